#pragma once
/// @file
/// The fixed-rate control interrupt: a timer's update event at the loop rate, with prescaler and reload
/// computed at compile time from the board (board_spec.hpp, exactTimebase).

#include <cstdint>

#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/cortex_m.hpp"
#include "funnelfc/hal/stm32/peripherals.hpp"

namespace funnelfc::hal::stm32 {

template <ControlTimerSpec kSpec, class Family>
class ControlTimer {
 public:
  static constexpr Timebase kTimebase = kSpec.timebase();
  static_assert(kTimebase.found, "control timer: the loop rate is not reachable exactly (see FUNNELFC_CHECK_BOARD)");
  static constexpr std::uint32_t kIrq = kSpec.timer.irq;

  /// Starts the update interrupt at kSpec.rate_hz. The reload is written last: it starts the count on the
  /// hardware (a zero reload holds the counter) and, in QEMU's timer model, arms the first period.
  static void start() {
    const std::uintptr_t base = kSpec.timer.base;
    enableClock<Family>(kSpec.timer.rcc);
    reg(base, tim::kCr1) = 0;
    reg(base, tim::kPsc) = kTimebase.prescaler;
    if constexpr (kTimebase.prescaler != 0) {
      // The prescaler is buffered: an update event loads it. That event also sets UIF, cleared here.
      // (Not done for a zero prescaler, which is already in effect; QEMU's model would restart its count.)
      reg(base, tim::kEgr) = tim::kEgrUg;
      reg(base, tim::kSr) = 0;
    }
    reg(base, tim::kDier) = tim::kDierUie;
    cortex_m::setIrqPriority(kIrq, kSpec.priority);
    cortex_m::enableIrq(kIrq);
    reg(base, tim::kCr1) = tim::kCr1Cen | tim::kCr1Urs;
    reg(base, tim::kArr) = kTimebase.reload;
  }

  /// Stops the interrupt.
  static void stop() {
    reg(kSpec.timer.base, tim::kDier) = 0;
    reg(kSpec.timer.base, tim::kCr1) = 0;
    cortex_m::disableIrq(kIrq);
  }

  /// Clears the update flag; call first thing in the interrupt handler. Returns whether it was set.
  static bool acknowledge() {
    volatile std::uint32_t& sr = reg(kSpec.timer.base, tim::kSr);
    const bool pending = (sr & tim::kSrUif) != 0U;
    sr = ~tim::kSrUif;
    return pending;
  }
};

/// A free-running 32-bit timer at its kernel clock (prescaler 0): a cycle counter for short intervals, since
/// the M4's DWT cycle counter is not modelled by QEMU. Differences of now() are exact modulo 2^32 ticks.
template <TimerInstance kTimer, std::uint32_t kClockHz, class Family>
class CycleCounter {
 public:
  static_assert(kTimer.width_bits == 32, "the cycle counter needs a 32-bit timer");
  static constexpr std::uint32_t kHz = kClockHz;

  static void start() {
    const std::uintptr_t base = kTimer.base;
    enableClock<Family>(kTimer.rcc);
    reg(base, tim::kCr1) = 0;
    reg(base, tim::kPsc) = 0;
    reg(base, tim::kCr1) = tim::kCr1Cen;
    reg(base, tim::kArr) = 0xFFFF'FFFFU;
  }
  [[nodiscard]] static std::uint32_t now() { return reg(kTimer.base, tim::kCnt); }
};

}  // namespace funnelfc::hal::stm32
