#pragma once
/// @file
/// Lock-free single-producer single-consumer ring of trivially copyable records.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstring>
#include <new>
#include <type_traits>

namespace funnelfc::hal::host {

/// Bounded SPSC ring: tryPush (producer thread) and tryPop (consumer thread) never block and never allocate.
/// @tparam Capacity a power of two; the ring holds up to Capacity records.
template <class T, std::size_t Capacity>
// NOLINTNEXTLINE(cppcoreguidelines-pro-type-member-init): slots_ is raw storage, each slot written before it is read
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>);
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");

 public:
  /// Producer: copies @p value in; false when full (the caller counts the drop).
  bool tryPush(const T& value) {
    return tryPushWith([&value](unsigned char* slot) { std::memcpy(slot, &value, sizeof(T)); });
  }

  /// Producer: writes the next record in place, @p fill(T&) setting every field; false when full. A record
  /// assembled from parts (a snapshot and its annotations) goes into its slot without a copy on the stack first.
  template <class Fill>
  bool tryEmplace(Fill&& fill) {
    // The slot's bytes are storage for a T (an implicit-lifetime type, all of whose fields fill sets).
    // NOLINTNEXTLINE(readability-non-const-parameter): fill writes the slot through the T* cast
    return tryPushWith([&fill](unsigned char* slot) { fill(*reinterpret_cast<T*>(slot)); });
  }

 private:
  template <class Write>
  bool tryPushWith(Write&& write) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ == Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == Capacity) {
        return false;
      }
    }
    write(slots_[head & kMask].bytes);
    head_.store(head + 1, std::memory_order_release);
    // The next slot's lines were last read by the consumer's core: ask for them now, for writing, so the
    // ownership transfer overlaps the producer's next period instead of stalling its next push.
    const unsigned char* next = slots_[(head + 1) & kMask].bytes;
    for (std::size_t offset = 0; offset < sizeof(T); offset += kLine) {
      prefetchForWrite(next + offset);
    }
    return true;
  }

 public:
  /// Consumer: copies the oldest record out; false when empty.
  bool tryPop(T& out) {
    return tryConsume([&out](const T& record) { std::memcpy(&out, &record, sizeof(T)); });
  }

  /// Consumer: hands the oldest record to @p use(const T&) where it lies, then frees its slot; false when
  /// empty. The reference is valid only during the call.
  template <class Use>
  bool tryConsume(Use&& use) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) {
        return false;
      }
    }
    use(*reinterpret_cast<const T*>(slots_[tail & kMask].bytes));
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Producer: true when a push would succeed. Reads the consumer's index only when the producer's cached view
  /// says full, so calling it every period costs no cache-line transfer.
  [[nodiscard]] bool hasRoom() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ == Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
    }
    return head - tail_cache_ < Capacity;
  }

  /// Records waiting; exact from either thread only when the other is idle.
  [[nodiscard]] std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  static constexpr std::size_t capacity() { return Capacity; }

 private:
  /// PREFETCHW on x86-64: the line arrives owned (exclusive), not shared. GCC's __builtin_prefetch(p, 1) emits
  /// it only when the target flags name the feature, and a shared line still costs an invalidation round trip
  /// at the store. Elsewhere the builtin's write hint.
  static void prefetchForWrite(const unsigned char* p) {
#if defined(__x86_64__)
    asm volatile("prefetchw %0" : : "m"(*p));
#else
    __builtin_prefetch(p, 1);
#endif
  }

  static constexpr std::size_t kMask = Capacity - 1;
  static constexpr std::size_t kLine = 64;
  alignas(kLine) std::atomic<std::size_t> head_{0};
  alignas(kLine) std::size_t tail_cache_ = 0;  // producer's view of tail_
  alignas(kLine) std::atomic<std::size_t> tail_{0};
  alignas(kLine) std::size_t head_cache_ = 0;  // consumer's view of head_
  // Raw storage: no constructor runs over megabytes of slots, each is written before it is read.
  struct Slot {
    alignas(T) unsigned char bytes[sizeof(T)];
  };
  alignas(kLine) std::array<Slot, Capacity> slots_;
};

}  // namespace funnelfc::hal::host
