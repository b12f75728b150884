# libFuzzer harnesses, one per parser (FUNNELFC_BUILD_FUZZERS, clang only; preset asan). Each fuzz_<what>.cpp
# feeds its bytes to one parser and catches only the error its API documents (sim::ConfigError's one line); any
# other exception, a sanitizer report, a crash, a hang or a broken invariant is a finding.
#
# ctest label fuzz:
#   fuzz.<harness>.run                 the harness for FUNNELFC_FUZZ_SECONDS on a copy of corpus/<harness>
#                                      (the repository is never written); fails on any finding
#   fuzz.<harness>.regression.<file>   the harness once on each input of regressions/<harness> (earlier findings)
# Long runs with a corpus that grows outside the repository: tools/fuzz.sh (docs/testing.md).
set(FUNNELFC_FUZZ_SECONDS 30 CACHE STRING "How long each fuzz.<harness>.run test fuzzes [s]")

# Regression inputs of findings whose fix is not in this tree yet: regressions/open.txt, "<harness>/<file>  <why>"
# per line. Their tests are expected to fail (WILL_FAIL) and their harness's run test is disabled until the fix
# lands; then ctest reports the regression test as failing, and the line goes.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/open.txt _open_findings REGEX "^[^#]")
set(_open_inputs "")
set(_open_harnesses "")
foreach(line IN LISTS _open_findings)
  string(REGEX MATCH "^[^ /]+/[^ ]+" input "${line}")
  string(REGEX MATCH "^[^ /]+" harness "${line}")
  list(APPEND _open_inputs ${input})
  list(APPEND _open_harnesses ${harness})
endforeach()

# Writes the seed inputs that come from our own encoders (PIL frames, DDS commands, flight logs) into a folder:
# how corpus/ was made, kept so that it can be made again after a format change.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE funnelfc_protocol funnelfc_dds funnelfc_dds_types funnelfc_sim
                      funnelfc_host_flags)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR}/sim_host/dds/src)
target_compile_definitions(fuzz_make_seeds PRIVATE FUNNELFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# funnelfc_add_fuzzer(<name> LIBS <targets...>): fuzz_<what>.cpp into a libFuzzer binary and its ctest tests.
function(funnelfc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS;INCLUDES" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} funnelfc_host_flags)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${ARG_INCLUDES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE FUNNELFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  add_test(NAME fuzz.${name}.run
           COMMAND bash ${PROJECT_SOURCE_DIR}/tools/fuzz.sh --seconds ${FUNNELFC_FUZZ_SECONDS} --build-dir
                   ${CMAKE_BINARY_DIR} --no-build --scratch ${CMAKE_CURRENT_BINARY_DIR}/run/${name} ${name})
  math(EXPR timeout "${FUNNELFC_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz.${name}.run PROPERTIES LABELS fuzz TIMEOUT ${timeout})
  if(name IN_LIST _open_harnesses)
    set_tests_properties(fuzz.${name}.run PROPERTIES DISABLED TRUE)  # regressions/open.txt
  endif()

  file(GLOB inputs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}/*)
  foreach(input IN LISTS inputs)
    get_filename_component(file ${input} NAME)
    add_test(NAME fuzz.${name}.regression.${file} COMMAND ${name} -timeout=60 -rss_limit_mb=4096 ${input})
    set_tests_properties(fuzz.${name}.regression.${file} PROPERTIES LABELS fuzz TIMEOUT 120)
    if("${name}/${file}" IN_LIST _open_inputs)
      set_tests_properties(fuzz.${name}.regression.${file} PROPERTIES WILL_FAIL TRUE)
    endif()
  endforeach()
endfunction()

funnelfc_add_fuzzer(fuzz_scenario LIBS funnelfc_config)
funnelfc_add_fuzzer(fuzz_vehicle LIBS funnelfc_config)
funnelfc_add_fuzzer(fuzz_flight_log LIBS funnelfc_replay funnelfc_config)
funnelfc_add_fuzzer(fuzz_pil_frames LIBS funnelfc_protocol funnelfc_recording)
funnelfc_add_fuzzer(fuzz_dds_command LIBS funnelfc_dds funnelfc_dds_types funnelfc_ground
                    INCLUDES ${PROJECT_SOURCE_DIR}/sim_host/dds/src)
