#pragma once
/// @file
/// The HAL clock (hal::Clock): SysTick on the core clock, wrapping kSpec.tick_hz times a second, extended to
/// 64 bits by its interrupt. Resolution one core cycle (5.95 ns at 168 MHz).

#include <cstdint>
#include <numeric>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/cortex_m.hpp"

namespace funnelfc::hal::stm32 {

template <SysTickSpec kSpec>
class SysTickClock {
 public:
  static_assert(kSpec.feasible(), "SysTick: infeasible tick (see FUNNELFC_CHECK_BOARD)");
  static constexpr std::uint32_t kReload = kSpec.reload();
  static constexpr std::uint32_t kCyclesPerWrap = kReload + 1U;
  static constexpr std::uint64_t kNsPerWrap = 1'000'000'000ULL / kSpec.tick_hz;
  // cycles → ns as cycles·kNum/kDen, the reduced form of 1e9/core_hz; in 32 bits for a whole wrap.
  static constexpr std::uint64_t kGcd = std::gcd(std::uint64_t{1'000'000'000}, std::uint64_t{kSpec.core_hz});
  static constexpr std::uint32_t kNum = static_cast<std::uint32_t>(1'000'000'000ULL / kGcd);
  static constexpr std::uint32_t kDen = static_cast<std::uint32_t>(kSpec.core_hz / kGcd);
  static_assert(std::uint64_t{kCyclesPerWrap} * kNum <= 0xFFFF'FFFFULL, "SysTick: ns conversion overflows 32 bits");

  void start() {
    using namespace cortex_m;
    reg(kSysTickCsr) = 0;
    reg(kSysTickRvr) = kReload;
    reg(kSysTickCvr) = 0;
    setSysTickPriority(kSpec.priority);
    reg(kSysTickCsr) = kSysTickEnable | kSysTickInterrupt | kSysTickProcessorClock;
  }

  /// Call from SysTick_Handler.
  void onWrap() { wraps_ = wraps_ + 1U; }

  /// Monotonic time since start() [ns] (hal::Clock).
  [[nodiscard]] std::uint64_t nowNs() {
    using namespace cortex_m;
    std::uint64_t wraps = 0;
    std::uint32_t value = 0;
    {
      const InterruptLock lock;
      wraps = wraps_;
      value = reg(kSysTickCvr);
      // A wrap whose interrupt has not run yet (masked here, or we are at a higher priority): count it, and
      // re-read the counter, which may have been read just before the wrap.
      if ((reg(kScbIcsr) & kIcsrPendStSet) != 0U) {
        value = reg(kSysTickCvr);
        ++wraps;
      }
    }
    const std::uint32_t cycles = kReload - value;
    return wraps * kNsPerWrap + cycles * kNum / kDen;
  }

 private:
  volatile std::uint64_t wraps_ = 0;
};

}  // namespace funnelfc::hal::stm32
