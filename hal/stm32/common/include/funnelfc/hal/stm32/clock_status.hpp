#pragma once
/// @file
/// Outcome of the clock set-up. Every wait in it is bounded, so a part that does not respond (a missing crystal,
/// or QEMU's netduinoplus2, which does not model the RCC) ends in a fallback instead of a hang.

#include <cstdint>

namespace funnelfc::hal::stm32 {

enum class ClockStatus : std::uint8_t {
  PllFromHse = 0,    ///< the board's clock tree, as designed
  PllFromHsi = 1,    ///< the crystal did not start; the PLL runs from the internal oscillator instead
  HsiNoPll = 2,      ///< the PLL did not lock: the core runs on the internal oscillator, timing is off
  SwitchFailed = 3,  ///< the PLL locked but the clock switch was not confirmed
};

/// Short name for logs: "pll-hse", "pll-hsi", "hsi-no-pll", "switch-failed".
[[nodiscard]] constexpr const char* clockStatusName(ClockStatus s) {
  switch (s) {
    case ClockStatus::PllFromHse:
      return "pll-hse";
    case ClockStatus::PllFromHsi:
      return "pll-hsi";
    case ClockStatus::HsiNoPll:
      return "hsi-no-pll";
    case ClockStatus::SwitchFailed:
      return "switch-failed";
  }
  return "unknown";
}

/// Polls of a ready bit before giving up: about 25 ms at 16 MHz, far beyond any crystal's start-up.
inline constexpr std::uint32_t kClockReadyPolls = 100'000;

}  // namespace funnelfc::hal::stm32
