// Funnel δ(t) = (δ0 − δ∞)·e^(−l·t) + δ∞, paper eq. (11), and its closed-form derivatives.
#include "funnelfc/control/funnel.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace funnelfc::control {
namespace {

constexpr float kDelta0 = 2.0F;
constexpr float kDeltaInf = 0.05F;
constexpr float kRate = 0.5F;
constexpr FunnelParams kParams{kDelta0, kDeltaInf, kRate};
// exp's argument l·t ≤ 5 carries its own float rounding (≈ 5·6e-8), so allow ≈ 80 float ulps relative.
constexpr double kRelTol = 1e-5;

struct ReferenceSample {
  double delta;
  double delta_dot;
  double delta_ddot;
};

ReferenceSample closedForm(double t_s, const FunnelParams& params = kParams) {
  const double span = static_cast<double>(params.delta0) - static_cast<double>(params.delta_inf);
  const double l = params.rate;
  const double decayed = span * std::exp(-l * t_s);
  return {decayed + static_cast<double>(params.delta_inf), -l * decayed, l * l * decayed};
}

Funnel startedFunnel(float start_s = 0.0F) {
  Funnel funnel;
  funnel.reset(kParams, start_s);
  return funnel;
}

TEST(Funnel, WidthAndDerivativesEqualTheClosedFormAtSeveralTimes) {
  Funnel funnel = startedFunnel();
  for (const float t : {0.0F, 0.1F, 0.5F, 1.0F, 2.5F, 4.0F, 10.0F}) {
    const FunnelSample actual = funnel.evaluate(t);
    const ReferenceSample expected = closedForm(t);
    EXPECT_NEAR(actual.delta, expected.delta, kRelTol * std::fabs(expected.delta)) << "t = " << t;
    EXPECT_NEAR(actual.delta_dot, expected.delta_dot, kRelTol * std::fabs(expected.delta_dot)) << "t = " << t;
    EXPECT_NEAR(actual.delta_ddot, expected.delta_ddot, kRelTol * std::fabs(expected.delta_ddot)) << "t = " << t;
  }
}

void expectClosedForm(const FunnelSample& actual, double t_s, const FunnelParams& params, double tol,
                      const char* what) {
  const ReferenceSample expected = closedForm(t_s, params);
  ASSERT_NEAR(actual.delta, expected.delta, tol * std::fabs(expected.delta)) << what << ", t = " << t_s;
  ASSERT_NEAR(actual.delta_dot, expected.delta_dot, tol * std::fabs(expected.delta_dot)) << what << ", t = " << t_s;
  ASSERT_NEAR(actual.delta_ddot, expected.delta_ddot, tol * std::fabs(expected.delta_ddot)) << what << ", t = " << t_s;
}

// The funnel steps its decay from an anchor with a series instead of an exponential per call. At a loop's fixed
// rate (1 kHz, the paper's) over 100 s, for the slowest and the fastest of the paper's rates, every value is the
// closed form's at that float time: within a few ulp (1e-6) plus what rounding the exponent l·t to float costs
// any float evaluation (half an ulp of l·t, relative: 1.2e-7·l·t, 1e-5 at l·t = 87). Nothing accumulates from step
// to step, so the bound does not grow with the number of steps.
TEST(Funnel, AFixedRateLoopGetsTheClosedFormAtEveryStep) {
  for (const FunnelParams params : {kParams, FunnelParams{0.5F, 0.02F, 3.0F}}) {
    Funnel funnel;
    funnel.reset(params, 0.0F);
    for (int k = 0; k <= 100'000; ++k) {
      const float t = static_cast<float>(k) * 1e-3F;
      const FunnelSample sample = funnel.evaluate(t);
      if (!(-params.rate * t > -87.0F)) {  // settled: exactly δ∞, no derivatives (the test below)
        ASSERT_EQ(sample.delta, params.delta_inf) << "t = " << t;
        ASSERT_EQ(sample.delta_dot, 0.0F) << "t = " << t;
        continue;
      }
      const double tol = 1e-6 + 1.2e-7 * static_cast<double>(params.rate) * static_cast<double>(t);
      expectClosedForm(sample, t, params, tol, "stepped");
    }
  }
}

// Whatever was evaluated before (forwards, backwards, far, near, repeated), a value is the closed form's (l·t ≤ 30
// here: 1e-6 plus the exponent's rounding, as above).
TEST(Funnel, AValueDoesNotDependOnTheTimesEvaluatedBefore) {
  constexpr double kTol = 5e-6;
  Funnel stepped = startedFunnel();
  for (const float t : {0.0F, 0.001F, 0.002F, 0.2F, 0.2F, 0.15F, 7.0F, 7.25F, 7.2501F, 3.0F, 0.0F, 60.0F, 59.999F}) {
    expectClosedForm(stepped.evaluate(t), t, kParams, kTol, "after others");
    expectClosedForm(startedFunnel().evaluate(t), t, kParams, kTol, "fresh");
  }
}

TEST(Funnel, StartsAtTheInitialWidth) {
  const FunnelSample origin = startedFunnel().evaluate(0.0F);
  EXPECT_FLOAT_EQ(origin.delta, kDelta0);
  EXPECT_FLOAT_EQ(origin.delta_dot, -kRate * (kDelta0 - kDeltaInf));
  EXPECT_FLOAT_EQ(origin.delta_ddot, kRate * kRate * (kDelta0 - kDeltaInf));
}

TEST(Funnel, ShrinksToTheSteadyStateWidth) {
  constexpr float kLongAfter_s = 100.0F;  // 50 time constants
  const FunnelSample late = startedFunnel().evaluate(kLongAfter_s);
  EXPECT_FLOAT_EQ(late.delta, kDeltaInf);
  EXPECT_NEAR(late.delta_dot, 0.0F, 1e-12F);
  EXPECT_NEAR(late.delta_ddot, 0.0F, 1e-12F);
}

// Where e^(−l·t) leaves float's normal range (l·t > 87) the decay is zero: δ = δ∞ exactly, no subnormal
// derivatives; just before, the closed form still holds, derivatives included.
TEST(Funnel, SettledFunnelIsExactlyTheSteadyStateWidthWithZeroDerivatives) {
  Funnel funnel = startedFunnel();
  const float before_s = 86.0F / kRate;  // l·t = 86: e^−86 ≈ 4.4e-38, a normal float
  const FunnelSample near = funnel.evaluate(before_s);
  const ReferenceSample expected = closedForm(before_s);
  EXPECT_EQ(near.delta, kDeltaInf);  // the decay is far below δ∞'s last bit
  EXPECT_GT(near.delta_ddot, 0.0F);
  EXPECT_NEAR(near.delta_dot, expected.delta_dot, 1e-4 * std::fabs(expected.delta_dot));
  EXPECT_NEAR(near.delta_ddot, expected.delta_ddot, 1e-4 * std::fabs(expected.delta_ddot));
  for (const float t : {88.0F / kRate, 100.0F / kRate, 1e6F, 3.4e38F}) {
    const FunnelSample settled = funnel.evaluate(t);
    EXPECT_EQ(settled.delta, kDeltaInf) << "t = " << t;
    EXPECT_EQ(settled.delta_dot, 0.0F) << "t = " << t;
    EXPECT_EQ(settled.delta_ddot, 0.0F) << "t = " << t;
  }
}

TEST(Funnel, WidthDecreasesMonotonically) {
  Funnel funnel = startedFunnel();
  constexpr float kStep_s = 0.05F;
  float previous = funnel.evaluate(0.0F).delta;
  for (int k = 1; k <= 200; ++k) {
    const float delta = funnel.evaluate(static_cast<float>(k) * kStep_s).delta;
    EXPECT_LT(delta, previous) << "step " << k;
    EXPECT_GE(delta, kDeltaInf);
    previous = delta;
  }
}

TEST(Funnel, DerivativesMatchFiniteDifferences) {
  Funnel funnel = startedFunnel();
  constexpr float kH = 1e-2F;
  // Central difference: truncation ≈ h²/6·|δ'''| ≈ 1e-5, float rounding of δ ≈ 1e-7/h ≈ 1e-5.
  constexpr float kTol = 1e-4F;
  for (const float t : {0.5F, 1.0F, 3.0F, 6.0F}) {
    const FunnelSample before = funnel.evaluate(t - kH);
    const FunnelSample at = funnel.evaluate(t);
    const FunnelSample after = funnel.evaluate(t + kH);
    EXPECT_NEAR((after.delta - before.delta) / (2.0F * kH), at.delta_dot, kTol) << "t = " << t;
    EXPECT_NEAR((after.delta_dot - before.delta_dot) / (2.0F * kH), at.delta_ddot, kTol) << "t = " << t;
  }
}

TEST(Funnel, TimesBeforeTheOriginGiveTheOriginsValues) {
  constexpr float kStart_s = 5.0F;
  Funnel funnel = startedFunnel(kStart_s);
  const FunnelSample origin = funnel.evaluate(kStart_s);
  for (const float t : {4.999F, 2.0F, 0.0F, -10.0F}) {
    const FunnelSample early = funnel.evaluate(t);
    EXPECT_FLOAT_EQ(early.delta, origin.delta) << "t = " << t;
    EXPECT_FLOAT_EQ(early.delta_dot, origin.delta_dot) << "t = " << t;
    EXPECT_FLOAT_EQ(early.delta_ddot, origin.delta_ddot) << "t = " << t;
  }
  EXPECT_FLOAT_EQ(origin.delta, kDelta0);
}

TEST(Funnel, RewidenRestartsFromTheGivenWidthWithTheSameRate) {
  // GIVEN a funnel that has shrunk for 10 s
  Funnel funnel = startedFunnel();
  constexpr float kEvent_s = 10.0F;
  constexpr float kWidened = 1.5F;
  // WHEN it is re-widened at the event
  funnel.rewiden(kWidened, kEvent_s);
  // THEN it restarts from the new width and decays towards the same δ∞ at the same rate
  EXPECT_FLOAT_EQ(funnel.evaluate(kEvent_s).delta, kWidened);
  constexpr float kLater_s = 2.0F;
  const double expected = (static_cast<double>(kWidened) - static_cast<double>(kDeltaInf)) *
                              std::exp(-static_cast<double>(kRate) * kLater_s) +
                          static_cast<double>(kDeltaInf);
  EXPECT_NEAR(funnel.evaluate(kEvent_s + kLater_s).delta, expected, kRelTol * expected);
  EXPECT_FLOAT_EQ(funnel.deltaInf(), kDeltaInf);
}

TEST(Funnel, RewidenNeverGoesBelowTheSteadyStateWidth) {
  Funnel funnel = startedFunnel();
  constexpr float kEvent_s = 3.0F;
  funnel.rewiden(0.5F * kDeltaInf, kEvent_s);
  for (const float t : {kEvent_s, kEvent_s + 1.0F, kEvent_s + 50.0F}) {
    const FunnelSample sample = funnel.evaluate(t);
    EXPECT_FLOAT_EQ(sample.delta, kDeltaInf) << "t = " << t;
    EXPECT_FLOAT_EQ(sample.delta_dot, 0.0F) << "t = " << t;
    EXPECT_FLOAT_EQ(sample.delta_ddot, 0.0F) << "t = " << t;
  }
}

}  // namespace
}  // namespace funnelfc::control
