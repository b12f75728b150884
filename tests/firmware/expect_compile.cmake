# cmake -DCXX=<compiler> -DSOURCE=<file.cpp> -DINCLUDES=<dir|dir> [-DEXPECT_ERROR=<regex> [-DEXPECT_NOTE=<regex>]]
#       [-DVEHICLE=<vehicle.toml> -DSCENARIO=<scenario.toml> -DPYTHON=<python3> -DGENERATOR=<vehicle_gen.py>
#        -DWORKDIR=<dir> [-DEDIT_OLD=<text> -DEDIT_NEW=<text>]]
#       -P expect_compile.cmake
#
# Compiles SOURCE (syntax only). With EXPECT_ERROR: the compile must fail and its output match the regex (a bad
# board is refused with a message naming it and the problem), and EXPECT_NOTE too when given (the values).
# Without: it must succeed. With VEHICLE: first generates the vehicle headers (funnelfc/generated/vehicle.hpp,
# vehicle_rate.hpp) from VEHICLE, with EDIT_OLD replaced by EDIT_NEW, into WORKDIR, which joins the includes.
foreach(var CXX SOURCE INCLUDES)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "expect_compile.cmake: ${var} is not set")
  endif()
endforeach()
set(args -std=c++20 -fsyntax-only -Wall -Wextra -Werror)
string(REPLACE "|" ";" INCLUDES "${INCLUDES}")
if(DEFINED VEHICLE)
  file(READ ${VEHICLE} vehicle_text)
  if(DEFINED EDIT_OLD)
    string(FIND "${vehicle_text}" "${EDIT_OLD}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${VEHICLE}: '${EDIT_OLD}' not found (the test's edit no longer applies)")
    endif()
    string(REPLACE "${EDIT_OLD}" "${EDIT_NEW}" vehicle_text "${vehicle_text}")
  endif()
  file(MAKE_DIRECTORY ${WORKDIR})
  file(WRITE ${WORKDIR}/vehicle.toml "${vehicle_text}")
  execute_process(COMMAND ${PYTHON} ${GENERATOR} ${WORKDIR}/vehicle.toml --scenario ${SCENARIO}
                          -o ${WORKDIR}/generated/funnelfc/generated/vehicle.hpp --source-name vehicle.toml
                  RESULT_VARIABLE gen_rc ERROR_VARIABLE gen_err)
  if(NOT gen_rc EQUAL 0)
    message(FATAL_ERROR "${VEHICLE}: the generator refused it: ${gen_err}")
  endif()
  list(APPEND INCLUDES ${WORKDIR}/generated)
endif()
foreach(dir ${INCLUDES})
  list(APPEND args -I${dir})
endforeach()
execute_process(COMMAND ${CXX} ${args} ${SOURCE} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(DEFINED EXPECT_ERROR)
  if(rc EQUAL 0)
    message(FATAL_ERROR "${SOURCE}: compiled, but this board must be refused (expected: ${EXPECT_ERROR})")
  endif()
  if(NOT out MATCHES "${EXPECT_ERROR}")
    message(FATAL_ERROR "${SOURCE}: refused, but without the expected message '${EXPECT_ERROR}':\n${out}")
  endif()
  if(DEFINED EXPECT_NOTE AND NOT out MATCHES "${EXPECT_NOTE}")
    message(FATAL_ERROR "${SOURCE}: refused, but the output does not show '${EXPECT_NOTE}':\n${out}")
  endif()
  string(REGEX MATCH "[^\n]*${EXPECT_ERROR}[^\n]*" line "${out}")
  message(STATUS "refused as expected: ${line}")
else()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${SOURCE}: does not compile:\n${out}")
  endif()
  message(STATUS "${SOURCE}: compiles")
endif()
