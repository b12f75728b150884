#pragma once
/// @file
/// Host memory that is faulted in when it is made, for the buffers the control loop and its writers stream
/// through (rings, write buffers). A page touched for the first time costs a fault; on a virtual machine with
/// shadow paging that is about 11 µs, against 0.9 µs a page for a mapping populated at once, and a fault taken
/// by one thread of the process can stall the others. A run's rings and buffers are megabytes: faulting them
/// in page by page while the loop runs costs milliseconds of a run that lasts tens of them.

#include <sys/mman.h>

#include <cstddef>
#include <new>
#include <utility>

namespace funnelfc::hal::host {

/// An anonymous mapping of at least @p bytes, populated (MAP_POPULATE) and zero-filled; none for 0 bytes.
/// Move-only.
class ResidentRegion {
 public:
  /// Throws std::bad_alloc when the mapping cannot be made.
  explicit ResidentRegion(std::size_t bytes) : size_(bytes) {
    if (size_ == 0) {
      return;
    }
    void* p = ::mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) {
      throw std::bad_alloc();
    }
    data_ = p;
  }
  ~ResidentRegion() {
    if (data_ != nullptr) {
      ::munmap(data_, size_);
    }
  }
  ResidentRegion(ResidentRegion&& other) noexcept
      : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}
  ResidentRegion& operator=(ResidentRegion&& other) noexcept {
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
    return *this;
  }
  ResidentRegion(const ResidentRegion&) = delete;
  ResidentRegion& operator=(const ResidentRegion&) = delete;

  [[nodiscard]] void* data() const { return data_; }
  [[nodiscard]] char* bytes() const { return static_cast<char*>(data_); }
  [[nodiscard]] std::size_t size() const { return size_; }

 private:
  void* data_ = nullptr;
  std::size_t size_ = 0;
};

/// One T constructed in its own ResidentRegion: for objects of megabytes (an SpscQueue of telemetry rows) that
/// would otherwise be faulted in by the loop's first pass over them.
template <class T>
class Resident {
 public:
  template <class... Args>
  explicit Resident(Args&&... args) : region_(sizeof(T)) {
    static_assert(alignof(T) <= 4096, "a mapping is page-aligned");
    if constexpr (sizeof...(Args) == 0) {
      object_ = ::new (region_.data()) T;  // default-initialised: the mapping is zero already, nothing to clear
    } else {
      object_ = ::new (region_.data()) T(std::forward<Args>(args)...);
    }
  }
  ~Resident() { object_->~T(); }
  Resident(const Resident&) = delete;
  Resident& operator=(const Resident&) = delete;

  T& operator*() const { return *object_; }
  T* operator->() const { return object_; }

 private:
  ResidentRegion region_;
  T* object_ = nullptr;
};

}  // namespace funnelfc::hal::host
