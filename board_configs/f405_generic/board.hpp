#pragma once
/// @file
/// Board manifest: a generic STM32F405 flight controller, the common F4 layout (8 MHz crystal, 168 MHz,
/// motors on TIM3 and TIM8, telemetry on UART1). Builds and links; not emulated.

#include <array>
#include <cstdint>

#include "funnelfc/generated/vehicle_rate.hpp"
#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/f4/family.hpp"

namespace funnelfc::board::f405_generic {

namespace s = funnelfc::hal::stm32;
namespace f4 = funnelfc::hal::stm32::f4;
using s::Port;

inline constexpr const char* kName = "f405_generic";
inline constexpr const char* kMcu = "stm32f405rg";
using Family = f4::Family;

inline constexpr f4::ClockTree kClockTree{.hse_hz = 8'000'000,
                                          .pll_m = 8,
                                          .pll_n = 336,
                                          .pll_p = 2,
                                          .pll_q = 7,
                                          .ahb_div = 1,
                                          .apb1_div = 4,
                                          .apb2_div = 2,
                                          .flash_wait_states = 5};
inline constexpr std::uint32_t kCoreClockHz = f4::coreClockHz(kClockTree);  // 168 MHz
inline constexpr std::uint32_t kApb1TimerHz = f4::apb1TimerHz(kClockTree);  // 84 MHz: TIM2..7
inline constexpr std::uint32_t kApb2TimerHz = f4::apb2TimerHz(kClockTree);  // 168 MHz: TIM1, TIM8

inline constexpr s::SysTickSpec kSysTick{.core_hz = kCoreClockHz, .tick_hz = 1000, .priority = 0};

/// The control loop: TIM6 (16-bit basic timer) at the vehicle's rate (controller.control_rate_hz, generated);
/// FUNNELFC_CHECK_BOARD proves a prescaler/reload pair reaches it (1 kHz: 84 MHz / 1 kHz = 84000, prescaler 2).
inline constexpr std::uint32_t kControlRateHz = vehicle::kControlRateHz;  // the vehicle file's
inline constexpr s::ControlTimerSpec kControlTimer{
    .timer = f4::kTim6, .clock_hz = kApb1TimerHz, .rate_hz = kControlRateHz, .priority = 2};

inline constexpr s::TimerInstance kCycleTimer = f4::kTim5;
inline constexpr std::uint32_t kCycleTimerClockHz = kApb1TimerHz;

/// Motors: M1 PB0 TIM3_CH3, M2 PB1 TIM3_CH4 (AF2), M3 PC8 TIM8_CH3, M4 PC9 TIM8_CH4 (AF3).
inline constexpr s::MotorOutputSpec kMotors{
    .channels = {{
        {f4::kTim3, kApb1TimerHz, 3, {Port::B, 0}, 2},
        {f4::kTim3, kApb1TimerHz, 4, {Port::B, 1}, 2},
        {f4::kTim8, kApb2TimerHz, 3, {Port::C, 8}, 3},
        {f4::kTim8, kApb2TimerHz, 4, {Port::C, 9}, 3},
    }},
    .pwm = {.frame_hz = 400, .min_pulse_us = 1000, .max_pulse_us = 2000, .tick_hz = 1'000'000, .min_steps = 1000}};

/// Telemetry: USART1 on PA9 (TX) / PA10 (RX), AF7, 115200 8N1 from PCLK2 = 84 MHz.
inline constexpr s::UartSpec kTelemetryUart{.uart = f4::kUsart1,
                                            .kernel_clock_hz = f4::pclk2Hz(kClockTree),
                                            .baud = 115200,
                                            .tx = {Port::A, 9},
                                            .rx = {Port::A, 10},
                                            .alternate = 7};

/// Other claimed pins: status LED (PB5), SWD (PA13, PA14).
inline constexpr std::array<s::Pin, 3> kExtraPins = {{{Port::B, 5}, {Port::A, 13}, {Port::A, 14}}};
inline constexpr auto kPins = s::claimedPins(kMotors, kTelemetryUart, kExtraPins);

inline constexpr std::size_t kUartTxBytes = 2048;
inline constexpr std::size_t kTelemetryDepth = 4;
inline constexpr std::uint32_t kTelemetryDecimation = 500;

inline constexpr bool kSemihostingExit = false;  ///< a real board: after the run it idles

}  // namespace funnelfc::board::f405_generic

FUNNELFC_CHECK_BOARD(f405_generic);

namespace funnelfc::board {
namespace current = f405_generic;  ///< the board this image is built for
}  // namespace funnelfc::board
