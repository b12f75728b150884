#include "funnelfc/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "funnelfc/sim/config_reader.hpp"

namespace funnelfc::sim {
namespace {

using control::ChannelGains;
using control::ControllerConfig;

/// Fallback for a field: none when the section is required (board files), the current value otherwise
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
Eigen::Vector3f toFloat(const Eigen::Vector3d& v) { return v.cast<float>(); }

void readVehicle(TableReader& t, PlantParams& p, Fill fill) {
  p.mass_kg = t.number("mass_kg", kPositive, fill(p.mass_kg));
  p.gravity = t.number("gravity_m_s2", kPositive, fill(p.gravity));
  p.inertia = toVector(t.numbers<3>("inertia_kg_m2", kPositive, fill(toArray(p.inertia))));
  p.arm_m = t.number("arm_m", kPositive, fill(p.arm_m));
  p.thrust_coeff = t.number("thrust_coeff", kPositive, fill(p.thrust_coeff));
  p.drag_torque_coeff = t.number("drag_torque_coeff", kPositive, fill(p.drag_torque_coeff));
  p.linear_drag = toVector(t.numbers<3>("linear_drag", kNonNegative, fill(toArray(p.linear_drag))));
  p.angular_drag = toVector(t.numbers<3>("angular_drag", kNonNegative, fill(toArray(p.angular_drag))));
}

void readRotorRange(TableReader& t, PlantParams& p, Fill fill) {
  p.omega_min = t.number("omega_min_rad_s", kNonNegative, fill(p.omega_min));
  p.omega_max = t.number("omega_max_rad_s", kPositive, fill(p.omega_max));
  p.motor_time_constant_s = t.number("motor_time_constant_s", kNonNegative, fill(p.motor_time_constant_s));
  if (p.omega_max <= p.omega_min) {
    t.fail("omega_max_rad_s", "value " + showNumber(p.omega_max) + " is not allowed (expected > omega_min_rad_s = " +
                                  showNumber(p.omega_min) + ")");
  }
}

void checkLift(TableReader& t, const PlantParams& p) {
  const double max_thrust = 4.0 * p.thrust_coeff * p.omega_max * p.omega_max;
  const double weight = p.mass_kg * p.gravity;
  if (max_thrust <= weight) {
    t.fail("omega_max_rad_s", "value " + showNumber(p.omega_max) + " cannot lift the vehicle (4·b·Ω_max² = " +
                                  showNumber(max_thrust) + " N, need more than m·g = " + showNumber(weight) +
                                  " N)");
  }
}

void readGains(TableReader& t, ChannelGains& g, Fill fill) {
  auto f = [&](float v) { return fill(static_cast<double>(v)); };
  g.funnel.delta0 = static_cast<float>(t.number("delta0", kPositive, f(g.funnel.delta0)));
  g.funnel.delta_inf = static_cast<float>(t.number("delta_inf", kPositive, f(g.funnel.delta_inf)));
  g.funnel.rate = static_cast<float>(t.number("rate", kPositive, f(g.funnel.rate)));
  g.alpha = static_cast<float>(t.number("alpha", kPositive, f(g.alpha)));
  g.beta = static_cast<float>(t.number("beta", kPositive, f(g.beta)));
  g.gamma = static_cast<float>(t.number("gamma", kOpenUnit, f(g.gamma)));
  g.k_s = static_cast<float>(t.number("k_s", kPositive, f(g.k_s)));
  g.k_robust = static_cast<float>(t.number("k_robust", kPositive, f(g.k_robust)));
  g.boundary = static_cast<float>(t.number("boundary", kPositive, f(g.boundary)));
  if (g.funnel.delta_inf > g.funnel.delta0) {
    t.fail("delta_inf", "value " + showNumber(g.funnel.delta_inf) + " is not allowed (expected <= delta0 = " +
                            showNumber(g.funnel.delta0) + ")");
  }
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
    readGains(*t, c.gains[ch], fill);
  }
  gains->finish();
}

void readControllerSettings(TableReader& t, task::TaskConfig& task, Fill fill) {
  ControllerConfig& c = task.controller;
  auto f = [&](float v) { return fill(static_cast<double>(v)); };
  c.settings.switching =
      parseSwitching(t.choice("switching", {"sign", "sat", "tanh"}, fill(std::string(switchingName(c.settings.switching)))),
                     t.field("switching"));
  c.settings.epsilon = static_cast<float>(t.number("epsilon", kPositive, f(c.settings.epsilon)));
  c.settings.funnel_guard = static_cast<float>(t.number("funnel_guard", kOpenUnit, f(c.settings.funnel_guard)));
  c.settings.recovery_ratio =
      static_cast<float>(t.number("funnel_recovery_ratio", kOpenUnit, f(c.settings.recovery_ratio)));
  if (c.settings.recovery_ratio >= c.settings.funnel_guard) {
    t.fail("funnel_recovery_ratio", "value " + showNumber(c.settings.recovery_ratio) +
                                        " is not allowed (expected < funnel_guard = " +
                                        showNumber(c.settings.funnel_guard) + ")");
  }
  c.settings.widen_initial_funnel = t.flag("widen_initial_funnel", fill(c.settings.widen_initial_funnel));
  c.filter_natural_frequency =
      static_cast<float>(t.number("filter_natural_frequency_rad_s", kPositive, f(c.filter_natural_frequency)));
  c.filter_damping = static_cast<float>(t.number("filter_damping", kPositive, f(c.filter_damping)));
  const std::int64_t rate = t.integer("control_rate_hz", task::kMinRateHz, task::kMaxRateHz,
                                      fill(static_cast<std::int64_t>(task.rate_hz)));
  if (task::periodUs(static_cast<std::uint32_t>(rate)) == 0) {
    t.fail("control_rate_hz", "value " + std::to_string(rate) + " is not allowed (expected a rate in [250, 8000] Hz "
                                                                "whose period is a whole number of microseconds)");
  }
  task.rate_hz = static_cast<std::uint32_t>(rate);
  // Optional everywhere: 1 (the position loop at the control rate) unless a file says otherwise.
  task.position_divider = static_cast<std::uint32_t>(
      t.integer("position_divider", 1, task::kMaxPositionDivider, static_cast<std::int64_t>(task.position_divider)));
  t.finish();
}

/// [failsafe]: the sensor plausibility limits and the stale timeout; optional, every field defaults.
void readFailsafe(TableReader& t, task::SensorLimits& l) {
  auto f = [](float v) { return std::optional<double>(static_cast<double>(v)); };
  l.max_position_m = static_cast<float>(t.number("max_position_m", kPositive, f(l.max_position_m)));
  l.max_speed_m_s = static_cast<float>(t.number("max_speed_m_s", kPositive, f(l.max_speed_m_s)));
  const Range tilt{0.0, std::numbers::pi / 2.0, true, true, "an angle in (0, pi/2) rad"};
  l.max_tilt_rad = static_cast<float>(t.number("max_tilt_rad", tilt, f(l.max_tilt_rad)));
  l.max_rate_rad_s = static_cast<float>(t.number("max_rate_rad_s", kPositive, f(l.max_rate_rad_s)));
  l.stale_timeout_us = static_cast<std::uint32_t>(
      t.integer("stale_timeout_us", 0, 1'000'000, static_cast<std::int64_t>(l.stale_timeout_us)));
  t.finish();
}

void readLimits(TableReader& t, ControllerConfig& c, Fill fill) {
  auto f3 = [&](const Eigen::Vector3f& v) { return fill(toArray(v.cast<double>())); };
  c.limits.accel_max = toFloat(toVector(t.numbers<3>("accel_max_m_s2", kPositive, f3(c.limits.accel_max))));
  c.limits.torque_max = toFloat(toVector(t.numbers<3>("torque_max_nm", kPositive, f3(c.limits.torque_max))));
  const Range tilt{0.0, std::numbers::pi / 2.0, true, true, "an angle in (0, pi/2) rad"};
  c.limits.tilt_max_rad =
      static_cast<float>(t.number("tilt_max_rad", tilt, fill(static_cast<double>(c.limits.tilt_max_rad))));
  c.limits.min_vertical_accel = static_cast<float>(
      t.number("min_vertical_accel_m_s2", kPositive, fill(static_cast<double>(c.limits.min_vertical_accel))));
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
  a.offset = static_cast<float>(t.number("offset", kFinite, 0.0));
  a.slope = static_cast<float>(t.number("slope", kFinite, 0.0));
  a.amplitude = static_cast<float>(t.number("amplitude", kFinite, 0.0));
  a.omega = static_cast<float>(t.number("omega_rad_s", kNonNegative, 0.0));
  a.phase = static_cast<float>(t.number("phase_rad", kFinite, 0.0));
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
    t.fail("end_s", "value " + showNumber(d.end_s) + " is not allowed (expected > start_s = " + showNumber(d.start_s) + ")");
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

BoardConfig loadBoard(const std::filesystem::path& file) {
  const toml::table root = parseTomlFile(file.string());
  TableReader top(root, "", file.string());
  BoardConfig board{};
  board.source = file;
  const Fill all{true};

  TableReader meta = required(top, "board", "a [board] table with name");
  board.name = meta.text("name");
  meta.text("description", "");
  meta.finish();

  TableReader vehicle = required(top, "vehicle", "a [vehicle] table");
  readVehicle(vehicle, board.vehicle, all);
  vehicle.finish();

  TableReader rotors = required(top, "rotors", "a [rotors] table");
  readRotorRange(rotors, board.vehicle, all);
  const std::array<double, 4> estimate = rotors.numbers<4>("efficiency_estimate", kHalfOpenUnit);
  checkLift(rotors, board.vehicle);
  rotors.finish();
  applyVehicle(board.vehicle, estimate, board.task.controller);

  TableReader limits = required(top, "limits", "a [limits] table");
  readLimits(limits, board.task.controller, all);
  TableReader controller = required(top, "controller", "a [controller] table");
  readControllerSettings(controller, board.task, all);
  readAllGains(top, board.task.controller, all);
  if (std::optional<TableReader> failsafe = top.table("failsafe")) {
    readFailsafe(*failsafe, board.task.sensor_limits);
  }
  top.finish();
  return board;
}

Scenario loadScenario(const std::filesystem::path& file) {
  const toml::table root = parseTomlFile(file.string());
  const std::string where = file.string();
  TableReader top(root, "", where);
  Scenario sc{};
  sc.source = file;
  const Fill overrides{false};

  TableReader meta = required(top, "scenario", "a [scenario] table with name, board and duration_s");
  sc.name = meta.text("name");
  sc.description = meta.text("description", "");
  const std::string board_ref = meta.text("board");
  const std::filesystem::path board_path = file.parent_path() / board_ref;
  if (!std::filesystem::is_regular_file(board_path)) {
    meta.fail("board", "value \"" + board_ref + "\" is not allowed (expected a board file, relative to the scenario; " +
                           board_path.string() + " does not exist)");
  }
  sc.duration_s = meta.number("duration_s", Range{0.0, 1e6, true, false, "a duration in (0, 1e6] s"});
  sc.plant_substeps = static_cast<int>(meta.integer("plant_substeps", 1, 64, 4));
  meta.finish();

  sc.board = loadBoard(board_path);
  sc.task = sc.board.task;
  sc.plant = sc.board.vehicle;

  if (std::optional<TableReader> controller = top.table("controller")) {
    readControllerSettings(*controller, sc.task, overrides);
  }
  readAllGains(top, sc.task.controller, overrides);
  if (std::optional<TableReader> limits = top.table("limits")) {
    readLimits(*limits, sc.task.controller, overrides);
  }
  if (std::optional<TableReader> failsafe = top.table("failsafe")) {
    readFailsafe(*failsafe, sc.task.sensor_limits);
  }
  if (std::optional<TableReader> plant = top.table("plant")) {
    readVehicle(*plant, sc.plant, overrides);
    readRotorRange(*plant, sc.plant, overrides);
    checkLift(*plant, sc.plant);
    plant->finish();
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
