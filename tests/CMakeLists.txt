find_package(GTest REQUIRED)
include(GoogleTest)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# Where the firmware.build.netduinoplus2 fixture cross-builds the netduinoplus2 images (a nested build through the
# fw-netduinoplus2 preset, in this folder instead of the preset's). The firmware and PIL tests find the images here.
set(FUNNELFC_FW_BUILD_DIR "${CMAKE_BINARY_DIR}/fw-netduinoplus2" CACHE PATH
    "Build folder of the netduinoplus2 images that the firmware and PIL tests boot")
set(FUNNELFC_FW_FLIGHT_ELF ${FUNNELFC_FW_BUILD_DIR}/funnelfc-netduinoplus2.elf)
set(FUNNELFC_FW_BENCH_ELF ${FUNNELFC_FW_BUILD_DIR}/funnelfc-netduinoplus2-bench.elf)
set(FUNNELFC_FW_PIL_ELF ${FUNNELFC_FW_BUILD_DIR}/funnelfc-netduinoplus2-pil.elf)
set(FUNNELFC_FW_PIL_REALISTIC_ELF ${FUNNELFC_FW_BUILD_DIR}/funnelfc-netduinoplus2-pil-realistic.elf)
# The tests that cross-build and boot those images (firmware.build/qemu/cost, pil). The sanitizer presets turn them
# off: they test the images, not host code, and the cross-build needs none of the sanitizer tree.
option(FUNNELFC_FIRMWARE_IMAGE_TESTS "Register the tests that cross-build and boot the firmware images" ON)

# funnelfc_add_gtest(<name> SOURCES <files...> LIBS <targets...> LABELS <labels...> [SLOW <regex>]
#                    [THREADS <regex>] [SERIAL] [PROPERTIES <prop> <value> ...])
# LABELS: the ctest labels of every test of the binary, by kind: unit (pure and fast: control math, protocol,
# plant, configuration), closed_loop (SITL runs), dds, firmware, pil; slow marks what takes over ~20 s.
# SLOW: the tests whose names match this regex get the label slow too (ctest --preset fast leaves them out).
# THREADS: the tests whose names match this regex get the label threads too: they run our code on more than one
# thread (recorder ring, real-time runner, DDS publisher and ground link); ctest --preset tsan runs them.
# SERIAL: ctest runs these tests alone (timing-sensitive tests across processes, e.g. DDS loss over loopback).
# PROPERTIES: test properties set on every discovered test (e.g. FIXTURES_REQUIRED fw_netduinoplus2, so that
# tests that boot a firmware image wait for the fixture that cross-builds it).
# ctest names the tests "<prefix>.<Suite>.<Test>", with the binary's name less "test_" as prefix
# (e.g. alloc.ControlTask...), so that `ctest -R alloc` selects one binary's tests.
function(funnelfc_add_gtest name)
  cmake_parse_arguments(ARG "SERIAL" "SLOW;THREADS" "SOURCES;LIBS;PROPERTIES;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    message(FATAL_ERROR "funnelfc_add_gtest(${name}): LABELS missing (unit, closed_loop, dds, firmware, pil, slow)")
  endif()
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
  # Labels go on after discovery (gtest_discover_tests would split a list of them): a ctest include file, run
  # after the discovered tests' own, labels the tests that discovery listed in ${name}_TESTS.
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  set(content "if(${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${ARG_LABELS}\")\n")
  if(ARG_SLOW OR ARG_THREADS)
    string(APPEND content "  foreach(t IN LISTS ${name}_TESTS)\n    set(labels \"${ARG_LABELS}\")\n")
    if(ARG_SLOW)
      string(APPEND content "    if(t MATCHES \"${ARG_SLOW}\")\n      list(APPEND labels slow)\n    endif()\n")
    endif()
    if(ARG_THREADS)
      string(APPEND content "    if(t MATCHES \"${ARG_THREADS}\")\n      list(APPEND labels threads)\n    endif()\n")
    endif()
    string(APPEND content "    set_tests_properties(\${t} PROPERTIES LABELS \"\${labels}\")\n  endforeach()\n")
  endif()
  string(APPEND content "endif()\n")
  file(WRITE ${labels_file} "${content}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
endfunction()

add_subdirectory(control)
add_subdirectory(estimation)
add_subdirectory(plant)
add_subdirectory(sensors)
add_subdirectory(sim)
add_subdirectory(closed_loop)
add_subdirectory(replay)
add_subdirectory(mission)
add_subdirectory(config)
add_subdirectory(alloc)
add_subdirectory(dds)
add_subdirectory(benchmarks)
add_subdirectory(firmware)
add_subdirectory(protocol)
if(FUNNELFC_FIRMWARE_IMAGE_TESTS)
  add_subdirectory(pil)
endif()
add_subdirectory(output)
add_subdirectory(campaign)
add_subdirectory(ulog)
if(FUNNELFC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The plotting tool, with Debian's python3 (matplotlib, numpy).
add_test(NAME tools.plot_run COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_plot_run.py)
set_tests_properties(tools.plot_run PROPERTIES LABELS "tools;slow")
# The campaign report (tools/campaign_report.py) on a synthetic campaign folder, and its refusals.
add_test(NAME tools.campaign_report COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_campaign_report.py)
set_tests_properties(tools.campaign_report PROPERTIES LABELS "tools;slow" TIMEOUT 600)
# The cascade's gain search (tools/tune_pid.py): its refusals, its start, its order of candidates and the tuning
# campaign it writes (no flight: a stand-in for funnel-campaign).
add_test(NAME tools.tune_pid COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_tune_pid.py)
set_tests_properties(tools.tune_pid PROPERTIES LABELS "tools")
# The robust variant's search (tools/tune_robust.py): its refusals, its start, its tables, and the gate of the paper
# runs against a stand-in funnel-sim.
add_test(NAME tools.tune_robust COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_tune_robust.py)
set_tests_properties(tools.tune_robust PROPERTIES LABELS "tools")
# The ROS 2 interface package against the IDL, parsed and translated by Debian's rosidl tools.
add_test(NAME tools.funnelfc_msgs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/ros2/test_funnelfc_msgs.py)
set_tests_properties(tools.funnelfc_msgs PROPERTIES LABELS tools)
# The DDS Security material (tools/dds_security_setup.sh): identities that verify (or, as meant, do not), signed
# documents that verify and stop verifying when touched, subjects taken from the certificates, and its refusals.
add_test(NAME tools.dds_security_setup
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_dds_security_setup.py)
set_tests_properties(tools.dds_security_setup PROPERTIES LABELS "tools")
# The realism ladder (tools/realism_ladder.sh, ladder_table.py) flown with the built funnel-sim, and
# tools/plot_estimation.py on the realistic run; about 20 s.
add_test(NAME tools.realism_ladder
         COMMAND ${CMAKE_COMMAND} -E env FUNNEL_SIM=$<TARGET_FILE:funnel-sim>
                 /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_realism_ladder.py)
set_tests_properties(tools.realism_ladder PROPERTIES LABELS "tools;slow" TIMEOUT 900)

# Lint (STYLE habit 15): the formatting of the C++ sources and clang-tidy over the host build's firmware/, hal/
# and sim_host/ sources (tools/check_format.sh, tools/run_tidy.sh).
# lint.format fails until the tree has been formatted in one commit (tools/check_format.sh --fix).
option(FUNNELFC_LINT_FORMAT "Register the lint.format test (clang-format over the C++ sources)" ON)
if(FUNNELFC_LINT_FORMAT)
  add_test(NAME lint.format COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_format.sh)
  set_tests_properties(lint.format PROPERTIES LABELS lint TIMEOUT 300)
endif()
# clang-tidy runs two files at a time: the test takes both of ctest's slots.
add_test(NAME lint.tidy COMMAND bash ${PROJECT_SOURCE_DIR}/tools/run_tidy.sh ${CMAKE_BINARY_DIR})
set_tests_properties(lint.tidy PROPERTIES LABELS "lint;slow" PROCESSORS 2 TIMEOUT 1800)
