#pragma once
/// @file
/// The SITL runner: plant → host HAL → control task → host HAL → plant, in lockstep time.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <stdexcept>

#include "funnelfc/control/switching.hpp"
#include "funnelfc/sim/metrics.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/pacer.hpp"

namespace funnelfc::sim {

/// The run could not start or finish; what() is one line for the user.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Publishing a run on DDS (sim_host/dds): telemetry, status; topics rt/<ns>/...
struct DdsOptions {
  std::uint32_t domain_id = 0;
  std::string ns = "quad0";
  std::filesystem::path profile_file;  ///< Fast DDS XML profiles; empty: the coded QoS
  std::uint32_t decimation = 1;        ///< publish every N-th control step
  /// Before arming, wait up to this long for a telemetry reader to match [s] (0: do not wait). Samples written
  /// before a reader matches are lost to it; discovery takes tens to hundreds of milliseconds.
  double wait_reader_s = 0.0;
};

/// Processor in the loop: the task runs in a firmware image under QEMU, the plant on the host (sim_host/pil).
struct PilOptions {
  std::filesystem::path image;            ///< funnelfc-<board>-pil.elf
  std::string qemu = "qemu-system-arm";
  std::string machine = "netduinoplus2";
  double timeout_s = 5.0;                 ///< per exchange and for QEMU's start
};

struct RunOptions {
  bool realtime = false;                           ///< pace by CLOCK_MONOTONIC instead of lockstep time
  task::LatePolicy late_policy = task::LatePolicy::Skip;  ///< real time: what to do with late ticks
  std::optional<std::uint32_t> rate_hz;            ///< override the control rate
  std::optional<std::uint32_t> position_divider;   ///< override the position-loop divider
  std::optional<double> duration_s;                ///< override the scenario's duration
  bool faults = true;                              ///< apply the scenario's rotor faults
  bool disturbances = true;                        ///< apply the scenario's disturbances
  std::optional<control::Switching> switching;     ///< override the configured switching function
  std::filesystem::path out_dir;                   ///< run folder: metrics.json, flight_log.bin, telemetry.csv
  bool write_csv = true;                           ///< record telemetry.csv (needs out_dir)
  bool write_flight_log = true;                    ///< record flight_log.bin for funnel-replay (needs out_dir)
  std::optional<DdsOptions> dds;                   ///< also publish telemetry and status on DDS, take commands
  /// With dds: start disarmed and wait for an ARM command (SET_SCENARIO may change the scenario first); after
  /// ARM hold the reference's starting point until START. Without it the run is armed and started at once.
  bool await_arm = false;
  /// Fly the image instead of the host's task (lockstep, one SENSOR frame per period). The image's
  /// configuration is built in: the scenario's controller settings must be the image's (see sim_host/pil).
  std::optional<PilOptions> pil;
  double await_timeout_s = 0.0;                    ///< give up waiting for ARM after this [s]; 0: wait for ever
  std::function<void(double sim_s, double total_s)> progress;  ///< called about once a second of wall time
};

struct RunResult {
  RunMetrics metrics;
  std::uint64_t csv_rows = 0;
  std::uint64_t dds_published = 0;  ///< telemetry samples written on DDS
  std::uint64_t dds_drops = 0;      ///< snapshots the DDS queue refused
  int dds_readers_at_start = 0;     ///< telemetry readers matched when the run armed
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
