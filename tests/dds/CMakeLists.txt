# DDS edge: command validation, publisher → subscriber loopback, funnel-telemetry against a fake vehicle
# in another process, no allocation on the control thread, and the benchmarks.
funnelfc_add_gtest(test_dds
  SOURCES test_command_validator.cpp test_dds_loopback.cpp test_funnel_telemetry_cli.cpp test_runner_dds.cpp
          test_sim_to_telemetry.cpp test_runner_commands.cpp
  LIBS funnelfc_dds_run funnelfc_sim funnelfc_replay
  LABELS dds
  SLOW "^dds\.SimToTelemetry"  # two processes over 10 s
  THREADS "."  # the publisher's and the ground link's threads beside Fast DDS's
  SERIAL)  # loss and latency over loopback: not in parallel with other tests
target_compile_definitions(test_dds PRIVATE FUNNEL_TELEMETRY_EXE="$<TARGET_FILE:funnel-telemetry>"
                                            FAKE_VEHICLE_EXE="$<TARGET_FILE:dds_fake_vehicle>")
add_dependencies(test_dds funnel-telemetry dds_fake_vehicle funnel-sim)

# DDS Security material checked before Fast DDS loads it, on enclaves of tools/dds_security_setup.sh.
funnelfc_add_gtest(test_security_material SOURCES test_security_material.cpp LIBS funnelfc_dds LABELS unit)
# DDS Security over loopback: the vehicle, an authorized ground station, an observer, a stranger of another CA and
# a participant without security; the tools' refusals of bad material.
funnelfc_add_gtest(test_dds_security
  SOURCES test_dds_security.cpp
  LIBS funnelfc_dds_run funnelfc_sim funnelfc_replay
  LABELS dds
  THREADS "."
  SERIAL)
target_compile_definitions(test_dds_security PRIVATE FUNNEL_TELEMETRY_EXE="$<TARGET_FILE:funnel-telemetry>"
                                                     FUNNEL_SIM_EXE="$<TARGET_FILE:funnel-sim>")
add_dependencies(test_dds_security funnel-telemetry funnel-sim)

find_package(CLI11 REQUIRED)
add_executable(dds_fake_vehicle fake_vehicle.cpp)
target_link_libraries(dds_fake_vehicle PRIVATE funnelfc_dds funnelfc_sim CLI11::CLI11 funnelfc_host_flags)
target_compile_definitions(dds_fake_vehicle PRIVATE FUNNELFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # dds_test_support.hpp

# Replaces the global operator new: a binary of its own.
# Not in the sanitizer trees: their runtimes own operator new (TSan defines it), which this binary replaces.
if(NOT FUNNELFC_SANITIZE)
  funnelfc_add_gtest(test_dds_alloc SOURCES test_publish_alloc.cpp LIBS funnelfc_dds LABELS dds)
endif()

find_package(benchmark REQUIRED)
add_executable(bench_dds bench_dds.cpp)
target_link_libraries(bench_dds PRIVATE funnelfc_dds fastrtps benchmark::benchmark funnelfc_host_flags)
target_compile_definitions(bench_dds PRIVATE FUNNELFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The benchmarks must keep running; this smoke test asserts nothing about time (EndToEnd/1000 paces 3 s).
add_test(NAME bench_dds.smoke
         COMMAND bench_dds --benchmark_filter=PublishEnqueue|EndToEnd/1000|EndToEndSecure/1000 --benchmark_min_time=0.01)
set_tests_properties(bench_dds.smoke PROPERTIES LABELS dds)
