funnelfc_add_gtest(test_closed_loop SOURCES test_paper_scenario.cpp test_control_task.cpp test_timing.cpp
                   test_realistic_scenario.cpp test_estimator_task.cpp test_robust_variant.cpp
                   LIBS funnelfc_sim LABELS closed_loop
                   # the recorder's writer thread (runs with a run folder) and the real-time runner
                   THREADS "Determinism|RealtimeMode")
