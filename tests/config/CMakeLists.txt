# The configuration model: the firmware's validation rules, the task refusing what breaks them, the host's
# one-line messages and the configuration fingerprint.
funnelfc_add_gtest(test_config SOURCES test_config_validation.cpp test_toml_limits.cpp LIBS funnelfc_config LABELS unit)
