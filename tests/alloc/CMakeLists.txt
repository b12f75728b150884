# The control task never allocates after initialisation (STYLE habit 4). The binary replaces the global
# allocator (counting_allocator.cpp), so it stays a binary of its own, linked with nothing else's tests.
# Not in the sanitizer trees: it replaces malloc itself (through glibc's __libc_malloc), which is the allocator
# ASan and TSan replace; the two cannot both own the heap.
if(NOT FUNNELFC_SANITIZE)
  funnelfc_add_gtest(test_alloc SOURCES test_alloc.cpp counting_allocator.cpp LIBS funnelfc_sim LABELS closed_loop)
  # Export the binary's symbols, so that the stack of an unexpected allocation shows function names.
  set_target_properties(test_alloc PROPERTIES ENABLE_EXPORTS ON)
endif()
