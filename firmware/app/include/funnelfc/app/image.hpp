#pragma once
/// @file
/// What every firmware image of this build shares: the board it is built for (board_configs/<board>/board.hpp,
/// found on the include path; exactly one per image), the vehicle generated from its TOML, the MCU HAL types
/// instantiated for that board, and the board bundle the control task is templated on, as SITL's is.

#include <array>
#include <cstdint>

#include "board.hpp"
#include "funnelfc/app/onboard_model.hpp"
#include "funnelfc/app/text.hpp"
#include "funnelfc/generated/vehicle.hpp"
#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/stm32/clock_status.hpp"
#include "funnelfc/hal/stm32/control_timer.hpp"
#include "funnelfc/hal/stm32/pwm_motors.hpp"
#include "funnelfc/hal/stm32/startup.hpp"
#include "funnelfc/hal/stm32/systick_clock.hpp"
#include "funnelfc/hal/stm32/telemetry_queue.hpp"
#include "funnelfc/hal/stm32/uart.hpp"
#include "funnelfc/task/config_validation.hpp"
#include "funnelfc/task/task_config.hpp"

namespace funnelfc::app {

namespace bsp = funnelfc::board::current;
using Family = bsp::Family;

using Clock = hal::stm32::SysTickClock<bsp::kSysTick>;
using Motors = hal::stm32::PwmMotors<bsp::kMotors, Family>;
using Telemetry = hal::stm32::TelemetryQueue<bsp::kTelemetryDepth, bsp::kTelemetryDecimation>;
using Uart = hal::stm32::UartTx<bsp::kTelemetryUart, Family, bsp::kUartTxBytes>;
using ControlTimer = hal::stm32::ControlTimer<bsp::kControlTimer, Family>;
using CycleCounter = hal::stm32::CycleCounter<bsp::kCycleTimer, bsp::kCycleTimerClockHz, Family>;

// The control timer runs at the rate the configuration was validated with (vehicle::kConfigCheck).
static_assert(bsp::kControlTimer.rate_hz == vehicle::kTaskConfig.rate_hz,
              "the board's control timer does not run at the vehicle's controller.control_rate_hz");

using Sensors = ModelSensors<bsp::kControlRateHz>;

/// The board bundle of an image (hal::Board): SysTick clock, the on-board model as sensors (its state sample, IMU
/// and pose fix), PWM motors and the telemetry queue. The task is `task::ControlTask<McuBoard>`, the same template
/// SITL instantiates.
class McuBoard {
 public:
  Clock& clock() { return clock_; }
  Sensors& sensors() { return sensors_; }
  Motors& motors() { return motors_; }
  Telemetry& telemetry() { return telemetry_; }

 private:
  Clock clock_{};
  Sensors sensors_{};
  Motors motors_{};
  Telemetry telemetry_{};
};

static_assert(hal::Board<McuBoard>);
static_assert(hal::RawSensorInput<Sensors>);

/// What the flight and benchmark images fly: the vehicle's configuration (generated from its TOML) on the
/// on-board estimator, which the model's IMU and pose fix feed (the vehicle file describes the paper's setting,
/// the true state; the image tests the estimator on the target).
consteval task::TaskConfig flightConfig() {
  task::TaskConfig config = vehicle::kTaskConfig;
  config.state_source = task::StateSource::Estimator;
  return config;
}
inline constexpr task::TaskConfig kFlightConfig = flightConfig();
inline constexpr task::ConfigCheck kFlightConfigCheck = task::validateConfig(kFlightConfig);
static_assert(task::ConfigAccepted<task::fieldText(kFlightConfigCheck), task::expectedText(kFlightConfigCheck),
                                   kFlightConfigCheck.value, kFlightConfigCheck.integer, kFlightConfigCheck.bound>::ok,
              "the images' configuration (the vehicle's, on the estimator) breaks a rule of task::validateConfig");

/// The rotor fault of the image's scenario (FUNNELFC_SCENARIO, generated): true efficiencies after the step.
inline constexpr std::array<float, 4> kFaultEfficiency = vehicle::kFaultEfficiency;

inline constexpr std::size_t kTextLineCapacity = 640;
using TextLine = Line<kTextLineCapacity>;
static_assert(bsp::kUartTxBytes > kTextLineCapacity,
              "the board's UART ring must hold one text line and its newline: print() drains each line");

/// The image's clock and UART (shared with the fault handler).
Clock& clock();
Uart& uart();
McuBoard& mcuBoard();

/// Clocks, SysTick, UART, cycle counter and motors; interrupts on. Returns how the clock tree came up.
hal::stm32::ClockStatus startImage();

/// Queues @p line plus a newline and drains what the UART takes.
void print(std::string_view line);

/// Prints "FUNNELFC BOOT ..." with the board, MCU, clocks and rate.
void printBoot(const char* image, hal::stm32::ClockStatus status);

/// Drains the UART, then ends: semihosting exit with @p pass on QEMU boards, an idle loop elsewhere.
[[noreturn]] void finish(bool pass);

/// Prints "FUNNELFC RESULT FAIL image=<image> board=... reason=<what> code=<code>" and ends (finish(false)):
/// for what goes wrong before the image's loop starts (configure, arm).
[[noreturn]] void failEarly(const char* image, const char* what, unsigned code);

/// SysTick and fault handlers for the vector table.
void sysTickHandler();
void faultHandler();

/// An image's vector table: SysTick (the HAL clock), the device interrupts in @p irqs, and every other
/// exception and interrupt the fault handler (it names the exception and ends the run).
template <std::size_t N>
consteval auto imageVectorTable(const std::array<hal::stm32::IrqHandler, N>& irqs) {
  return hal::stm32::makeVectorTable<Family::kIrqCount>(&faultHandler, &sysTickHandler, irqs);
}

}  // namespace funnelfc::app
