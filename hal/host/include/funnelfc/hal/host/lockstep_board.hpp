#pragma once
/// @file
/// Host backend in lockstep (simulated) time: the SITL runner owns the time line, the plant writes the sensor
/// sample before each period and reads the motor command after it.

#include <cstdint>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/sample_sensors.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::hal::host {

/// Simulated clock: time moves only when the runner sets it, so every step takes zero time.
class LockstepClock {
 public:
  [[nodiscard]] std::uint64_t nowNs() const { return now_ns_; }
  void setUs(std::uint64_t now_us) { now_ns_ = now_us * 1000U; }

 private:
  std::uint64_t now_ns_ = 0;
};

/// Sensor port that the plant side fills (hal/sample_sensors.hpp).
using hal::SampleSensors;

/// Motor port that latches the last command for the plant side.
class LatchedMotors {
 public:
  void write(const MotorCommand& command) {
    latest_ = command;
    ++writes_;
  }
  [[nodiscard]] const MotorCommand& latest() const { return latest_; }
  [[nodiscard]] std::uint64_t writes() const { return writes_; }

 private:
  MotorCommand latest_{};
  std::uint64_t writes_ = 0;
};

/// Sink that takes every snapshot and keeps nothing (telemetry off).
class NullTelemetry {
 public:
  bool publish(const TelemetrySnapshot& /*snapshot*/) { return true; }
};

/// The lockstep host board, generic over the telemetry sink.
template <TelemetrySink Sink>
class LockstepBoard {
 public:
  explicit LockstepBoard(Sink& sink) : sink_(sink) {}
  LockstepClock& clock() { return clock_; }
  SampleSensors& sensors() { return sensors_; }
  LatchedMotors& motors() { return motors_; }
  Sink& telemetry() { return sink_; }

 private:
  LockstepClock clock_{};
  SampleSensors sensors_{};
  LatchedMotors motors_{};
  Sink& sink_;
};

static_assert(Board<LockstepBoard<NullTelemetry>>);

}  // namespace funnelfc::hal::host
