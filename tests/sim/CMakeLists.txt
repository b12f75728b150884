# Bad-input handling of the host: board and scenario files, the runner's start checks, the funnel-sim CLI.
funnelfc_add_gtest(test_scenario
  SOURCES test_scenario_load.cpp test_runner_start.cpp test_funnel_sim_cli.cpp test_recorder_format.cpp test_resident.cpp
  LIBS funnelfc_sim
  LABELS unit)
add_dependencies(test_scenario funnel-sim)
