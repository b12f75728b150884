// Mixer: wrench to rotor speeds with per-rotor efficiency ρ̂ and the saturation priority
// roll/pitch, then thrust, then yaw (SPEC §2–§3, '+' layout).
#include "funnelfc/control/mixer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace funnelfc::control {
namespace {

constexpr float kArm_m = 0.45F;
constexpr float kThrustCoeff = 2e-6F;
constexpr float kDragCoeff = 2.1e-7F;
constexpr float kOmegaMax = 1400.0F;
constexpr float kHoverThrust_n = 0.8F * 9.81F;
constexpr float kRotorThrustMax_n = kThrustCoeff * kOmegaMax * kOmegaMax;  // 3.92 N at ρ = 1
constexpr std::array<float, kRotorCount> kFaulty{0.85F, 0.80F, 0.75F, 0.70F};
// Ω is a float sqrt of T/(ρb): round-tripping through Ω² loses a few ulps of T ≈ 2 N, i.e. ≪ 1e-4 relative.
constexpr float kRelTol = 1e-4F;

Mixer configured(const std::array<float, kRotorCount>& efficiency = {1.0F, 1.0F, 1.0F, 1.0F}, float omega_min = 0.0F) {
  MixerConfig config{};
  config.arm_m = kArm_m;
  config.thrust_coeff = kThrustCoeff;
  config.drag_torque_coeff = kDragCoeff;
  config.omega_min = omega_min;
  config.omega_max = kOmegaMax;
  config.efficiency = efficiency;
  Mixer mixer;
  mixer.configure(config);
  return mixer;
}

void expectWrenchNear(const Eigen::Vector4f& actual, const Eigen::Vector4f& expected, const char* what) {
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(actual(i), expected(i), kRelTol * std::fmax(std::fabs(expected(i)), 1e-2F)) << what << " U" << i + 1;
  }
}

void expectSpeedsInRange(const MixerOutput& out, float omega_min) {
  for (unsigned i = 0; i < kRotorCount; ++i) {
    const float speed = out.rotor_speed_rad_s[i];
    const float command = out.normalized[i];
    // Written as one predicate each (NaN fails it) so that a broken request reports one line per rotor.
    EXPECT_TRUE(std::isfinite(speed) && speed >= omega_min && speed <= kOmegaMax)
        << "rotor " << i + 1 << ": Ω = " << speed;
    EXPECT_TRUE(std::isfinite(command) && command >= 0.0F && command <= 1.0F)
        << "rotor " << i + 1 << ": command = " << command;
  }
}

/// Per-rotor thrusts from the SPEC §2 rotor model, independent of the mixer.
Eigen::Vector4f specWrench(const MixerOutput& out, const std::array<float, kRotorCount>& efficiency) {
  std::array<double, kRotorCount> t{};
  for (unsigned i = 0; i < kRotorCount; ++i) {
    const double speed = out.rotor_speed_rad_s[i];
    t[i] = static_cast<double>(efficiency[i]) * kThrustCoeff * speed * speed;
  }
  const double d = kArm_m;
  const double kappa = static_cast<double>(kDragCoeff) / static_cast<double>(kThrustCoeff);
  return Eigen::Vector4d(t[0] + t[1] + t[2] + t[3], d * (t[3] - t[1]), d * (t[2] - t[0]),
                         kappa * (-t[0] + t[1] - t[2] + t[3]))
      .cast<float>();
}

const Eigen::Vector4f kModerate(kHoverThrust_n, 0.1F, -0.05F, 0.05F);

TEST(Mixer, UnsaturatedRequestRoundTripsThroughTheRotorModel) {
  const Mixer mixer = configured();
  const MixerOutput out = mixer.mix(kModerate);
  expectWrenchNear(mixer.wrenchFromSpeeds(out.rotor_speed_rad_s, mixer.config().efficiency), kModerate, "model");
  expectWrenchNear(specWrench(out, mixer.config().efficiency), kModerate, "SPEC §2");
  expectWrenchNear(out.achieved, kModerate, "achieved");
  EXPECT_FALSE(out.saturated);
  EXPECT_FALSE(out.thrust_clipped);
  EXPECT_FLOAT_EQ(out.roll_pitch_scale, 1.0F);
  EXPECT_FLOAT_EQ(out.yaw_scale, 1.0F);
}

TEST(Mixer, TorquesDriveTheRotorsOfThePlusLayout) {
  // U2 > 0 speeds up rotor 4 (+y) against rotor 2 (−y); U3 > 0 rotor 3 (−x) against rotor 1 (+x);
  // U4 > 0 speeds up rotors 2 and 4.
  const Mixer mixer = configured();
  const MixerOutput roll = mixer.mix(Eigen::Vector4f(kHoverThrust_n, 0.2F, 0.0F, 0.0F));
  EXPECT_GT(roll.rotor_speed_rad_s[3], roll.rotor_speed_rad_s[1]);
  EXPECT_FLOAT_EQ(roll.rotor_speed_rad_s[0], roll.rotor_speed_rad_s[2]);
  const MixerOutput pitch = mixer.mix(Eigen::Vector4f(kHoverThrust_n, 0.0F, 0.2F, 0.0F));
  EXPECT_GT(pitch.rotor_speed_rad_s[2], pitch.rotor_speed_rad_s[0]);
  EXPECT_FLOAT_EQ(pitch.rotor_speed_rad_s[1], pitch.rotor_speed_rad_s[3]);
  const MixerOutput yaw = mixer.mix(Eigen::Vector4f(kHoverThrust_n, 0.0F, 0.0F, 0.05F));
  EXPECT_GT(yaw.rotor_speed_rad_s[1], yaw.rotor_speed_rad_s[0]);
  EXPECT_GT(yaw.rotor_speed_rad_s[3], yaw.rotor_speed_rad_s[2]);
}

TEST(Mixer, RoundTripHoldsWithTheControllersEfficiencyBelief) {
  const Mixer mixer = configured(kFaulty);
  const MixerOutput out = mixer.mix(kModerate);
  expectWrenchNear(mixer.wrenchFromSpeeds(out.rotor_speed_rad_s, kFaulty), kModerate, "model");
  expectWrenchNear(specWrench(out, kFaulty), kModerate, "SPEC §2");
  expectWrenchNear(out.achieved, kModerate, "achieved");
  EXPECT_FALSE(out.saturated);
}

TEST(Mixer, LessEfficientRotorsSpinFasterForTheSameThrust) {
  // GIVEN ρ̂ decreasing from rotor 1 to rotor 4, WHEN a pure hover thrust is requested (equal T_i)
  const Mixer mixer = configured(kFaulty);
  const MixerOutput out = mixer.mix(Eigen::Vector4f(kHoverThrust_n, 0.0F, 0.0F, 0.0F));
  // THEN Ω_i = sqrt(T/(ρ̂_i b)) grows as ρ̂_i falls
  for (unsigned i = 0; i < kRotorCount; ++i) {
    const double expected = std::sqrt(static_cast<double>(kHoverThrust_n) / 4.0 /
                                      (static_cast<double>(kFaulty[i]) * static_cast<double>(kThrustCoeff)));
    EXPECT_NEAR(out.rotor_speed_rad_s[i], expected, 1e-5 * expected) << "rotor " << i + 1;
  }
  for (unsigned i = 1; i < kRotorCount; ++i) {
    EXPECT_GT(out.rotor_speed_rad_s[i], out.rotor_speed_rad_s[i - 1]) << "rotor " << i + 1;
  }
}

TEST(Mixer, NormalizedCommandMapsTheSpeedRangeToZeroOne) {
  constexpr float kOmegaMin = 200.0F;
  const Mixer mixer = configured({1.0F, 1.0F, 1.0F, 1.0F}, kOmegaMin);
  const MixerOutput out = mixer.mix(kModerate);
  for (unsigned i = 0; i < kRotorCount; ++i) {
    const float expected = (out.rotor_speed_rad_s[i] - kOmegaMin) / (kOmegaMax - kOmegaMin);
    EXPECT_FLOAT_EQ(out.normalized[i], expected) << "rotor " << i + 1;
  }
  expectSpeedsInRange(out, kOmegaMin);
  const MixerOutput idle = mixer.mix(Eigen::Vector4f::Zero());
  const MixerOutput full = mixer.mix(Eigen::Vector4f(4.0F * kRotorThrustMax_n, 0.0F, 0.0F, 0.0F));
  for (unsigned i = 0; i < kRotorCount; ++i) {
    EXPECT_FLOAT_EQ(idle.normalized[i], 0.0F) << "rotor " << i + 1;
    EXPECT_FLOAT_EQ(full.normalized[i], 1.0F) << "rotor " << i + 1;
  }
}

TEST(Mixer, TooMuchThrustIsClippedWhileRollAndPitchAreKeptWhole) {
  // GIVEN more collective thrust than the rotors can give, plus a roll/pitch torque that fits
  const Mixer mixer = configured();
  const Eigen::Vector4f request(5.0F * kRotorThrustMax_n, 0.3F, -0.2F, 0.0F);
  const MixerOutput out = mixer.mix(request);
  // THEN roll/pitch are delivered whole and the thrust gives way
  EXPECT_TRUE(out.thrust_clipped);
  EXPECT_TRUE(out.saturated);
  EXPECT_FLOAT_EQ(out.roll_pitch_scale, 1.0F);
  EXPECT_NEAR(out.achieved(1), request(1), kRelTol * std::fabs(request(1)));
  EXPECT_NEAR(out.achieved(2), request(2), kRelTol * std::fabs(request(2)));
  EXPECT_LT(out.achieved(0), request(0));
  expectWrenchNear(mixer.wrenchFromSpeeds(out.rotor_speed_rad_s, mixer.config().efficiency), out.achieved, "speeds");
  expectSpeedsInRange(out, 0.0F);
  // AND the most loaded rotor is at full speed: the thrust was only cut as far as needed
  EXPECT_FLOAT_EQ(*std::max_element(out.rotor_speed_rad_s.begin(), out.rotor_speed_rad_s.end()), kOmegaMax);
}

TEST(Mixer, YawIsReducedFirstWhenItAloneDoesNotFit) {
  // GIVEN hover thrust, a small roll/pitch torque and a yaw torque beyond the rotors' differential range
  const Mixer mixer = configured();
  const Eigen::Vector4f request(kHoverThrust_n, 0.2F, -0.1F, 1.0F);
  const MixerOutput out = mixer.mix(request);
  // THEN only yaw is cut: roll/pitch and thrust are delivered as requested
  EXPECT_LT(out.yaw_scale, 1.0F);
  EXPECT_GT(out.yaw_scale, 0.0F);
  EXPECT_FLOAT_EQ(out.roll_pitch_scale, 1.0F);
  EXPECT_FALSE(out.thrust_clipped);
  EXPECT_TRUE(out.saturated);
  EXPECT_NEAR(out.achieved(0), request(0), kRelTol * request(0));
  EXPECT_NEAR(out.achieved(1), request(1), kRelTol * std::fabs(request(1)));
  EXPECT_NEAR(out.achieved(2), request(2), kRelTol * std::fabs(request(2)));
  EXPECT_NEAR(out.achieved(3), out.yaw_scale * request(3), kRelTol);
  expectSpeedsInRange(out, 0.0F);
  // AND yaw got as much as fits: some rotor sits on a range edge
  const float fastest = *std::max_element(out.rotor_speed_rad_s.begin(), out.rotor_speed_rad_s.end());
  const float slowest = *std::min_element(out.rotor_speed_rad_s.begin(), out.rotor_speed_rad_s.end());
  EXPECT_TRUE(fastest >= kOmegaMax - 1e-2F || slowest <= 1e-2F) << fastest << " " << slowest;
}

TEST(Mixer, RollAndPitchAreScaledKeepingTheirDirectionOnlyWhenNoThrustCanHoldThem) {
  // GIVEN a roll/pitch torque beyond what any collective thrust leaves room for (T4 − T2 > T_max)
  const Mixer mixer = configured();
  const Eigen::Vector4f request(kHoverThrust_n, 3.0F, 1.5F, 0.0F);
  const MixerOutput out = mixer.mix(request);
  // THEN roll/pitch are scaled by one common factor: the torque keeps its direction
  EXPECT_LT(out.roll_pitch_scale, 1.0F);
  EXPECT_GT(out.roll_pitch_scale, 0.0F);
  EXPECT_TRUE(out.saturated);
  EXPECT_NEAR(out.achieved(1) / out.achieved(2), request(1) / request(2), kRelTol * 2.0F);
  EXPECT_NEAR(out.achieved(1), out.roll_pitch_scale * request(1), kRelTol * std::fabs(request(1)));
  // AND the scale is the largest that fits: rotor 4 at Ω_max and rotor 2 at Ω_min
  EXPECT_NEAR(out.rotor_speed_rad_s[3], kOmegaMax, 1e-2F);
  EXPECT_NEAR(out.rotor_speed_rad_s[1], 0.0F, 1.0F);
  expectSpeedsInRange(out, 0.0F);
}

TEST(Mixer, RollAndPitchThatFitAreNeverScaledEvenAtFullThrust) {
  const Mixer mixer = configured();
  const MixerOutput out = mixer.mix(Eigen::Vector4f(4.0F * kRotorThrustMax_n, 1.0F, 0.0F, 0.3F));
  EXPECT_FLOAT_EQ(out.roll_pitch_scale, 1.0F);
  EXPECT_NEAR(out.achieved(1), 1.0F, kRelTol);
  EXPECT_TRUE(out.thrust_clipped);
}

TEST(Mixer, NegativeThrustRequestLeavesAllRotorsAtMinimumSpeed) {
  constexpr float kOmegaMin = 150.0F;
  const Mixer mixer = configured({1.0F, 1.0F, 1.0F, 1.0F}, kOmegaMin);
  const MixerOutput out = mixer.mix(Eigen::Vector4f(-10.0F, 0.0F, 0.0F, 0.0F));
  EXPECT_TRUE(out.thrust_clipped);
  EXPECT_TRUE(out.saturated);
  for (unsigned i = 0; i < kRotorCount; ++i) {
    EXPECT_FLOAT_EQ(out.rotor_speed_rad_s[i], kOmegaMin) << "rotor " << i + 1;
  }
}

TEST(Mixer, NonFiniteRequestIsInvalidAndStopsTheRotorsAtMinimumSpeed) {
  constexpr float kOmegaMin = 150.0F;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const Mixer mixer = configured({1.0F, 1.0F, 1.0F, 1.0F}, kOmegaMin);
  for (int component = 0; component < 4; ++component) {
    for (const float bad : {kNaN, kInf, -kInf}) {
      Eigen::Vector4f request = kModerate;
      request(component) = bad;
      const MixerOutput out = mixer.mix(request);
      EXPECT_TRUE(out.invalid_input) << "U" << component + 1 << " = " << bad;
      EXPECT_TRUE(out.saturated);
      for (unsigned i = 0; i < kRotorCount; ++i) {
        EXPECT_FLOAT_EQ(out.rotor_speed_rad_s[i], kOmegaMin) << "U" << component + 1 << " = " << bad;
        EXPECT_FLOAT_EQ(out.normalized[i], 0.0F);
      }
    }
  }
}

TEST(Mixer, HugeRequestsKeepEveryRotorInRange) {
  constexpr float kHuge = 1e30F;
  const Mixer mixer = configured(kFaulty);
  for (const Eigen::Vector4f& request :
       {Eigen::Vector4f(kHuge, 0.0F, 0.0F, 0.0F), Eigen::Vector4f(kHuge, kHuge, kHuge, kHuge),
        Eigen::Vector4f(-kHuge, -kHuge, kHuge, -kHuge), Eigen::Vector4f(kHoverThrust_n, -kHuge, 0.0F, 0.0F),
        Eigen::Vector4f(kHoverThrust_n, 0.0F, 0.0F, kHuge)}) {
    const MixerOutput out = mixer.mix(request);
    EXPECT_TRUE(out.saturated) << request.transpose();
    EXPECT_FALSE(out.invalid_input) << request.transpose();
    expectSpeedsInRange(out, 0.0F);
  }
}

TEST(Mixer, LargestFiniteRequestsKeepEveryRotorInRange) {
  // Finite torques near FLT_MAX: the allocation's products overflow unless the mixer guards them.
  constexpr float kMax = std::numeric_limits<float>::max();
  const Mixer mixer = configured();
  for (int component = 0; component < 4; ++component) {
    for (const float sign : {1.0F, -1.0F}) {
      Eigen::Vector4f request(kHoverThrust_n, 0.0F, 0.0F, 0.0F);
      request(component) = sign * kMax;
      const MixerOutput out = mixer.mix(request);
      SCOPED_TRACE(testing::Message() << "U" << component + 1 << " = " << sign * kMax);
      expectSpeedsInRange(out, 0.0F);
    }
  }
}

}  // namespace
}  // namespace funnelfc::control
