// The whole chain: position loop → thrust/attitude reference → command filter → attitude loop → mixer,
// and the yaw-error wrap.
#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/control/robust_variant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace funnelfc::control {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kDt = 1e-3F;  // 1 kHz control period [s]
constexpr float kHoverHeight_m = 1.0F;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// ---- wrapAngle ----

TEST(WrapAngle, KeepsAnglesAlreadyInRange) {
  // The wrap shifts by π and back, so an in-range angle may move by half an ulp of π (≈ 1.2e-7 rad).
  constexpr float kShiftRounding = 2.4e-7F;
  for (const float angle : {0.0F, 1e-6F, 0.1F, -0.1F, 3.0F, -3.0F, kPi}) {
    EXPECT_NEAR(wrapAngle(angle), angle, kShiftRounding) << "angle = " << angle;
  }
}

TEST(WrapAngle, MapsTheBranchPointsToPlusPi) {
  EXPECT_FLOAT_EQ(wrapAngle(-kPi), kPi);
  EXPECT_FLOAT_EQ(wrapAngle(3.0F * kPi), kPi);
  EXPECT_FLOAT_EQ(wrapAngle(kPi), kPi);
}

TEST(WrapAngle, RemovesWholeTurns) {
  EXPECT_NEAR(wrapAngle(2.0F * kPi + 0.1F), 0.1F, 1e-6F);
  EXPECT_NEAR(wrapAngle(-2.0F * kPi - 0.1F), -0.1F, 1e-6F);
  EXPECT_NEAR(wrapAngle(7.0F), 7.0F - 2.0F * kPi, 1e-6F);
  EXPECT_NEAR(wrapAngle(-100.0F), -100.0F + 32.0F * kPi, 1e-5F);  // float 2π is rounded: 16 turns add ≈ 1e-5
}

TEST(WrapAngle, ResultIsAlwaysInTheHalfOpenRangeAndTheSameDirection) {
  for (int k = -2000; k <= 2000; ++k) {
    const float angle = static_cast<float>(k) * 0.0137F;
    const float wrapped = wrapAngle(angle);
    EXPECT_GT(wrapped, -kPi) << "angle = " << angle;
    EXPECT_LE(wrapped, kPi) << "angle = " << angle;
    EXPECT_NEAR(std::cos(wrapped), std::cos(angle), 1e-5F) << "angle = " << angle;
    EXPECT_NEAR(std::sin(wrapped), std::sin(angle), 1e-5F) << "angle = " << angle;
  }
}

// ---- ControlChain ----

ChannelGains gains(float delta0, float delta_inf, float rate, float alpha, float beta, float k_s, float k_robust,
                   float boundary) {
  ChannelGains g{};
  g.funnel = {delta0, delta_inf, rate};
  g.alpha = alpha;
  g.beta = beta;
  g.gamma = 0.7F;
  g.k_s = k_s;
  g.k_robust = k_robust;
  g.boundary = boundary;
  return g;
}

/// SPEC §3 starting gains and limits.
ControllerConfig specConfig() {
  ControllerConfig config{};
  const ChannelGains horizontal = gains(2.0F, 0.05F, 0.5F, 1.0F, 0.3F, 2.0F, 0.5F, 0.05F);
  const ChannelGains tilt = gains(1.0F, 0.03F, 3.0F, 6.0F, 1.5F, 10.0F, 4.0F, 0.1F);
  config.gains[kX] = horizontal;
  config.gains[kY] = horizontal;
  config.gains[kZ] = gains(2.0F, 0.05F, 1.0F, 2.0F, 0.5F, 4.0F, 3.0F, 0.05F);
  config.gains[kRoll] = tilt;
  config.gains[kPitch] = tilt;
  config.gains[kYaw] = gains(0.3F, 0.03F, 2.0F, 5.0F, 1.0F, 10.0F, 4.0F, 0.05F);
  config.settings.epsilon = 0.02F;
  config.limits.accel_max = {3.0F, 3.0F, 3.0F};
  config.limits.torque_max = {1.2F, 1.2F, 0.5F};
  config.limits.tilt_max_rad = 0.5F;
  config.filter_natural_frequency = 40.0F;
  config.filter_damping = 0.9F;
  return config;
}

Trajectory hoverTrajectory() {
  Trajectory trajectory{};
  trajectory.axes[2].offset = kHoverHeight_m;
  return trajectory;
}

VehicleState onHover() {
  VehicleState state{};
  state.position = {0.0F, 0.0F, kHoverHeight_m};
  return state;
}

ControlChain configuredChain() {
  ControlChain chain;
  chain.configure(specConfig());
  return chain;
}

void expectRotorsFiniteAndInRange(const MixerOutput& mixer, const MixerConfig& config) {
  for (unsigned i = 0; i < kRotorCount; ++i) {
    EXPECT_TRUE(std::isfinite(mixer.rotor_speed_rad_s[i])) << "rotor " << i + 1;
    EXPECT_GE(mixer.rotor_speed_rad_s[i], config.omega_min) << "rotor " << i + 1;
    EXPECT_LE(mixer.rotor_speed_rad_s[i], config.omega_max) << "rotor " << i + 1;
  }
}

TEST(ControlChain, VehicleAtRestOnAHoverTrajectoryGetsItsWeightAndEqualRotors) {
  // GIVEN the vehicle level and at rest exactly on a hover reference
  ControlChain chain = configuredChain();
  const Trajectory trajectory = hoverTrajectory();
  ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
  const VehicleModel& vehicle = chain.config().vehicle;
  ChainOutput out{};
  ChainStatus status{};
  // WHEN the chain runs for a while
  for (int k = 0; k < 100; ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, onHover(), trajectory, out, status);
    // THEN it asks for the weight and no torque, and all four rotors spin alike
    EXPECT_NEAR(out.wrench(0), vehicle.mass_kg * vehicle.gravity, 1e-5F) << "step " << k;
    EXPECT_NEAR(out.wrench(1), 0.0F, 1e-6F) << "step " << k;
    EXPECT_NEAR(out.wrench(2), 0.0F, 1e-6F) << "step " << k;
    EXPECT_NEAR(out.wrench(3), 0.0F, 1e-6F) << "step " << k;
    for (unsigned i = 1; i < kRotorCount; ++i) {
      EXPECT_FLOAT_EQ(out.mixer.rotor_speed_rad_s[i], out.mixer.rotor_speed_rad_s[0]) << "step " << k;
    }
  }
  EXPECT_FALSE(out.mixer.saturated);
  EXPECT_EQ(status.funnel_events, 0U);
  EXPECT_FALSE(status.output_limited);
  EXPECT_FALSE(status.tilt_limited);
  EXPECT_NEAR(status.reference[kZ], kHoverHeight_m, 1e-6F);
}

TEST(ControlChain, HoverRotorSpeedCarriesAQuarterOfTheWeight) {
  ControlChain chain = configuredChain();
  const Trajectory trajectory = hoverTrajectory();
  ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  chain.update(0.0F, kDt, onHover(), trajectory, out, status);
  const ControllerConfig& config = chain.config();
  const double expected = std::sqrt(static_cast<double>(config.vehicle.mass_kg) * config.vehicle.gravity / 4.0 /
                                    static_cast<double>(config.mixer.thrust_coeff));
  EXPECT_NEAR(out.mixer.rotor_speed_rad_s[0], expected, 1e-5 * expected);
}

TEST(ControlChain, NaNInAnyStateComponentNeverReachesTheRotors) {
  const Trajectory trajectory = hoverTrajectory();
  for (int field = 0; field < 4; ++field) {
    for (int axis = 0; axis < 3; ++axis) {
      ControlChain chain = configuredChain();
      ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
      VehicleState state = onHover();
      Eigen::Vector3f* fields[] = {&state.position, &state.velocity, &state.attitude, &state.attitude_rate};
      (*fields[field])(axis) = kNaN;
      ChainOutput out{};
      ChainStatus status{};
      chain.update(1.0F, kDt, state, trajectory, out, status);
      SCOPED_TRACE(testing::Message() << "state field " << field << ", axis " << axis);
      expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
      for (unsigned i = 0; i < kRotorCount; ++i) {
        EXPECT_TRUE(std::isfinite(out.mixer.normalized[i]));
      }
    }
  }
}

TEST(ControlChain, OneNaNStateDoesNotLockTheOutputForTheFollowingPeriods) {
  // GIVEN a chain on hover that receives one state with a NaN velocity
  const Trajectory trajectory = hoverTrajectory();
  ControlChain chain = configuredChain();
  ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
  VehicleState bad = onHover();
  bad.velocity.x() = kNaN;
  ChainOutput out{};
  ChainStatus status{};
  chain.update(kDt, kDt, bad, trajectory, out, status);
  EXPECT_TRUE(out.mixer.invalid_input);
  // WHEN the next states are valid again
  chain.update(2.0F * kDt, kDt, onHover(), trajectory, out, status);
  // THEN the commands are valid again: the command filters held their last good state
  EXPECT_FALSE(out.mixer.invalid_input);
  EXPECT_TRUE(out.wrench.allFinite());
  expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
}

TEST(ControlChain, TheRobustVariantLearnsNothingFromANonFiniteStateAndFliesOnAfterIt) {
  const Trajectory trajectory = hoverTrajectory();
  ControlChain chain;
  chain.configure(robustVariant(specConfig()));
  VehicleState state = onHover();
  state.position.z() -= 0.002F;  // a small error, inside every boundary layer: the loads learn
  ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  int k = 0;
  for (; k < 50; ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
  }
  const float learned = status.channels[kZ].load;
  ASSERT_NE(learned, 0.0F);
  for (const float bad : {kNaN, std::numeric_limits<float>::infinity()}) {
    VehicleState hostile = state;
    hostile.position.z() = bad;
    hostile.attitude_rate.x() = bad;
    chain.update(static_cast<float>(k++) * kDt, kDt, hostile, trajectory, out, status);
    EXPECT_TRUE(out.mixer.invalid_input || out.mixer.saturated);
  }
  chain.update(static_cast<float>(k++) * kDt, kDt, state, trajectory, out, status);
  chain.update(static_cast<float>(k++) * kDt, kDt, state, trajectory, out, status);
  EXPECT_FALSE(out.mixer.invalid_input);
  EXPECT_TRUE(out.wrench.allFinite());
  for (const ChannelStatus& c : status.channels) {
    EXPECT_TRUE(std::isfinite(c.load));
    EXPECT_TRUE(std::isfinite(c.robust_gain));
  }
  EXPECT_NEAR(status.channels[kZ].load, learned, 0.1F * std::fabs(learned) + 1e-4F);
  expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
}

TEST(ControlChain, StartRefusesAnInitialPositionErrorOnTheFunnelNamingTheChannel) {
  const Trajectory trajectory = hoverTrajectory();
  struct Case {
    Channel channel;
    float error;
  };
  for (const Case c : {Case{kX, 2.0F}, Case{kY, -2.5F}, Case{kZ, -3.0F}}) {
    ControlChain chain = configuredChain();
    VehicleState state = onHover();
    state.position(c.channel) += c.error;
    const ChainStartResult result = chain.start(0.0F, state, trajectory);
    EXPECT_EQ(result.result, StartResult::InitialErrorOutsideFunnel) << "channel " << static_cast<int>(c.channel);
    EXPECT_EQ(result.channel, c.channel);
    EXPECT_NEAR(result.error, c.error, 1e-6F);
  }
}

TEST(ControlChain, StartRefusesAYawErrorOutsideItsFunnel) {
  ControlChain chain = configuredChain();
  VehicleState state = onHover();
  state.attitude.z() = 0.5F;  // beyond the yaw funnel's δ0 = 0.3 rad
  const ChainStartResult result = chain.start(0.0F, state, hoverTrajectory());
  EXPECT_EQ(result.result, StartResult::InitialErrorOutsideFunnel);
  EXPECT_EQ(result.channel, kYaw);
}

TEST(ControlChain, StartRefusesANonFiniteStateNamingTheChannel) {
  ControlChain chain = configuredChain();
  VehicleState state = onHover();
  state.position.y() = kNaN;
  const ChainStartResult result = chain.start(0.0F, state, hoverTrajectory());
  EXPECT_EQ(result.result, StartResult::NonFiniteError);
  EXPECT_EQ(result.channel, kY);
}

TEST(ControlChain, StartAcceptsAnInitialErrorInsideEveryFunnel) {
  ControlChain chain = configuredChain();
  VehicleState state = onHover();
  state.position = {1.0F, -1.5F, 0.0F};  // SPEC §4 starts at the origin: 1 m below the reference
  const ChainStartResult result = chain.start(0.0F, state, hoverTrajectory());
  EXPECT_EQ(result.result, StartResult::Ok);
}

TEST(ControlChain, PositionErrorTiltsTheVehicleBackTowardsTheReference) {
  // GIVEN the vehicle 0.5 m on +x of a hover reference, WHEN the chain runs
  ControlChain chain = configuredChain();
  const Trajectory trajectory = hoverTrajectory();
  VehicleState state = onHover();
  state.position.x() += 0.5F;
  ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  chain.update(0.0F, kDt, state, trajectory, out, status);
  // THEN it accelerates towards −x and, with ψ = 0, pitches negative (eq. (9))
  EXPECT_LT(out.accel_cmd.x(), 0.0F);
  EXPECT_LT(status.reference[kPitch], 0.0F);
  expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
}

/// The heading of the thrust's horizontal part when the vehicle flies (φ, θ) at heading ψ (ZYX Euler, eqs. 1-3).
float thrustHeading(float roll, float pitch, float yaw) {
  const float x = std::cos(roll) * std::sin(pitch) * std::cos(yaw) + std::sin(roll) * std::sin(yaw);
  const float y = std::cos(roll) * std::sin(pitch) * std::sin(yaw) - std::sin(roll) * std::cos(yaw);
  return std::atan2(y, x);
}

/// The SPEC §3 chain flying @p kind, tilting about the measured heading when @p measured_heading.
ControlChain chainOf(ControllerKind kind, bool measured_heading = false) {
  ControllerConfig config = specConfig();
  config.kind = kind;
  config.measured_heading = measured_heading;
  ControlChain chain;
  chain.configure(config);
  return chain;
}

TEST(ControlChain, AMeasuredHeadingTiltsTheThrustTowardTheCommandedAccelerationWhereTheDesiredOneDoesNot) {
  // GIVEN the vehicle 0.5 m on +x of a hover reference (ψ_d = 0) but yawed 0.25 rad (inside the yaw funnel)
  const Trajectory trajectory = hoverTrajectory();
  VehicleState state = onHover();
  state.position.x() += 0.5F;
  state.attitude.z() = 0.25F;
  for (const bool measured : {false, true}) {
    ControlChain chain = chainOf(ControllerKind::PpcNftsmc, measured);
    ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    chain.update(0.0F, kDt, state, trajectory, out, status);
    // WHEN the roll/pitch reference is flown at the measured heading
    const float commanded = std::atan2(out.accel_cmd.y(), out.accel_cmd.x());
    const float flown = thrustHeading(status.reference[kRoll], status.reference[kPitch], state.attitude.z());
    // THEN with the measured heading the thrust points where the position loop asks (−x); with the desired one
    // (the paper's) it is off by ψ − ψ_d
    ASSERT_LT(out.accel_cmd.x(), 0.0F);
    EXPECT_NEAR(wrapAngle(flown - commanded), measured ? 0.0F : 0.25F, 2e-3F) << "measured heading " << measured;
  }
}

TEST(ControlChain, TheMeasuredHeadingChangesNothingWhileTheVehicleHoldsItsDesiredHeading) {
  const Trajectory trajectory = hoverTrajectory();
  VehicleState state = onHover();
  state.position.x() += 0.3F;
  state.position.y() -= 0.2F;
  std::array<MixerOutput, 2> outputs{};
  for (const bool measured : {false, true}) {
    ControlChain chain = chainOf(ControllerKind::PpcNftsmc, measured);
    ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    for (int k = 0; k < 10; ++k) {
      chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
    }
    outputs[measured ? 1U : 0U] = out.mixer;
  }
  for (unsigned i = 0; i < kRotorCount; ++i) {
    EXPECT_EQ(outputs[0].rotor_speed_rad_s[i], outputs[1].rotor_speed_rad_s[i]) << "rotor " << i + 1;
  }
}

// ---- Beyond the paper: limits from the thrust margin, yaw given up, learning frozen by saturation ----

TEST(FlownLimits, AreTheConfiguredOnesUnlessDerivedFromTheThrustMargin) {
  ControllerConfig config = specConfig();
  config.limits.thrust_reserve = 0.1F;  // ignored while off
  const ControlLimits off = flownLimits(config);
  EXPECT_EQ(off.accel_max, config.limits.accel_max);
  config.limits.accel_from_thrust = true;
  config.limits.thrust_reserve = 0.25F;
  const ControlLimits on = flownLimits(config);
  // (1 − 0.25)·4·b·Ω_max²/m − g with b = 2e-6, Ω_max = 1400, m = 0.8: 14.7 − 9.81 = 4.89 m/s²
  const MixerConfig& m = config.mixer;
  const float usable = 0.75F * 4.0F * m.thrust_coeff * m.omega_max * m.omega_max / config.vehicle.mass_kg;
  EXPECT_NEAR(on.accel_max[2], usable - config.vehicle.gravity, 1e-4F);
  EXPECT_NEAR(on.accel_max[2], 4.89F, 1e-4F);
  EXPECT_EQ(on.accel_max[0], 3.0F) << "sideways √(14.7² − 9.81²) = 10.9 leaves the configured 3";
  EXPECT_EQ(on.torque_max, config.limits.torque_max);
  // Believed weaker rotors lower both; a small sideways margin caps x and y.
  config.mixer.efficiency = {0.55F, 0.55F, 0.55F, 0.55F};
  config.limits.thrust_reserve = 0.05F;
  const ControlLimits weak = flownLimits(config);
  const float weak_usable = 0.95F * 0.55F * 4.0F * m.thrust_coeff * m.omega_max * m.omega_max / config.vehicle.mass_kg;
  EXPECT_NEAR(weak.accel_max[2], weak_usable - config.vehicle.gravity, 1e-4F);
  EXPECT_LT(weak.accel_max[2], 3.0F);
  const float sideways = std::sqrt(weak_usable * weak_usable - 9.81F * 9.81F);
  ASSERT_LT(sideways, 3.0F);
  EXPECT_NEAR(weak.accel_max[0], sideways, 1e-4F);
  EXPECT_NEAR(weak.accel_max[1], sideways, 1e-4F);
  // No margin at all (validation refuses such a file): the configured limits, never a negative or NaN one.
  config.mixer.efficiency = {0.3F, 0.3F, 0.3F, 0.3F};
  EXPECT_EQ(flownLimits(config).accel_max, config.limits.accel_max);
}

TEST(FlownLimits, TheChainClampsItsVerticalCommandAtTheDerivedLimit) {
  const Trajectory trajectory = hoverTrajectory();
  VehicleState state = onHover();
  state.position.z() -= 1.5F;  // far below the reference: the z command saturates
  for (const bool derived : {false, true}) {
    ControllerConfig config = specConfig();
    config.limits.accel_from_thrust = derived;
    ControlChain chain;
    chain.configure(config);
    ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    chain.update(0.0F, kDt, state, trajectory, out, status);
    EXPECT_NEAR(out.accel_cmd.z(), derived ? flownLimits(config).accel_max[2] : 3.0F, 1e-5F);
    EXPECT_TRUE(status.output_limited);
  }
}

/// The SPEC §3 chain that gives yaw up beyond @p rebase_rad.
ControlChain yawRebasing(float rebase_rad, float return_rad_s = 0.1F) {
  ControllerConfig config = specConfig();
  config.measured_heading = true;
  config.yaw_rebase_rad = rebase_rad;
  config.yaw_return_rad_s = return_rad_s;
  ControlChain chain;
  chain.configure(config);
  return chain;
}

TEST(YawGivenUp, AYawErrorBeyondTheLimitMovesTheReferenceToTheHeadingAndItReturnsAtItsRate) {
  const Trajectory trajectory = hoverTrajectory();  // ψ_d = 0
  ControlChain chain = yawRebasing(1.0F, 0.1F);
  VehicleState state = onHover();
  ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  chain.update(0.0F, kDt, state, trajectory, out, status);
  EXPECT_EQ(status.reference[kYaw], 0.0F);
  // The vehicle spun 2.5 rad away (a yaw torque it could not hold): the reference jumps to it, so the law only
  // sees the spin rate, not an error of 2.5 rad (or, past π, one of the other sign).
  state.attitude.z() = 2.5F;
  state.attitude_rate.z() = 3.0F;
  chain.update(kDt, kDt, state, trajectory, out, status);
  EXPECT_NEAR(status.reference[kYaw], 2.5F, 1e-6F);
  EXPECT_NEAR(status.channels[kYaw].error, 0.0F, 1e-6F);
  EXPECT_LT(out.wrench(3), 0.0F) << "the torque brakes the spin";
  // Held there, the reference walks back to ψ_d at 0.1 rad/s: 0.1 rad in 1 s.
  state.attitude_rate.z() = 0.0F;
  for (int k = 2; k <= 1001; ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
  }
  EXPECT_NEAR(status.reference[kYaw], 2.4F, 1e-3F);
  EXPECT_NEAR(status.channels[kYaw].error, 0.1F, 1e-3F);
}

TEST(YawGivenUp, PastPiTheErrorKeepsItsSignOnlyWithTheRebase) {
  // A vehicle spinning up through +π with ψ_d = 0: the paper's wrapped error flips to −π and with it the torque,
  // which then pushes with the spin; the rebased one keeps braking.
  const Trajectory trajectory = hoverTrajectory();
  for (const float rebase : {0.0F, 1.0F}) {
    ControllerConfig config = specConfig();
    config.settings.widen_initial_funnel = true;
    config.measured_heading = true;
    config.yaw_rebase_rad = rebase;
    ControlChain chain;
    chain.configure(config);
    VehicleState state = onHover();
    ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    state.attitude_rate.z() = 5.0F;
    float last_torque = 0.0F;
    for (int k = 0; k < 8; ++k) {
      state.attitude.z() = wrapAngle(0.5F * static_cast<float>(k));  // 0 … 3.5 rad, past π
      chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
      last_torque = out.wrench(3);
    }
    if (rebase > 0.0F) {
      EXPECT_LT(last_torque, 0.0F) << "still braking the spin";
    } else {
      EXPECT_GT(last_torque, 0.0F) << "the paper's law turned to push with the spin (the reason for the rebase)";
    }
  }
}

TEST(YawGivenUp, TheYawTorqueYieldsWhileTheVerticalCommandIsAtItsLimitAndComesBackAfter) {
  // A spin to brake (a yaw torque at its limit) while the vehicle is far below its reference (the vertical command at
  // its limit): with yaw given up the yaw torque limit falls at 1/kYawYieldTimeS to kYawYieldFloor of torque_max,
  // and once the vertical command is free again grows back at 1/kYawRegainTimeS; without it the yaw torque stays
  // at its limit.
  const Trajectory trajectory = hoverTrajectory();
  const float kLimit = specConfig().limits.torque_max[2];
  const float floor = kLimit * kYawYieldFloor;
  for (const float rebase : {0.0F, 1.0F}) {
    const bool yields = rebase > 0.0F;
    ControlChain chain = yawRebasing(rebase);
    VehicleState state = onHover();
    state.position.z() -= 1.5F;
    state.attitude_rate.z() = 3.0F;
    ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    int k = 0;
    auto fly = [&](float seconds) {
      const auto steps = static_cast<int>(std::lround(seconds / kDt));
      for (int i = 0; i < steps; ++i, ++k) {
        chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
      }
    };
    fly(kDt);
    EXPECT_NEAR(out.accel_cmd.z(), 3.0F, 1e-5F) << "the vertical command is at its limit";
    const float first_step = yields ? kDt / kYawYieldTimeS : 0.0F;  // the limit falls from the first step
    EXPECT_NEAR(out.wrench(3), -kLimit * (1.0F - first_step), 1e-6F) << "braking the spin at the yaw torque limit";
    fly(0.25F * kYawYieldTimeS - kDt);
    const float one_step = kLimit * kDt / kYawYieldTimeS;
    EXPECT_NEAR(out.wrench(3), yields ? -0.75F * kLimit : -kLimit, one_step) << "a quarter of the way down";
    fly(kYawYieldTimeS);
    EXPECT_NEAR(out.wrench(3), yields ? -floor : -kLimit, 1e-6F) << "at the floor, and no lower";
    EXPECT_TRUE(std::isfinite(out.wrench(0)));
    state.position.z() += 1.5F;  // back on the reference: the vertical command is free again
    fly(0.25F * kYawRegainTimeS);
    EXPECT_NEAR(out.wrench(3), yields ? -(floor + 0.25F * kLimit) : -kLimit, 1e-3F)
        << "a quarter of the whole limit back in a quarter of kYawRegainTimeS";
    fly(kYawRegainTimeS);
    EXPECT_NEAR(out.wrench(3), -kLimit, 1e-6F) << "the whole limit back";
  }
}

TEST(YawGivenUp, AVerticalCommandClampedDownwardLeavesYawItsTorque) {
  // Far above the reference the vertical command is clamped too, at −accel_max: lift is not short, yaw keeps all.
  const Trajectory trajectory = hoverTrajectory();
  ControlChain chain = yawRebasing(1.0F);
  VehicleState state = onHover();
  state.position.z() += 1.5F;
  state.attitude_rate.z() = 3.0F;
  ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  for (int k = 0; k < static_cast<int>(std::lround(2.0F * kYawYieldTimeS / kDt)); ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
  }
  EXPECT_NEAR(out.accel_cmd.z(), -3.0F, 1e-5F) << "the vertical command is at its lower limit";
  EXPECT_NEAR(out.wrench(3), -specConfig().limits.torque_max[2], 1e-6F) << "yaw keeps its whole torque limit";
}

TEST(ControlChainLearning, ASaturatedChannelLearnsNothing) {
  // z far below its reference: its command is clamped at accel_max every period, so d̂_z must stay 0.
  const Trajectory trajectory = hoverTrajectory();
  ControllerConfig config = specConfig();
  for (ChannelAdaptation& a : config.adaptation) {
    a.bias_rate = 100.0F;
  }
  ControlChain chain;
  chain.configure(config);
  VehicleState state = onHover();
  state.position.z() -= 0.002F;  // inside z's boundary layer at first ...
  ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  for (int k = 0; k < 100; ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
  }
  EXPECT_LT(status.channels[kZ].load, 0.0F) << "z below its reference: d̂_z < 0 (a load pulling it down)";
  for (ChannelAdaptation& a : config.adaptation) {
    a.bias_rate = 1e4F;
  }
  config.limits.accel_max[2] = 1e-3F;  // ... and clamped: the command is not flown in full
  chain.configure(config);
  ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
  for (int k = 0; k < 100; ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, state, trajectory, out, status);
    ASSERT_TRUE(status.output_limited);
  }
  EXPECT_EQ(status.channels[kZ].load, 0.0F);
}

// ---- Controller kinds ----

TEST(ControllerKinds, EveryKindHoldsAVehicleAtRestWithItsWeightAndNoTorque) {
  for (const ControllerKind kind : {ControllerKind::PpcNftsmc, ControllerKind::Nftsmc, ControllerKind::PidCascade}) {
    SCOPED_TRACE(controllerKindName(kind));
    ControlChain chain = chainOf(kind);
    const Trajectory trajectory = hoverTrajectory();
    ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    for (int k = 0; k < 200; ++k) {
      chain.update(static_cast<float>(k) * kDt, kDt, onHover(), trajectory, out, status);
    }
    const VehicleModel& vehicle = chain.config().vehicle;
    EXPECT_NEAR(out.wrench(0), vehicle.mass_kg * vehicle.gravity, 1e-4F);
    EXPECT_NEAR(out.wrench(1), 0.0F, 1e-6F);
    EXPECT_NEAR(out.wrench(2), 0.0F, 1e-6F);
    EXPECT_NEAR(out.wrench(3), 0.0F, 1e-6F);
    EXPECT_EQ(status.funnel_events, 0U);
    EXPECT_NEAR(status.reference[kZ], kHoverHeight_m, 1e-6F);
    // The funnels are tracked whatever flies: δ shrinks from δ0 as configured.
    EXPECT_LT(status.channels[kX].delta, specConfig().gains[kX].funnel.delta0);
    EXPECT_GT(status.channels[kX].delta, specConfig().gains[kX].funnel.delta_inf);
  }
}

TEST(ControllerKinds, EveryKindPushesAPositionErrorBackTowardsTheReference) {
  for (const ControllerKind kind : {ControllerKind::PpcNftsmc, ControllerKind::Nftsmc, ControllerKind::PidCascade}) {
    SCOPED_TRACE(controllerKindName(kind));
    ControlChain chain = chainOf(kind);
    const Trajectory trajectory = hoverTrajectory();
    VehicleState state = onHover();
    state.position.x() = 0.5F;   // 0.5 m beyond the reference in x
    state.position.z() -= 0.3F;  // 0.3 m below it
    ASSERT_EQ(chain.start(0.0F, state, trajectory).result, StartResult::Ok);
    ChainOutput out{};
    ChainStatus status{};
    chain.update(0.0F, kDt, state, trajectory, out, status);
    EXPECT_LT(out.accel_cmd.x(), 0.0F);
    EXPECT_GT(out.accel_cmd.z(), 0.0F);
    EXPECT_NEAR(status.channels[kX].error, 0.5F, 1e-6F);
  }
}

TEST(ControllerKinds, TheCascadesErrorBeyondItsFunnelIsAFunnelEventAndTheRotorsStayInRange) {
  // GIVEN the cascade on a hover reference, its x funnel shrunk towards δ∞ = 0.05 m after 20 s
  ControlChain chain = chainOf(ControllerKind::PidCascade);
  const Trajectory trajectory = hoverTrajectory();
  ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
  ChainOutput out{};
  ChainStatus status{};
  for (int k = 0; k < 20000; ++k) {
    chain.update(static_cast<float>(k) * kDt, kDt, onHover(), trajectory, out, status);
  }
  ASSERT_EQ(status.funnel_events, 0U);
  // WHEN the vehicle is suddenly 1 m off in y
  VehicleState off = onHover();
  off.position.y() = 1.0F;
  chain.update(20.0F, kDt, off, trajectory, out, status);
  // THEN the monitor counts one event on y, as the paper's law would, and the cascade's output is sane (its
  // attitude setpoint jumps unfiltered towards the new tilt, so the roll funnel may see an event too)
  EXPECT_EQ(status.channels[kY].funnel_events, 1U);
  EXPECT_EQ(status.channels[kX].funnel_events, 0U);
  EXPECT_EQ(status.channels[kZ].funnel_events, 0U);
  EXPECT_EQ(status.channels[kYaw].funnel_events, 0U);
  EXPECT_TRUE(status.channels[kY].funnel_event);
  EXPECT_LT(out.accel_cmd.y(), 0.0F);
  expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
}

TEST(ControllerKinds, NaNStateNeverReachesTheRotorsWhateverFlies) {
  for (const ControllerKind kind : {ControllerKind::Nftsmc, ControllerKind::PidCascade}) {
    SCOPED_TRACE(controllerKindName(kind));
    const Trajectory trajectory = hoverTrajectory();
    for (int field = 0; field < 4; ++field) {
      ControlChain chain = chainOf(kind);
      ASSERT_EQ(chain.start(0.0F, onHover(), trajectory).result, StartResult::Ok);
      VehicleState state = onHover();
      Eigen::Vector3f* fields[] = {&state.position, &state.velocity, &state.attitude, &state.attitude_rate};
      (*fields[field])(1) = kNaN;
      ChainOutput out{};
      ChainStatus status{};
      chain.update(1.0F, kDt, state, trajectory, out, status);
      expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
      // AND the next good state gives finite outputs again
      chain.update(1.001F, kDt, onHover(), trajectory, out, status);
      expectRotorsFiniteAndInRange(out.mixer, chain.config().mixer);
      EXPECT_TRUE(std::isfinite(out.wrench(0)));
    }
  }
}

TEST(ControllerKinds, NamesAreTheVehicleFilesWords) {
  EXPECT_STREQ(controllerKindName(ControllerKind::PpcNftsmc), "ppc_nftsmc");
  EXPECT_STREQ(controllerKindName(ControllerKind::Nftsmc), "nftsmc");
  EXPECT_STREQ(controllerKindName(ControllerKind::PidCascade), "pid_cascade");
}

}  // namespace
}  // namespace funnelfc::control
