#pragma once
/// @file
/// Memory-mapped register access: a register is a base address plus an offset, read and written as volatile
/// 32-bit words. No vendor headers: the few registers the backend touches are named where they are used.

#include <cstdint>

namespace funnelfc::hal::stm32 {

/// The 32-bit register at @p address.
[[nodiscard]] inline volatile std::uint32_t& reg(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

/// The register at @p base + @p offset.
[[nodiscard]] inline volatile std::uint32_t& reg(std::uintptr_t base, std::uint32_t offset) {
  return reg(base + offset);
}

/// Sets the bits of @p mask.
inline void setBits(volatile std::uint32_t& r, std::uint32_t mask) { r = r | mask; }

/// Clears the bits of @p mask.
inline void clearBits(volatile std::uint32_t& r, std::uint32_t mask) { r = r & ~mask; }

/// Replaces the field @p mask with @p value (already shifted into place).
inline void writeField(volatile std::uint32_t& r, std::uint32_t mask, std::uint32_t value) {
  r = (r & ~mask) | (value & mask);
}

/// Polls until (register & @p mask) == @p expected or @p max_polls reads have passed; returns true on success.
/// Every wait on hardware is bounded: QEMU's netduinoplus2 does not model the RCC, whose ready bits never set.
[[nodiscard]] inline bool waitFor(const volatile std::uint32_t& r, std::uint32_t mask, std::uint32_t expected,
                                  std::uint32_t max_polls) {
  for (std::uint32_t i = 0; i < max_polls; ++i) {
    if ((r & mask) == expected) {
      return true;
    }
  }
  return false;
}

}  // namespace funnelfc::hal::stm32
