#include "funnelfc/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/rigid_body_plant.hpp"

namespace funnelfc::sim {
namespace {

using control::ChannelGains;
using control::ControllerConfig;
using control::ControllerKind;
using control::controllerKindName;

/// Fallback for a field: none when the section is required (vehicle files), the current value otherwise
/// (scenario overrides).
struct Fill {
  bool required;
  template <class T>
  std::optional<T> operator()(const T& current) const {
    return required ? std::nullopt : std::optional<T>(current);
  }
};

std::array<double, 3> toArray(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d toVector(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
std::array<float, 3> toFloat(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
std::array<double, 3> toDouble(const std::array<float, 3>& v) {
  return {static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2])};
}

using task::ConfigRule;

/// How a [vehicle]/[rotors] table is read. A vehicle file's is the controller's model as well as the plant: its
/// ranges are task::validateConfig()'s, checked there on the model (here only the types). A scenario's [plant]
/// is the true vehicle alone, a host fact: its ranges are checked here.
enum class VehicleTable : std::uint8_t { Model, TruePlant };

Range vehicleRange(VehicleTable table, ConfigRule rule, const Range& plant_range) {
  return table == VehicleTable::Model ? validatedBy(rule) : plant_range;
}

void readVehicle(TableReader& t, PlantParams& p, Fill fill, VehicleTable table) {
  const Range positive = vehicleRange(table, ConfigRule::Positive, kPositive);
  const Range non_negative = vehicleRange(table, ConfigRule::NonNegative, kNonNegative);
  p.mass_kg = t.number("mass_kg", positive, fill(p.mass_kg));
  p.gravity = t.number("gravity_m_s2", positive, fill(p.gravity));
  p.inertia = toVector(t.numbers<3>("inertia_kg_m2", positive, fill(toArray(p.inertia))));
  p.arm_m = t.number("arm_m", positive, fill(p.arm_m));
  p.thrust_coeff = t.number("thrust_coeff", positive, fill(p.thrust_coeff));
  p.drag_torque_coeff = t.number("drag_torque_coeff", positive, fill(p.drag_torque_coeff));
  p.linear_drag = toVector(t.numbers<3>("linear_drag", non_negative, fill(toArray(p.linear_drag))));
  p.angular_drag = toVector(t.numbers<3>("angular_drag", non_negative, fill(toArray(p.angular_drag))));
}

void readRotorRange(TableReader& t, PlantParams& p, Fill fill, VehicleTable table) {
  p.omega_min =
      t.number("omega_min_rad_s", vehicleRange(table, ConfigRule::NonNegative, kNonNegative), fill(p.omega_min));
  p.omega_max = t.number("omega_max_rad_s", vehicleRange(table, ConfigRule::Positive, kPositive), fill(p.omega_max));
  // The motor lag is the plant's alone (the controller has no model of it): checked here for both tables.
  p.motor_time_constant_s = t.number("motor_time_constant_s", kNonNegative, fill(p.motor_time_constant_s));
  if (table == VehicleTable::TruePlant && p.omega_max <= p.omega_min) {
    t.fail("omega_max_rad_s", "value " + showNumber(p.omega_max) +
                                  " is not allowed (expected > omega_min_rad_s = " + showNumber(p.omega_min) + ")");
  }
}

/// The true plant's lift (the model's is task::validateConfig()'s, in float).
void checkLift(TableReader& t, const PlantParams& p) {
  const double max_thrust = 4.0 * p.thrust_coeff * p.omega_max * p.omega_max;
  const double weight = p.mass_kg * p.gravity;
  if (max_thrust <= weight) {
    t.fail("omega_max_rad_s", "value " + showNumber(p.omega_max) + " cannot lift the vehicle (4·b·Ω_max² = " +
                                  showNumber(max_thrust) + " N, need more than m·g = " + showNumber(weight) + " N)");
  }
}

void readGains(TableReader& t, ChannelGains& g, control::ChannelAdaptation& a, Fill fill) {
  auto f = [&](float v) { return fill(static_cast<double>(v)); };
  const Range positive = validatedBy(ConfigRule::Positive);
  g.funnel.delta0 = static_cast<float>(t.number("delta0", positive, f(g.funnel.delta0)));
  g.funnel.delta_inf = static_cast<float>(t.number("delta_inf", positive, f(g.funnel.delta_inf)));
  g.funnel.rate = static_cast<float>(t.number("rate", positive, f(g.funnel.rate)));
  g.alpha = static_cast<float>(t.number("alpha", positive, f(g.alpha)));
  g.beta = static_cast<float>(t.number("beta", positive, f(g.beta)));
  g.gamma = static_cast<float>(t.number("gamma", validatedBy(ConfigRule::OpenUnit), f(g.gamma)));
  g.k_s = static_cast<float>(t.number("k_s", positive, f(g.k_s)));
  g.k_robust = static_cast<float>(t.number("k_robust", positive, f(g.k_robust)));
  g.boundary = static_cast<float>(t.number("boundary", positive, f(g.boundary)));
  // Optional everywhere: the paper's law (no learning) unless a file says otherwise.
  const Range non_negative = validatedBy(ConfigRule::NonNegative);
  a.bias_rate = static_cast<float>(t.number("bias_rate", non_negative, static_cast<double>(a.bias_rate)));
  a.k_rate = static_cast<float>(t.number("k_rate", non_negative, static_cast<double>(a.k_rate)));
  a.k_leak = static_cast<float>(t.number("k_leak", positive, static_cast<double>(a.k_leak)));
  t.finish();
}

void readAllGains(TableReader& parent, ControllerConfig& c, Fill fill) {
  std::optional<TableReader> gains = parent.table("gains");
  if (!gains) {
    if (fill.required) {
      parent.fail("gains", "missing (expected a table with one sub-table per channel: x, y, z, roll, pitch, yaw)");
    }
    return;
  }
  for (std::size_t ch = 0; ch < kChannelNames.size(); ++ch) {
    std::optional<TableReader> t = gains->table(kChannelNames[ch]);
    if (!t) {
      if (fill.required) {
        gains->fail(kChannelNames[ch], "missing (expected a table of channel gains)");
      }
      continue;
    }
    readGains(*t, c.gains[ch], c.adaptation[ch], fill);
  }
  gains->finish();
}

/// The robust variant's rule sets the learning rates, the heading, the yaw rebase and the thrust-margin limits: a
/// value of the file's own for any of them would be lost, so it is refused with the variant (one line naming the
/// first). Only where the rule applies (kind ppc_nftsmc).
void checkVariant(const std::string& where, const ControllerConfig& c, control::LawVariant variant) {
  if (!control::variantApplies(c, variant)) {
    return;
  }
  const ControllerConfig unset{};
  std::string key;
  for (std::size_t ch = 0; ch < kChannelNames.size() && key.empty(); ++ch) {
    const control::ChannelAdaptation& a = c.adaptation[ch];
    const control::ChannelAdaptation& d = unset.adaptation[ch];
    const char* name = a.bias_rate != d.bias_rate ? "bias_rate"
                       : a.k_rate != d.k_rate     ? "k_rate"
                       : a.k_leak != d.k_leak     ? "k_leak"
                                                  : nullptr;
    if (name != nullptr) {
      key = "gains." + std::string(kChannelNames[ch]) + "." + name;
    }
  }
  if (key.empty()) {
    key = c.measured_heading != unset.measured_heading                   ? "controller.measured_heading"
          : c.yaw_rebase_rad != unset.yaw_rebase_rad                     ? "controller.yaw_rebase_rad"
          : c.limits.accel_from_thrust != unset.limits.accel_from_thrust ? "limits.accel_from_thrust"
          : c.limits.thrust_reserve != unset.limits.thrust_reserve       ? "limits.thrust_reserve"
                                                                         : "";
  }
  if (!key.empty()) {
    throw ConfigError(where + ": field 'controller.variant': value \"robust\" is not allowed with " + key +
                      " set (expected variant = \"paper\" with settings of the file's own, or none: the variant's "
                      "rule sets them)");
  }
}

void readControllerSettings(TableReader& t, task::TaskConfig& task, control::LawVariant& variant, Fill fill) {
  ControllerConfig& c = task.controller;
  auto f = [&](float v) { return fill(static_cast<double>(v)); };
  // Optional everywhere: the paper's law unless a file says otherwise.
  const std::string kind =
      t.choice("kind", {"ppc_nftsmc", "nftsmc", "pid_cascade"}, std::string(controllerKindName(c.kind)));
  c.kind = kind == "nftsmc"        ? ControllerKind::Nftsmc
           : kind == "pid_cascade" ? ControllerKind::PidCascade
                                   : ControllerKind::PpcNftsmc;
  c.settings.switching = parseSwitching(
      t.choice("switching", {"sign", "sat", "tanh"}, fill(std::string(switchingName(c.settings.switching)))),
      t.field("switching"));
  const Range positive = validatedBy(ConfigRule::Positive);
  const Range open_unit = validatedBy(ConfigRule::OpenUnit);
  c.settings.epsilon = static_cast<float>(t.number("epsilon", positive, f(c.settings.epsilon)));
  c.settings.funnel_guard = static_cast<float>(t.number("funnel_guard", open_unit, f(c.settings.funnel_guard)));
  c.settings.recovery_ratio =
      static_cast<float>(t.number("funnel_recovery_ratio", open_unit, f(c.settings.recovery_ratio)));
  c.settings.widen_initial_funnel = t.flag("widen_initial_funnel", fill(c.settings.widen_initial_funnel));
  // Optional everywhere: the robust variant unless a file says otherwise (the vehicle's default is
  // VehicleConfig::variant's, a scenario's the vehicle's).
  variant = t.choice("variant", {"paper", "robust"},
                     std::string(variant == control::LawVariant::Robust ? "robust" : "paper")) == "robust"
                ? control::LawVariant::Robust
                : control::LawVariant::Paper;
  // Optional everywhere: the paper's tilt about ψ_d unless a file says otherwise.
  c.measured_heading = t.flag("measured_heading", c.measured_heading);
  c.yaw_rebase_rad = static_cast<float>(
      t.number("yaw_rebase_rad", validatedBy(ConfigRule::NonNegative), static_cast<double>(c.yaw_rebase_rad)));
  c.yaw_return_rad_s =
      static_cast<float>(t.number("yaw_return_rad_s", positive, static_cast<double>(c.yaw_return_rad_s)));
  c.filter_natural_frequency =
      static_cast<float>(t.number("filter_natural_frequency_rad_s", positive, f(c.filter_natural_frequency)));
  c.filter_damping = static_cast<float>(t.number("filter_damping", positive, f(c.filter_damping)));
  task.rate_hz = t.integerFor("control_rate_hz", ConfigRule::RateRange, fill(task.rate_hz));
  // Optional everywhere: 1 (the position loop at the control rate) unless a file says otherwise.
  task.position_divider = t.integerFor("position_divider", ConfigRule::DividerRange, task.position_divider);
  t.finish();
}

/// [estimator]: what the task flies on and the filter's tuning; optional, every field defaults.
void readEstimator(TableReader& t, task::TaskConfig& task) {
  auto f = [](float v) { return std::optional<double>(static_cast<double>(v)); };
  const Range positive = validatedBy(ConfigRule::Positive);
  const bool estimator = task.state_source == task::StateSource::Estimator;
  task.state_source =
      t.choice("source", {"truth", "estimator"}, std::string(estimator ? "estimator" : "truth")) == "estimator"
          ? task::StateSource::Estimator
          : task::StateSource::Truth;
  estimation::EstimatorConfig& e = task.estimator;
  auto read = [&](const char* key, float& v) { v = static_cast<float>(t.number(key, positive, f(v))); };
  read("gyro_noise_density", e.gyro_noise_density);
  read("accel_noise_density", e.accel_noise_density);
  read("gyro_bias_walk", e.gyro_bias_walk);
  read("accel_bias_walk", e.accel_bias_walk);
  read("fix_horizontal_sigma_m", e.fix_horizontal_sigma_m);
  read("fix_vertical_sigma_m", e.fix_vertical_sigma_m);
  read("fix_yaw_sigma_rad", e.fix_yaw_sigma_rad);
  read("fix_velocity_sigma_m_s", e.fix_velocity_sigma_m_s);
  read("gate_sigma", e.gate_sigma);
  read("initial_tilt_sigma_rad", e.initial_tilt_sigma_rad);
  read("initial_yaw_sigma_rad", e.initial_yaw_sigma_rad);
  read("initial_velocity_sigma_m_s", e.initial_velocity_sigma_m_s);
  read("initial_gyro_bias_sigma_rad_s", e.initial_gyro_bias_sigma_rad_s);
  read("initial_accel_bias_sigma_m_s2", e.initial_accel_bias_sigma_m_s2);
  read("output_time_constant_s", e.output_time_constant_s);
  e.covariance_divider = t.integerFor("covariance_divider", ConfigRule::CovarianceDividerRange, e.covariance_divider);
  t.finish();
}

/// [sensors.imu.gyro] or [sensors.imu.accel]: overrides of the preset's values.
void readInertialSensor(TableReader& t, InertialSensorSettings& s) {
  s.noise_density = t.number("noise_density", kNonNegative, s.noise_density);
  s.bias_walk = t.number("bias_walk", kNonNegative, s.bias_walk);
  s.turn_on_bias_sigma = t.number("turn_on_bias_sigma", kNonNegative, s.turn_on_bias_sigma);
  s.scale_error_sigma = t.number("scale_error_sigma", kNonNegative, s.scale_error_sigma);
  s.range = t.number("range", kPositive, s.range);
  s.resolution_bits = static_cast<int>(t.integer("resolution_bits", 0, 24, s.resolution_bits));
  t.finish();
}

/// [sensors]: the IMU and pose-fix presets, the seed and overrides; checked against the control rate and the
/// estimator's history.
void readSensors(TableReader& t, SensorSuite& s, const task::TaskConfig& task, const std::string& where) {
  s.enabled = true;
  s.imu_profile = t.choice("imu", {"ideal", "icm42688p"}, std::string("icm42688p"));
  s.imu = s.imu_profile == "ideal" ? imuIdeal() : imuIcm42688p();
  s.fix_profile = t.choice("fix", {"mocap", "rtk"}, std::string("mocap"));
  s.fix = s.fix_profile == "rtk" ? poseFixRtkGnss() : poseFixMotionCapture();
  s.seed = static_cast<std::uint64_t>(t.integer("seed", 0, 9007199254740991LL, 1));  // 2^53 − 1: exact in TOML
  if (std::optional<TableReader> imu = t.table("imu_settings")) {
    if (std::optional<TableReader> gyro = imu->table("gyro")) {
      readInertialSensor(*gyro, s.imu.gyro);
    }
    if (std::optional<TableReader> accel = imu->table("accel")) {
      readInertialSensor(*accel, s.imu.accel);
    }
    imu->finish();
  }
  if (std::optional<TableReader> fix = t.table("fix_settings")) {
    PoseFixSettings& p = s.fix;
    p.rate_hz = fix->number("rate_hz", kPositive, p.rate_hz);
    p.latency_s = fix->number("latency_s", kNonNegative, p.latency_s);
    p.position_sigma_horizontal_m =
        fix->number("position_sigma_horizontal_m", kNonNegative, p.position_sigma_horizontal_m);
    p.position_sigma_vertical_m = fix->number("position_sigma_vertical_m", kNonNegative, p.position_sigma_vertical_m);
    p.yaw_sigma_rad = fix->number("yaw_sigma_rad", kNonNegative, p.yaw_sigma_rad);
    p.velocity_sigma_m_s = fix->number("velocity_sigma_m_s", kNonNegative, p.velocity_sigma_m_s);
    p.has_velocity = fix->flag("has_velocity", p.has_velocity);
    p.dropout_probability = fix->number("dropout_probability", kClosedUnit, p.dropout_probability);
    for (TableReader& outage : fix->tables("outages")) {
      OutageWindow w;
      w.start_s = outage.number("start_s", kNonNegative);
      w.end_s = outage.number("end_s", kNonNegative);
      outage.finish();
      p.outages.push_back(w);
    }
    fix->finish();
  }
  t.finish();
  const double period_s = static_cast<double>(task::periodUs(task.rate_hz)) * 1e-6;
  const double max_latency_s = static_cast<double>(estimation::kHistoryLength - 1U) * period_s;
  for (const std::optional<std::string>& line :
       {checkImuSettings(s.imu, "sensors.imu_settings"),
        checkPoseFixSettings(s.fix, static_cast<double>(task.rate_hz), max_latency_s, "sensors.fix_settings")}) {
    if (line) {
      throw ConfigError(where + ": " + *line);
    }
  }
}

/// [failsafe]: the sensor plausibility limits and the stale timeout; optional, every field defaults.
void readFailsafe(TableReader& t, task::SensorLimits& l) {
  auto f = [](float v) { return std::optional<double>(static_cast<double>(v)); };
  const Range positive = validatedBy(ConfigRule::Positive);
  l.max_position_m = static_cast<float>(t.number("max_position_m", positive, f(l.max_position_m)));
  l.max_speed_m_s = static_cast<float>(t.number("max_speed_m_s", positive, f(l.max_speed_m_s)));
  l.max_tilt_rad = static_cast<float>(t.number("max_tilt_rad", validatedBy(ConfigRule::Tilt), f(l.max_tilt_rad)));
  l.max_rate_rad_s = static_cast<float>(t.number("max_rate_rad_s", positive, f(l.max_rate_rad_s)));
  l.stale_timeout_us = t.integerFor("stale_timeout_us", ConfigRule::StaleTimeout, l.stale_timeout_us);
  l.max_gyro_rad_s = static_cast<float>(t.number("max_gyro_rad_s", positive, f(l.max_gyro_rad_s)));
  l.max_accel_m_s2 = static_cast<float>(t.number("max_accel_m_s2", positive, f(l.max_accel_m_s2)));
  l.fix_timeout_us = t.integerFor("fix_timeout_us", ConfigRule::FixTimeout, l.fix_timeout_us);
  l.max_rejected_fixes = t.integerFor("max_rejected_fixes", ConfigRule::RejectedFixes, l.max_rejected_fixes);
  t.finish();
}

void readLimits(TableReader& t, ControllerConfig& c, Fill fill) {
  auto f3 = [&](const std::array<float, 3>& v) { return fill(toDouble(v)); };
  const Range positive = validatedBy(ConfigRule::Positive);
  c.limits.accel_max = toFloat(toVector(t.numbers<3>("accel_max_m_s2", positive, f3(c.limits.accel_max))));
  c.limits.torque_max = toFloat(toVector(t.numbers<3>("torque_max_nm", positive, f3(c.limits.torque_max))));
  c.limits.tilt_max_rad = static_cast<float>(
      t.number("tilt_max_rad", validatedBy(ConfigRule::Tilt), fill(static_cast<double>(c.limits.tilt_max_rad))));
  c.limits.min_vertical_accel = static_cast<float>(
      t.number("min_vertical_accel_m_s2", positive, fill(static_cast<double>(c.limits.min_vertical_accel))));
  // Optional everywhere: the configured limits unless a file says otherwise.
  c.limits.accel_from_thrust = t.flag("accel_from_thrust", c.limits.accel_from_thrust);
  c.limits.thrust_reserve = static_cast<float>(
      t.number("thrust_reserve", validatedBy(ConfigRule::Reserve), static_cast<double>(c.limits.thrust_reserve)));
  t.finish();
}

/// [pid_cascade]: the gains of kind "pid_cascade", optional everywhere: every key keeps the value it has (PX4's
/// defaults converted to the vehicle, or the vehicle file's) unless the table sets it.
void readPidGains(TableReader& t, control::PidCascadeGains& g) {
  auto one = [&](const char* key, float& v, ConfigRule rule) {
    v = static_cast<float>(t.number(key, validatedBy(rule), static_cast<double>(v)));
  };
  auto three = [&](const char* key, std::array<float, 3>& v, ConfigRule rule) {
    v = toFloat(toVector(t.numbers<3>(key, validatedBy(rule), toDouble(v))));
  };
#define FUNNELFC_PID_READ_S(field, rule) one(#field, g.field, ConfigRule::rule);
#define FUNNELFC_PID_READ_V(field, rule) three(#field, g.field, ConfigRule::rule);
  FUNNELFC_PID_CASCADE_GAINS(FUNNELFC_PID_READ_S, FUNNELFC_PID_READ_V)
#undef FUNNELFC_PID_READ_S
#undef FUNNELFC_PID_READ_V
  t.finish();
}

/// Copies the double vehicle into the controller's float model and mixer.
void applyVehicle(const PlantParams& p, const std::array<double, 4>& efficiency_estimate, ControllerConfig& c) {
  c.vehicle.mass_kg = static_cast<float>(p.mass_kg);
  c.vehicle.gravity = static_cast<float>(p.gravity);
  c.vehicle.inertia = toFloat(p.inertia);
  c.vehicle.linear_drag = toFloat(p.linear_drag);
  c.vehicle.angular_drag = toFloat(p.angular_drag);
  c.mixer.arm_m = static_cast<float>(p.arm_m);
  c.mixer.thrust_coeff = static_cast<float>(p.thrust_coeff);
  c.mixer.drag_torque_coeff = static_cast<float>(p.drag_torque_coeff);
  c.mixer.omega_min = static_cast<float>(p.omega_min);
  c.mixer.omega_max = static_cast<float>(p.omega_max);
  for (std::size_t i = 0; i < 4; ++i) {
    c.mixer.efficiency[i] = static_cast<float>(efficiency_estimate[i]);
  }
}

TableReader required(TableReader& parent, std::string_view key, const char* what) {
  std::optional<TableReader> t = parent.table(key);
  if (!t) {
    parent.fail(key, std::string("missing (expected ") + what + ")");
  }
  return *t;
}

control::AxisTrajectory readAxis(TableReader& t) {
  control::AxisTrajectory a{};
  const Range finite = validatedBy(ConfigRule::Finite);
  a.offset = static_cast<float>(t.number("offset", finite, 0.0));
  a.slope = static_cast<float>(t.number("slope", finite, 0.0));
  a.amplitude = static_cast<float>(t.number("amplitude", finite, 0.0));
  a.omega = static_cast<float>(t.number("omega_rad_s", validatedBy(ConfigRule::NonNegative), 0.0));
  a.phase = static_cast<float>(t.number("phase_rad", finite, 0.0));
  t.finish();
  return a;
}

DisturbanceTerm readDisturbance(TableReader& t) {
  DisturbanceTerm d{};
  const std::string kind = t.choice("kind", {"paper", "constant", "sine", "exponential", "custom"});
  for (const std::string& ch : t.choices("channels", {"x", "y", "z", "roll", "pitch", "yaw"})) {
    const auto* const it = std::find(kChannelNames.begin(), kChannelNames.end(), ch);
    d.channels[static_cast<std::size_t>(it - kChannelNames.begin())] = true;
  }
  d.start_s = t.number("start_s", kNonNegative, 0.0);
  d.end_s = t.number("end_s", kPositive, 1e300);
  if (d.end_s <= d.start_s) {
    t.fail("end_s",
           "value " + showNumber(d.end_s) + " is not allowed (expected > start_s = " + showNumber(d.start_s) + ")");
  }
  double scale = t.number("scale", kFinite, 1.0);
  if (kind == "paper") {
    // SPEC §4: d(τ) = 1 + e^(−τ/2) + sin τ.
    d.offset = 1.0;
    d.exp_amplitude = 1.0;
    d.exp_time_constant_s = 2.0;
    d.sine_amplitude = 1.0;
    d.sine_omega = 1.0;
  } else if (kind == "constant") {
    d.offset = t.number("value", kFinite);
  } else if (kind == "sine") {
    d.sine_amplitude = t.number("amplitude", kFinite);
    d.sine_omega = t.number("omega_rad_s", kNonNegative);
    d.sine_phase = t.number("phase_rad", kFinite, 0.0);
  } else if (kind == "exponential") {
    d.exp_amplitude = t.number("amplitude", kFinite);
    d.exp_time_constant_s = t.number("time_constant_s", kPositive);
  } else {
    d.offset = t.number("offset", kFinite, 0.0);
    d.exp_amplitude = t.number("exp_amplitude", kFinite, 0.0);
    d.exp_time_constant_s = t.number("exp_time_constant_s", kPositive, 1.0);
    d.sine_amplitude = t.number("sine_amplitude", kFinite, 0.0);
    d.sine_omega = t.number("sine_omega_rad_s", kNonNegative, 0.0);
    d.sine_phase = t.number("sine_phase_rad", kFinite, 0.0);
  }
  d.offset *= scale;
  d.exp_amplitude *= scale;
  d.sine_amplitude *= scale;
  t.finish();
  return d;
}

}  // namespace

const char* switchingName(control::Switching s) {
  switch (s) {
    case control::Switching::Sign:
      return "sign";
    case control::Switching::Tanh:
      return "tanh";
    case control::Switching::Sat:
    default:
      return "sat";
  }
}

control::Switching parseSwitching(const std::string& name, const std::string& what) {
  if (name == "sign") {
    return control::Switching::Sign;
  }
  if (name == "sat") {
    return control::Switching::Sat;
  }
  if (name == "tanh") {
    return control::Switching::Tanh;
  }
  throw ConfigError(what + ": value \"" + name + "\" is not allowed (expected one of \"sign\", \"sat\", \"tanh\")");
}

const char* plantModelName(PlantModel m) { return m == PlantModel::RigidBody ? "rigid_body" : "euler"; }

double Scenario::onsetS() const {
  double onset = -1.0;
  auto consider = [&](double t) { onset = onset < 0.0 ? t : std::min(onset, t); };
  for (const EfficiencyStep& s : faults.steps) {
    consider(s.time_s);
  }
  for (const DisturbanceTerm& d : disturbances.terms) {
    consider(d.start_s);
  }
  return onset;
}

VehicleConfig loadVehicle(const std::filesystem::path& file) {
  const toml::table root = parseTomlFile(file.string());
  TableReader top(root, "", file.string());
  VehicleConfig config{};
  config.source = file;
  const Fill all{true};

  TableReader vehicle = required(top, "vehicle", "a [vehicle] table with name");
  config.name = vehicle.text("name");
  if (config.name.size() > kMaxNameBytes) {
    vehicle.fail("name", "a value of " + std::to_string(config.name.size()) +
                             " bytes is not allowed (expected at most " + std::to_string(kMaxNameBytes) + ")");
  }
  vehicle.text("description", "");
  readVehicle(vehicle, config.plant, all, VehicleTable::Model);
  vehicle.finish();

  TableReader rotors = required(top, "rotors", "a [rotors] table");
  readRotorRange(rotors, config.plant, all, VehicleTable::Model);
  const std::array<double, 4> estimate =
      rotors.numbers<4>("efficiency_estimate", validatedBy(ConfigRule::HalfOpenUnit));
  rotors.finish();
  applyVehicle(config.plant, estimate, config.task.controller);

  TableReader limits = required(top, "limits", "a [limits] table");
  readLimits(limits, config.task.controller, all);
  TableReader controller = required(top, "controller", "a [controller] table");
  readControllerSettings(controller, config.task, config.variant, all);
  readAllGains(top, config.task.controller, all);
  ControllerConfig& cc = config.task.controller;
  cc.pid = control::px4DefaultGains(cc.vehicle, cc.limits);
  if (std::optional<TableReader> pid = top.table("pid_cascade")) {
    readPidGains(*pid, cc.pid);
  }
  if (std::optional<TableReader> failsafe = top.table("failsafe")) {
    readFailsafe(*failsafe, config.task.sensor_limits);
  }
  if (std::optional<TableReader> estimator = top.table("estimator")) {
    readEstimator(*estimator, config.task);
  }
  top.finish();
  // The ranges of everything above that the controller holds: the firmware's rules, on its float values, as the
  // vehicle flies them.
  checkVariant(file.string(), config.task.controller, config.variant);
  task::TaskConfig flown = config.task;
  flown.controller = control::withVariant(flown.controller, config.variant);
  if (const task::ConfigCheck check = task::validateConfig(flown); !check.ok()) {
    throw ConfigError(configCheckLine(file.string(), check, &root));
  }
  return config;
}

Scenario loadScenario(const std::filesystem::path& file) { return loadScenario(parseTomlFile(file.string()), file); }

Scenario loadScenario(const toml::table& root, const std::filesystem::path& file) {
  const std::string where = file.string();
  TableReader top(root, "", where);
  Scenario sc{};
  sc.source = file;
  const Fill overrides{false};

  TableReader meta = required(top, "scenario", "a [scenario] table with name, vehicle and duration_s");
  sc.name = meta.text("name");
  if (sc.name.size() > kMaxNameBytes) {
    meta.fail("name", "a value of " + std::to_string(sc.name.size()) + " bytes is not allowed (expected at most " +
                          std::to_string(kMaxNameBytes) + ")");
  }
  sc.description = meta.text("description", "");
  const std::string vehicle_ref = meta.text("vehicle");
  const std::filesystem::path vehicle_path = file.parent_path() / vehicle_ref;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(vehicle_path, ec)) {
    const bool exists = std::filesystem::exists(vehicle_path, ec);
    meta.fail("vehicle", "value \"" + vehicle_ref +
                             "\" is not allowed (expected a vehicle file, relative to the scenario; " +
                             vehicle_path.string() + (exists ? " is not a regular file)" : " does not exist)"));
  }
  sc.duration_s = meta.number("duration_s", Range{0.0, 1e6, true, false, "a duration in (0, 1e6] s"});
  sc.plant_substeps = static_cast<int>(meta.integer("plant_substeps", 1, 64, 4));
  meta.finish();

  sc.vehicle = loadVehicle(vehicle_path);
  sc.task = sc.vehicle.task;
  sc.variant = sc.vehicle.variant;
  sc.plant = sc.vehicle.plant;

  if (std::optional<TableReader> controller = top.table("controller")) {
    readControllerSettings(*controller, sc.task, sc.variant, overrides);
  }
  readAllGains(top, sc.task.controller, overrides);
  if (std::optional<TableReader> limits = top.table("limits")) {
    readLimits(*limits, sc.task.controller, overrides);
  }
  if (std::optional<TableReader> pid = top.table("pid_cascade")) {
    readPidGains(*pid, sc.task.controller.pid);
  }
  if (std::optional<TableReader> failsafe = top.table("failsafe")) {
    readFailsafe(*failsafe, sc.task.sensor_limits);
  }
  if (std::optional<TableReader> estimator = top.table("estimator")) {
    readEstimator(*estimator, sc.task);
  }
  if (std::optional<TableReader> plant = top.table("plant")) {
    sc.plant_model = plant->choice("model", {"euler", "rigid_body"}, std::string("euler")) == "rigid_body"
                         ? PlantModel::RigidBody
                         : PlantModel::Euler;
    readVehicle(*plant, sc.plant, overrides, VehicleTable::TruePlant);
    readRotorRange(*plant, sc.plant, overrides, VehicleTable::TruePlant);
    // Mismatch against the controller's belief: factors on the true values (after any absolute override).
    sc.plant.mass_kg *= plant->number("mass_factor", kPositive, 1.0);
    const double inertia_factor = plant->number("inertia_factor", kPositive, 1.0);
    sc.plant.inertia *= inertia_factor;
    sc.plant.thrust_coeff *= plant->number("thrust_coeff_factor", kPositive, 1.0);
    sc.plant.drag_torque_coeff *= plant->number("drag_torque_coeff_factor", kPositive, 1.0);
    sc.inertia_products =
        inertia_factor * toVector(plant->numbers<3>("inertia_products_kg_m2", kFinite, std::array<double, 3>{}));
    if (sc.plant_model == PlantModel::Euler && !sc.inertia_products.isZero(0.0)) {
      plant->fail("inertia_products_kg_m2",
                  "non-zero products of inertia are not allowed with model = \"euler\" "
                  "(expected model = \"rigid_body\" or [0, 0, 0])");
    }
    if (sc.plant_model == PlantModel::RigidBody) {
      const RigidBodyParams rb = rigidBodyParams(sc.plant, sc.inertia_products);
      if (rb.inertia_tensor.llt().info() != Eigen::Success) {
        plant->fail("inertia_products_kg_m2", "value [" + showNumber(sc.inertia_products.x()) + ", " +
                                                  showNumber(sc.inertia_products.y()) + ", " +
                                                  showNumber(sc.inertia_products.z()) +
                                                  "] is not allowed (expected an inertia tensor that is positive "
                                                  "definite with inertia_kg_m2)");
      }
    }
    checkLift(*plant, sc.plant);
    plant->finish();
  }
  if (std::optional<TableReader> sensors = top.table("sensors")) {
    readSensors(*sensors, sc.sensors, sc.task, where);
  }
  if (sc.task.state_source == task::StateSource::Estimator && !sc.sensors.enabled) {
    throw ConfigError(where +
                      ": field 'sensors': missing (expected a [sensors] table when estimator.source = "
                      "\"estimator\": the estimator reads the simulated IMU and pose fix)");
  }

  if (std::optional<TableReader> initial = top.table("initial")) {
    sc.initial.position = toVector(initial->numbers<3>("position_m", kFinite, std::array<double, 3>{}));
    sc.initial.velocity = toVector(initial->numbers<3>("velocity_m_s", kFinite, std::array<double, 3>{}));
    const Range tilt{-1.5, 1.5, false, false, "an angle in [-1.5, 1.5] rad"};
    const std::array<double, 3> att = initial->numbers<3>("attitude_rad", kFinite, std::array<double, 3>{});
    for (std::size_t i = 0; i < 2; ++i) {
      if (!tilt.contains(att[i])) {
        initial->fail("attitude_rad", "element " + std::to_string(i) + " value " + showNumber(att[i]) +
                                          " is not allowed (expected " + tilt.text + ")");
      }
    }
    sc.initial.attitude = toVector(att);
    sc.initial.attitude_rate = toVector(initial->numbers<3>("attitude_rate_rad_s", kFinite, std::array<double, 3>{}));
    sc.hover_rotors = initial->choice("rotors", {"stopped", "hover"}, std::string("stopped")) == "hover";
    initial->finish();
  }

  if (std::optional<TableReader> reference = top.table("reference")) {
    const std::array<const char*, 4> axes = {"x", "y", "z", "yaw"};
    for (std::size_t a = 0; a < axes.size(); ++a) {
      if (std::optional<TableReader> axis = reference->table(axes[a])) {
        sc.task.trajectory.axes[a] = readAxis(*axis);
      }
    }
    reference->finish();
  }
  // The board alone passed; what fails now comes from this file's overrides or reference.
  checkVariant(where, sc.task.controller, sc.variant);
  sc.task.controller = control::withVariant(sc.task.controller, sc.variant);
  if (const task::ConfigCheck check = task::validateConfig(sc.task); !check.ok()) {
    throw ConfigError(configCheckLine(where, check, &root));
  }

  for (TableReader& fault : top.tables("faults")) {
    EfficiencyStep step{};
    step.time_s = fault.number("time_s", kNonNegative);
    step.efficiency = fault.numbers<4>("efficiency", kClosedUnit);
    fault.finish();
    sc.faults.steps.push_back(step);
  }
  std::stable_sort(sc.faults.steps.begin(), sc.faults.steps.end(),
                   [](const EfficiencyStep& a, const EfficiencyStep& b) { return a.time_s < b.time_s; });
  for (TableReader& d : top.tables("disturbances")) {
    sc.disturbances.terms.push_back(readDisturbance(d));
  }
  top.finish();
  return sc;
}

}  // namespace funnelfc::sim
