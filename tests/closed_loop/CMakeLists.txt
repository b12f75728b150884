funnelfc_add_gtest(test_closed_loop SOURCES test_plant.cpp test_paper_scenario.cpp test_control_task.cpp test_timing.cpp
                   test_config_validation.cpp
                   LIBS funnelfc_sim)
