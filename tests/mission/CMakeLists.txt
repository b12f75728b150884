# The mission and what ground commands do to it, without a task, a plant or DDS.
funnelfc_add_gtest(test_mission SOURCES test_mission.cpp LIBS funnelfc_mission LABELS unit)
