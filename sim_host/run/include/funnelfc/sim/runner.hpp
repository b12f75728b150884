#pragma once
/// @file
/// The SITL runner: plant → host HAL → control task → host HAL → plant, in lockstep time.

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "funnelfc/control/switching.hpp"
#include "funnelfc/sim/metrics.hpp"
#include "funnelfc/sim/run_links.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/pacer.hpp"

namespace funnelfc::sim {

/// The run could not start or finish; what() is one line for the user.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  bool realtime = false;                                  ///< pace by CLOCK_MONOTONIC instead of lockstep time
  task::LatePolicy late_policy = task::LatePolicy::Skip;  ///< real time: what to do with late ticks
  std::optional<std::uint32_t> rate_hz;                   ///< override the control rate
  std::optional<std::uint32_t> position_divider;          ///< override the position-loop divider
  std::optional<double> duration_s;                       ///< override the scenario's duration
  bool faults = true;                                     ///< apply the scenario's rotor faults
  bool disturbances = true;                               ///< apply the scenario's disturbances
  std::optional<control::Switching> switching;            ///< override the configured switching function
  /// RunMetrics::position_rms_post_fault_window starts this long after the onset [s].
  double post_fault_window_s = RunMetrics::kDefaultPostFaultWindowS;
  /// Run folder: metrics.json, flight.ulg, telemetry.csv. Written as `<out_dir>.partial` under the lock
  /// `<out_dir>.lock` and renamed into place when the run is complete (funnelfc/output/staged_output.hpp).
  std::filesystem::path out_dir;
  bool replace_output = false;  ///< out_dir may hold a finished run, which the new one replaces (--force)
  bool write_csv = true;        ///< record telemetry.csv (needs out_dir)
  /// record flight.ulg, PX4's ULog with the replay records funnel-replay reads (needs out_dir)
  bool write_ulog = true;
  /// Also publishes every period's telemetry and the vehicle's status (sim_host/dds plugs in here); not owned.
  RunObserver* observer = nullptr;
  /// Ground commands carried out before each control step (sim_host/dds); not owned.
  CommandSource* commands = nullptr;
  /// With commands: start disarmed and wait for an ARM command (SET_SCENARIO may change the scenario first);
  /// after ARM hold the reference's starting point until START. Without it the run is armed and started at once.
  bool await_arm = false;
  /// Flies the task there instead of on the host (sim_host/pil: a firmware image under QEMU); not owned.
  RemoteTask* remote_task = nullptr;
  double await_timeout_s = 0.0;  ///< give up waiting for ARM after this [s]; 0: wait for ever
  std::function<void(double sim_s, double total_s)> progress;  ///< called about once a second of wall time
  /// Set (by a signal handler) to end the run early: the loop stops at the next period and runScenario()
  /// throws RunInterrupted, leaving the run folder's old contents as they were and the new run in
  /// `<out_dir>.partial`; not owned.
  const std::atomic<bool>* stop = nullptr;
};

/// The run was ended by RunOptions::stop; what() is one line for the user.
class RunInterrupted : public RunError {
 public:
  using RunError::RunError;
};

struct RunResult {
  RunMetrics metrics;
  std::uint64_t csv_rows = 0;
};

/// Runs @p scenario with @p options; writes the run folder when out_dir is set.
[[nodiscard]] RunResult runScenario(const Scenario& scenario, const RunOptions& options);

/// Checks the command-line overrides of the configuration and puts them into @p options; throws ConfigError
/// naming the flag (--switching, --rate-hz, --position-divider). Empty/absent values leave the option unset.
void setConfigOverrides(RunOptions& options, const std::string& switching, std::optional<std::uint32_t> rate_hz,
                        std::optional<std::uint32_t> position_divider);

/// The task configuration a run uses: the scenario's, with the options' overrides.
[[nodiscard]] task::TaskConfig effectiveConfig(const Scenario& scenario, const RunOptions& options);

/// The float sensor sample the host backend gives the task for plant state @p state at @p timestamp_us.
[[nodiscard]] hal::SensorSnapshot sampleFromPlant(const PlantState& state, std::uint64_t timestamp_us);

}  // namespace funnelfc::sim
