// The firmware's configuration rules (task::validateConfig): every rule, hostile values (NaN, inf, values a
// double holds but a float does not), values exactly at the bounds, and the control task refusing what breaks
// them. The same function runs at compile time on a generated image's configuration (static_assert below).

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/task/config_fingerprint.hpp"
#include "funnelfc/task/config_validation.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::task {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kFloatMax = std::numeric_limits<float>::max();
constexpr float kDenormal = std::numeric_limits<float>::denorm_min();
// What a TOML double becomes in the float the controller holds.
const float kHugeDouble = static_cast<float>(1e300);   // inf
const float kTinyDouble = static_cast<float>(1e-300);  // 0

// The default configuration is valid, and the check runs at compile time: a generated image relies on that.
static_assert(validateConfig(TaskConfig{}).ok());
// (Only scalar fields are changed in constant expressions here: GCC 12's constant evaluation of an assignment to an
// element of a default-initialized std::array member corrupts that default in the translation unit.)
static_assert(validateConfig([] {
                TaskConfig c{};
                c.position_divider = 9;
                return c;
              }())
                  .key.is("controller.position_divider"));
static_assert(checkRate(1000).ok() && !checkRate(999).ok() && !checkRate(0).ok());

using Edit = std::function<void(TaskConfig&)>;

ConfigCheck checkOf(const Edit& edit) {
  TaskConfig c{};
  edit(c);
  return validateConfig(c);
}

std::string keyOf(const ConfigCheck& check) { return check.ok() ? "(valid)" : sim::configKeyText(check.key); }

struct Case {
  const char* key;
  ConfigRule rule;
  Edit edit;
};

// One field per rule the loaders checked: each bad value is refused naming the field and the rule.
std::vector<Case> badFields() {
  using R = ConfigRule;
  return {
      {"vehicle.mass_kg", R::Positive, [](TaskConfig& c) { c.controller.vehicle.mass_kg = -0.8F; }},
      {"vehicle.gravity_m_s2", R::Positive, [](TaskConfig& c) { c.controller.vehicle.gravity = 0.0F; }},
      {"vehicle.inertia_kg_m2", R::Positive, [](TaskConfig& c) { c.controller.vehicle.inertia[1] = -0.5F; }},
      {"vehicle.arm_m", R::Positive, [](TaskConfig& c) { c.controller.mixer.arm_m = 0.0F; }},
      {"vehicle.thrust_coeff", R::Positive, [](TaskConfig& c) { c.controller.mixer.thrust_coeff = -2e-6F; }},
      {"vehicle.drag_torque_coeff", R::Positive, [](TaskConfig& c) { c.controller.mixer.drag_torque_coeff = kNaN; }},
      {"vehicle.linear_drag", R::NonNegative, [](TaskConfig& c) { c.controller.vehicle.linear_drag[2] = -0.01F; }},
      {"vehicle.angular_drag", R::NonNegative, [](TaskConfig& c) { c.controller.vehicle.angular_drag[0] = kInf; }},
      {"rotors.omega_min_rad_s", R::NonNegative, [](TaskConfig& c) { c.controller.mixer.omega_min = -1.0F; }},
      {"rotors.omega_max_rad_s", R::Positive, [](TaskConfig& c) { c.controller.mixer.omega_max = kHugeDouble; }},
      {"rotors.omega_max_rad_s", R::AboveOther, [](TaskConfig& c) { c.controller.mixer.omega_min = 1500.0F; }},
      {"rotors.efficiency_estimate", R::HalfOpenUnit, [](TaskConfig& c) { c.controller.mixer.efficiency[1] = 0.0F; }},
      {"rotors.omega_max_rad_s", R::Lift, [](TaskConfig& c) { c.controller.mixer.omega_max = 300.0F; }},
      {"rotors.omega_max_rad_s", R::RotorFinite, [](TaskConfig& c) { c.controller.mixer.omega_max = 1e20F; }},
      {"limits.accel_max_m_s2", R::Positive, [](TaskConfig& c) { c.controller.limits.accel_max[0] = kTinyDouble; }},
      {"limits.torque_max_nm", R::Positive, [](TaskConfig& c) { c.controller.limits.torque_max[2] = -kInf; }},
      {"limits.tilt_max_rad", R::Tilt, [](TaskConfig& c) { c.controller.limits.tilt_max_rad = 1.6F; }},
      {"limits.min_vertical_accel_m_s2", R::Positive,
       [](TaskConfig& c) { c.controller.limits.min_vertical_accel = 0.0F; }},
      {"controller.switching", R::SwitchingKnown,
       [](TaskConfig& c) { c.controller.settings.switching = static_cast<control::Switching>(7); }},
      {"controller.epsilon", R::Positive, [](TaskConfig& c) { c.controller.settings.epsilon = 0.0F; }},
      {"controller.funnel_guard", R::OpenUnit, [](TaskConfig& c) { c.controller.settings.funnel_guard = 1.0F; }},
      {"controller.funnel_recovery_ratio", R::OpenUnit,
       [](TaskConfig& c) { c.controller.settings.recovery_ratio = 0.0F; }},
      {"controller.funnel_recovery_ratio", R::BelowOther,
       [](TaskConfig& c) { c.controller.settings.recovery_ratio = 0.99F; }},
      {"controller.filter_natural_frequency_rad_s", R::Positive,
       [](TaskConfig& c) { c.controller.filter_natural_frequency = kNaN; }},
      {"controller.filter_damping", R::Positive, [](TaskConfig& c) { c.controller.filter_damping = -0.9F; }},
      {"controller.yaw_rebase_rad", R::NonNegative, [](TaskConfig& c) { c.controller.yaw_rebase_rad = -1.0F; }},
      {"controller.yaw_return_rad_s", R::Positive, [](TaskConfig& c) { c.controller.yaw_return_rad_s = kNaN; }},
      {"gains.z.bias_rate", R::NonNegative, [](TaskConfig& c) { c.controller.adaptation[2].bias_rate = -1.0F; }},
      {"gains.yaw.k_rate", R::NonNegative, [](TaskConfig& c) { c.controller.adaptation[5].k_rate = kInf; }},
      {"gains.roll.k_leak", R::Positive, [](TaskConfig& c) { c.controller.adaptation[3].k_leak = 0.0F; }},
      {"limits.thrust_reserve", R::Reserve,
       [](TaskConfig& c) {
         c.controller.limits.accel_from_thrust = true;
         c.controller.limits.thrust_reserve = 1.0F;
       }},
      {"limits.thrust_reserve", R::ThrustMargin,
       [](TaskConfig& c) {
         c.controller.limits.accel_from_thrust = true;
         c.controller.limits.thrust_reserve = 0.5F;  // 0.5·15.68 N < 0.8·(9.81 + 0.1) N
       }},
      {"controller.control_rate_hz", R::RateRange, [](TaskConfig& c) { c.rate_hz = 100; }},
      {"controller.control_rate_hz", R::RatePeriod, [](TaskConfig& c) { c.rate_hz = 999; }},
      {"controller.position_divider", R::DividerRange, [](TaskConfig& c) { c.position_divider = 0; }},
      {"controller.position_divider", R::DividerRange, [](TaskConfig& c) { c.position_divider = 9; }},
      {"gains.x.delta0", R::Positive, [](TaskConfig& c) { c.controller.gains[0].funnel.delta0 = -1.0F; }},
      {"gains.y.delta_inf", R::Positive, [](TaskConfig& c) { c.controller.gains[1].funnel.delta_inf = 0.0F; }},
      {"gains.z.rate", R::Positive, [](TaskConfig& c) { c.controller.gains[2].funnel.rate = 0.0F; }},
      {"gains.roll.alpha", R::Positive, [](TaskConfig& c) { c.controller.gains[3].alpha = kInf; }},
      {"gains.pitch.beta", R::Positive, [](TaskConfig& c) { c.controller.gains[4].beta = -0.3F; }},
      {"gains.yaw.gamma", R::OpenUnit, [](TaskConfig& c) { c.controller.gains[5].gamma = 1.0F; }},
      {"gains.roll.k_s", R::Positive, [](TaskConfig& c) { c.controller.gains[3].k_s = kHugeDouble; }},
      {"gains.pitch.k_robust", R::Positive, [](TaskConfig& c) { c.controller.gains[4].k_robust = kTinyDouble; }},
      {"gains.yaw.boundary", R::Positive, [](TaskConfig& c) { c.controller.gains[5].boundary = kNaN; }},
      {"gains.x.delta_inf", R::AtMostOther, [](TaskConfig& c) { c.controller.gains[0].funnel.delta_inf = 3.0F; }},
      {"failsafe.max_position_m", R::Positive, [](TaskConfig& c) { c.sensor_limits.max_position_m = 0.0F; }},
      {"failsafe.max_speed_m_s", R::Positive, [](TaskConfig& c) { c.sensor_limits.max_speed_m_s = kInf; }},
      {"failsafe.max_tilt_rad", R::Tilt, [](TaskConfig& c) { c.sensor_limits.max_tilt_rad = 0.0F; }},
      {"failsafe.max_rate_rad_s", R::Positive, [](TaskConfig& c) { c.sensor_limits.max_rate_rad_s = -35.0F; }},
      {"failsafe.stale_timeout_us", R::StaleTimeout,
       [](TaskConfig& c) { c.sensor_limits.stale_timeout_us = 1'000'001; }},
      {"reference.x.offset", R::Finite, [](TaskConfig& c) { c.trajectory.axes[0].offset = kNaN; }},
      {"reference.y.slope", R::Finite, [](TaskConfig& c) { c.trajectory.axes[1].slope = kHugeDouble; }},
      {"reference.z.amplitude", R::Finite, [](TaskConfig& c) { c.trajectory.axes[2].amplitude = -kInf; }},
      {"reference.yaw.omega_rad_s", R::NonNegative, [](TaskConfig& c) { c.trajectory.axes[3].omega = -0.1F; }},
      {"reference.yaw.phase_rad", R::Finite, [](TaskConfig& c) { c.trajectory.axes[3].phase = kInf; }},
  };
}

TEST(ConfigValidation, TheDefaultConfigurationIsValid) { EXPECT_TRUE(validateConfig(TaskConfig{}).ok()); }

TEST(ConfigValidation, EachBrokenRuleIsRefusedNamingTheFieldAndTheRule) {
  for (const Case& c : badFields()) {
    const ConfigCheck check = checkOf(c.edit);
    EXPECT_FALSE(check.ok()) << c.key;
    EXPECT_EQ(keyOf(check), c.key);
    EXPECT_EQ(check.rule, c.rule) << c.key << ": " << ruleText(check.rule);
  }
}

TEST(ConfigValidation, TheOffendingValueAndElementAreReported) {
  const ConfigCheck inertia = checkOf([](TaskConfig& c) { c.controller.vehicle.inertia[1] = -0.5F; });
  EXPECT_EQ(inertia.element, 1);
  EXPECT_FLOAT_EQ(inertia.value, -0.5F);
  const ConfigCheck rate = checkOf([](TaskConfig& c) { c.rate_hz = 999; });
  EXPECT_EQ(rate.integer, 999U);
  EXPECT_EQ(rate.element, -1);
}

TEST(ConfigValidation, CrossFieldRulesNameTheOtherFieldAndItsValue) {
  const ConfigCheck delta = checkOf([](TaskConfig& c) {
    c.controller.gains[0].funnel.delta0 = 2.0F;
    c.controller.gains[0].funnel.delta_inf = 3.0F;
  });
  EXPECT_EQ(sim::configCheckText(delta), "value 3 is not allowed (expected <= delta0 = 2)");
  const ConfigCheck omega = checkOf([](TaskConfig& c) { c.controller.mixer.omega_min = 1400.0F; });
  EXPECT_EQ(sim::configCheckText(omega), "value 1400 is not allowed (expected > omega_min_rad_s = 1400)");
  const ConfigCheck recovery = checkOf([](TaskConfig& c) { c.controller.settings.recovery_ratio = 0.99F; });
  EXPECT_EQ(sim::configCheckText(recovery), "value 0.99 is not allowed (expected < funnel_guard = 0.99)");
}

TEST(ConfigValidation, LiftShortfallIsComputedInFloatAndShown) {
  // 4 b Ω² = 4 · 2e-6 · 300² = 0.72 N against m g = 0.8 · 9.81 = 7.848 N.
  const ConfigCheck lift = checkOf([](TaskConfig& c) { c.controller.mixer.omega_max = 300.0F; });
  ASSERT_EQ(lift.rule, ConfigRule::Lift);
  EXPECT_FLOAT_EQ(lift.aux, 0.72F);
  EXPECT_FLOAT_EQ(lift.bound, 7.848F);
  EXPECT_EQ(sim::configCheckText(lift),
            "value 300 cannot lift the vehicle (4·b·Ω_max² = 0.71999997 N, need more than m·g = 7.8480005 N)");
}

TEST(ConfigValidation, ValuesExactlyAtTheBoundsAreJudgedByTheBoundsOpenness) {
  // Closed ends are accepted.
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.controller.vehicle.linear_drag = {0.0F, 0.0F, 0.0F}; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.controller.mixer.omega_min = 0.0F; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.controller.mixer.efficiency = {1.0F, 1.0F, 1.0F, 1.0F}; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) {
                c.controller.gains[2].funnel.delta_inf = c.controller.gains[2].funnel.delta0;
              }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.rate_hz = kMinRateHz; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.rate_hz = kMaxRateHz; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.position_divider = 1; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.position_divider = kMaxPositionDivider; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.sensor_limits.stale_timeout_us = kMaxStaleTimeoutUs; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.trajectory.axes[0].omega = 0.0F; }).ok());
  // Open ends are refused.
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.gains[0].gamma = 0.0F; }).rule, ConfigRule::OpenUnit);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.gains[0].gamma = 1.0F; }).rule, ConfigRule::OpenUnit);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.mixer.efficiency[0] = 0.0F; }).rule, ConfigRule::HalfOpenUnit);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.limits.tilt_max_rad = 0.0F; }).rule, ConfigRule::Tilt);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.rate_hz = kMinRateHz - 1U; }).rule, ConfigRule::RateRange);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.rate_hz = kMaxRateHz + 1U; }).rule, ConfigRule::RateRange);
  EXPECT_EQ(
      checkOf([](TaskConfig& c) { c.controller.settings.recovery_ratio = c.controller.settings.funnel_guard; }).rule,
      ConfigRule::BelowOther);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.mixer.omega_min = c.controller.mixer.omega_max; }).rule,
            ConfigRule::AboveOther);
}

TEST(ConfigValidation, TiltBoundIsPiOverTwoNotItsFloatRoundedUp) {
  // float(π/2) = 1.5707963705 lies above π/2: it is refused; the float just below π/2 passes.
  const float rounded_up = static_cast<float>(std::numbers::pi / 2.0);
  ASSERT_GT(static_cast<double>(rounded_up), std::numbers::pi / 2.0);
  EXPECT_EQ(checkOf([&](TaskConfig& c) { c.controller.limits.tilt_max_rad = rounded_up; }).rule, ConfigRule::Tilt);
  const float below = std::nextafter(rounded_up, 0.0F);
  EXPECT_TRUE(checkOf([&](TaskConfig& c) { c.controller.limits.tilt_max_rad = below; }).ok());
  EXPECT_TRUE(checkOf([&](TaskConfig& c) { c.sensor_limits.max_tilt_rad = below; }).ok());
}

TEST(ConfigValidation, FloatExtremesAreJudgedAsTheControllerHoldsThem) {
  // The largest float is finite; a double 1e300 is inf in float and refused; a denormal is > 0.
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.sensor_limits.max_position_m = kFloatMax; }).ok());
  EXPECT_TRUE(checkOf([](TaskConfig& c) { c.controller.gains[0].k_robust = kDenormal; }).ok());
  EXPECT_TRUE(std::isinf(kHugeDouble));
  EXPECT_FLOAT_EQ(kTinyDouble, 0.0F);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.sensor_limits.max_position_m = kHugeDouble; }).rule, ConfigRule::Positive);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.gains[0].k_robust = kTinyDouble; }).rule, ConfigRule::Positive);
  // A reference value of 1e300 cannot be flown either.
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.trajectory.axes[2].offset = kHugeDouble; }).rule, ConfigRule::Finite);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.trajectory.axes[2].offset = kFloatMax; }).rule, ConfigRule::None);
}

TEST(ConfigValidation, NaNBreaksEveryNumericRule) {
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.vehicle.mass_kg = kNaN; }).rule, ConfigRule::Positive);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.vehicle.linear_drag[0] = kNaN; }).rule, ConfigRule::NonNegative);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.gains[1].gamma = kNaN; }).rule, ConfigRule::OpenUnit);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.mixer.efficiency[3] = kNaN; }).rule, ConfigRule::HalfOpenUnit);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.controller.limits.tilt_max_rad = kNaN; }).rule, ConfigRule::Tilt);
  EXPECT_EQ(checkOf([](TaskConfig& c) { c.trajectory.axes[1].phase = kNaN; }).rule, ConfigRule::Finite);
}

TEST(ConfigValidation, TheFirstFailureInFileOrderIsReported) {
  const ConfigCheck check = checkOf([](TaskConfig& c) {
    c.trajectory.axes[0].offset = kNaN;
    c.controller.gains[5].alpha = 0.0F;
    c.controller.vehicle.gravity = 0.0F;
  });
  EXPECT_EQ(keyOf(check), "vehicle.gravity_m_s2");
}

TEST(ConfigValidation, ARefusedDoubleIsShownAsWrittenWithWhatTheFloatBecame) {
  toml::table written = toml::parse("[gains.x]\nk_s = 1e300\n[limits]\naccel_max_m_s2 = [3.0, 1e-300, 3.0]\n");
  const ConfigCheck huge = checkOf([](TaskConfig& c) { c.controller.gains[0].k_s = kHugeDouble; });
  EXPECT_EQ(sim::configCheckText(huge, &written),
            "value 1e+300 (inf as a float) is not allowed (expected a finite number > 0)");
  const ConfigCheck tiny = checkOf([](TaskConfig& c) { c.controller.limits.accel_max[1] = kTinyDouble; });
  EXPECT_EQ(sim::configCheckText(tiny, &written),
            "element 1 value 1e-300 (0 as a float) is not allowed (expected a finite number > 0)");
}

TEST(ConfigValidation, TheRateRuleHasOneMessage) {
  EXPECT_EQ(sim::configCheckText(checkRate(999)),
            "value 999 is not allowed (expected a rate in [250, 8000] Hz whose period is a whole number of "
            "microseconds)");
  EXPECT_EQ(sim::configCheckText(checkRate(100)), "value 100 is not allowed (expected an integer in [250, 8000])");
  EXPECT_EQ(sim::configCheckLine("vehicle.toml", checkRate(999))
                .rfind("vehicle.toml: field 'controller.control_rate_hz': "
                       "value 999",
                       0),
            0U);
}

TEST(ConfigKey, MatchesOnlyItsOwnDottedName) {
  constexpr ConfigKey nested{"gains", "roll", "delta0"};
  static_assert(nested.is("gains.roll.delta0"));
  EXPECT_FALSE(nested.is("gains.roll.delta0x"));
  EXPECT_FALSE(nested.is("gains.rol.delta0"));
  EXPECT_FALSE(nested.is("gains.roll"));
  constexpr ConfigKey flat{"vehicle", nullptr, "mass_kg"};
  static_assert(flat.is("vehicle.mass_kg"));
  EXPECT_FALSE(flat.is("vehicle..mass_kg"));
  EXPECT_FALSE(ConfigKey{}.is(""));
}

// --- The fingerprint of what a task flies ----------------------------------------------------------------------

static_assert(fingerprintOf(TaskConfig{}) == fingerprintOf(TaskConfig{}));

TEST(ConfigFingerprint, EachSectionChangesWithItsOwnFieldsOnly) {
  const ConfigFingerprint base = fingerprintOf(TaskConfig{});
  auto changed = [&](const Edit& edit) {
    TaskConfig c{};
    edit(c);
    return fingerprintOf(c);
  };
  const ConfigFingerprint gain = changed([](TaskConfig& c) { c.controller.gains[5].boundary = 0.06F; });
  EXPECT_NE(gain.gains, base.gains);
  EXPECT_EQ(gain.vehicle, base.vehicle);
  EXPECT_EQ(gain.reference, base.reference);
  EXPECT_NE(gain.whole(), base.whole());
  const ConfigFingerprint rate = changed([](TaskConfig& c) { c.rate_hz = 500; });
  EXPECT_EQ(rate.rate_hz, 500U);
  EXPECT_EQ(rate.gains, base.gains);
  EXPECT_NE(rate.whole(), base.whole());
  EXPECT_NE(changed([](TaskConfig& c) { c.trajectory.axes[2].offset = 1.0F; }).reference, base.reference);
  EXPECT_NE(changed([](TaskConfig& c) { c.controller.mixer.efficiency[3] = 0.9F; }).vehicle, base.vehicle);
  EXPECT_NE(changed([](TaskConfig& c) { c.controller.limits.torque_max[2] = 0.6F; }).limits, base.limits);
  EXPECT_NE(changed([](TaskConfig& c) { c.position_divider = 2; }).settings, base.settings);
  EXPECT_NE(changed([](TaskConfig& c) { c.sensor_limits.stale_timeout_us = 5; }).failsafe, base.failsafe);
  // What goes beyond the paper counts only when it is on: the paper's fingerprint stays what it was.
  EXPECT_EQ(changed([](TaskConfig& c) { c.controller.adaptation[0].k_leak = 2.0F; }).whole(), base.whole());
  EXPECT_EQ(changed([](TaskConfig& c) { c.controller.limits.thrust_reserve = 0.3F; }).whole(), base.whole());
  EXPECT_EQ(changed([](TaskConfig& c) { c.controller.yaw_return_rad_s = 0.3F; }).whole(), base.whole());
  const ConfigFingerprint learns = changed([](TaskConfig& c) { c.controller.adaptation[4].bias_rate = 1.0F; });
  EXPECT_NE(learns.settings, base.settings);
  EXPECT_NE(changed([](TaskConfig& c) {
              c.controller.adaptation[4].bias_rate = 1.0F;
              c.controller.adaptation[0].k_leak = 2.0F;
            }).settings,
            learns.settings);
  EXPECT_NE(changed([](TaskConfig& c) { c.controller.adaptation[1].k_rate = 1.0F; }).settings, learns.settings);
  EXPECT_NE(changed([](TaskConfig& c) { c.controller.limits.accel_from_thrust = true; }).settings, base.settings);
  EXPECT_NE(changed([](TaskConfig& c) { c.controller.yaw_rebase_rad = 1.0F; }).settings, base.settings);
  // The measured heading is a setting of the chain; on, it differs from off and from every kind alone.
  const ConfigFingerprint heading = changed([](TaskConfig& c) { c.controller.measured_heading = true; });
  EXPECT_NE(heading.settings, base.settings);
  EXPECT_EQ(heading.gains, base.gains);
  EXPECT_NE(heading.whole(), base.whole());
  for (const control::ControllerKind kind : {control::ControllerKind::Nftsmc, control::ControllerKind::PidCascade}) {
    const ConfigFingerprint k = changed([kind](TaskConfig& c) { c.controller.kind = kind; });
    const ConfigFingerprint both = changed([kind](TaskConfig& c) {
      c.controller.kind = kind;
      c.controller.measured_heading = true;
    });
    EXPECT_NE(k.settings, heading.settings);
    EXPECT_NE(both.settings, k.settings);
    EXPECT_NE(both.settings, heading.settings);
  }
}

TEST(ConfigFingerprint, TheEstimatorsSettingsCountOnlyWhenTheTaskFliesOnItsEstimate) {
  // The default configuration's fingerprint from before the estimator's section existed: a truth-path image and
  // host of either age agree.
  constexpr std::uint32_t kTruthWhole = 0x9d6d4689U;
  const ConfigFingerprint base = fingerprintOf(TaskConfig{});
  EXPECT_EQ(base.whole(), kTruthWhole);
  EXPECT_EQ(base.estimator, 0U);
  auto changed = [&](const Edit& edit) {
    TaskConfig c{};
    edit(c);
    return fingerprintOf(c);
  };
  // On the true state, the estimator's settings and the raw-sensor limits do not enter.
  EXPECT_EQ(changed([](TaskConfig& c) { c.estimator.gate_sigma = 4.0F; }), base);
  EXPECT_EQ(changed([](TaskConfig& c) { c.sensor_limits.fix_timeout_us = 1000; }), base);
  // On the estimate, they do, in their own section, and the state source itself does.
  auto estimated = [&](const Edit& edit) {
    return changed([&edit](TaskConfig& c) {
      c.state_source = StateSource::Estimator;
      edit(c);
    });
  };
  const ConfigFingerprint on_estimate = estimated([](TaskConfig&) {});
  EXPECT_EQ(on_estimate.state_source, StateSource::Estimator);
  EXPECT_NE(on_estimate.estimator, 0U);
  EXPECT_EQ(on_estimate.gains, base.gains);
  EXPECT_EQ(on_estimate.failsafe, base.failsafe);
  EXPECT_NE(on_estimate.whole(), base.whole());
  for (const Edit& edit : std::vector<Edit>{
           [](TaskConfig& c) { c.estimator.gate_sigma = 4.0F; },
           [](TaskConfig& c) { c.estimator.covariance_divider = 2; },
           [](TaskConfig& c) { c.estimator.output_time_constant_s = 0.2F; },
           [](TaskConfig& c) { c.sensor_limits.max_gyro_rad_s = 20.0F; },
           [](TaskConfig& c) { c.sensor_limits.max_rejected_fixes = 5; },
       }) {
    const ConfigFingerprint f = estimated(edit);
    EXPECT_NE(f.estimator, on_estimate.estimator);
    EXPECT_NE(f.whole(), on_estimate.whole());
    EXPECT_EQ(f.failsafe, on_estimate.failsafe);
  }
}

TEST(ConfigFingerprint, FloatsCountByTheirBits) {
  const ConfigFingerprint plus = fingerprintOf(TaskConfig{});
  TaskConfig c{};
  c.trajectory.axes[0].phase = -0.0F;  // == 0.0F, other bits
  EXPECT_NE(fingerprintOf(c).reference, plus.reference);
}

// --- The control task refuses what breaks a rule ---------------------------------------------------------------

struct NullBoard {
  struct Clock {
    [[nodiscard]] std::uint64_t nowNs() const { return 0; }
  };
  struct Sensors {
    bool read(hal::SensorSnapshot& out) {
      out = {};
      out.position_m = {0.0F, 0.0F, 0.0F};
      return true;
    }
  };
  struct Motors {
    int writes = 0;
    hal::MotorCommand last{};
    void write(const hal::MotorCommand& command) {
      ++writes;
      last = command;
    }
  };
  struct Telemetry {
    bool publish(const hal::TelemetrySnapshot&) { return true; }
  };
  Clock& clock() { return clock_; }
  Sensors& sensors() { return sensors_; }
  Motors& motors() { return motors_; }
  Telemetry& telemetry() { return telemetry_; }
  Clock clock_{};
  Sensors sensors_{};
  Motors motors_{};
  Telemetry telemetry_{};
};
static_assert(hal::Board<NullBoard>);

TEST(ControlTaskConfigure, RefusesAnInvalidConfigStaysDisarmedAndSaysWhy) {
  NullBoard board;
  ControlTask<NullBoard> task(board);
  TaskConfig bad{};
  bad.controller.gains[3].funnel.delta_inf = 5.0F;  // above δ0 = 1

  EXPECT_EQ(task.configure(bad), TaskError::InvalidConfig);

  EXPECT_EQ(task.mode(), hal::TaskMode::Disarmed);
  EXPECT_EQ(keyOf(task.configCheck()), "gains.roll.delta_inf");
  EXPECT_EQ(task.configCheck().rule, ConfigRule::AtMostOther);
  EXPECT_EQ(task.arm(), TaskError::InvalidConfig);
  task.step();
  EXPECT_EQ(task.mode(), hal::TaskMode::Disarmed);
  EXPECT_EQ(board.motors_.last.rotor_speed_rad_s, safeMotorCommand().rotor_speed_rad_s);
}

TEST(ControlTaskConfigure, ARefusedConfigAfterAValidOneDisarmsAndBlocksArming) {
  NullBoard board;
  ControlTask<NullBoard> task(board);
  TaskConfig good{};
  good.controller.settings.widen_initial_funnel = true;
  ASSERT_EQ(task.configure(good), TaskError::None);
  ASSERT_EQ(task.arm(), TaskError::None);
  ASSERT_EQ(task.mode(), hal::TaskMode::Armed);

  TaskConfig bad = good;
  bad.controller.vehicle.mass_kg = kNaN;
  EXPECT_EQ(task.configure(bad), TaskError::InvalidConfig);

  EXPECT_EQ(task.mode(), hal::TaskMode::Disarmed);
  EXPECT_EQ(keyOf(task.configCheck()), "vehicle.mass_kg");
  EXPECT_EQ(task.arm(), TaskError::InvalidConfig);
  ASSERT_EQ(task.configure(good), TaskError::None);
  EXPECT_TRUE(task.configCheck().ok());
  EXPECT_EQ(task.arm(), TaskError::None);
}

TEST(ControlTaskConfigure, RateAndDividerKeepTheirOwnErrors) {
  NullBoard board;
  ControlTask<NullBoard> task(board);
  TaskConfig c{};
  c.rate_hz = 999;
  EXPECT_EQ(task.configure(c), TaskError::InvalidRate);
  c.rate_hz = 1000;
  c.position_divider = 9;
  EXPECT_EQ(task.configure(c), TaskError::InvalidDivider);
}

}  // namespace
}  // namespace funnelfc::task
