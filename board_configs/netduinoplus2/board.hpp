#pragma once
/// @file
/// Board manifest: Netduino Plus 2 (STM32F405RG, Cortex-M4F) as QEMU emulates it (`-M netduinoplus2`).
///
/// The clock tree is the real board's (25 MHz crystal, PLL to 168 MHz). QEMU differs in two ways that this
/// manifest states as data rather than working around in code:
///  - its STM32 timer model (hw/timer/stm32f2xx_timer.c) counts at a fixed 1 GHz "clock-frequency",
///    whatever the RCC says, so the timers here are clocked at kQemuTimerClockHz (on the real board: 84 MHz);
///  - it does not model the RCC, so the clock set-up's ready-bit polls time out and it falls back (the result
///    line reports "clock=hsi-no-pll"); QEMU's core clock is 168 MHz regardless, which SysTick follows.
/// Only TIM2..TIM5 and the USARTs are modelled; the control timer (TIM2), cycle counter (TIM5) and motor
/// timer (TIM3) are chosen among them.

#include <array>
#include <cstdint>

#include "funnelfc/generated/vehicle_rate.hpp"
#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/f4/family.hpp"

namespace funnelfc::board::netduinoplus2 {

namespace s = funnelfc::hal::stm32;
namespace f4 = funnelfc::hal::stm32::f4;
using s::Port;

inline constexpr const char* kName = "netduinoplus2";
inline constexpr const char* kMcu = "stm32f405rg";
using Family = f4::Family;

inline constexpr f4::ClockTree kClockTree{.hse_hz = 25'000'000,
                                          .pll_m = 25,
                                          .pll_n = 336,
                                          .pll_p = 2,
                                          .pll_q = 7,
                                          .ahb_div = 1,
                                          .apb1_div = 4,
                                          .apb2_div = 2,
                                          .flash_wait_states = 5};
inline constexpr std::uint32_t kCoreClockHz = f4::coreClockHz(kClockTree);  // 168 MHz
inline constexpr std::uint32_t kQemuTimerClockHz = 1'000'000'000;           // see above; real board: 84 MHz

/// The HAL clock: SysTick on the 168 MHz core clock, 1 kHz wrap.
inline constexpr s::SysTickSpec kSysTick{.core_hz = kCoreClockHz, .tick_hz = 1000, .priority = 0};

/// The control loop: TIM2 (32-bit) update interrupt at the vehicle's rate (controller.control_rate_hz, generated).
inline constexpr std::uint32_t kControlRateHz = vehicle::kControlRateHz;  // the vehicle file's
inline constexpr s::ControlTimerSpec kControlTimer{
    .timer = f4::kTim2, .clock_hz = kQemuTimerClockHz, .rate_hz = kControlRateHz, .priority = 2};

/// Free-running 32-bit cycle counter for cost measurements: TIM5. At QEMU's 1 GHz one tick is one ns, which is
/// one instruction under `-icount shift=0`.
inline constexpr s::TimerInstance kCycleTimer = f4::kTim5;
inline constexpr std::uint32_t kCycleTimerClockHz = kQemuTimerClockHz;

/// Motors: TIM3 CH1..CH4 (PA6, PA7, PB0, PB1, AF2), standard 400 Hz PWM, 1000..2000 µs.
inline constexpr s::MotorOutputSpec kMotors{
    .channels = {{
        {f4::kTim3, kQemuTimerClockHz, 1, {Port::A, 6}, 2},
        {f4::kTim3, kQemuTimerClockHz, 2, {Port::A, 7}, 2},
        {f4::kTim3, kQemuTimerClockHz, 3, {Port::B, 0}, 2},
        {f4::kTim3, kQemuTimerClockHz, 4, {Port::B, 1}, 2},
    }},
    .pwm = {.frame_hz = 400, .min_pulse_us = 1000, .max_pulse_us = 2000, .tick_hz = 1'000'000, .min_steps = 1000}};

/// Telemetry and results: USART1 (QEMU's first serial port) on PB6/PB7, 115200 8N1 from PCLK2 = 84 MHz.
inline constexpr s::UartSpec kTelemetryUart{.uart = f4::kUsart1,
                                            .kernel_clock_hz = f4::pclk2Hz(kClockTree),
                                            .baud = 115200,
                                            .tx = {Port::B, 6},
                                            .rx = {Port::B, 7},
                                            .alternate = 7};

/// Other claimed pins: the user LED (PA10), SWD (PA13, PA14).
inline constexpr std::array<s::Pin, 3> kExtraPins = {{{Port::A, 10}, {Port::A, 13}, {Port::A, 14}}};
inline constexpr auto kPins = s::claimedPins(kMotors, kTelemetryUart, kExtraPins);

/// UART transmit ring [bytes]: one text line and its newline (app::TextLine, 640), since each line is drained
/// before the next (app::print); the PIL frames are written blocking. 1 KiB of the image's 32 KiB budget.
inline constexpr std::size_t kUartTxBytes = 1024;
inline constexpr std::size_t kTelemetryDepth = 4;           ///< queued snapshots for the main loop
inline constexpr std::uint32_t kTelemetryDecimation = 250;  ///< one snapshot in this many periods is kept

/// QEMU only: semihosting is there. The run ends through it (exit status = result), so a test needs no kill, and
/// the PIL image can move its frames through it (protocol::kSemihostingTransportArg).
inline constexpr bool kSemihostingExit = true;

}  // namespace funnelfc::board::netduinoplus2

FUNNELFC_CHECK_BOARD(netduinoplus2);

namespace funnelfc::board {
namespace current = netduinoplus2;  ///< the board this image is built for
}  // namespace funnelfc::board
