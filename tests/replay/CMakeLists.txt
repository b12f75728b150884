# The flight log (format, corrupt files, fuzz, fingerprint), the in-process replay, and funnel-replay's command
# line, including end-to-end runs through funnel-sim.
funnelfc_add_gtest(test_replay
  SOURCES test_flight_log.cpp test_replay.cpp test_funnel_replay_cli.cpp
  LIBS funnelfc_sim funnelfc_replay
  LABELS closed_loop
  THREADS "FunnelSimReplay")  # funnel-sim runs (recorder thread, --realtime) replayed
target_compile_definitions(test_replay PRIVATE FUNNEL_REPLAY_EXE="$<TARGET_FILE:funnel-replay>")
add_dependencies(test_replay funnel-sim funnel-replay)
