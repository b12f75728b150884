// Reference trajectories: the parametric form, holds, time shifts and the smooth move used by ground commands.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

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

/// |sampled − evaluate| allowed on a value of scale @p scale at angle @p angle: a few ulp of the value plus the
/// angle's own rounding in float (half an ulp of ω·t + φ, which evaluate carries as well) times the scale.
float samplerTol(float scale, float angle) { return scale * (4.0F * 6e-8F + 1.2e-7F * std::fabs(angle)) + 1e-7F; }

void expectNearReference(const AxisReference& got, const AxisReference& want, const AxisTrajectory& a, float t,
                         const char* what) {
  const float angle = a.omega * t + a.phase;
  const float scale = std::fabs(a.amplitude) + std::fabs(a.offset) + std::fabs(a.slope * t);
  ASSERT_NEAR(got.value, want.value, samplerTol(scale, angle)) << what << ", t = " << t;
  ASSERT_NEAR(got.rate, want.rate, samplerTol(std::fabs(a.slope) + std::fabs(a.amplitude * a.omega), angle))
      << what << ", t = " << t;
  ASSERT_NEAR(got.accel, want.accel, samplerTol(std::fabs(a.amplitude * a.omega * a.omega), angle))
      << what << ", t = " << t;
}

// The sampler steps sin and cos from an anchor instead of calling them every period: at the paper's 1 kHz over
// 80 s its values are evaluate's on every axis at every step, to the rounding evaluate itself carries.
TEST(TrajectorySampler, AFixedRateLoopGetsTheClosedFormOnEveryAxisAtEveryStep) {
  const Trajectory ref = paper();
  TrajectorySampler sampler;
  for (int k = 0; k <= 80'000; ++k) {
    const float t = static_cast<float>(k) * 1e-3F;
    for (int axis = 0; axis < kAxisCount; ++axis) {
      expectNearReference(sampler.evaluate(ref, axis, t), ref.evaluate(axis, t), ref.axes[static_cast<unsigned>(axis)],
                          t, "stepped");
    }
  }
}

// Jumps back and forth, repeated times, a trajectory changed under it (another phase, another ω, a hold, a smooth
// move), NaN time: each value is evaluate's, and a NaN stays NaN instead of poisoning the next call.
TEST(TrajectorySampler, HistoryAndChangedTrajectoriesDoNotChangeAValue) {
  TrajectorySampler sampler;
  Trajectory shifted = paper();
  shifted.axes[1].phase = 0.3F;
  Trajectory faster = paper();
  faster.axes[0].omega = 2.0F;
  const std::array<Trajectory, 5> trajectories = {
      paper(), shifted, faster, holdAt(1.0F, 2.0F, 3.0F, 0.5F),
      smoothMove({0.0F, 0.0F, 1.0F, 0.0F}, {1.0F, -1.0F, 2.0F, 1.0F}, 10.0F, 4.0F)};
  std::size_t n = 0;
  for (const float t : {0.0F, 0.001F, 0.002F, 0.3F, 0.3F, 0.25F, 12.0F, 11.9F, 40.0F, 0.0F, 79.999F, 80.0F}) {
    for (const Trajectory& traj : trajectories) {
      const int axis = static_cast<int>(n++ % kAxisCount);
      expectNearReference(sampler.evaluate(traj, axis, t), traj.evaluate(axis, t),
                          traj.axes[static_cast<unsigned>(axis)], t, "after others");
    }
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(std::isnan(sampler.evaluate(paper(), kAxisX, nan).value));
  expectNearReference(sampler.evaluate(paper(), kAxisX, 5.0F), paper().evaluate(kAxisX, 5.0F), paper().axes[0], 5.0F,
                      "after NaN");
  expectNearReference(sampler.evaluate(paper(), kAxisX, 5.001F), paper().evaluate(kAxisX, 5.001F), paper().axes[0],
                      5.001F, "stepped after NaN");
}

}  // namespace
}  // namespace funnelfc::control
