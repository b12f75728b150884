#pragma once
/// @file
/// What a run talks to besides its plant and its recording, as three small interfaces that the edges of the host
/// implement and the applications plug in: sim_host/dds (a ground station over DDS: observer and command source)
/// and sim_host/pil (the task in a firmware image under QEMU: a remote task). The run core (sim_host/run) knows
/// only these, so it links neither Fast DDS nor the PIL link.

#include <array>
#include <cstdint>
#include <string>

#include "funnelfc/ground/commands.hpp"
#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/plant_truth.hpp"
#include "funnelfc/task/task_config.hpp"

namespace funnelfc::sim {

struct RunOptions;
struct RunMetrics;
struct Scenario;
namespace detail {
class RunSink;
}  // namespace detail

/// Takes what a run publishes besides its run folder: the task's telemetry with the plant's truth, and the
/// vehicle's status. Called from the control loop: never blocks (a full queue drops and counts, in the observer).
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  /// A run row: the task's snapshot of one period and the plant's truth in that period.
  virtual void publish(const hal::TelemetrySnapshot& snapshot, const PlantTruth& truth) = 0;
  /// The vehicle's state after a period (mode, running, faults, last command carried out).
  virtual void publishStatus(const ground::StatusReport& report) = 0;
  /// Lockstep runs only (faster than real time): waits until publish() would not drop.
  virtual void waitForRoom() = 0;
};

/// Where a run's ground commands come from; each has passed the command rules (ground::CommandValidator).
class CommandSource {
 public:
  virtual ~CommandSource() = default;
  /// Takes the oldest command; false when there is none. Never blocks.
  virtual bool poll(ground::Command& out) = 0;
  /// A command taken from poll() that the vehicle could not carry out, with one line saying why.
  virtual void reportNotApplied(std::uint32_t sequence, std::string reason) = 0;
  /// The run failed (or was interrupted) with @p reason, one line: the commands taken will not be carried out.
  virtual void reportFailure(std::string reason) = 0;
};

/// A control task that runs outside this process, in lockstep with the run's plant (a firmware image under
/// QEMU): it flies the whole run instead of the host's task.
class RemoteTask {
 public:
  virtual ~RemoteTask() = default;
  /// Throws RunError (one line) for an option this task cannot honour (real time, overrides of its built-in
  /// configuration, ...). Called before the run folder is touched.
  virtual void checkOptions(const RunOptions& options) const = 0;
  /// Flies @p scenario; the run's sink takes every period's snapshot, and commands, if any, come from
  /// options.commands.
  virtual RunMetrics fly(const Scenario& scenario, const RunOptions& options, const task::TaskConfig& config,
                         detail::RunSink& sink) = 0;
};

}  // namespace funnelfc::sim
