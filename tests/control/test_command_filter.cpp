// Second-order command filter ẍ = ω_n²(r − x) − 2ζω_n·ẋ that feeds φ_d, φ̇_d, φ̈_d to the attitude loop.
#include "funnelfc/control/command_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace funnelfc::control {
namespace {

constexpr float kDt = 1e-3F;                // 1 kHz control period [s]
constexpr float kNaturalFrequency = 40.0F;  // ω_n [rad/s], SPEC §3
constexpr float kDamping = 0.9F;            // ζ
constexpr float kStep = 0.3F;               // step size [rad]
constexpr int kOneSecond = 1000;            // periods

CommandFilter configured(float rest = 0.0F) {
  CommandFilter filter;
  filter.configure(kNaturalFrequency, kDamping);
  filter.reset(rest);
  return filter;
}

TEST(CommandFilter, ResetPutsTheFilterAtRestOnTheValue) {
  CommandFilter filter = configured();
  (void)filter.update(1.0F, kDt);  // disturb it first
  filter.reset(kStep);
  EXPECT_FLOAT_EQ(filter.state().value, kStep);
  EXPECT_FLOAT_EQ(filter.state().rate, 0.0F);
  EXPECT_FLOAT_EQ(filter.state().accel, 0.0F);
}

TEST(CommandFilter, ConstantInputKeepsItAtRest) {
  CommandFilter filter = configured(kStep);
  for (int k = 0; k < kOneSecond; ++k) {
    const FilteredCommand out = filter.update(kStep, kDt);
    ASSERT_FLOAT_EQ(out.value, kStep) << "step " << k;
    ASSERT_FLOAT_EQ(out.rate, 0.0F) << "step " << k;
    ASSERT_FLOAT_EQ(out.accel, 0.0F) << "step " << k;
  }
}

TEST(CommandFilter, StepResponseConvergesWithoutMeaningfulOvershoot) {
  // GIVEN the filter at rest on 0, WHEN the input steps to kStep for one second
  CommandFilter filter = configured();
  float peak = 0.0F;
  FilteredCommand out{};
  for (int k = 0; k < kOneSecond; ++k) {
    out = filter.update(kStep, kDt);
    peak = std::max(peak, out.value);
  }
  // THEN ζ = 0.9 allows ≈ 0.15 % overshoot (continuous time); 1 % leaves room for the discretisation
  EXPECT_LT(peak, 1.01F * kStep);
  // AND after 36 decay constants (ζω_n = 36 /s) it sits on the input
  EXPECT_NEAR(out.value, kStep, 1e-5F);
  EXPECT_NEAR(out.rate, 0.0F, 1e-4F);
  EXPECT_NEAR(out.accel, 0.0F, 1e-2F);
}

TEST(CommandFilter, StepResponseSettlesWithinTheExpectedTime) {
  CommandFilter filter = configured();
  constexpr float kSettling_s = 4.0F / (kDamping * kNaturalFrequency) * 1.5F;  // 2 % rule with 50 % margin
  const int steps = static_cast<int>(kSettling_s / kDt);
  FilteredCommand out{};
  for (int k = 0; k < steps; ++k) {
    out = filter.update(kStep, kDt);
  }
  EXPECT_NEAR(out.value, kStep, 0.02F * kStep);
}

TEST(CommandFilter, RateAndAccelerationAreConsistentWithTheValue) {
  CommandFilter filter = configured();
  FilteredCommand previous = filter.state();
  for (int k = 0; k < 300; ++k) {
    const FilteredCommand out = filter.update(kStep, kDt);
    // Semi-implicit Euler: ẋ_k+1 = ẋ_k + ẍ·dt, x_k+1 = x_k + ẋ_k+1·dt. Differences of float values ~0.3
    // carry ≈ 3e-8 rounding, i.e. ≈ 3e-5 after dividing by dt; the rate differences ≈ 1e-6 → 1e-3.
    EXPECT_NEAR((out.value - previous.value) / kDt, out.rate, 1e-4F) << "step " << k;
    EXPECT_NEAR((out.rate - previous.rate) / kDt, out.accel, 5e-3F) << "step " << k;
    previous = out;
  }
}

TEST(CommandFilter, AccelerationFollowsTheSecondOrderLaw) {
  CommandFilter filter = configured();
  (void)filter.update(kStep, kDt);
  const FilteredCommand before = filter.state();
  const FilteredCommand out = filter.update(kStep, kDt);
  const float expected = kNaturalFrequency * kNaturalFrequency * (kStep - before.value) -
                         2.0F * kDamping * kNaturalFrequency * before.rate;
  EXPECT_FLOAT_EQ(out.accel, expected);
}

}  // namespace
}  // namespace funnelfc::control
