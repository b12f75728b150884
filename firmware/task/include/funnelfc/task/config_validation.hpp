#pragma once
/// @file
/// The rules of a task configuration, in one place: `constexpr`, so that the control task checks what it is
/// handed at run time (ControlTask::configure), a generated image checks its built-in configuration at compile
/// time (static_assert), and the host's TOML loader reports the same verdict for a file (docs/design.md,
/// "Configuration"). The result names the failing field by its TOML key, the rule and the offending value;
/// no exceptions, no text formatting here (the callers format).
///
/// Values are checked as the controller holds them, in float: "finite" means finite in float
/// (|v| <= 3.4028235e38, so a TOML 1e300 that became inf is refused), "> 0" means > 0 in float (a TOML 1e-300
/// that became 0 is refused; a float denormal passes), NaN fails every rule.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string_view>

#include "funnelfc/task/task_config.hpp"

namespace funnelfc::task {

/// What a field must satisfy.
enum class ConfigRule : std::uint8_t {
  None,                    ///< valid
  Finite,                  ///< a finite number
  Positive,                ///< a finite number > 0
  NonNegative,             ///< a finite number >= 0
  OpenUnit,                ///< in (0, 1)
  HalfOpenUnit,            ///< in (0, 1]
  Tilt,                    ///< an angle in (0, pi/2) rad
  AboveOther,              ///< > another field (ConfigCheck::other, ConfigCheck::bound)
  AtMostOther,             ///< <= another field
  BelowOther,              ///< < another field
  Lift,                    ///< 4·b·Ω_max² > m·g (ConfigCheck::bound = m·g, ConfigCheck::aux = 4·b·Ω_max²)
  RotorFinite,             ///< the rotors' thrust 4·b·Ω_max² and drag torque 4·d·Ω_max² are finite floats
  RateRange,               ///< an integer in [kMinRateHz, kMaxRateHz]
  RatePeriod,              ///< a rate whose period is a whole number of µs
  DividerRange,            ///< an integer in [1, kMaxPositionDivider]
  StaleTimeout,            ///< an integer in [0, kMaxStaleTimeoutUs]
  SwitchingKnown,          ///< one of the Switching enumerators
  CovarianceDividerRange,  ///< an integer in [1, estimation::kMaxCovarianceDivider]
  FixTimeout,              ///< an integer in [1, kMaxFixTimeoutUs]
  RejectedFixes,           ///< an integer in [1, kMaxRejectedFixes]
  StateSourceKnown,        ///< one of the StateSource enumerators
  ControllerKindKnown,     ///< one of the ControllerKind enumerators
  Reserve,                 ///< in [0, 1)
  ThrustMargin,  ///< (1 − reserve)·T̂ > m·(g + 0.1) (ConfigCheck::bound = m·(g + 0.1), aux = (1 − reserve)·T̂)
};

inline constexpr std::uint32_t kMaxStaleTimeoutUs = 1'000'000;
inline constexpr std::uint32_t kMaxFixTimeoutUs = 10'000'000;
inline constexpr std::uint32_t kMaxRejectedFixes = 1000;
static_assert(estimation::kMaxCovarianceDivider == 16 && kMaxFixTimeoutUs == 10'000'000 && kMaxRejectedFixes == 1000,
              "ruleText() states these bounds: change it with them");
static_assert(kMinRateHz == 250 && kMaxRateHz == 8000 && kMaxPositionDivider == 8 && kMaxStaleTimeoutUs == 1'000'000,
              "ruleText() states these bounds: change it with them");

/// A field by its TOML key: `section.name` or `section.sub.name` (gains.roll.delta0, reference.x.offset).
struct ConfigKey {
  const char* section = nullptr;
  const char* sub = nullptr;  ///< channel or axis, nullptr for a flat key
  const char* name = nullptr;

  /// True when this key reads @p dotted ("gains.roll.delta0").
  [[nodiscard]] constexpr bool is(std::string_view dotted) const {
    if (section == nullptr) {
      return false;
    }
    auto take = [&dotted](std::string_view part, bool last) {
      if (dotted.substr(0, part.size()) != part) {
        return false;
      }
      dotted.remove_prefix(part.size());
      if (last) {
        return dotted.empty();
      }
      if (dotted.empty() || dotted.front() != '.') {
        return false;
      }
      dotted.remove_prefix(1);
      return true;
    };
    return take(section, false) && (sub == nullptr || take(sub, false)) && take(name, true);
  }
};

/// The verdict on a configuration: ok(), or the first field that breaks a rule.
struct ConfigCheck {
  ConfigKey key{};
  ConfigRule rule = ConfigRule::None;
  int element = -1;             ///< the array element that fails, -1 for a scalar
  float value = 0.0F;           ///< the offending value (float fields)
  std::uint32_t integer = 0;    ///< the offending value (integer fields: rates, divider, timeout, enum)
  const char* other = nullptr;  ///< AboveOther/AtMostOther/BelowOther: the other field's name (delta0)
  float bound = 0.0F;           ///< ... and its value; Lift: m·g [N]
  float aux = 0.0F;             ///< Lift: 4·b·Ω_max² [N]

  [[nodiscard]] constexpr bool ok() const { return rule == ConfigRule::None; }
};

/// What @p rule allows, as the host shows it after "expected " (without the other field's value).
[[nodiscard]] constexpr const char* ruleText(ConfigRule rule) {
  switch (rule) {
    case ConfigRule::Finite:
      return "a finite number";
    case ConfigRule::Positive:
      return "a finite number > 0";
    case ConfigRule::NonNegative:
      return "a finite number >= 0";
    case ConfigRule::OpenUnit:
      return "a number in (0, 1)";
    case ConfigRule::HalfOpenUnit:
      return "a number in (0, 1]";
    case ConfigRule::Tilt:
      return "an angle in (0, pi/2) rad";
    case ConfigRule::AboveOther:
      return ">";
    case ConfigRule::AtMostOther:
      return "<=";
    case ConfigRule::BelowOther:
      return "<";
    case ConfigRule::Lift:
      return "lift 4*b*omega_max^2 > m*g";  // ASCII: compilers print it escaped otherwise (ConfigAccepted)
    case ConfigRule::RotorFinite:
      return "a speed whose thrust 4*b*omega_max^2 and drag torque 4*d*omega_max^2 are finite floats";
    case ConfigRule::RateRange:
      return "an integer in [250, 8000]";
    case ConfigRule::RatePeriod:
      return "a rate in [250, 8000] Hz whose period is a whole number of microseconds";
    case ConfigRule::DividerRange:
      return "an integer in [1, 8]";
    case ConfigRule::StaleTimeout:
      return "an integer in [0, 1000000]";
    case ConfigRule::SwitchingKnown:
      return "one of \"sign\", \"sat\", \"tanh\"";
    case ConfigRule::CovarianceDividerRange:
      return "an integer in [1, 16]";
    case ConfigRule::FixTimeout:
      return "an integer in [1, 10000000]";
    case ConfigRule::RejectedFixes:
      return "an integer in [1, 1000]";
    case ConfigRule::StateSourceKnown:
      return "one of \"truth\", \"estimator\"";
    case ConfigRule::ControllerKindKnown:
      return "one of \"ppc_nftsmc\", \"nftsmc\", \"pid_cascade\"";
    case ConfigRule::Reserve:
      return "a number in [0, 1)";
    case ConfigRule::ThrustMargin:
      return "a reserve that leaves (1 - thrust_reserve)*sum(rho)*b*omega_max^2 > m*(g + 0.1)";
    case ConfigRule::None:
    default:
      return "valid";
  }
}

namespace detail {

inline constexpr float kFloatMax = std::numeric_limits<float>::max();

[[nodiscard]] constexpr bool holds(ConfigRule rule, float v) {
  switch (rule) {
    case ConfigRule::Finite:
      return v >= -kFloatMax && v <= kFloatMax;  // false for NaN and ±inf
    case ConfigRule::Positive:
      return v > 0.0F && v <= kFloatMax;
    case ConfigRule::NonNegative:
      return v >= 0.0F && v <= kFloatMax;
    case ConfigRule::OpenUnit:
      return v > 0.0F && v < 1.0F;
    case ConfigRule::HalfOpenUnit:
      return v > 0.0F && v <= 1.0F;
    case ConfigRule::Reserve:
      return v >= 0.0F && v < 1.0F;
    case ConfigRule::Tilt:
      // Against π/2 in double: float(π/2) is above π/2, and the bound must not move.
      return v > 0.0F && static_cast<double>(v) < std::numbers::pi / 2.0;
    default:
      return false;
  }
}

/// Collects the first failure; every later check is skipped once one failed.
class Checker {
 public:
  constexpr void number(ConfigKey key, float v, ConfigRule rule) {
    if (result_.ok() && !holds(rule, v)) {
      result_.key = key;
      result_.rule = rule;
      result_.value = v;
    }
  }
  template <std::size_t N>
  constexpr void numbers(ConfigKey key, const std::array<float, N>& v, ConfigRule rule) {
    for (std::size_t i = 0; i < N && result_.ok(); ++i) {
      if (!holds(rule, v[i])) {
        result_.key = key;
        result_.rule = rule;
        result_.element = static_cast<int>(i);
        result_.value = v[i];
      }
    }
  }
  /// @p v against the other field @p other_name = @p other (already checked on its own).
  constexpr void compare(ConfigKey key, float v, ConfigRule rule, const char* other_name, float other) {
    if (!result_.ok()) {
      return;
    }
    const bool holds_here = rule == ConfigRule::AboveOther    ? v > other
                            : rule == ConfigRule::AtMostOther ? v <= other
                                                              : v < other;
    if (!holds_here) {
      result_.key = key;
      result_.rule = rule;
      result_.value = v;
      result_.other = other_name;
      result_.bound = other;
    }
  }
  constexpr void integer(ConfigKey key, std::uint32_t v, ConfigRule rule, bool holds_here) {
    if (result_.ok() && !holds_here) {
      result_.key = key;
      result_.rule = rule;
      result_.integer = v;
    }
  }
  constexpr void fail(const ConfigCheck& check) {
    if (result_.ok()) {
      result_ = check;
    }
  }
  [[nodiscard]] constexpr const ConfigCheck& result() const { return result_; }

 private:
  ConfigCheck result_{};
};

inline constexpr std::array<const char*, 6> kChannelKeys = {"x", "y", "z", "roll", "pitch", "yaw"};
inline constexpr std::array<const char*, 4> kAxisKeys = {"x", "y", "z", "yaw"};

}  // namespace detail

/// The rule of the control rate alone: [kMinRateHz, kMaxRateHz] with a whole-µs period.
[[nodiscard]] constexpr ConfigCheck checkRate(std::uint32_t rate_hz) {
  detail::Checker c;
  const ConfigKey key{"controller", nullptr, "control_rate_hz"};
  c.integer(key, rate_hz, ConfigRule::RateRange, rate_hz >= kMinRateHz && rate_hz <= kMaxRateHz);
  c.integer(key, rate_hz, ConfigRule::RatePeriod, rate_hz != 0U && 1'000'000U % rate_hz == 0U);
  return c.result();
}

/// The rule of the position-loop divider alone: [1, kMaxPositionDivider].
[[nodiscard]] constexpr ConfigCheck checkDivider(std::uint32_t divider) {
  detail::Checker c;
  c.integer({"controller", nullptr, "position_divider"}, divider, ConfigRule::DividerRange,
            divider >= 1U && divider <= kMaxPositionDivider);
  return c.result();
}

/// Checks the controller's model and gains, the rate, divider, failsafe limits and the reference of @p t, in
/// the order of a vehicle file ([vehicle], [rotors], [limits], [controller], [gains.*], [failsafe], then the
/// scenario's [reference.*]); the first failure is returned.
[[nodiscard]] constexpr ConfigCheck validateConfig(const TaskConfig& t) {
  using R = ConfigRule;
  detail::Checker c;
  const control::ControllerConfig& cc = t.controller;
  const control::VehicleModel& v = cc.vehicle;
  const control::MixerConfig& m = cc.mixer;

  c.number({"vehicle", nullptr, "mass_kg"}, v.mass_kg, R::Positive);
  c.number({"vehicle", nullptr, "gravity_m_s2"}, v.gravity, R::Positive);
  c.numbers({"vehicle", nullptr, "inertia_kg_m2"}, v.inertia, R::Positive);
  c.number({"vehicle", nullptr, "arm_m"}, m.arm_m, R::Positive);
  c.number({"vehicle", nullptr, "thrust_coeff"}, m.thrust_coeff, R::Positive);
  c.number({"vehicle", nullptr, "drag_torque_coeff"}, m.drag_torque_coeff, R::Positive);
  c.numbers({"vehicle", nullptr, "linear_drag"}, v.linear_drag, R::NonNegative);
  c.numbers({"vehicle", nullptr, "angular_drag"}, v.angular_drag, R::NonNegative);

  const ConfigKey omega_max_key{"rotors", nullptr, "omega_max_rad_s"};
  c.number({"rotors", nullptr, "omega_min_rad_s"}, m.omega_min, R::NonNegative);
  c.number(omega_max_key, m.omega_max, R::Positive);
  c.compare(omega_max_key, m.omega_max, R::AboveOther, "omega_min_rad_s", m.omega_min);
  c.numbers({"rotors", nullptr, "efficiency_estimate"}, m.efficiency, R::HalfOpenUnit);
  if (c.result().ok()) {
    // The lift check in float, as the mixer computes thrust: all four rotors at Ω_max against the weight.
    const float max_thrust = 4.0F * m.thrust_coeff * m.omega_max * m.omega_max;
    const float max_drag_torque = 4.0F * m.drag_torque_coeff * m.omega_max * m.omega_max;
    const float weight = v.mass_kg * v.gravity;
    if (!detail::holds(R::Finite, max_thrust) || !detail::holds(R::Finite, max_drag_torque) ||
        !detail::holds(R::Finite, m.omega_max * m.omega_max)) {
      // Ω_max² itself, or a thrust or torque from it, beyond float: the mixer would see inf (Ω_max = 1e20).
      ConfigCheck rotor{};
      rotor.key = omega_max_key;
      rotor.rule = R::RotorFinite;
      rotor.value = m.omega_max;
      c.fail(rotor);
    } else if (!(max_thrust > weight)) {
      ConfigCheck lift{};
      lift.key = omega_max_key;
      lift.rule = R::Lift;
      lift.value = m.omega_max;
      lift.bound = weight;
      lift.aux = max_thrust;
      c.fail(lift);
    }
  }

  const control::ControlLimits& l = cc.limits;
  c.numbers({"limits", nullptr, "accel_max_m_s2"}, l.accel_max, R::Positive);
  c.numbers({"limits", nullptr, "torque_max_nm"}, l.torque_max, R::Positive);
  c.number({"limits", nullptr, "tilt_max_rad"}, l.tilt_max_rad, R::Tilt);
  c.number({"limits", nullptr, "min_vertical_accel_m_s2"}, l.min_vertical_accel, R::Positive);
  if (l.accel_from_thrust) {
    const ConfigKey reserve_key{"limits", nullptr, "thrust_reserve"};
    c.number(reserve_key, l.thrust_reserve, R::Reserve);
    float believed = 0.0F;
    for (const float rho : m.efficiency) {
      believed += rho;
    }
    // As control::flownLimits() computes it; a margin of 0.1 m/s² or less leaves nothing to derive.
    const float usable = (1.0F - l.thrust_reserve) * believed * m.thrust_coeff * m.omega_max * m.omega_max;
    const float needed = v.mass_kg * (v.gravity + 0.1F);
    if (c.result().ok() && !(usable > needed)) {
      ConfigCheck margin{};
      margin.key = reserve_key;
      margin.rule = R::ThrustMargin;
      margin.value = l.thrust_reserve;
      margin.bound = needed;
      margin.aux = usable;
      c.fail(margin);
    }
  }

  c.integer({"controller", nullptr, "kind"}, static_cast<std::uint32_t>(cc.kind), R::ControllerKindKnown,
            static_cast<std::uint32_t>(cc.kind) <= static_cast<std::uint32_t>(control::kLastControllerKind));
  const control::PidCascadeGains& pid = cc.pid;
  auto pidNumber = [&c](const char* name, float value, ConfigRule rule) {
    c.number({"pid_cascade", nullptr, name}, value, rule);
  };
  auto pidNumbers = [&c](const char* name, const control::Vec3& value, ConfigRule rule) {
    c.numbers({"pid_cascade", nullptr, name}, value, rule);
  };
#define FUNNELFC_PID_CHECK_S(field, rule) pidNumber(#field, pid.field, R::rule);
#define FUNNELFC_PID_CHECK_V(field, rule) pidNumbers(#field, pid.field, R::rule);
  FUNNELFC_PID_CASCADE_GAINS(FUNNELFC_PID_CHECK_S, FUNNELFC_PID_CHECK_V)
#undef FUNNELFC_PID_CHECK_S
#undef FUNNELFC_PID_CHECK_V
  const control::ChannelSettings& s = cc.settings;
  const auto switching = static_cast<std::uint32_t>(s.switching);
  c.integer({"controller", nullptr, "switching"}, switching, R::SwitchingKnown,
            s.switching == control::Switching::Sign || s.switching == control::Switching::Sat ||
                s.switching == control::Switching::Tanh);
  c.number({"controller", nullptr, "epsilon"}, s.epsilon, R::Positive);
  c.number({"controller", nullptr, "funnel_guard"}, s.funnel_guard, R::OpenUnit);
  const ConfigKey recovery_key{"controller", nullptr, "funnel_recovery_ratio"};
  c.number(recovery_key, s.recovery_ratio, R::OpenUnit);
  c.compare(recovery_key, s.recovery_ratio, R::BelowOther, "funnel_guard", s.funnel_guard);
  c.number({"controller", nullptr, "filter_natural_frequency_rad_s"}, cc.filter_natural_frequency, R::Positive);
  c.number({"controller", nullptr, "filter_damping"}, cc.filter_damping, R::Positive);
  c.number({"controller", nullptr, "yaw_rebase_rad"}, cc.yaw_rebase_rad, R::NonNegative);
  c.number({"controller", nullptr, "yaw_return_rad_s"}, cc.yaw_return_rad_s, R::Positive);
  c.fail(checkRate(t.rate_hz));
  c.fail(checkDivider(t.position_divider));

  for (std::size_t ch = 0; ch < cc.gains.size(); ++ch) {
    const control::ChannelGains& g = cc.gains[ch];
    const char* sub = detail::kChannelKeys[ch];
    const ConfigKey delta_inf_key{"gains", sub, "delta_inf"};
    c.number({"gains", sub, "delta0"}, g.funnel.delta0, R::Positive);
    c.number(delta_inf_key, g.funnel.delta_inf, R::Positive);
    c.number({"gains", sub, "rate"}, g.funnel.rate, R::Positive);
    c.number({"gains", sub, "alpha"}, g.alpha, R::Positive);
    c.number({"gains", sub, "beta"}, g.beta, R::Positive);
    c.number({"gains", sub, "gamma"}, g.gamma, R::OpenUnit);
    c.number({"gains", sub, "k_s"}, g.k_s, R::Positive);
    c.number({"gains", sub, "k_robust"}, g.k_robust, R::Positive);
    c.number({"gains", sub, "boundary"}, g.boundary, R::Positive);
    c.compare(delta_inf_key, g.funnel.delta_inf, R::AtMostOther, "delta0", g.funnel.delta0);
    const control::ChannelAdaptation& a = cc.adaptation[ch];
    c.number({"gains", sub, "bias_rate"}, a.bias_rate, R::NonNegative);
    c.number({"gains", sub, "k_rate"}, a.k_rate, R::NonNegative);
    c.number({"gains", sub, "k_leak"}, a.k_leak, R::Positive);
  }

  const SensorLimits& f = t.sensor_limits;
  c.number({"failsafe", nullptr, "max_position_m"}, f.max_position_m, R::Positive);
  c.number({"failsafe", nullptr, "max_speed_m_s"}, f.max_speed_m_s, R::Positive);
  c.number({"failsafe", nullptr, "max_tilt_rad"}, f.max_tilt_rad, R::Tilt);
  c.number({"failsafe", nullptr, "max_rate_rad_s"}, f.max_rate_rad_s, R::Positive);
  c.integer({"failsafe", nullptr, "stale_timeout_us"}, f.stale_timeout_us, R::StaleTimeout,
            f.stale_timeout_us <= kMaxStaleTimeoutUs);
  c.number({"failsafe", nullptr, "max_gyro_rad_s"}, f.max_gyro_rad_s, R::Positive);
  c.number({"failsafe", nullptr, "max_accel_m_s2"}, f.max_accel_m_s2, R::Positive);
  c.integer({"failsafe", nullptr, "fix_timeout_us"}, f.fix_timeout_us, R::FixTimeout,
            f.fix_timeout_us >= 1U && f.fix_timeout_us <= kMaxFixTimeoutUs);
  c.integer({"failsafe", nullptr, "max_rejected_fixes"}, f.max_rejected_fixes, R::RejectedFixes,
            f.max_rejected_fixes >= 1U && f.max_rejected_fixes <= kMaxRejectedFixes);

  c.integer({"estimator", nullptr, "source"}, static_cast<std::uint32_t>(t.state_source), R::StateSourceKnown,
            t.state_source == StateSource::Truth || t.state_source == StateSource::Estimator);
  const estimation::EstimatorConfig& e = t.estimator;
  c.number({"estimator", nullptr, "gyro_noise_density"}, e.gyro_noise_density, R::Positive);
  c.number({"estimator", nullptr, "accel_noise_density"}, e.accel_noise_density, R::Positive);
  c.number({"estimator", nullptr, "gyro_bias_walk"}, e.gyro_bias_walk, R::Positive);
  c.number({"estimator", nullptr, "accel_bias_walk"}, e.accel_bias_walk, R::Positive);
  c.number({"estimator", nullptr, "fix_horizontal_sigma_m"}, e.fix_horizontal_sigma_m, R::Positive);
  c.number({"estimator", nullptr, "fix_vertical_sigma_m"}, e.fix_vertical_sigma_m, R::Positive);
  c.number({"estimator", nullptr, "fix_yaw_sigma_rad"}, e.fix_yaw_sigma_rad, R::Positive);
  c.number({"estimator", nullptr, "fix_velocity_sigma_m_s"}, e.fix_velocity_sigma_m_s, R::Positive);
  c.number({"estimator", nullptr, "gate_sigma"}, e.gate_sigma, R::Positive);
  c.number({"estimator", nullptr, "initial_tilt_sigma_rad"}, e.initial_tilt_sigma_rad, R::Positive);
  c.number({"estimator", nullptr, "initial_yaw_sigma_rad"}, e.initial_yaw_sigma_rad, R::Positive);
  c.number({"estimator", nullptr, "initial_velocity_sigma_m_s"}, e.initial_velocity_sigma_m_s, R::Positive);
  c.number({"estimator", nullptr, "initial_gyro_bias_sigma_rad_s"}, e.initial_gyro_bias_sigma_rad_s, R::Positive);
  c.number({"estimator", nullptr, "initial_accel_bias_sigma_m_s2"}, e.initial_accel_bias_sigma_m_s2, R::Positive);
  c.number({"estimator", nullptr, "output_time_constant_s"}, e.output_time_constant_s, R::Positive);
  c.integer({"estimator", nullptr, "covariance_divider"}, e.covariance_divider, R::CovarianceDividerRange,
            e.covariance_divider >= 1U && e.covariance_divider <= estimation::kMaxCovarianceDivider);

  for (std::size_t a = 0; a < t.trajectory.axes.size(); ++a) {
    const control::AxisTrajectory& axis = t.trajectory.axes[a];
    const char* sub = detail::kAxisKeys[a];
    c.number({"reference", sub, "offset"}, axis.offset, R::Finite);
    c.number({"reference", sub, "slope"}, axis.slope, R::Finite);
    c.number({"reference", sub, "amplitude"}, axis.amplitude, R::Finite);
    c.number({"reference", sub, "omega_rad_s"}, axis.omega, R::NonNegative);
    c.number({"reference", sub, "phase_rad"}, axis.phase, R::Finite);
  }
  return c.result();
}

/// A short text as a template argument, which the compiler prints as a string: the diagnostics of a
/// configuration refused at compile time (ConfigAccepted).
struct DiagnosticText {
  char chars[96]{};
};

namespace detail {

constexpr void append(DiagnosticText& t, std::size_t& n, const char* s) {
  for (; s != nullptr && *s != '\0' && n + 1 < sizeof t.chars; ++s) {
    t.chars[n++] = *s;
  }
}

constexpr void appendUnsigned(DiagnosticText& t, std::size_t& n, std::uint32_t v) {
  char digits[10]{};
  std::size_t count = 0;
  do {
    digits[count++] = static_cast<char>('0' + v % 10U);
    v /= 10U;
  } while (v != 0U);
  while (count > 0 && n + 1 < sizeof t.chars) {
    t.chars[n++] = digits[--count];
  }
}

}  // namespace detail

/// The failing field of @p check, "gains.yaw.delta0" or "rotors.efficiency_estimate[1]"; empty when valid.
[[nodiscard]] constexpr DiagnosticText fieldText(const ConfigCheck& check) {
  DiagnosticText t{};
  if (check.ok()) {
    return t;
  }
  std::size_t n = 0;
  detail::append(t, n, check.key.section);
  detail::append(t, n, ".");
  if (check.key.sub != nullptr) {
    detail::append(t, n, check.key.sub);
    detail::append(t, n, ".");
  }
  detail::append(t, n, check.key.name);
  if (check.element >= 0) {
    detail::append(t, n, "[");
    detail::appendUnsigned(t, n, static_cast<std::uint32_t>(check.element));
    detail::append(t, n, "]");
  }
  return t;
}

/// What the failing field of @p check must be: "expected a finite number > 0", "expected <= delta0" (its value
/// is ConfigCheck::bound); empty when valid.
[[nodiscard]] constexpr DiagnosticText expectedText(const ConfigCheck& check) {
  DiagnosticText t{};
  if (check.ok()) {
    return t;
  }
  std::size_t n = 0;
  detail::append(t, n, "expected ");
  detail::append(t, n, ruleText(check.rule));
  if (check.other != nullptr) {
    detail::append(t, n, " ");
    detail::append(t, n, check.other);
  }
  return t;
}

/// For a static_assert on a configuration built into an image: refused, the compiler's note shows the field,
/// the rule, the offending value (float fields; integer fields: kInteger) and the other field's value or, for
/// the lift rule, m·g: "ConfigAccepted<DiagnosticText{"gains.yaw.delta0"},
/// DiagnosticText{"expected a finite number > 0"}, -3.00000012e-1f, 0, 0.0f>".
template <DiagnosticText kField, DiagnosticText kExpected, float kValue, std::uint32_t kInteger, float kOther>
struct ConfigAccepted {
  static_assert(kField.chars[0] == '\0',
                "configuration refused: ConfigAccepted<field, expected, value, integer value, other value> above");
  static constexpr bool ok = kField.chars[0] == '\0';
};

}  // namespace funnelfc::task
