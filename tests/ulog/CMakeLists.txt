# PX4 ULog: the writer and reader of sim_host/ulog, the flight log's frames and parameters (unit), and flight.ulg of
# real runs read by the tests' own reader (ulog_check.py), with funnel-log's check, export and info.
funnelfc_add_gtest(test_ulog SOURCES test_ulog.cpp LIBS funnelfc_recording LABELS unit)

add_test(NAME tools.flight_ulog
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_flight_ulog.py $<TARGET_FILE:funnel-sim>
                 $<TARGET_FILE:funnel-log> ${PROJECT_SOURCE_DIR})
set_tests_properties(tools.flight_ulog PROPERTIES LABELS "tools" TIMEOUT 600)
