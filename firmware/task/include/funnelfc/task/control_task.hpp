#pragma once
/// @file
/// The fixed-rate control task: once per period it reads the HAL, runs the control chain, writes the motors
/// and hands a telemetry snapshot to the sink. No heap, no blocking, no virtual calls.

#include <cstdint>

#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/types.hpp"
#include "funnelfc/task/task_config.hpp"

namespace funnelfc::task {

/// Control task templated on the board (HAL backend) it runs against.
///
/// Modes: Idle until start() succeeds, then Running. A period whose sensor sample is missing or not finite, or
/// whose chain output is not finite, moves the task to Failsafe: the motors get safeMotorCommand() (all rotors
/// stopped) on that same period and on every later one; the bad values never reach the motors. Leaving
/// Failsafe takes a new start().
template <hal::Board B>
class ControlTask {
 public:
  explicit ControlTask(B& board) : board_(board) {}

  /// Takes @p config; refuses unsupported rates. The task is Idle afterwards.
  [[nodiscard]] TaskError configure(const TaskConfig& config) {
    const std::uint32_t period = task::periodUs(config.rate_hz);
    if (period == 0) {
      return TaskError::InvalidRate;
    }
    config_ = config;
    period_us_ = period;
    period_s_ = static_cast<float>(period) * 1e-6F;
    chain_.configure(config.controller);
    snapshot_ = {};
    snapshot_.mode = hal::TaskMode::Idle;
    return TaskError::None;
  }

  /// Reads one sample and starts every funnel from it; the controller's time starts now.
  [[nodiscard]] TaskError start() {
    hal::SensorSnapshot sample{};
    if (!board_.sensors().read(sample)) {
      return TaskError::SensorUnavailable;
    }
    if (!isFinite(sample)) {
      return TaskError::NonFiniteInput;
    }
    start_us_ = board_.clock().nowUs();
    start_result_ = chain_.start(0.0F, toVehicleState(sample), config_.trajectory);
    if (start_result_.result != control::StartResult::Ok) {
      return TaskError::InitialErrorOutsideFunnel;
    }
    snapshot_ = {};
    snapshot_.mode = hal::TaskMode::Running;
    return TaskError::None;
  }

  /// One control period. Call at the configured rate.
  void step() {
    const std::uint64_t now = board_.clock().nowUs();
    snapshot_.timestamp_us = now;
    snapshot_.time_s = static_cast<float>(now - start_us_) * 1e-6F;
    if (snapshot_.mode != hal::TaskMode::Running) {
      board_.motors().write(safeMotorCommand());
      snapshot_.motors = safeMotorCommand();
      publish();
      return;
    }
    hal::SensorSnapshot sample{};
    if (!board_.sensors().read(sample) || !isFinite(sample)) {
      enterFailsafe();
      return;
    }
    chain_.update(snapshot_.time_s, period_s_, toVehicleState(sample), config_.trajectory, output_, status_);
    if (!output_.wrench.allFinite() || output_.mixer.invalid_input) {
      enterFailsafe();
      return;
    }
    hal::MotorCommand command{};
    command.rotor_speed_rad_s = output_.mixer.rotor_speed_rad_s;
    command.normalized = output_.mixer.command;
    board_.motors().write(command);

    fillSnapshot(sample, output_, status_, snapshot_);
    if (output_.mixer.saturated) {
      ++snapshot_.saturated_steps;
    }
    ++snapshot_.step;
    publish();
  }

  [[nodiscard]] hal::TaskMode mode() const { return snapshot_.mode; }
  [[nodiscard]] const hal::TelemetrySnapshot& snapshot() const { return snapshot_; }
  [[nodiscard]] const control::ChainStartResult& startResult() const { return start_result_; }
  [[nodiscard]] const control::ChainStatus& chainStatus() const { return status_; }
  [[nodiscard]] const control::ChainOutput& chainOutput() const { return output_; }
  [[nodiscard]] std::uint32_t periodUs() const { return period_us_; }

 private:
  void enterFailsafe() {
    board_.motors().write(safeMotorCommand());
    snapshot_.mode = hal::TaskMode::Failsafe;
    snapshot_.motors = safeMotorCommand();
    publish();
  }

  void publish() {
    if (!board_.telemetry().publish(snapshot_)) {
      ++snapshot_.telemetry_drops;
    }
  }

  B& board_;
  TaskConfig config_{};
  control::ControlChain chain_{};
  control::ChainOutput output_{};
  control::ChainStatus status_{};
  control::ChainStartResult start_result_{};
  hal::TelemetrySnapshot snapshot_{};
  std::uint64_t start_us_ = 0;
  std::uint32_t period_us_ = 1000;
  float period_s_ = 1e-3F;
};

}  // namespace funnelfc::task
