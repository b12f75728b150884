#include "funnelfc/sim/metrics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// 1 when some value of @p a is inf or NaN (all exponent bits set). No branch per value: the run checks
/// some forty values a step.
template <std::size_t N>
std::uint32_t nonFinite(const std::array<float, N>& a) {
  constexpr std::uint32_t kExponent = 0x7F800000U;
  std::uint32_t any = 0;
  for (const float v : a) {
    any |= static_cast<std::uint32_t>((std::bit_cast<std::uint32_t>(v) & kExponent) == kExponent);
  }
  return any;
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

}  // namespace

MetricsAccumulator::MetricsAccumulator(double onset_s, double position_delta_inf, double period_s,
                                       double post_fault_window_s)
    : onset_s_(onset_s), after_s_(onset_s >= 0.0 ? onset_s : 40.0), threshold_(position_delta_inf), period_s_(period_s),
      post_fault_window_s_(post_fault_window_s), after_window_{after_s_ + post_fault_window_s, 1e300} {}

const char* runEndName(RunEnd end) {
  switch (end) {
    case RunEnd::Disarmed:
      return "disarmed";
    case RunEnd::Interrupted:
      return "interrupted";
    case RunEnd::Complete:
    default:
      return "complete";
  }
}

void EstimationAccumulator::add(double attitude_error_rad, double position_error_m, double velocity_error_m_s) {
  attitude_sq += attitude_error_rad * attitude_error_rad;
  attitude_max = std::max(attitude_max, attitude_error_rad);
  position_sq += position_error_m * position_error_m;
  velocity_sq += velocity_error_m_s * velocity_error_m_s;
  ++steps;
}

void EstimationAccumulator::finish(EstimationMetrics& out) const {
  const double n = steps > 0 ? static_cast<double>(steps) : 1.0;
  out.attitude_error_rms_rad = std::sqrt(attitude_sq / n);
  out.attitude_error_max_rad = attitude_max;
  out.position_error_rms_m = std::sqrt(position_sq / n);
  out.velocity_error_rms_m_s = std::sqrt(velocity_sq / n);
  out.steps = steps;
}

void MetricsAccumulator::add(const hal::TelemetrySnapshot& s, double t) {
  last_time_ = t;
  ++steps_;
  const std::uint32_t non_finite =
      nonFinite(s.position_m) | nonFinite(s.attitude_rad) | nonFinite(s.error) | nonFinite(s.delta) | nonFinite(s.xi) |
      nonFinite(s.surface) | nonFinite(s.accel_cmd_m_s2) | nonFinite(std::array<float, 1>{s.thrust_n}) |
      nonFinite(s.torque_nm) | nonFinite(s.motors.normalized) | nonFinite(s.motors.rotor_speed_rad_s);
  if (non_finite != 0U) {
    ++non_finite_;
  }
  saturated_ += s.saturated;
  tilt_limited_ += s.tilt_limited;
  funnel_events_ = s.funnel_events;
  drops_ = s.telemetry_drops;
  if (s.mode == hal::TaskMode::Failsafe) {
    ++failsafe_;
    if (failsafe_onset_s_ < 0.0) {
      failsafe_onset_s_ = t;
    }
  }
  if (failsafe_onset_s_ >= 0.0) {
    return;  // not flown from the first failsafe on: a frozen snapshot is not tracking
  }
  for (std::size_t c = 0; c < 6; ++c) {
    const double e = s.error[c];
    sum_sq_[c] += e * e;
    if (s.delta[c] > 0.0F) {
      max_ratio_[c] = std::max(max_ratio_[c], std::fabs(e) / static_cast<double>(s.delta[c]));
    }
    if (((s.funnel_event_mask >> c) & 1U) != 0U) {
      ++events_[c];
    }
  }
  const double ex = s.error[0];
  const double ey = s.error[1];
  const double ez = s.error[2];
  const double e2 = ex * ex + ey * ey + ez * ez;
  for (Window* w : {&nominal_, &post_, &after_window_}) {
    if (t >= w->lo && t < w->hi) {
      w->sum_sq += e2;
      ++w->count;
    }
  }
  const double e3 = std::sqrt(e2);
  if (t >= after_s_) {
    max_after_ = seen_after_ ? std::max(max_after_, e3) : e3;
    seen_after_ = true;
    if (!(e3 < threshold_)) {
      last_exceed_ = t;
    }
  }
  // Each output straight from the snapshot: an array of them built first is written to the stack in halves and
  // read back whole, which the store buffer cannot forward (a stall of its own on every step).
  const bool first = tracked_ == 0;
  auto track = [&](std::size_t i, float output) {
    const double v = output;
    if (!first) {
      iadu_[i] += std::fabs(v - previous_[i]);
    }
    previous_[i] = v;
  };
  track(0, s.accel_cmd_m_s2[0]);
  track(1, s.accel_cmd_m_s2[1]);
  track(2, s.accel_cmd_m_s2[2]);
  track(3, s.thrust_n);
  track(4, s.torque_nm[0]);
  track(5, s.torque_nm[1]);
  track(6, s.torque_nm[2]);
  for (const float cmd : s.motors.normalized) {
    cmd_min_ = std::min(cmd_min_, static_cast<double>(cmd));
    cmd_max_ = std::max(cmd_max_, static_cast<double>(cmd));
  }
  last_tracked_time_ = t;
  ++tracked_;
}

void MetricsAccumulator::finish(RunMetrics& m) const {
  m.steps = steps_;
  m.fault_onset_s = onset_s_ >= 0.0 ? onset_s_ : RunMetrics::kNone;
  for (std::size_t c = 0; c < 6; ++c) {
    m.channels[c].max_funnel_ratio = max_ratio_[c];
    m.channels[c].funnel_events = events_[c];
    m.channels[c].rms_error = tracked_ > 0 ? std::sqrt(sum_sq_[c] / static_cast<double>(tracked_)) : RunMetrics::kNone;
  }
  auto rms = [](const Window& w) {
    return w.count > 0 ? std::sqrt(w.sum_sq / static_cast<double>(w.count)) : RunMetrics::kNone;
  };
  m.position_rms_nominal_10_40 = rms(nominal_);
  m.position_rms_post_fault_45_80 = rms(post_);
  m.position_rms_post_fault_window = rms(after_window_);
  m.post_fault_window_s = post_fault_window_s_;
  m.position_max_error_after_fault = seen_after_ ? max_after_ : RunMetrics::kNone;
  // NOLINTNEXTLINE(bugprone-branch-clone): two reasons for "no recovery" (no sample after the fault, still outside)
  if (!seen_after_) {
    m.recovery_time_s = RunMetrics::kNone;
  } else if (last_exceed_ < 0.0) {
    m.recovery_time_s = 0.0;
  } else if (last_exceed_ + period_s_ > last_tracked_time_) {
    m.recovery_time_s = RunMetrics::kNone;  // still outside at the end of the run
  } else {
    m.recovery_time_s = last_exceed_ + period_s_ - after_s_;
  }
  m.chattering_iadu = iadu_;
  m.saturated_steps = saturated_;
  m.tilt_limited_steps = tilt_limited_;
  m.failsafe_steps = failsafe_;
  m.failsafe_onset_s = failsafe_onset_s_ >= 0.0 ? failsafe_onset_s_ : RunMetrics::kNone;
  m.funnel_events = funnel_events_;
  m.non_finite_steps = non_finite_;
  m.motor_command_min = steps_ > 0 ? cmd_min_ : 0.0;
  m.motor_command_max = steps_ > 0 ? cmd_max_ : 0.0;
  m.telemetry_drops = drops_;
}

nlohmann::json RunMetrics::toJson() const {
  nlohmann::json j;
  j["scenario"] = scenario;
  j["switching"] = switching;
  j["duration_s"] = duration_s;
  j["scheduled_duration_s"] = scheduled_duration_s;
  j["ended"] = runEndName(ended);
  j["control_rate_hz"] = control_rate_hz;
  j["steps"] = steps;
  j["fault_onset_s"] = numberOrNull(fault_onset_s);
  for (std::size_t c = 0; c < 6; ++c) {
    j["channels"][kChannelNames[c]] = {{"max_funnel_ratio", channels[c].max_funnel_ratio},
                                       {"funnel_events", channels[c].funnel_events},
                                       {"rms_error", numberOrNull(channels[c].rms_error)}};
  }
  j["position_rms_m"] = {{"nominal_10_40", numberOrNull(position_rms_nominal_10_40)},
                         {"post_fault_45_80", numberOrNull(position_rms_post_fault_45_80)},
                         {"post_fault_window", numberOrNull(position_rms_post_fault_window)}};
  j["post_fault_window_s"] = post_fault_window_s;
  j["position_max_error_after_fault_m"] = numberOrNull(position_max_error_after_fault);
  j["recovery_time_s"] = numberOrNull(recovery_time_s);
  for (std::size_t i = 0; i < kOutputNames.size(); ++i) {
    j["chattering_iadu"][kOutputNames[i]] = chattering_iadu[i];
  }
  j["saturated_steps"] = saturated_steps;
  j["tilt_limited_steps"] = tilt_limited_steps;
  j["failsafe_steps"] = failsafe_steps;
  j["failsafe_onset_s"] = numberOrNull(failsafe_onset_s);
  j["funnel_events"] = funnel_events;
  j["non_finite_steps"] = non_finite_steps;
  j["motor_command_range"] = {motor_command_min, motor_command_max};
  j["telemetry_drops"] = telemetry_drops;
  j["wall_time_s"] = wall_time_s;
  j["realtime_factor"] = realtime_factor;
  j["position_divider"] = position_divider;
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(control_output_hash));
  j["control_output_hash"] = hash;
  nlohmann::json histogram = nlohmann::json::array();
  for (const std::uint32_t count : loop.jitter_histogram) {
    histogram.push_back(count);
  }
  const double exec_mean =
      loop.periods > 0 ? static_cast<double>(loop.exec_total_ns) / static_cast<double>(loop.periods) : 0.0;
  j["loop"] = {{"periods", loop.periods},
               {"exec_ns", {{"min", loop.exec_min_ns}, {"mean", exec_mean}, {"max", loop.exec_max_ns}}},
               {"overruns", loop.overruns},
               {"missed_deadlines", loop.missed_deadlines},
               {"jitter_max_us", loop.jitter_max_us},
               {"jitter_histogram_edges_us", hal::kJitterBinEdgesUs},
               {"jitter_histogram", histogram},
               {"cpu_load", loop.cpu_load}};
  auto pct = [](const Percentiles& p) { return nlohmann::json{{"p50", p.p50}, {"p99", p.p99}, {"max", p.max}}; };
  if (realtime) {
    j["realtime"] = {{"late_policy", realtime->late_policy},
                     {"sched_fifo", realtime->sched_fifo},
                     {"memory_locked", realtime->memory_locked},
                     {"notes", realtime->notes},
                     {"skipped_periods", realtime->skipped_periods},
                     {"wake_latency_us", pct(realtime->wake_latency_us)},
                     {"period_jitter_us", pct(realtime->period_jitter_us)}};
  }
  if (estimation) {
    j["estimation"] = {{"attitude_error_rms_rad", estimation->attitude_error_rms_rad},
                       {"attitude_error_max_rad", estimation->attitude_error_max_rad},
                       {"position_error_rms_m", estimation->position_error_rms_m},
                       {"velocity_error_rms_m_s", estimation->velocity_error_rms_m_s},
                       {"rejected_fixes", estimation->rejected_fixes},
                       {"fused_fixes", estimation->fused_fixes},
                       {"fixes_delivered", estimation->fixes_delivered},
                       {"fixes_dropped", estimation->fixes_dropped},
                       {"steps", estimation->steps}};
  }
  if (pil) {
    j["pil"] = {{"image", pil->image},
                {"machine", pil->machine},
                {"transport", pil->transport},
                {"exchanges", pil->exchanges},
                {"exchange_us", pct(pil->exchange_us)},
                {"host_decoder",
                 {{"frames_ok", pil->host_frames_ok},
                  {"frames_rejected", pil->host_frames_rejected},
                  {"bytes_discarded", pil->host_bytes_discarded}}},
                {"firmware_receiver",
                 {{"frames_ok", pil->firmware_frames_ok},
                  {"frames_rejected", pil->firmware_frames_rejected},
                  {"bytes_discarded", pil->firmware_bytes_discarded}}},
                {"target_exec_max_ns", pil->target_exec_max_ns},
                {"capture_to_firmware", pil->capture_to_firmware},
                {"capture_from_firmware", pil->capture_from_firmware}};
  }
  j["spec4_failures"] = spec4Failures();
  return j;
}

std::vector<std::string> RunMetrics::spec4Failures() const {
  std::vector<std::string> failed;
  for (std::size_t c = 0; c < 6; ++c) {
    if (!(channels[c].max_funnel_ratio < 0.9)) {
      failed.push_back(std::string(kChannelNames[c]) + ": max |e/delta| = " + fmt(channels[c].max_funnel_ratio) +
                       " (need < 0.9)");
    }
    if (channels[c].funnel_events != 0) {
      failed.push_back(std::string(kChannelNames[c]) + ": " + std::to_string(channels[c].funnel_events) +
                       " funnel events (need 0)");
    }
  }
  auto bound = [&](double value, double limit, const std::string& what) {
    if (std::isnan(value)) {
      failed.push_back(what + ": not measured, the run does not reach its window (need <= " + fmt(limit) + " m)");
    } else if (!(value <= limit)) {
      failed.push_back(what + " = " + fmt(value) + " m (need <= " + fmt(limit) + ")");
    }
  };
  bound(position_rms_nominal_10_40, 0.005, "position RMS [10, 40) s");
  bound(position_rms_post_fault_45_80, 0.025, "position RMS [45, 80) s");
  bound(position_max_error_after_fault, 0.05, "max 3D error after the fault");
  if (non_finite_steps != 0) {
    failed.push_back(std::to_string(non_finite_steps) + " steps with NaN or inf (need 0)");
  }
  if (motor_command_min < 0.0 || motor_command_max > 1.0) {
    failed.push_back("motor commands in [" + fmt(motor_command_min) + ", " + fmt(motor_command_max) +
                     "] (need inside [0, 1])");
  }
  if (failsafe_steps != 0) {
    failed.push_back("failsafe from t = " + fmt(failsafe_onset_s) + " s: the vehicle was not flown from then on (" +
                     std::to_string(failsafe_steps) + " failsafe steps, need 0)");
  }
  if (ended != RunEnd::Complete) {
    failed.push_back(std::string("the run was ") + runEndName(ended) + " at t = " + fmt(duration_s) + " s of " +
                     fmt(scheduled_duration_s) + " s (need the whole scenario)");
  }
  return failed;
}

}  // namespace funnelfc::sim
