# Outputs that never lose data: staging beside the target, the lock, the atomic replacement.
funnelfc_add_gtest(test_output SOURCES test_staged_output.cpp LIBS funnelfc_output LABELS unit)
