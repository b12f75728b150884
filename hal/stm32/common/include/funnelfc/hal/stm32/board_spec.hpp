#pragma once
/// @file
/// The vocabulary of a board manifest (board_configs/<board>/board.hpp): pins, timers, UARTs, the control
/// timer, motor outputs, and the compile-time arithmetic that proves them feasible. Everything here is
/// constexpr data and consteval checks; FUNNELFC_CHECK_BOARD turns the checks into static_asserts whose
/// messages name the board and the problem.

#include <array>
#include <cstddef>
#include <cstdint>

#include "funnelfc/hal/types.hpp"

namespace funnelfc::hal::stm32 {

/// GPIO port. None marks "no pin".
enum class Port : std::uint8_t { A, B, C, D, E, F, G, H, I, J, K, None };

/// One GPIO pin, e.g. {Port::B, 6} for PB6.
struct Pin {
  Port port = Port::None;
  std::uint8_t number = 0;  ///< 0..15
  friend constexpr bool operator==(const Pin&, const Pin&) = default;
};

inline constexpr Pin kNoPin{};

/// A clock-enable bit: register offset from the RCC base and bit number.
struct RccBit {
  std::uint16_t offset = 0;
  std::uint8_t bit = 0;
  friend constexpr bool operator==(const RccBit&, const RccBit&) = default;
};

/// A timer peripheral: where it is and what it can count.
struct TimerInstance {
  std::uintptr_t base = 0;
  std::uint16_t irq = 0;         ///< its update interrupt (NVIC number)
  std::uint8_t number = 0;       ///< TIMn
  std::uint8_t width_bits = 16;  ///< counter width: 16 or 32
  bool advanced = false;         ///< TIM1/TIM8: outputs need BDTR.MOE
  RccBit rcc{};
  friend constexpr bool operator==(const TimerInstance&, const TimerInstance&) = default;
};

/// A U(S)ART peripheral.
struct UartInstance {
  std::uintptr_t base = 0;
  std::uint16_t irq = 0;
  std::uint8_t number = 0;
  RccBit rcc{};
};

/// Prescaler and reload register values of a timer: the update rate is clock / ((psc + 1)(arr + 1)).
struct Timebase {
  bool found = false;           ///< an exact pair that fits the timer exists
  std::uint32_t prescaler = 0;  ///< PSC
  std::uint32_t reload = 0;     ///< ARR
};

/// Largest count of a timer of @p width_bits.
[[nodiscard]] constexpr std::uint64_t timerRange(std::uint8_t width_bits) {
  return width_bits >= 32 ? (std::uint64_t{1} << 32U) : (std::uint64_t{1} << width_bits);
}

/// The smallest prescaler, and its reload, that divide @p clock_hz into exactly @p rate_hz with a reload that
/// fits @p width_bits; found = false when there is none (the rate is then not reachable without error).
[[nodiscard]] constexpr Timebase exactTimebase(std::uint64_t clock_hz, std::uint64_t rate_hz, std::uint8_t width_bits) {
  if (clock_hz == 0 || rate_hz == 0 || clock_hz % rate_hz != 0) {
    return {};
  }
  const std::uint64_t ticks = clock_hz / rate_hz;  // (psc + 1)(arr + 1)
  for (std::uint64_t psc = 1; psc <= 0x1'0000U; ++psc) {
    if (ticks % psc == 0 && ticks / psc <= timerRange(width_bits) && ticks / psc >= 2) {
      return {true, static_cast<std::uint32_t>(psc - 1), static_cast<std::uint32_t>(ticks / psc - 1)};
    }
  }
  return {};
}

/// The fixed-rate control interrupt: a timer's update event at the loop rate.
struct ControlTimerSpec {
  TimerInstance timer{};
  std::uint32_t clock_hz = 0;  ///< the timer's kernel clock [Hz]
  std::uint32_t rate_hz = 0;   ///< the control rate [Hz]
  std::uint8_t priority = 2;   ///< NVIC priority of the control interrupt
  [[nodiscard]] constexpr Timebase timebase() const { return exactTimebase(clock_hz, rate_hz, timer.width_bits); }
};

/// The HAL clock: SysTick on the core clock, extended to 64 bits by its own interrupt.
struct SysTickSpec {
  std::uint32_t core_hz = 0;     ///< SysTick input (processor clock) [Hz]
  std::uint32_t tick_hz = 1000;  ///< wrap rate [Hz]; one wrap is a whole number of ns
  std::uint8_t priority = 0;     ///< above the control interrupt, so a step never misses a wrap
  [[nodiscard]] constexpr std::uint32_t reload() const { return core_hz / tick_hz - 1U; }
  [[nodiscard]] constexpr bool feasible() const {
    return tick_hz != 0 && core_hz % tick_hz == 0 && 1'000'000'000U % tick_hz == 0 &&
           core_hz / tick_hz - 1U <= 0x00FF'FFFFU && core_hz / tick_hz >= 2;
  }
};

/// One motor output: a timer channel driven in PWM mode on a pin.
struct MotorChannel {
  TimerInstance timer{};
  std::uint32_t timer_clock_hz = 0;  ///< the timer's kernel clock [Hz]
  std::uint8_t channel = 1;          ///< 1..4
  Pin pin{};
  std::uint8_t alternate = 0;  ///< GPIO alternate function number
};

/// Pulse timing of the motor protocol (standard PWM: a 1000..2000 µs pulse in a 400 Hz frame).
struct PwmTiming {
  std::uint32_t frame_hz = 400;
  std::uint32_t min_pulse_us = 1000;  ///< command 0
  std::uint32_t max_pulse_us = 2000;  ///< command 1
  std::uint32_t tick_hz = 1'000'000;  ///< timer tick after the prescaler [Hz]
  std::uint32_t min_steps = 1000;     ///< required resolution between min and max pulse
};

/// All motor outputs of the board, in rotor order (rotor 1 on +x, 2 on −y, 3 on −x, 4 on +y).
struct MotorOutputSpec {
  std::array<MotorChannel, hal::kRotorCount> channels{};
  PwmTiming pwm{};

  [[nodiscard]] constexpr std::uint32_t prescaler(std::size_t i) const {
    return channels[i].timer_clock_hz / pwm.tick_hz - 1U;
  }
  [[nodiscard]] constexpr std::uint32_t frameTicks() const { return pwm.tick_hz / pwm.frame_hz; }
  [[nodiscard]] constexpr std::uint32_t minPulseTicks() const {
    return static_cast<std::uint32_t>(std::uint64_t{pwm.min_pulse_us} * pwm.tick_hz / 1'000'000U);
  }
  [[nodiscard]] constexpr std::uint32_t maxPulseTicks() const {
    return static_cast<std::uint32_t>(std::uint64_t{pwm.max_pulse_us} * pwm.tick_hz / 1'000'000U);
  }
  /// Every channel's timer reaches the tick exactly, the frame fits the counter and the pulses fit the frame.
  [[nodiscard]] constexpr bool timingFeasible() const {
    if (pwm.tick_hz == 0 || pwm.frame_hz == 0 || pwm.tick_hz % pwm.frame_hz != 0 ||
        std::uint64_t{pwm.min_pulse_us} * pwm.tick_hz % 1'000'000U != 0 ||
        std::uint64_t{pwm.max_pulse_us} * pwm.tick_hz % 1'000'000U != 0) {
      return false;
    }
    if (!(minPulseTicks() < maxPulseTicks() && maxPulseTicks() < frameTicks() &&
          maxPulseTicks() - minPulseTicks() >= pwm.min_steps)) {
      return false;
    }
    for (const MotorChannel& m : channels) {
      if (m.timer_clock_hz % pwm.tick_hz != 0 || m.timer_clock_hz / pwm.tick_hz - 1U > 0xFFFFU ||
          frameTicks() > timerRange(m.timer.width_bits) || m.channel < 1 || m.channel > 4) {
        return false;
      }
    }
    return true;
  }
  /// No two motors on the same timer channel.
  [[nodiscard]] constexpr bool channelsDistinct() const {
    for (std::size_t i = 0; i < channels.size(); ++i) {
      for (std::size_t j = i + 1; j < channels.size(); ++j) {
        if (channels[i].timer == channels[j].timer && channels[i].channel == channels[j].channel) {
          return false;
        }
      }
    }
    return true;
  }
  /// True when @p timer drives one of the motors.
  [[nodiscard]] constexpr bool uses(const TimerInstance& timer) const {
    for (const MotorChannel& m : channels) {
      if (m.timer == timer) {
        return true;
      }
    }
    return false;
  }
};

/// The UART that carries telemetry and results (8N1, oversampling by 16).
struct UartSpec {
  UartInstance uart{};
  std::uint32_t kernel_clock_hz = 0;
  std::uint32_t baud = 115200;
  Pin tx{};
  Pin rx{};
  std::uint8_t alternate = 7;
  [[nodiscard]] constexpr std::uint32_t brr() const {
    return baud == 0 ? 0 : static_cast<std::uint32_t>((std::uint64_t{kernel_clock_hz} + baud / 2U) / baud);
  }
  /// The divider fits BRR and the baud rate error is at most 2 %.
  [[nodiscard]] constexpr bool baudFeasible() const {
    if (baud == 0 || brr() < 16U || brr() > 0xFFFFU) {
      return false;
    }
    const std::uint64_t actual_x_brr = kernel_clock_hz;  // actual baud = clock / brr
    const std::uint64_t wanted_x_brr = std::uint64_t{baud} * brr();
    const std::uint64_t diff = actual_x_brr > wanted_x_brr ? actual_x_brr - wanted_x_brr : wanted_x_brr - actual_x_brr;
    return diff * 50U <= wanted_x_brr;
  }
};

[[nodiscard]] constexpr bool isPowerOfTwo(std::size_t n) { return n != 0 && (n & (n - 1)) == 0; }

/// Every pin the board claims: the motors, the UART and @p extra (LEDs, reserved pins).
template <std::size_t N>
[[nodiscard]] constexpr std::array<Pin, hal::kRotorCount + 2 + N> claimedPins(const MotorOutputSpec& motors,
                                                                              const UartSpec& uart,
                                                                              const std::array<Pin, N>& extra) {
  std::array<Pin, hal::kRotorCount + 2 + N> pins{};
  std::size_t k = 0;
  for (const MotorChannel& m : motors.channels) {
    pins[k++] = m.pin;
  }
  pins[k++] = uart.tx;
  pins[k++] = uart.rx;
  for (const Pin& p : extra) {
    pins[k++] = p;
  }
  return pins;
}

/// The first pin that appears twice in @p pins, or kNoPin.
template <std::size_t N>
[[nodiscard]] constexpr Pin firstDuplicatePin(const std::array<Pin, N>& pins) {
  for (std::size_t i = 0; i < N; ++i) {
    for (std::size_t j = i + 1; j < N; ++j) {
      if (pins[i] == pins[j] && pins[i].port != Port::None) {
        return pins[i];
      }
    }
  }
  return kNoPin;
}

/// True when every pin is a real pin (port A..K, number 0..15).
template <std::size_t N>
[[nodiscard]] constexpr bool pinsValid(const std::array<Pin, N>& pins) {
  for (const Pin& p : pins) {
    if (p.port == Port::None || p.number > 15) {
      return false;
    }
  }
  return true;
}

// Checks as class templates: instantiating one with failing values reports "In instantiation of
// 'PinUsedTwice<Port::B, 6>'", which puts the numbers next to the board's message.
template <Port kPort, unsigned kNumber>
struct PinUsedTwice {
  static_assert(kPort == Port::None, "a pin is used twice: it is named in PinUsedTwice<port, pin> above");
  static constexpr bool ok = kPort == Port::None;
};
template <bool kOk, std::uint64_t kTimerClockHz, std::uint64_t kRateHz, unsigned kTimerWidthBits>
struct ControlRateReachable {
  static_assert(kOk,
                "loop rate not reachable: ControlRateReachable<ok, timer clock [Hz], rate [Hz], timer bits> above");
  static constexpr bool ok = kOk;
};

}  // namespace funnelfc::hal::stm32

/// Compile-time validation of board manifest `funnelfc::board::<board>`: put it after the manifest's namespace.
/// The manifest provides kClockTree (its family's clockTreeValid and coreClockHz are found by ADL), kControlTimer,
/// kSysTick, kMotors, kTelemetryUart, kCycleTimer, kPins, kUartTxBytes and kTelemetryDepth. Each failure names the
/// board and the problem.
#define FUNNELFC_CHECK_BOARD(name)                                                                                   \
  static_assert(                                                                                                     \
      ::funnelfc::hal::stm32::ControlRateReachable<::funnelfc::board::name::kControlTimer.timebase().found,          \
                                                   ::funnelfc::board::name::kControlTimer.clock_hz,                  \
                                                   ::funnelfc::board::name::kControlTimer.rate_hz,                   \
                                                   ::funnelfc::board::name::kControlTimer.timer.width_bits>::ok,     \
      "board " #name                                                                                                 \
      ": control rate not reachable exactly: no prescaler/reload pair of the control timer divides "                 \
      "its clock into the loop rate without remainder (or the reload does not fit the timer width)");                \
  static_assert(clockTreeValid(::funnelfc::board::name::kClockTree),                                                 \
                "board " #name ": clock tree outside the MCU's limits (PLL ranges, bus clocks, flash wait states)"); \
  static_assert(::funnelfc::board::name::kSysTick.core_hz == coreClockHz(::funnelfc::board::name::kClockTree),       \
                "board " #name ": SysTick core clock differs from the clock tree's core clock");                     \
  static_assert(::funnelfc::board::name::kSysTick.feasible(),                                                        \
                "board " #name                                                                                       \
                ": SysTick clock infeasible: core clock / tick rate must be whole, fit 24 bits, and one tick "       \
                "must be a whole number of ns");                                                                     \
  static_assert(::funnelfc::board::name::kMotors.timingFeasible(),                                                   \
                "board " #name                                                                                       \
                ": motor PWM timing infeasible: a motor timer cannot reach the PWM tick exactly, the frame "         \
                "does not fit its counter, or the pulse range does not fit the frame with enough steps");            \
  static_assert(::funnelfc::board::name::kMotors.channelsDistinct(),                                                 \
                "board " #name ": two motors on the same timer channel");                                            \
  static_assert(!::funnelfc::board::name::kMotors.uses(::funnelfc::board::name::kControlTimer.timer),                \
                "board " #name ": the control timer also drives a motor");                                           \
  static_assert(!::funnelfc::board::name::kMotors.uses(::funnelfc::board::name::kCycleTimer) &&                      \
                    !(::funnelfc::board::name::kCycleTimer == ::funnelfc::board::name::kControlTimer.timer),         \
                "board " #name ": the cycle timer is shared with the control timer or a motor");                     \
  static_assert(::funnelfc::board::name::kCycleTimer.width_bits == 32,                                               \
                "board " #name ": the cycle timer must be a 32-bit timer");                                          \
  static_assert(::funnelfc::board::name::kTelemetryUart.baudFeasible(),                                              \
                "board " #name ": UART baud rate not reachable within 2 % from its kernel clock");                   \
  static_assert(::funnelfc::hal::stm32::pinsValid(::funnelfc::board::name::kPins),                                   \
                "board " #name ": a pin is not a real pin (port A..K, number 0..15)");                               \
  static_assert(::funnelfc::hal::stm32::PinUsedTwice<                                                                \
                    ::funnelfc::hal::stm32::firstDuplicatePin(::funnelfc::board::name::kPins).port,                  \
                    ::funnelfc::hal::stm32::firstDuplicatePin(::funnelfc::board::name::kPins).number>::ok,           \
                "board " #name ": a pin is used twice (PinUsedTwice<port, pin> above names it)");                    \
  static_assert(::funnelfc::hal::stm32::isPowerOfTwo(::funnelfc::board::name::kUartTxBytes) &&                       \
                    ::funnelfc::board::name::kUartTxBytes >= 256,                                                    \
                "board " #name ": UART TX buffer must be a power of two of at least 256 bytes");                     \
  static_assert(::funnelfc::hal::stm32::isPowerOfTwo(::funnelfc::board::name::kTelemetryDepth) &&                    \
                    ::funnelfc::board::name::kTelemetryDepth >= 2,                                                   \
                "board " #name ": telemetry queue depth must be a power of two, at least 2")
