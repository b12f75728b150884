find_package(GTest REQUIRED)
include(GoogleTest)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# funnelfc_add_gtest(<name> SOURCES <files...> LIBS <targets...> [SERIAL] [PROPERTIES <prop> <value> ...])
# SERIAL: ctest runs these tests alone (timing-sensitive tests across processes, e.g. DDS loss over loopback).
# PROPERTIES: test properties set on every discovered test (e.g. FIXTURES_REQUIRED fw_netduinoplus2, so that
# tests that boot a firmware image wait for the fixture that cross-builds it).
# ctest names the tests "<prefix>.<Suite>.<Test>", with the binary's name less "test_" as prefix
# (e.g. alloc.ControlTask...), so that `ctest -R alloc` selects one binary's tests.
function(funnelfc_add_gtest name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock funnelfc_host_flags)
  target_compile_definitions(${name} PRIVATE FUNNELFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             FUNNEL_SIM_EXE="$<TARGET_FILE:funnel-sim>")
  string(REGEX REPLACE "^test_" "" prefix "${name}")
  set(properties ${ARG_PROPERTIES})
  if(ARG_SERIAL)
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  if(properties)
    gtest_discover_tests(${name} TEST_PREFIX "${prefix}." DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
  else()
    gtest_discover_tests(${name} TEST_PREFIX "${prefix}." DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_subdirectory(control)
add_subdirectory(sim)
add_subdirectory(closed_loop)
add_subdirectory(replay)
add_subdirectory(mission)
add_subdirectory(alloc)
add_subdirectory(dds)
add_subdirectory(benchmarks)
add_subdirectory(firmware)
add_subdirectory(protocol)
add_subdirectory(pil)

# The plotting tool, with Debian's python3 (matplotlib, numpy).
add_test(NAME tools.plot_run COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_plot_run.py)
