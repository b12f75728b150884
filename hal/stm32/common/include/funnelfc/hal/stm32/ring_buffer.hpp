#pragma once
/// @file
/// Single-producer single-consumer ring of fixed capacity, for an interrupt handing data to the main loop
/// (or the other way round). Capacity a power of two; no heap, no locks.

#include <array>
#include <cstddef>
#include <cstdint>

#include "funnelfc/hal/stm32/board_spec.hpp"

namespace funnelfc::hal::stm32 {

template <class T, std::size_t kCapacity>
class SpscRing {
 public:
  static_assert(isPowerOfTwo(kCapacity), "SpscRing: the capacity must be a power of two");

  /// Producer side; false when full (the item is dropped).
  bool push(const T& item) {
    const std::uint32_t head = head_;
    if (head - tail_ == kCapacity) {
      return false;
    }
    items_[head & kMask] = item;
    asm volatile("" ::: "memory");  // the item is stored before the index that publishes it
    head_ = head + 1U;
    return true;
  }

  /// Consumer side; false when empty.
  bool pop(T& out) {
    const std::uint32_t tail = tail_;
    if (head_ == tail) {
      return false;
    }
    out = items_[tail & kMask];
    asm volatile("" ::: "memory");
    tail_ = tail + 1U;
    return true;
  }

  [[nodiscard]] std::size_t size() const { return head_ - tail_; }
  [[nodiscard]] bool empty() const { return head_ == tail_; }
  [[nodiscard]] static constexpr std::size_t capacity() { return kCapacity; }

 private:
  static constexpr std::uint32_t kMask = kCapacity - 1U;
  std::array<T, kCapacity> items_{};
  volatile std::uint32_t head_ = 0;
  volatile std::uint32_t tail_ = 0;
};

}  // namespace funnelfc::hal::stm32
