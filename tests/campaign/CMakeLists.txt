# Monte Carlo campaigns (sim_host/campaign, funnel-campaign): the campaign file and its bad inputs through the CLI,
# the draws, the statistics, feasibility and the shard files (unit); campaigns flown by the engines (closed_loop).
funnelfc_add_gtest(test_campaign
  SOURCES test_campaign_file.cpp test_statistics.cpp test_feasibility.cpp test_results.cpp test_campaign_cli.cpp
  LIBS funnelfc_campaign funnelfc_sim
  LABELS unit
  THREADS "APoolOfThreads")  # runScenario on two threads at once
target_compile_definitions(test_campaign PRIVATE FUNNEL_CAMPAIGN_EXE="$<TARGET_FILE:funnel-campaign>")
add_dependencies(test_campaign funnel-campaign)

# The engines need GNU parallel (Debian parallel, installed by tools/setup.sh).
funnelfc_add_gtest(test_campaign_flights
  SOURCES test_campaign_flights.cpp
  LIBS funnelfc_campaign funnelfc_sim
  LABELS closed_loop)
target_compile_definitions(test_campaign_flights PRIVATE FUNNEL_CAMPAIGN_EXE="$<TARGET_FILE:funnel-campaign>")
add_dependencies(test_campaign_flights funnel-campaign funnel-sim)

# The Slurm engine on a single-node cluster that tools/slurm_single_node.sh starts and stops around the test (Debian
# munge and slurm-wlm, installed by tools/setup.sh; no systemd; root, as CI runs). Label slurm: about 30 s, in the
# whole suite and .ci/run, not in the fast preset; skipped (status 77 of the script) when not root.
funnelfc_add_gtest(test_campaign_slurm
  SOURCES test_campaign_slurm.cpp
  LIBS funnelfc_sim
  LABELS slurm
  PROPERTIES RESOURCE_LOCK slurm_cluster)
target_compile_definitions(test_campaign_slurm PRIVATE FUNNEL_CAMPAIGN_EXE="$<TARGET_FILE:funnel-campaign>")
add_dependencies(test_campaign_slurm funnel-campaign)
