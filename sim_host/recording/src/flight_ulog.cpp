#include "funnelfc/sim/flight_ulog.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "replay_topics.hpp"

#ifndef FUNNELFC_VERSION
#error "FUNNELFC_VERSION: the build defines it (the project's version)"
#endif

namespace funnelfc::sim {
namespace {

using ulog::Field;
using ulog::Format;
using ulog::Type;

constexpr std::uint64_t kSlowPeriodUs = 100'000;      // 10 Hz: efficiencies, loop statistics
constexpr std::uint64_t kStatusPeriodUs = 1'000'000;  // 1 Hz, and on every change of mode
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr std::array<const char*, hal::kChannelCount> kChannelNames = {"X", "Y", "Z", "ROLL", "PITCH", "YAW"};

// PX4's message definitions (msg/*.msg), the fields funnelfc has, under PX4's names and types.
Format localPosition() {
  return {"vehicle_local_position",
          {{Type::U64, "timestamp"},
           {Type::U64, "timestamp_sample"},
           {Type::Bool, "xy_valid"},
           {Type::Bool, "z_valid"},
           {Type::Bool, "v_xy_valid"},
           {Type::Bool, "v_z_valid"},
           {Type::F32, "x"},
           {Type::F32, "y"},
           {Type::F32, "z"},
           {Type::F32, "vx"},
           {Type::F32, "vy"},
           {Type::F32, "vz"},
           {Type::F32, "heading"}}};
}
Format attitude() {
  return {"vehicle_attitude", {{Type::U64, "timestamp"}, {Type::U64, "timestamp_sample"}, {Type::F32, "q", 4}}};
}
Format angularVelocity() {
  return {"vehicle_angular_velocity",
          {{Type::U64, "timestamp"}, {Type::U64, "timestamp_sample"}, {Type::F32, "xyz", 3}}};
}
Format setpoint() {
  return {"vehicle_local_position_setpoint",
          {{Type::U64, "timestamp"},
           {Type::F32, "x"},
           {Type::F32, "y"},
           {Type::F32, "z"},
           {Type::F32, "vx"},
           {Type::F32, "vy"},
           {Type::F32, "vz"},
           {Type::F32, "acceleration", 3},
           {Type::F32, "thrust", 3},
           {Type::F32, "yaw"},
           {Type::F32, "yawspeed"}}};
}
Format motors() {
  return {"actuator_motors",
          {{Type::U64, "timestamp"},
           {Type::U64, "timestamp_sample"},
           {Type::U16, "reversible_flags"},
           {Type::F32, "control", 12}}};
}
Format status() {
  return {"vehicle_status",
          {{Type::U64, "timestamp"},
           {Type::U8, "arming_state"},
           {Type::U8, "nav_state"},
           {Type::Bool, "failsafe"},
           {Type::U8, "vehicle_type"}}};
}
// funnelfc's own.
Format channel() {
  return {"funnelfc_channel",
          {{Type::U64, "timestamp"},
           {Type::F32, "reference"},
           {Type::F32, "error"},
           {Type::F32, "delta"},
           {Type::F32, "xi"},
           {Type::F32, "surface"}}};
}
Format control() {
  return {"funnelfc_control",
          {{Type::U64, "timestamp"},
           {Type::U32, "step"},
           {Type::F32, "time_s"},
           {Type::F32, "accel_cmd", 3},
           {Type::F32, "thrust"},
           {Type::F32, "torque", 3},
           {Type::F32, "rotor_speed", 4},
           {Type::U8, "mode"},
           {Type::U8, "failsafe_reason"},
           {Type::U8, "saturated"},
           {Type::U8, "tilt_limited"},
           {Type::U8, "funnel_event_mask"}}};
}
Format funnelEvent() {
  return {"funnelfc_funnel_event", {{Type::U64, "timestamp"}, {Type::U8, "channel_mask"}, {Type::U32, "events_total"}}};
}
Format efficiency() {
  return {"funnelfc_rotor_efficiency",
          {{Type::U64, "timestamp"}, {Type::F32, "believed", 4}, {Type::F32, "true_efficiency", 4}}};
}
Format loop() {
  return {"funnelfc_loop",
          {{Type::U64, "timestamp"},
           {Type::U32, "exec_max_ns"},
           {Type::U32, "overruns"},
           {Type::U32, "saturated_steps"},
           {Type::U32, "telemetry_drops"},
           {Type::U32, "funnel_events"}}};
}
Format estimator() {
  return {"funnelfc_estimator",
          {{Type::U64, "timestamp"},
           {Type::F32, "gyro_bias", 3},
           {Type::F32, "accel_bias", 3},
           {Type::F32, "innovation", 4},
           {Type::U32, "fixes_fused"},
           {Type::U32, "fixes_rejected"},
           {Type::U8, "fix_outcome"}}};
}
Format truth() {
  return {"funnelfc_truth", {{Type::U64, "timestamp"}, {Type::F32, "position", 3}, {Type::F32, "attitude", 3}}};
}

void channelParameters(FlightUlogInfo& info, std::size_t ch, const control::ChannelGains& g,
                       const control::ChannelAdaptation& a) {
  const std::string p = std::string("FFC_") + kChannelNames[ch] + "_";
  const std::array<std::pair<const char*, float>, 12> values = {{{"KS", g.k_s},
                                                                 {"K", g.k_robust},
                                                                 {"PHI", g.boundary},
                                                                 {"ALPHA", g.alpha},
                                                                 {"BETA", g.beta},
                                                                 {"GAMMA", g.gamma},
                                                                 {"D0", g.funnel.delta0},
                                                                 {"DINF", g.funnel.delta_inf},
                                                                 {"L", g.funnel.rate},
                                                                 {"GD", a.bias_rate},
                                                                 {"GK", a.k_rate},
                                                                 {"SIG", a.k_leak}}};
  for (const auto& [name, value] : values) {
    info.float_parameters.emplace_back(p + name, value);
  }
}

}  // namespace

std::array<float, 3> toNed(const std::array<float, 3>& v) { return {v[0], -v[1], -v[2]}; }

std::array<float, 3> eulerToNed(const std::array<float, 3>& euler) { return {euler[0], -euler[1], -euler[2]}; }

std::array<float, 4> nedQuaternion(const std::array<float, 3>& euler) {
  const std::array<float, 3> e = eulerToNed(euler);
  const float cr = std::cos(0.5F * e[0]);
  const float sr = std::sin(0.5F * e[0]);
  const float cp = std::cos(0.5F * e[1]);
  const float sp = std::sin(0.5F * e[1]);
  const float cy = std::cos(0.5F * e[2]);
  const float sy = std::sin(0.5F * e[2]);
  std::array<float, 4> q = {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                            cr * cp * sy - sr * sp * cy};
  if (q[0] < 0.0F) {
    for (float& c : q) {
      c = -c;
    }
  }
  return q;
}

std::array<float, 3> bodyRates(const std::array<float, 3>& euler, const std::array<float, 3>& rates) {
  const float sphi = std::sin(euler[0]);
  const float cphi = std::cos(euler[0]);
  const float sth = std::sin(euler[1]);
  const float cth = std::cos(euler[1]);
  return {rates[0] - sth * rates[2], cphi * rates[1] + sphi * cth * rates[2], -sphi * rates[1] + cphi * cth * rates[2]};
}

FlightUlogInfo flightUlogInfo(const task::TaskConfig& cfg, std::string scenario, std::string ver_hw) {
  FlightUlogInfo info;
  info.ver_hw = std::move(ver_hw);
  info.scenario = std::move(scenario);
  const control::ControllerConfig& c = cfg.controller;
  info.believed_efficiency = c.mixer.efficiency;
  info.int_parameters = {{"FFC_RATE_HZ", static_cast<std::int32_t>(cfg.rate_hz)},
                         {"FFC_POS_DIV", static_cast<std::int32_t>(cfg.position_divider)},
                         {"FFC_KIND", static_cast<std::int32_t>(c.kind)},
                         {"FFC_SWITCHING", static_cast<std::int32_t>(c.settings.switching)},
                         {"FFC_MEAS_HDG", c.measured_heading ? 1 : 0},
                         {"FFC_ACC_THRUST", c.limits.accel_from_thrust ? 1 : 0},
                         {"FFC_STATE_SRC", static_cast<std::int32_t>(cfg.state_source)}};
  for (std::size_t ch = 0; ch < hal::kChannelCount; ++ch) {
    channelParameters(info, ch, c.gains[ch], c.adaptation[ch]);
  }
  const control::ControlLimits& l = c.limits;
  const control::VehicleModel& v = c.vehicle;
  const control::MixerConfig& m = c.mixer;
  const control::PidCascadeGains& pid = c.pid;
  info.float_parameters.insert(info.float_parameters.end(), {{"FFC_ACC_MAX_X", l.accel_max[0]},
                                                             {"FFC_ACC_MAX_Y", l.accel_max[1]},
                                                             {"FFC_ACC_MAX_Z", l.accel_max[2]},
                                                             {"FFC_TRQ_MAX_R", l.torque_max[0]},
                                                             {"FFC_TRQ_MAX_P", l.torque_max[1]},
                                                             {"FFC_TRQ_MAX_Y", l.torque_max[2]},
                                                             {"FFC_TILT_MAX", l.tilt_max_rad},
                                                             {"FFC_MIN_VACC", l.min_vertical_accel},
                                                             {"FFC_THR_RSV", l.thrust_reserve},
                                                             {"FFC_EPS", c.settings.epsilon},
                                                             {"FFC_GUARD", c.settings.funnel_guard},
                                                             {"FFC_RECOVERY", c.settings.recovery_ratio},
                                                             {"FFC_FLT_WN", c.filter_natural_frequency},
                                                             {"FFC_FLT_ZETA", c.filter_damping},
                                                             {"FFC_YAW_REBASE", c.yaw_rebase_rad},
                                                             {"FFC_MASS", v.mass_kg},
                                                             {"FFC_IXX", v.inertia[0]},
                                                             {"FFC_IYY", v.inertia[1]},
                                                             {"FFC_IZZ", v.inertia[2]},
                                                             {"FFC_ARM", m.arm_m},
                                                             {"FFC_KT", m.thrust_coeff},
                                                             {"FFC_KM", m.drag_torque_coeff},
                                                             {"FFC_OMEGA_MIN", m.omega_min},
                                                             {"FFC_OMEGA_MAX", m.omega_max},
                                                             {"FFC_EFF1", m.efficiency[0]},
                                                             {"FFC_EFF2", m.efficiency[1]},
                                                             {"FFC_EFF3", m.efficiency[2]},
                                                             {"FFC_EFF4", m.efficiency[3]},
                                                             {"MPC_XY_P", pid.xy_p},
                                                             {"MPC_Z_P", pid.z_p},
                                                             {"MPC_XY_VEL_P_ACC", pid.xy_vel_p},
                                                             {"MPC_XY_VEL_I_ACC", pid.xy_vel_i},
                                                             {"MPC_XY_VEL_D_ACC", pid.xy_vel_d},
                                                             {"MPC_Z_VEL_P_ACC", pid.z_vel_p},
                                                             {"MPC_Z_VEL_I_ACC", pid.z_vel_i},
                                                             {"MPC_Z_VEL_D_ACC", pid.z_vel_d},
                                                             {"MC_ROLL_P", pid.roll_p},
                                                             {"MC_PITCH_P", pid.pitch_p},
                                                             {"MC_YAW_P", pid.yaw_p},
                                                             {"MC_ROLLRATE_P", pid.rate_p[0]},
                                                             {"MC_PITCHRATE_P", pid.rate_p[1]},
                                                             {"MC_YAWRATE_P", pid.rate_p[2]},
                                                             {"MC_ROLLRATE_I", pid.rate_i[0]},
                                                             {"MC_PITCHRATE_I", pid.rate_i[1]},
                                                             {"MC_YAWRATE_I", pid.rate_i[2]}});
  return info;
}

FlightUlog::FlightUlog(const std::string& path) : writer_(path) {}

FlightUlog::~FlightUlog() = default;

void FlightUlog::start(const FlightUlogInfo& info, std::uint64_t start_us) {
  // The replay header's message is at the arming time, which can come before the first row.
  writer_.begin(info.replay ? std::min(start_us, info.replay->arming_time_us) : start_us);
  const std::array<Format, 13> formats = {
      localPosition(), attitude(),    angularVelocity(), setpoint(), motors(),    status(), channel(),
      control(),       funnelEvent(), efficiency(),      loop(),     estimator(), truth()};
  std::array<std::size_t, formats.size()> index{};
  for (std::size_t i = 0; i < formats.size(); ++i) {
    index[i] = writer_.format(formats[i]);
  }
  if (info.replay) {
    replay_ = std::make_unique<detail::ReplayTopics>();
    replay_->define(writer_, *info.replay);
  }
  writer_.info("sys_name", "funnelfc");
  writer_.info("ver_sw", FUNNELFC_VERSION);
  writer_.info("ver_hw", info.ver_hw);
  writer_.info("sys_toolchain", "funnelfc");
  if (!info.scenario.empty()) {
    writer_.info("funnelfc_scenario", info.scenario);
  }
  for (const auto& [name, value] : info.int_parameters) {
    writer_.parameter(name, value);
  }
  for (const auto& [name, value] : info.float_parameters) {
    writer_.parameter(name, value);
  }
  ids_.local_position = writer_.subscribe(index[0]);
  ids_.attitude = writer_.subscribe(index[1]);
  ids_.angular_velocity = writer_.subscribe(index[2]);
  ids_.setpoint = writer_.subscribe(index[3]);
  ids_.motors = writer_.subscribe(index[4]);
  ids_.status = writer_.subscribe(index[5]);
  for (std::size_t ch = 0; ch < hal::kChannelCount; ++ch) {
    ids_.channel[ch] = writer_.subscribe(index[6], static_cast<std::uint8_t>(ch));
  }
  ids_.control = writer_.subscribe(index[7]);
  ids_.funnel_event = writer_.subscribe(index[8]);
  ids_.efficiency = writer_.subscribe(index[9]);
  ids_.loop = writer_.subscribe(index[10]);
  ids_.estimator = writer_.subscribe(index[11]);
  has_truth_ = info.has_truth;
  if (has_truth_) {
    ids_.truth = writer_.subscribe(index[12]);
  }
  if (replay_) {
    replay_->begin(writer_);
  }
  believed_ = info.believed_efficiency;
  started_ = true;
}

void FlightUlog::emit(std::uint16_t id) {
  (void)writer_.data(id, payload_.bytes());
  payload_.clear();
}

void FlightUlog::write(const hal::TelemetrySnapshot& s, const PlantTruth& truth_row) {
  const std::uint64_t ts = s.timestamp_us;
  if (!started_ || (any_row_ && ts <= last_timestamp_us_)) {
    if (started_ && replay_ && failure_.empty()) {
      failure_ = "the control period at " + std::to_string(ts) +
                 " us does not come after the one before; the replay records would miss it";
    }
    return;  // the subscriptions' timestamps must rise
  }
  const bool first = !any_row_;
  any_row_ = true;
  last_timestamp_us_ = ts;
  const bool valid = s.mode != hal::TaskMode::Failsafe;
  const std::array<float, 3> p = toNed(s.position_m);
  const std::array<float, 3> v = toNed(s.velocity_m_s);
  const std::array<float, 3> euler = eulerToNed(s.attitude_rad);
  payload_.put(ts).put(s.sample_timestamp_us).put(valid).put(valid).put(valid).put(valid).put(p).put(v).put(euler[2]);
  emit(ids_.local_position);
  payload_.put(ts).put(s.sample_timestamp_us).put(nedQuaternion(s.attitude_rad));
  emit(ids_.attitude);
  payload_.put(ts).put(s.sample_timestamp_us).put(toNed(bodyRates(s.attitude_rad, s.attitude_rate_rad_s)));
  emit(ids_.angular_velocity);
  const std::array<float, 3> ref = toNed({s.reference[0], s.reference[1], s.reference[2]});
  payload_.put(ts).put(ref).put(kNan).put(kNan).put(kNan).put(toNed(s.accel_cmd_m_s2));
  payload_.put(std::array<float, 3>{kNan, kNan, kNan}).put(-s.reference[5]).put(kNan);
  emit(ids_.setpoint);
  std::array<float, 12> control_out{};
  control_out.fill(kNan);  // PX4: NaN for the motors a vehicle does not have
  for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
    control_out[i] = s.mode == hal::TaskMode::Armed ? s.motors.normalized[i] : kNan;
  }
  payload_.put(ts).put(s.sample_timestamp_us).put(std::uint16_t{0}).put(control_out);
  emit(ids_.motors);
  if (first || s.mode != last_mode_ || ts >= last_status_us_ + kStatusPeriodUs) {
    // PX4: arming_state 1 disarmed, 2 armed; nav_state 3 auto mission; vehicle_type 1 rotary wing.
    const std::uint8_t arming = s.mode == hal::TaskMode::Armed ? 2 : 1;
    payload_.put(ts).put(arming).put(std::uint8_t{3}).put(s.mode == hal::TaskMode::Failsafe).put(std::uint8_t{1});
    emit(ids_.status);
    last_status_us_ = ts;
    last_mode_ = s.mode;
  }
  for (std::size_t ch = 0; ch < hal::kChannelCount; ++ch) {
    payload_.put(ts).put(s.reference[ch]).put(s.error[ch]).put(s.delta[ch]).put(s.xi[ch]).put(s.surface[ch]);
    emit(ids_.channel[ch]);
  }
  payload_.put(ts).put(s.step).put(s.time_s).put(s.accel_cmd_m_s2).put(s.thrust_n).put(s.torque_nm);
  payload_.put(s.motors.rotor_speed_rad_s).put(static_cast<std::uint8_t>(s.mode));
  payload_.put(static_cast<std::uint8_t>(s.failsafe_reason)).put(s.saturated).put(s.tilt_limited);
  payload_.put(s.funnel_event_mask);
  emit(ids_.control);
  if (s.funnel_event_mask != 0) {
    payload_.put(ts).put(s.funnel_event_mask).put(s.funnel_events);
    emit(ids_.funnel_event);
  }
  const bool slow = first || ts >= last_slow_us_ + kSlowPeriodUs;
  if (slow || (has_truth_ && truth_row.efficiency != last_true_efficiency_)) {
    payload_.put(ts).put(believed_).put(truth_row.efficiency);
    emit(ids_.efficiency);
    last_true_efficiency_ = truth_row.efficiency;
  }
  if (slow) {
    payload_.put(ts).put(s.loop.exec_max_ns).put(s.loop.overruns).put(s.saturated_steps).put(s.telemetry_drops);
    payload_.put(s.funnel_events);
    emit(ids_.loop);
    last_slow_us_ = ts;
  }
  const std::uint32_t fixes = s.estimator.fixes_fused + s.estimator.fixes_rejected;
  if (fixes != last_fix_count_) {
    payload_.put(ts).put(s.estimator.gyro_bias_rad_s).put(s.estimator.accel_bias_m_s2).put(s.estimator.innovation);
    payload_.put(s.estimator.fixes_fused).put(s.estimator.fixes_rejected).put(s.estimator.fix_outcome);
    emit(ids_.estimator);
    last_fix_count_ = fixes;
  }
  if (has_truth_) {
    payload_.put(ts).put(truth_row.position_m).put(truth_row.attitude_rad);
    emit(ids_.truth);
  }
  if (replay_ && !replay_->record(writer_, s) && failure_.empty()) {
    failure_ = "the replay record at " + std::to_string(ts) + " us was refused";
  }
}

bool FlightUlog::close() {
  if (replay_ && started_) {
    replay_->end(writer_);
  }
  const bool written = writer_.close();
  return written && failure_.empty();
}

const std::string& FlightUlog::failure() const { return writer_.failure().empty() ? failure_ : writer_.failure(); }

}  // namespace funnelfc::sim
