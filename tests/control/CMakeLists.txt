# Unit tests of the firmware control math (firmware/control): one behaviour per test.
funnelfc_add_gtest(test_control
  SOURCES
    test_funnel.cpp
    test_error_transform.cpp
    test_terminal.cpp
    test_switching.cpp
    test_channel_law.cpp
    test_channel_adaptation.cpp
    test_command_filter.cpp
    test_attitude_reference.cpp
    test_mixer.cpp
    test_pid_cascade.cpp
    test_control_chain.cpp
    test_trajectory.cpp
  LIBS funnelfc_control
  LABELS unit)
