#pragma once
/// @file
/// Configuration of the control task and the helpers shared by every instantiation of it.

#include <cstdint>

#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/control/trajectory.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::task {

/// What the task runs and how fast.
struct TaskConfig {
  control::ControllerConfig controller{};
  control::Trajectory trajectory{};
  std::uint32_t rate_hz = 1000;  ///< control rate [Hz], 1 kHz by default
};

/// Why configure() or start() refused.
enum class TaskError : std::uint8_t {
  None,
  InvalidRate,                ///< rate_hz outside [kMinRateHz, kMaxRateHz] or not dividing 1 s in whole µs
  SensorUnavailable,          ///< no sample at start
  NonFiniteInput,             ///< the sample at start is not finite
  InitialErrorOutsideFunnel,  ///< δ0 ≤ |e(0)| on some channel and widening is off
};

inline constexpr std::uint32_t kMinRateHz = 250;
inline constexpr std::uint32_t kMaxRateHz = 8000;

/// The control period for @p rate_hz [µs], or 0 when the rate is not supported.
[[nodiscard]] std::uint32_t periodUs(std::uint32_t rate_hz);

/// True when every field of @p sample is finite.
[[nodiscard]] bool isFinite(const hal::SensorSnapshot& sample);

/// The chain's view of a sensor sample.
[[nodiscard]] control::VehicleState toVehicleState(const hal::SensorSnapshot& sample);

/// Copies the chain's results of one period into the telemetry record.
void fillSnapshot(const hal::SensorSnapshot& sample, const control::ChainOutput& out,
                  const control::ChainStatus& status, hal::TelemetrySnapshot& snapshot);

/// The safe motor output: every rotor stopped.
[[nodiscard]] hal::MotorCommand safeMotorCommand();

}  // namespace funnelfc::task
