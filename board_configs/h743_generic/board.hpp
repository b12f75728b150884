#pragma once
/// @file
/// Board manifest: a generic STM32H743 flight controller (Cortex-M7 with double-precision FPU, 480 MHz from an
/// 8 MHz crystal, voltage scale 0; motors on TIM1 and TIM8, telemetry on UART1). Builds and links; not emulated.

#include <array>
#include <cstdint>

#include "funnelfc/generated/vehicle_rate.hpp"
#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/h7/family.hpp"

namespace funnelfc::board::h743_generic {

namespace s = funnelfc::hal::stm32;
namespace h7 = funnelfc::hal::stm32::h7;
using s::Port;

inline constexpr const char* kName = "h743_generic";
inline constexpr const char* kMcu = "stm32h743vi";
using Family = h7::Family;

inline constexpr h7::ClockTree kClockTree{.hse_hz = 8'000'000,
                                          .pll_m = 1,
                                          .pll_n = 120,
                                          .pll_p = 2,
                                          .pll_q = 20,
                                          .pll_r = 2,
                                          .hpre_div = 2,
                                          .apb_div = 2,
                                          .flash_wait_states = 4,
                                          .flash_programming_delay = 2};
inline constexpr std::uint32_t kCoreClockHz = h7::coreClockHz(kClockTree);  // 480 MHz
inline constexpr std::uint32_t kTimerHz = h7::timerHz(kClockTree);          // 240 MHz, every timer

inline constexpr s::SysTickSpec kSysTick{.core_hz = kCoreClockHz, .tick_hz = 1000, .priority = 0};

/// The control loop: TIM6 at the vehicle's rate (controller.control_rate_hz, generated); FUNNELFC_CHECK_BOARD
/// proves a prescaler/reload pair reaches it (1 kHz: 240 MHz / 1 kHz = 240000 needs a prescaler of 4).
inline constexpr std::uint32_t kControlRateHz = vehicle::kControlRateHz;  // the vehicle file's
inline constexpr s::ControlTimerSpec kControlTimer{
    .timer = h7::kTim6, .clock_hz = kTimerHz, .rate_hz = kControlRateHz, .priority = 2};

inline constexpr s::TimerInstance kCycleTimer = h7::kTim5;
inline constexpr std::uint32_t kCycleTimerClockHz = kTimerHz;

/// Motors: M1 PE9 TIM1_CH1, M2 PE11 TIM1_CH2 (AF1), M3 PC8 TIM8_CH3, M4 PC9 TIM8_CH4 (AF3).
inline constexpr s::MotorOutputSpec kMotors{
    .channels = {{
        {h7::kTim1, kTimerHz, 1, {Port::E, 9}, 1},
        {h7::kTim1, kTimerHz, 2, {Port::E, 11}, 1},
        {h7::kTim8, kTimerHz, 3, {Port::C, 8}, 3},
        {h7::kTim8, kTimerHz, 4, {Port::C, 9}, 3},
    }},
    .pwm = {.frame_hz = 400, .min_pulse_us = 1000, .max_pulse_us = 2000, .tick_hz = 1'000'000, .min_steps = 1000}};

/// Telemetry: USART1 on PA9 / PA10, AF7, 115200 8N1 from its default kernel clock PCLK2 = 120 MHz.
inline constexpr s::UartSpec kTelemetryUart{.uart = h7::kUsart1,
                                            .kernel_clock_hz = h7::pclkHz(kClockTree),
                                            .baud = 115200,
                                            .tx = {Port::A, 9},
                                            .rx = {Port::A, 10},
                                            .alternate = 7};

/// Other claimed pins: status LED (PE3), SWD (PA13, PA14).
inline constexpr std::array<s::Pin, 3> kExtraPins = {{{Port::E, 3}, {Port::A, 13}, {Port::A, 14}}};
inline constexpr auto kPins = s::claimedPins(kMotors, kTelemetryUart, kExtraPins);

inline constexpr std::size_t kUartTxBytes = 2048;
inline constexpr std::size_t kTelemetryDepth = 4;
inline constexpr std::uint32_t kTelemetryDecimation = 500;

inline constexpr bool kSemihostingExit = false;

}  // namespace funnelfc::board::h743_generic

FUNNELFC_CHECK_BOARD(h743_generic);

namespace funnelfc::board {
namespace current = h743_generic;  ///< the board this image is built for
}  // namespace funnelfc::board
