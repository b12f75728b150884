#pragma once
/// @file
/// Run metrics of SPEC §5, accumulated one control step at a time.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "funnelfc/hal/types.hpp"

namespace funnelfc::sim {

struct ChannelMetrics {
  double max_funnel_ratio = 0.0;  ///< max |e/δ|
  std::uint32_t funnel_events = 0;
  double rms_error = 0.0;
};

/// Names of the control outputs whose chattering index is reported.
inline constexpr std::array<const char*, 7> kOutputNames = {"u1x",         "u1y",          "u1z",       "thrust",
                                                            "torque_roll", "torque_pitch", "torque_yaw"};

/// p50, p99 and max of a distribution [µs].
struct Percentiles {
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

/// What a real-time run measured of its own timing.
struct RealtimeReport {
  std::string late_policy;
  bool sched_fifo = false;
  bool memory_locked = false;
  std::vector<std::string> notes;     ///< what was used or skipped, one line each
  std::uint64_t skipped_periods = 0;  ///< ticks the pacer dropped (late policy)
  Percentiles wake_latency_us;        ///< wake-up time − absolute deadline
  Percentiles period_jitter_us;       ///< |start-to-start interval of control steps − period|
};

/// What a processor-in-the-loop run measured of its link to the image.
struct PilReport {
  std::string image;                 ///< the -pil .elf
  std::string machine;               ///< QEMU machine
  std::string transport;             ///< how the frames travelled: "uart" or "semihosting" (pil::PilTransport)
  std::uint64_t exchanges = 0;       ///< SENSOR frames answered (ARM included)
  Percentiles exchange_us;           ///< SENSOR sent → MOTOR and TELEMETRY received, wall time
  std::uint64_t host_frames_ok = 0;  ///< frames from the image the host decoder delivered
  std::uint64_t host_frames_rejected = 0;
  std::uint64_t host_bytes_discarded = 0;
  std::uint32_t firmware_frames_ok = 0;  ///< the image's receiver, from its last MOTOR frame
  std::uint32_t firmware_frames_rejected = 0;
  std::uint32_t firmware_bytes_discarded = 0;
  /// Longest task step as the image timed it (TELEMETRY exec_last_ns, its cycle timer). Under QEMU without
  /// -icount that timer follows the host's clock: emulation time, not the M4's.
  std::uint32_t target_exec_max_ns = 0;
  /// The raw byte stream, the same on either transport (its files keep the UART's name: the vehicle's link).
  std::string capture_to_firmware;    ///< host → image (empty: not recorded)
  std::string capture_from_firmware;  ///< image → host (funnel-pil-decode reads it)
};

/// How a run ended.
enum class RunEnd : std::uint8_t {
  Complete,     ///< every period of the scenario's duration was flown
  Disarmed,     ///< a DISARM command ended it early
  Interrupted,  ///< a signal ended it early (RunOptions::stop)
};
[[nodiscard]] const char* runEndName(RunEnd end);

/// How well the on-board estimate followed the truth (runs with the estimator), over the armed steps before
/// any failsafe.
struct EstimationMetrics {
  double attitude_error_rms_rad = 0.0;  ///< angle of q_true⁻¹·q_estimate
  double attitude_error_max_rad = 0.0;
  double position_error_rms_m = 0.0;    ///< |p_estimate − p_true|
  double velocity_error_rms_m_s = 0.0;  ///< |v_estimate − v_true|
  std::uint32_t rejected_fixes = 0;     ///< fixes a gate refused (partly or wholly)
  std::uint32_t fused_fixes = 0;
  std::uint64_t fixes_delivered = 0;  ///< by the simulated pose-fix source
  std::uint64_t fixes_dropped = 0;
  std::uint64_t steps = 0;
};

/// Sums for EstimationMetrics.
struct EstimationAccumulator {
  double attitude_sq = 0.0;
  double attitude_max = 0.0;
  double position_sq = 0.0;
  double velocity_sq = 0.0;
  std::uint64_t steps = 0;
  void add(double attitude_error_rad, double position_error_m, double velocity_error_m_s);
  void finish(EstimationMetrics& out) const;
};

struct RunMetrics {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();  ///< "not defined" (JSON null)

  std::string scenario;
  std::string switching;
  double duration_s = 0.0;            ///< flown [s]: the periods stepped (less than scheduled when ended early)
  double scheduled_duration_s = 0.0;  ///< the scenario's duration (or --duration) [s]
  RunEnd ended = RunEnd::Complete;
  std::uint32_t control_rate_hz = 0;
  std::uint64_t steps = 0;
  double fault_onset_s = kNone;
  std::array<ChannelMetrics, 6> channels{};
  double position_rms_nominal_10_40 = kNone;
  double position_rms_post_fault_45_80 = kNone;
  /// Default of post_fault_window_s [s]: the fault's transient left out of position_rms_post_fault_window.
  static constexpr double kDefaultPostFaultWindowS = 5.0;
  /// 3-D position RMS over [onset + post_fault_window_s, end) (40 s for the onset when the run has none): the
  /// post-fault window relative to the onset, for runs whose fault is not at 40 s (evaluation campaigns).
  double position_rms_post_fault_window = kNone;
  double post_fault_window_s = kDefaultPostFaultWindowS;  ///< [s] after the onset
  double position_max_error_after_fault = kNone;          ///< after the onset (40 s when the run has none)
  double recovery_time_s = kNone;                         ///< kNone when the error never settles below δ∞
  std::array<double, 7> chattering_iadu{};
  std::uint64_t saturated_steps = 0;
  std::uint64_t tilt_limited_steps = 0;
  std::uint64_t failsafe_steps = 0;
  /// The first failsafe step's time [s] (kNone: none). From then on the vehicle is not flown: the tracking
  /// metrics (errors, funnel ratios, RMS windows, recovery, chattering) cover only [0, failsafe_onset_s).
  double failsafe_onset_s = kNone;
  std::uint32_t funnel_events = 0;
  std::uint64_t non_finite_steps = 0;  ///< steps with a NaN or inf anywhere in the telemetry
  double motor_command_min = 0.0;
  double motor_command_max = 0.0;
  std::uint64_t telemetry_drops = 0;
  double wall_time_s = 0.0;
  double realtime_factor = 0.0;
  std::uint32_t position_divider = 1;
  std::uint64_t control_output_hash = 0;   ///< FNV-1a (per 32-bit word) of every step's motor commands, wrench, mode
  hal::LoopStats loop{};                   ///< the task's own loop statistics
  std::optional<RealtimeReport> realtime;  ///< set by real-time runs
  std::optional<PilReport> pil;            ///< set by processor-in-the-loop runs
  std::optional<EstimationMetrics> estimation;  ///< set by runs that fly on the on-board estimate

  [[nodiscard]] nlohmann::json toJson() const;
  /// SPEC §4 criteria; returns the failed ones, each as one line (empty = all met).
  [[nodiscard]] std::vector<std::string> spec4Failures() const;
};

/// Accumulates RunMetrics from telemetry snapshots.
class MetricsAccumulator {
 public:
  /// @param onset_s fault/disturbance onset [s] (negative: none); @param position_delta_inf recovery threshold [m];
  /// @param post_fault_window_s the post-fault RMS window starts this long after the onset [s].
  MetricsAccumulator(double onset_s, double position_delta_inf, double period_s,
                     double post_fault_window_s = RunMetrics::kDefaultPostFaultWindowS);
  /// One control step whose snapshot is @p snapshot, at plant time @p t_s.
  void add(const hal::TelemetrySnapshot& snapshot, double t_s);
  /// Closes the run; fills every field of @p out except identity and timing ones.
  void finish(RunMetrics& out) const;

 private:
  struct Window {
    double lo = 0.0, hi = 0.0, sum_sq = 0.0;
    std::uint64_t count = 0;
  };
  double onset_s_;
  double after_s_;
  double threshold_;
  double period_s_;
  std::array<double, 6> sum_sq_{};
  std::array<double, 6> max_ratio_{};
  std::array<std::uint32_t, 6> events_{};
  Window nominal_{10.0, 40.0};
  Window post_{45.0, 80.0};
  double post_fault_window_s_;
  Window after_window_;  ///< [after_s_ + post_fault_window_s_, end)
  double max_after_ = RunMetrics::kNone;
  double last_exceed_ = -1.0;
  bool seen_after_ = false;
  std::array<double, 7> previous_{};
  std::array<double, 7> iadu_{};
  std::uint64_t steps_ = 0;
  std::uint64_t saturated_ = 0;
  std::uint64_t tilt_limited_ = 0;
  std::uint64_t failsafe_ = 0;
  double failsafe_onset_s_ = -1.0;
  std::uint64_t tracked_ = 0;  ///< steps before the first failsafe, which the tracking metrics cover
  std::uint64_t non_finite_ = 0;
  std::uint32_t funnel_events_ = 0;
  std::uint64_t drops_ = 0;
  double cmd_min_ = 1e300;
  double cmd_max_ = -1e300;
  double last_time_ = 0.0;
  double last_tracked_time_ = 0.0;
};

}  // namespace funnelfc::sim
