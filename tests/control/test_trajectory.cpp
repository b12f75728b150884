// Reference trajectories: the parametric form, holds, time shifts and the smooth move used by ground commands.

#include <gtest/gtest.h>

#include <cmath>

#include "funnelfc/control/trajectory.hpp"

namespace funnelfc::control {
namespace {

constexpr float kTol = 1e-5F;

Trajectory paper() {
  Trajectory t{};
  t.axes[0] = {0.0F, 0.0F, 1.0F, 0.5F, 1.5707964F};  // x = cos 0.5t
  t.axes[1] = {0.0F, 0.0F, 1.0F, 0.5F, 0.0F};        // y = sin 0.5t
  t.axes[2] = {1.0F, 0.1F, 0.0F, 0.0F, 0.0F};        // z = 1 + 0.1t
  t.axes[3] = {0.0F, 0.0F, 0.2F, 0.1F, 0.0F};        // ψ = 0.2 sin 0.1t
  return t;
}

TEST(Trajectory, HoldIsConstantWithZeroRateAndAcceleration) {
  const Trajectory hold = holdAt(1.5F, -2.0F, 3.0F, 0.25F);
  for (const float t : {0.0F, 7.0F, 123.0F}) {
    const float expected[4] = {1.5F, -2.0F, 3.0F, 0.25F};
    for (int axis = 0; axis < 4; ++axis) {
      const AxisReference r = hold.evaluate(axis, t);
      EXPECT_EQ(r.value, expected[axis]);
      EXPECT_EQ(r.rate, 0.0F);
      EXPECT_EQ(r.accel, 0.0F);
    }
  }
}

TEST(Trajectory, DelayedEqualsTheOriginalEarlierInTime) {
  const Trajectory original = paper();
  const float delay_s = 12.5F;
  const Trajectory late = delayed(original, delay_s);
  for (const float t : {12.5F, 20.0F, 47.3F, 80.0F}) {
    for (int axis = 0; axis < 4; ++axis) {
      const AxisReference a = late.evaluate(axis, t);
      const AxisReference b = original.evaluate(axis, t - delay_s);
      EXPECT_NEAR(a.value, b.value, kTol) << "axis " << axis << " t " << t;
      EXPECT_NEAR(a.rate, b.rate, kTol);
      EXPECT_NEAR(a.accel, b.accel, kTol);
    }
  }
}

TEST(Trajectory, SmoothMoveStartsAndEndsAtRestAtItsEndpoints) {
  const std::array<float, 4> from = {0.2F, -0.4F, 1.0F, 0.1F};
  const std::array<float, 4> to = {1.2F, 0.6F, 2.5F, -0.5F};
  const float t0 = 30.0F;
  const float duration = 4.0F;
  const Trajectory move = smoothMove(from, to, t0, duration);
  for (int axis = 0; axis < 4; ++axis) {
    const auto u = static_cast<std::size_t>(axis);
    const AxisReference start = move.evaluate(axis, t0);
    const AxisReference end = move.evaluate(axis, t0 + duration);
    EXPECT_NEAR(start.value, from[u], 1e-4F);
    EXPECT_NEAR(end.value, to[u], 1e-4F);
    EXPECT_NEAR(start.rate, 0.0F, 1e-4F);
    EXPECT_NEAR(end.rate, 0.0F, 1e-4F);
    EXPECT_NEAR(start.accel, 0.0F, 1e-4F);
    EXPECT_NEAR(end.accel, 0.0F, 1e-4F);
    // halfway: half the way, at the peak speed 2Δ/T
    const AxisReference mid = move.evaluate(axis, t0 + 0.5F * duration);
    EXPECT_NEAR(mid.value, 0.5F * (from[u] + to[u]), 1e-4F);
    EXPECT_NEAR(mid.rate, 2.0F * (to[u] - from[u]) / duration, 1e-4F);
  }
}

TEST(Trajectory, SmoothMoveIsMonotonicBetweenItsEndpoints) {
  const Trajectory move = smoothMove({0.0F, 0.0F, 1.0F, 0.0F}, {2.0F, 0.0F, 1.0F, 0.0F}, 5.0F, 8.0F);
  float previous = move.evaluate(0, 5.0F).value;
  for (int k = 1; k <= 800; ++k) {
    const float v = move.evaluate(0, 5.0F + 0.01F * static_cast<float>(k)).value;
    EXPECT_GE(v, previous - 1e-6F) << "step " << k;
    previous = v;
  }
}

TEST(Trajectory, SmoothMoveOfZeroLengthHoldsStill) {
  const std::array<float, 4> p = {1.0F, 2.0F, 3.0F, 0.5F};
  const Trajectory move = smoothMove(p, p, 2.0F, 1.0F);
  for (int axis = 0; axis < 4; ++axis) {
    EXPECT_EQ(move.evaluate(axis, 2.5F).value, p[static_cast<std::size_t>(axis)]);
    EXPECT_EQ(move.evaluate(axis, 2.5F).rate, 0.0F);
  }
}

}  // namespace
}  // namespace funnelfc::control
