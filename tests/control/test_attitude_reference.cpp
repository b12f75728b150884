// Thrust and attitude reference from the virtual accelerations, paper eqs. (8)–(9), with tilt limit and floor.
#include "funnelfc/control/attitude_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace funnelfc::control {
namespace {

constexpr float kMass_kg = 0.8F;
constexpr float kGravity = 9.81F;
constexpr float kTiltMax_rad = 0.5F;
constexpr float kMinVertical = 1.0F;  // floor of U1z + g [m/s²]
const float kTanTiltMax = std::tan(kTiltMax_rad);

ThrustAttitude reference(const Eigen::Vector3f& accel, float yaw_rad = 0.0F) {
  return thrustAttitude(accel, yaw_rad, kMass_kg, kGravity, kTanTiltMax, kMinVertical);
}

/// Tilt of the body z axis from vertical for ZYX Euler angles: cos(tilt) = cos φ · cos θ.
double tiltOf(const ThrustAttitude& ta) {
  return std::acos(std::cos(static_cast<double>(ta.roll_rad)) * std::cos(static_cast<double>(ta.pitch_rad)));
}

/// Tilt of the acceleration actually used.
double tiltOfAccel(const ThrustAttitude& ta) {
  const double horizontal = std::hypot(static_cast<double>(ta.accel.x()), static_cast<double>(ta.accel.y()));
  return std::atan2(horizontal, static_cast<double>(ta.accel.z()) + kGravity);
}

TEST(AttitudeReference, HoverCommandGivesWeightAndLevelAttitude) {
  for (const float yaw : {0.0F, 1.0F, -2.5F}) {
    const ThrustAttitude ta = reference(Eigen::Vector3f::Zero(), yaw);
    EXPECT_FLOAT_EQ(ta.thrust_n, kMass_kg * kGravity) << "ψ = " << yaw;
    EXPECT_FLOAT_EQ(ta.roll_rad, 0.0F) << "ψ = " << yaw;
    EXPECT_FLOAT_EQ(ta.pitch_rad, 0.0F) << "ψ = " << yaw;
    EXPECT_FALSE(ta.tilt_limited);
    EXPECT_TRUE(ta.accel.isZero());
  }
}

TEST(AttitudeReference, ModerateCommandFollowsEquationsEightAndNine) {
  for (const float yaw : {0.0F, 0.4F, -1.2F, 3.0F}) {
    const Eigen::Vector3f cmd(1.0F, -0.5F, 0.3F);
    const ThrustAttitude ta = reference(cmd, yaw);
    const double ax = cmd.x();
    const double ay = cmd.y();
    const double vertical = static_cast<double>(cmd.z()) + kGravity;
    const double norm = std::sqrt(ax * ax + ay * ay + vertical * vertical);
    const double s = std::sin(static_cast<double>(yaw));
    const double c = std::cos(static_cast<double>(yaw));
    EXPECT_NEAR(ta.roll_rad, std::asin((ax * s - ay * c) / norm), 1e-6) << "ψ = " << yaw;     // eq. (8)
    EXPECT_NEAR(ta.pitch_rad, std::atan2(ax * c + ay * s, vertical), 1e-6) << "ψ = " << yaw;  // eq. (9)
    EXPECT_NEAR(ta.thrust_n, kMass_kg * norm, 1e-6 * kMass_kg * norm) << "ψ = " << yaw;
    EXPECT_FALSE(ta.tilt_limited);
    EXPECT_TRUE(ta.accel.isApprox(cmd));
  }
}

TEST(AttitudeReference, AttitudePointsTheThrustAlongTheCommand) {
  // Rotating e3 by (φ_d, θ_d, ψ_d) must give the commanded acceleration's direction (that is what (8)–(9) solve).
  const Eigen::Vector3f cmd(-1.3F, 2.1F, -0.7F);
  constexpr float kYaw = 0.8F;
  const ThrustAttitude ta = reference(cmd, kYaw);
  const double phi = ta.roll_rad;
  const double theta = ta.pitch_rad;
  const double psi = kYaw;
  const double bx = std::cos(phi) * std::sin(theta) * std::cos(psi) + std::sin(phi) * std::sin(psi);
  const double by = std::cos(phi) * std::sin(theta) * std::sin(psi) - std::sin(phi) * std::cos(psi);
  const double bz = std::cos(phi) * std::cos(theta);
  const double n = ta.thrust_n / static_cast<double>(kMass_kg);
  EXPECT_NEAR(bx * n, cmd.x(), 1e-5);
  EXPECT_NEAR(by * n, cmd.y(), 1e-5);
  EXPECT_NEAR(bz * n, static_cast<double>(cmd.z()) + kGravity, 1e-5);
}

TEST(AttitudeReference, LargeHorizontalCommandIsScaledToTheTiltLimit) {
  // GIVEN a horizontal command far beyond tan(0.5)·g
  const Eigen::Vector3f cmd(20.0F, 10.0F, 0.0F);
  const ThrustAttitude ta = reference(cmd, 0.3F);
  // THEN the thrust vector tilts exactly to the limit, in the commanded direction, with the vertical kept
  EXPECT_TRUE(ta.tilt_limited);
  EXPECT_LE(tiltOf(ta), kTiltMax_rad + 1e-5);
  EXPECT_NEAR(tiltOf(ta), kTiltMax_rad, 1e-5);
  EXPECT_NEAR(tiltOfAccel(ta), kTiltMax_rad, 1e-6);
  EXPECT_FLOAT_EQ(ta.accel.x() / ta.accel.y(), cmd.x() / cmd.y());
  EXPECT_FLOAT_EQ(ta.accel.z(), cmd.z());
}

TEST(AttitudeReference, CommandJustInsideTheTiltLimitIsNotLimited) {
  const float horizontal = 0.999F * kTanTiltMax * kGravity;
  const ThrustAttitude ta = reference(Eigen::Vector3f(0.0F, -horizontal, 0.0F));
  EXPECT_FALSE(ta.tilt_limited);
  EXPECT_FLOAT_EQ(ta.accel.y(), -horizontal);
  EXPECT_LT(tiltOf(ta), kTiltMax_rad);
}

TEST(AttitudeReference, VerticalAccelerationIsFlooredToKeepThrustUp) {
  // GIVEN a command to fall faster than gravity
  const ThrustAttitude ta = reference(Eigen::Vector3f(0.0F, 0.0F, -20.0F));
  // THEN U1z + g is held at its floor and the thrust still points up
  EXPECT_FLOAT_EQ(ta.accel.z() + kGravity, kMinVertical);
  EXPECT_FLOAT_EQ(ta.thrust_n, kMass_kg * kMinVertical);
  EXPECT_FLOAT_EQ(ta.roll_rad, 0.0F);
  EXPECT_FLOAT_EQ(ta.pitch_rad, 0.0F);
}

TEST(AttitudeReference, TiltLimitUsesTheFlooredVertical) {
  const ThrustAttitude ta = reference(Eigen::Vector3f(3.0F, 0.0F, -15.0F));
  EXPECT_TRUE(ta.tilt_limited);
  EXPECT_NEAR(ta.accel.x(), kMinVertical * kTanTiltMax, 1e-6F);
  EXPECT_NEAR(ta.pitch_rad, kTiltMax_rad, 1e-6F);
}

TEST(AttitudeReference, ExtremeCommandsNeverGiveNaN) {
  constexpr float kHuge = 1e30F;
  for (const Eigen::Vector3f& cmd : {Eigen::Vector3f(kHuge, 0.0F, 0.0F), Eigen::Vector3f(0.0F, -kHuge, 0.0F),
                                     Eigen::Vector3f(0.0F, 0.0F, kHuge), Eigen::Vector3f(0.0F, 0.0F, -kHuge),
                                     Eigen::Vector3f(kHuge, kHuge, kHuge), Eigen::Vector3f(-kHuge, kHuge, -kHuge)}) {
    for (const float yaw : {0.0F, 2.0F, kHuge}) {
      const ThrustAttitude ta = reference(cmd, yaw);
      EXPECT_FALSE(std::isnan(ta.thrust_n)) << cmd.transpose() << ", ψ = " << yaw;
      EXPECT_FALSE(std::isnan(ta.roll_rad)) << cmd.transpose() << ", ψ = " << yaw;
      EXPECT_FALSE(std::isnan(ta.pitch_rad)) << cmd.transpose() << ", ψ = " << yaw;
      EXPECT_FALSE(ta.accel.hasNaN()) << cmd.transpose() << ", ψ = " << yaw;
      EXPECT_LE(tiltOf(ta), kTiltMax_rad + 1e-5) << cmd.transpose() << ", ψ = " << yaw;
    }
  }
}

// The two tests below assert the SPEC formula on inputs whose intermediate squares overflow float.
TEST(AttitudeReference, HugeClimbCommandGivesTheFiniteFormulaThrust) {
  constexpr float kHuge = 1e30F;  // m·(U1z + g) = 8e29 N is representable; (U1z + g)² is not
  const ThrustAttitude ta = reference(Eigen::Vector3f(0.0F, 0.0F, kHuge));
  EXPECT_TRUE(std::isfinite(ta.thrust_n));
  EXPECT_NEAR(ta.thrust_n, kMass_kg * kHuge, 1e-6F * kMass_kg * kHuge);
}

TEST(AttitudeReference, HugeHorizontalCommandTiltsToTheLimitInItsDirection) {
  constexpr float kHuge = 1e30F;  // U1x² overflows float
  const ThrustAttitude ta = reference(Eigen::Vector3f(kHuge, 0.0F, 0.0F));
  EXPECT_TRUE(ta.tilt_limited);
  EXPECT_NEAR(ta.pitch_rad, kTiltMax_rad, 1e-5F);  // ψ = 0: the tilt is all pitch, towards +x
  EXPECT_NEAR(ta.accel.x(), kGravity * kTanTiltMax, 1e-4F);
}

}  // namespace
}  // namespace funnelfc::control
