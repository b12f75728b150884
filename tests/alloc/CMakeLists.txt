# The control task never allocates after initialisation (STYLE habit 4). The binary replaces the global
# allocator (counting_allocator.cpp), so it stays a binary of its own, linked with nothing else's tests.
funnelfc_add_gtest(test_alloc SOURCES test_alloc.cpp counting_allocator.cpp LIBS funnelfc_sim LABELS closed_loop)
# Export the binary's symbols, so that the stack of an unexpected allocation shows function names.
set_target_properties(test_alloc PROPERTIES ENABLE_EXPORTS ON)
