// Replacement global allocation functions that count while armed and forward to glibc's allocator.
//
// glibc lets a program interpose malloc and friends; its own internal users (strdup, fopen, ...) then call
// the program's versions too. Forwarding to the __libc_* entry points keeps glibc's allocator underneath,
// so memory from either side can be released by either side. operator new forwards to __libc_* directly (not
// to malloc), so one allocation is counted once.

#include "counting_allocator.hpp"

#include <cxxabi.h>
#include <execinfo.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <string>

extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void* __libc_calloc(std::size_t count, std::size_t size) noexcept;
void* __libc_realloc(void* pointer, std::size_t size) noexcept;
void __libc_free(void* pointer) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t size) noexcept;
void* __libc_valloc(std::size_t size) noexcept;
void* __libc_pvalloc(std::size_t size) noexcept;
}

namespace {

constexpr int kMaxFrames = 48;

// Lock-free atomics: safe to touch from inside malloc, before main and from any thread.
std::atomic<bool> g_armed{false};
std::atomic<std::uint64_t> g_allocations{0};
std::atomic<std::uint64_t> g_frees{0};
void* g_first_stack[kMaxFrames];
std::atomic<int> g_first_depth{0};
// Set while the hook itself runs: backtrace() may allocate, and that must neither recurse nor count.
thread_local bool t_in_hook = false;

static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<std::uint64_t>::is_always_lock_free);

[[gnu::noinline]] void noteAllocation() {
  if (!g_armed.load(std::memory_order_relaxed) || t_in_hook) {
    return;
  }
  t_in_hook = true;
  if (g_allocations.fetch_add(1, std::memory_order_relaxed) == 0) {
    g_first_depth.store(backtrace(g_first_stack, kMaxFrames), std::memory_order_relaxed);
  }
  t_in_hook = false;
}

void noteFree(const void* pointer) {
  if (pointer != nullptr && g_armed.load(std::memory_order_relaxed) && !t_in_hook) {
    g_frees.fetch_add(1, std::memory_order_relaxed);
  }
}

void* rawAllocate(std::size_t size, std::size_t alignment) {
  if (size == 0) {
    size = 1;  // operator new must return a distinct non-null pointer for size 0
  }
  return alignment <= __STDCPP_DEFAULT_NEW_ALIGNMENT__ ? __libc_malloc(size) : __libc_memalign(alignment, size);
}

/// The throwing operator new: retries through the new-handler, throws std::bad_alloc without one.
void* allocateOrThrow(std::size_t size, std::size_t alignment) {
  noteAllocation();
  for (;;) {
    if (void* p = rawAllocate(size, alignment)) {
      return p;
    }
    const std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) {
      throw std::bad_alloc();
    }
    handler();
  }
}

void* allocateOrNull(std::size_t size, std::size_t alignment) noexcept {
  try {
    return allocateOrThrow(size, alignment);
  } catch (...) {
    return nullptr;
  }
}

void release(void* pointer) noexcept {
  noteFree(pointer);
  __libc_free(pointer);
}

std::string demangledFrame(const char* line) {
  // backtrace_symbols: "binary(mangled+0x1f) [0x...]"; keep the line when it has no symbol.
  const std::string text(line);
  const std::size_t open = text.find('(');
  const std::size_t plus = text.find('+', open == std::string::npos ? 0 : open);
  if (open == std::string::npos || plus == std::string::npos || plus == open + 1) {
    return text;
  }
  const std::string mangled = text.substr(open + 1, plus - open - 1);
  int status = 0;
  char* demangled = abi::__cxa_demangle(mangled.c_str(), nullptr, nullptr, &status);
  if (status != 0 || demangled == nullptr) {
    return text;
  }
  std::string result = text.substr(0, open + 1) + demangled + text.substr(plus);
  std::free(demangled);
  return result;
}

}  // namespace

namespace funnelfc::test::alloc {

void arm() {
  // backtrace() loads the unwinder on its first call, which allocates: do that now, uncounted.
  void* warm_up[2];
  (void)backtrace(warm_up, 2);
  g_allocations.store(0);
  g_frees.store(0);
  g_first_depth.store(0);
  g_armed.store(true);
}

void disarm() { g_armed.store(false); }

std::uint64_t count() { return g_allocations.load(); }

std::uint64_t frees() { return g_frees.load(); }

std::string firstAllocationStack() {
  const int depth = g_first_depth.load();
  if (depth <= 1) {
    return {};
  }
  // Frame 0 is noteAllocation itself.
  char** symbols = backtrace_symbols(g_first_stack + 1, depth - 1);
  if (symbols == nullptr) {
    return "(backtrace_symbols failed)\n";
  }
  std::string stack;
  for (int i = 0; i < depth - 1; ++i) {
    stack += "  #" + std::to_string(i) + " " + demangledFrame(symbols[i]) + "\n";
  }
  std::free(symbols);
  return stack;
}

}  // namespace funnelfc::test::alloc

// ---- C allocation functions ----

extern "C" {

void* malloc(std::size_t size) noexcept {
  noteAllocation();
  return __libc_malloc(size);
}

void* calloc(std::size_t count, std::size_t size) noexcept {
  noteAllocation();
  return __libc_calloc(count, size);
}

/// Every realloc counts as an allocation, also a shrink or realloc(p, 0): each is heap traffic.
void* realloc(void* pointer, std::size_t size) noexcept {
  noteAllocation();
  return __libc_realloc(pointer, size);
}

void* reallocarray(void* pointer, std::size_t count, std::size_t size) noexcept {
  std::size_t bytes = 0;
  if (__builtin_mul_overflow(count, size, &bytes)) {
    errno = ENOMEM;
    return nullptr;
  }
  noteAllocation();
  return __libc_realloc(pointer, bytes);
}

void free(void* pointer) noexcept { release(pointer); }

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  noteAllocation();
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0 || alignment == 0) {
    return EINVAL;
  }
  noteAllocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) {
    return ENOMEM;
  }
  *out = p;
  return 0;
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  noteAllocation();
  return __libc_memalign(alignment, size);
}

void* valloc(std::size_t size) noexcept {
  noteAllocation();
  return __libc_valloc(size);
}

void* pvalloc(std::size_t size) noexcept {
  noteAllocation();
  return __libc_pvalloc(size);
}

}  // extern "C"

// ---- operator new / delete, every replaceable form ----

void* operator new(std::size_t size) { return allocateOrThrow(size, 0); }
void* operator new[](std::size_t size) { return allocateOrThrow(size, 0); }
void* operator new(std::size_t size, const std::nothrow_t& /*tag*/) noexcept { return allocateOrNull(size, 0); }
void* operator new[](std::size_t size, const std::nothrow_t& /*tag*/) noexcept { return allocateOrNull(size, 0); }
void* operator new(std::size_t size, std::align_val_t alignment) {
  return allocateOrThrow(size, static_cast<std::size_t>(alignment));
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return allocateOrThrow(size, static_cast<std::size_t>(alignment));
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t& /*tag*/) noexcept {
  return allocateOrNull(size, static_cast<std::size_t>(alignment));
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t& /*tag*/) noexcept {
  return allocateOrNull(size, static_cast<std::size_t>(alignment));
}

void operator delete(void* pointer) noexcept { release(pointer); }
void operator delete[](void* pointer) noexcept { release(pointer); }
void operator delete(void* pointer, const std::nothrow_t& /*tag*/) noexcept { release(pointer); }
void operator delete[](void* pointer, const std::nothrow_t& /*tag*/) noexcept { release(pointer); }
void operator delete(void* pointer, std::size_t /*size*/) noexcept { release(pointer); }
void operator delete[](void* pointer, std::size_t /*size*/) noexcept { release(pointer); }
void operator delete(void* pointer, std::align_val_t /*alignment*/) noexcept { release(pointer); }
void operator delete[](void* pointer, std::align_val_t /*alignment*/) noexcept { release(pointer); }
void operator delete(void* pointer, std::size_t /*size*/, std::align_val_t /*alignment*/) noexcept { release(pointer); }
void operator delete[](void* pointer, std::size_t /*size*/, std::align_val_t /*alignment*/) noexcept {
  release(pointer);
}
void operator delete(void* pointer, std::align_val_t /*alignment*/, const std::nothrow_t& /*tag*/) noexcept {
  release(pointer);
}
void operator delete[](void* pointer, std::align_val_t /*alignment*/, const std::nothrow_t& /*tag*/) noexcept {
  release(pointer);
}
