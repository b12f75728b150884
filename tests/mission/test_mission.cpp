// The mission as a pure unit: what each ground command does to the reference the task follows, without a task,
// a plant or DDS.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "funnelfc/control/trajectory.hpp"
#include "funnelfc/sim/mission.hpp"

namespace funnelfc::sim {
namespace {

constexpr float kTol = 1e-5F;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// The paper's reference: x = cos 0.5t, y = sin 0.5t, z = 1 + 0.1t, ψ = 0.2 sin 0.1t.
control::Trajectory paperMission() {
  control::Trajectory t{};
  t.axes[0] = {0.0F, 0.0F, 1.0F, 0.5F, 1.5707963F};
  t.axes[1] = {0.0F, 0.0F, 1.0F, 0.5F, 0.0F};
  t.axes[2] = {1.0F, 0.1F, 0.0F, 0.0F, 0.0F};
  t.axes[3] = {0.0F, 0.0F, 0.2F, 0.1F, 0.0F};
  return t;
}

ground::Command command(ground::CommandKind kind, std::uint32_t sequence = 1) {
  ground::Command c;
  c.kind = kind;
  c.sequence = sequence;
  return c;
}

ground::Command setpoint(float x, float y, float z, float yaw) {
  ground::Command c = command(ground::CommandKind::SetSetpoint);
  c.position_m = {x, y, z};
  c.yaw_rad = yaw;
  return c;
}

void expectAt(const control::Trajectory& t, float t_s, const std::array<float, 4>& expected) {
  const std::array<float, 4> v = Mission::valuesAt(t, t_s);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(v[i], expected[i], kTol) << "axis " << i << " at t = " << t_s;
  }
}

void expectVelocityZero(const control::Trajectory& t, float t_s) {
  for (std::size_t axis = 0; axis < 4; ++axis) {
    EXPECT_NEAR(t.evaluate(axis, t_s).rate, 0.0F, kTol) << "axis " << axis << " at t = " << t_s;
  }
}

TEST(Mission, RunningMissionIsTheScenariosReference) {
  const Mission m(paperMission(), true);
  EXPECT_TRUE(m.running());
  expectAt(m.reference(), 7.0F, Mission::valuesAt(paperMission(), 7.0F));
}

TEST(Mission, ArmedByCommandHoldsTheMissionsStartingPointUntilStart) {
  const Mission m(paperMission(), false);
  EXPECT_FALSE(m.running());
  const std::array<float, 4> start = Mission::valuesAt(paperMission(), 0.0F);
  expectAt(m.reference(), 0.0F, start);
  expectAt(m.reference(), 30.0F, start);
  expectVelocityZero(m.reference(), 30.0F);
}

TEST(Mission, StopHoldsTheReferenceWhereItIsAndStopsTheClock) {
  Mission m(paperMission(), true);
  const std::array<float, 4> here = Mission::valuesAt(paperMission(), 4.0F);
  EXPECT_EQ(m.apply(command(ground::CommandKind::Stop), 4.0F), CommandEffect::ReferenceChanged);
  EXPECT_FALSE(m.running());
  expectAt(m.reference(), 4.0F, here);
  expectAt(m.reference(), 60.0F, here);
  expectVelocityZero(m.reference(), 60.0F);
}

TEST(Mission, SetpointMovesSmoothlyThereThenHolds) {
  Mission m(paperMission(), false);  // holding (1, 0, 1, 0)
  const std::array<float, 4> from = Mission::valuesAt(m.reference(), 2.0F);
  const std::array<float, 4> to = {3.0F, 0.0F, 1.0F, 0.0F};  // 2 m away: 2·2/0.5 = 8 s
  ASSERT_EQ(m.apply(setpoint(to[0], to[1], to[2], to[3]), 2.0F), CommandEffect::ReferenceChanged);
  EXPECT_FLOAT_EQ(Mission::moveDuration(from, to), 8.0F);
  expectAt(m.reference(), 2.0F, from);
  expectVelocityZero(m.reference(), 2.0F);
  expectAt(m.reference(), 6.0F, {2.0F, 0.0F, 1.0F, 0.0F});  // half way at half time
  // Peak speed 2|Δ|/T = 0.5 m/s, at mid-move.
  EXPECT_NEAR(m.reference().evaluate(0, 6.0F).rate, Mission::kMoveSpeedMS, 1e-4F);
  EXPECT_FALSE(m.advance(9.999F));
  expectAt(m.reference(), 10.0F, to);
  expectVelocityZero(m.reference(), 10.0F);
  EXPECT_TRUE(m.advance(10.0F));  // the move's time is up: a hold takes over
  expectAt(m.reference(), 50.0F, to);
  expectVelocityZero(m.reference(), 50.0F);
  EXPECT_FALSE(m.advance(11.0F));  // nothing more to end
}

TEST(Mission, SetpointTurnsTheShortWayRound) {
  Mission m(paperMission(), true);
  ASSERT_EQ(m.apply(setpoint(1.0F, 0.0F, 1.0F, 3.0F), 0.0F), CommandEffect::ReferenceChanged);
  ASSERT_TRUE(m.advance(100.0F));
  // From 3.0 rad to −3.0 rad is +0.283 rad the short way, not −6 rad.
  ASSERT_EQ(m.apply(setpoint(1.0F, 0.0F, 1.0F, -3.0F), 100.0F), CommandEffect::ReferenceChanged);
  ASSERT_TRUE(m.advance(200.0F));
  const float yaw = Mission::valuesAt(m.reference(), 200.0F)[3];
  EXPECT_NEAR(yaw, 3.0F + (2.0F * 3.14159265F - 6.0F), 1e-4F);
}

TEST(Mission, SetpointAtTheReferenceHoldsAtOnce) {
  Mission m(paperMission(), false);
  const std::array<float, 4> here = Mission::valuesAt(m.reference(), 0.0F);
  ASSERT_EQ(m.apply(setpoint(here[0], here[1], here[2], here[3]), 3.0F), CommandEffect::ReferenceChanged);
  EXPECT_FALSE(m.advance(3.0F));  // no move under way
  expectAt(m.reference(), 3.0F, here);
  expectVelocityZero(m.reference(), 3.0F);
}

TEST(Mission, StartResumesTheMissionWhereItsClockStopped) {
  Mission m(paperMission(), true);
  ASSERT_EQ(m.apply(command(ground::CommandKind::Stop), 10.0F), CommandEffect::ReferenceChanged);
  ASSERT_EQ(m.apply(setpoint(0.0F, 0.0F, 3.0F, 0.0F), 12.0F), CommandEffect::ReferenceChanged);
  ASSERT_TRUE(m.advance(40.0F));
  const std::array<float, 4> at_setpoint = Mission::valuesAt(m.reference(), 40.0F);
  const std::array<float, 4> resume = Mission::valuesAt(paperMission(), 10.0F);
  const float back_s = Mission::moveDuration(at_setpoint, resume);
  ASSERT_EQ(m.apply(command(ground::CommandKind::Start), 40.0F), CommandEffect::ReferenceChanged);
  EXPECT_TRUE(m.running());
  expectAt(m.reference(), 40.0F, at_setpoint);
  EXPECT_FALSE(m.advance(40.0F + back_s - 0.01F));
  ASSERT_TRUE(m.advance(40.0F + back_s));
  // Back where the clock stopped, then the mission goes on, delayed by the time it stood still.
  const float delay_s = 40.0F + back_s - 10.0F;
  expectAt(m.reference(), 40.0F + back_s, resume);
  expectAt(m.reference(), 50.0F + back_s, Mission::valuesAt(paperMission(), 50.0F + back_s - delay_s));
}

TEST(Mission, StartWhileRunningChangesNothing) {
  Mission m(paperMission(), true);
  EXPECT_EQ(m.apply(command(ground::CommandKind::Start), 5.0F), CommandEffect::NoChange);
  EXPECT_TRUE(m.running());
  expectAt(m.reference(), 5.0F, Mission::valuesAt(paperMission(), 5.0F));
}

TEST(Mission, DisarmEndsTheRun) {
  Mission m(paperMission(), true);
  EXPECT_EQ(m.apply(command(ground::CommandKind::Disarm), 5.0F), CommandEffect::Disarm);
  EXPECT_FALSE(m.running());
}

TEST(Mission, ArmAndSetScenarioAreNotAppliedDuringARun) {
  Mission m(paperMission(), true);
  EXPECT_EQ(m.apply(command(ground::CommandKind::Arm), 5.0F), CommandEffect::NotApplied);
  EXPECT_EQ(m.apply(command(ground::CommandKind::SetScenario), 5.0F), CommandEffect::NotApplied);
  EXPECT_TRUE(m.running());
  expectAt(m.reference(), 5.0F, Mission::valuesAt(paperMission(), 5.0F));
}

TEST(Mission, NonFiniteSetpointIsNotAppliedAndLeavesTheReference) {
  for (const ground::Command& bad : {setpoint(kNaN, 0.0F, 1.0F, 0.0F), setpoint(0.0F, 0.0F, 1.0F, kNaN),
                                     setpoint(0.0F, std::numeric_limits<float>::infinity(), 1.0F, 0.0F)}) {
    Mission m(paperMission(), true);
    EXPECT_EQ(m.apply(bad, 5.0F), CommandEffect::NonFinite);
    EXPECT_TRUE(m.running());
    expectAt(m.reference(), 6.0F, Mission::valuesAt(paperMission(), 6.0F));
  }
}

TEST(Mission, MoveDurationRespectsSpeedYawRateAndMinimum) {
  EXPECT_FLOAT_EQ(Mission::moveDuration({0, 0, 0, 0}, {0, 0, 0, 0}), 0.0F);
  EXPECT_FLOAT_EQ(Mission::moveDuration({0, 0, 0, 0}, {0.00005F, 0, 0, 0}), 0.0F);  // below kMoveEpsilon
  EXPECT_FLOAT_EQ(Mission::moveDuration({0, 0, 0, 0}, {0.1F, 0, 0, 0}), Mission::kMinMoveS);
  EXPECT_FLOAT_EQ(Mission::moveDuration({0, 0, 0, 0}, {0, 3.0F, 4.0F, 0}), 20.0F);  // 5 m at 0.5 m/s peak
  EXPECT_FLOAT_EQ(Mission::moveDuration({0, 0, 0, 0}, {0, 0, 0, 2.0F}), 8.0F);      // 2 rad at 0.5 rad/s peak
}

}  // namespace
}  // namespace funnelfc::sim
