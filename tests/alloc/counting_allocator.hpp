#pragma once
/// @file
/// Counting allocator for the allocation tests. counting_allocator.cpp replaces the global operator new/delete
/// (every standard overload) and the C allocation functions of this binary; each forwards to glibc's own
/// allocator (__libc_malloc, ...) and, while counting is armed, counts the call.
///
/// Use: arm(), run the code under test, disarm(), then look at count(). Between arm() and disarm() nothing
/// may allocate on the test's behalf: no GoogleTest assertions, no std::string, no streams; collect results
/// in plain variables and assert after disarm().

#include <cstdint>
#include <string>

namespace funnelfc::test::alloc {

/// Resets the counters and starts counting allocations (all threads; the tests run on one).
void arm();

/// Stops counting. The counters keep their values until the next arm().
void disarm();

/// Allocations counted since the last arm(): operator new of any form, malloc, calloc, realloc,
/// reallocarray, aligned_alloc, posix_memalign, memalign, valloc, pvalloc.
[[nodiscard]] std::uint64_t count();

/// Releases of non-null pointers counted since the last arm(): operator delete of any form and free.
[[nodiscard]] std::uint64_t frees();

/// The call stack of the first allocation counted since the last arm(), one demangled frame per line;
/// empty when there was none. Allocates: call it only after disarm().
[[nodiscard]] std::string firstAllocationStack();

}  // namespace funnelfc::test::alloc
