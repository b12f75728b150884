# cmake -DSOURCE_DIR=<repo> -DPRESET=<fw-preset> [-DBUILD_DIR=<folder>] -P build_image.cmake
#
# Configures and builds a firmware image through its preset (nested cross build in BUILD_DIR, by default the
# preset's own build/<preset>), for the tests that boot it. Incremental after the first run.
find_program(ARM_GXX arm-none-eabi-g++)
if(NOT ARM_GXX)
  message(FATAL_ERROR "arm-none-eabi-g++ not found: install the cross toolchain (tools/setup.sh)")
endif()
if(BUILD_DIR)
  set(configure --preset ${PRESET} -B ${BUILD_DIR})
  set(build --build ${BUILD_DIR})
else()
  set(configure --preset ${PRESET})
  set(build --build --preset ${PRESET})
endif()
foreach(step configure build)
  execute_process(COMMAND ${CMAKE_COMMAND} ${${step}} WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " shown "${${step}}")
    message(FATAL_ERROR "cmake ${shown} failed (exit status ${rc})")
  endif()
endforeach()
