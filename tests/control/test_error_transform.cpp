// Guarded error transformation z = e/δ, ξ = atanh z, paper eq. (12), and its derivatives (SPEC §3).
#include "funnelfc/control/error_transform.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace funnelfc::control {
namespace {

constexpr float kGuard = 0.99F;
constexpr FunnelSample kFunnel{2.0F, -0.5F, 0.25F};  // δ, δ̇, δ̈ of a shrinking funnel
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void expectFinite(const TransformedError& tr) {
  EXPECT_TRUE(std::isfinite(tr.z));
  EXPECT_TRUE(std::isfinite(tr.xi));
  EXPECT_TRUE(std::isfinite(tr.z_dot));
  EXPECT_TRUE(std::isfinite(tr.xi_dot));
  EXPECT_GT(tr.one_minus_z2, 0.0F);
}

TEST(ErrorTransform, InteriorErrorGivesAtanhOfTheNormalizedError) {
  for (const float ratio : {-0.95F, -0.7F, -0.3F, -0.01F, 0.01F, 0.2F, 0.5F, 0.8F, 0.95F, 0.985F}) {
    const float e = ratio * kFunnel.delta;
    const TransformedError tr = transformError(e, 0.0F, kFunnel, kGuard);
    const double z = static_cast<double>(e) / static_cast<double>(kFunnel.delta);
    EXPECT_NEAR(tr.z, z, 1e-7 * std::fabs(z)) << "e/δ = " << ratio;
    // Against atanh of the float z actually used: only the log1p formulation's rounding is left (a few ulps).
    const double xi = std::atanh(static_cast<double>(tr.z));
    EXPECT_NEAR(tr.xi, xi, 1e-6 * std::fmax(1.0, std::fabs(xi))) << "e/δ = " << ratio;
    EXPECT_NEAR(tr.one_minus_z2, 1.0 - z * z, 1e-6) << "e/δ = " << ratio;
    EXPECT_FALSE(tr.at_guard) << "e/δ = " << ratio;
  }
}

TEST(ErrorTransform, RatesFollowTheQuotientRule) {
  constexpr float kError = 0.6F;
  constexpr float kErrorRate = 0.3F;
  const TransformedError tr = transformError(kError, kErrorRate, kFunnel, kGuard);
  const double delta = kFunnel.delta;
  const double z = kError / delta;
  const double z_dot = (static_cast<double>(kErrorRate) - z * static_cast<double>(kFunnel.delta_dot)) / delta;
  const double xi_dot = z_dot / (1.0 - z * z);
  EXPECT_NEAR(tr.z_dot, z_dot, 1e-6 * std::fabs(z_dot));
  EXPECT_NEAR(tr.xi_dot, xi_dot, 1e-6 * std::fabs(xi_dot));
}

TEST(ErrorTransform, XiRateMatchesFiniteDifferenceOfXi) {
  // GIVEN e(t) = e0 + ė·t inside δ(t) = δ0 + δ̇·t (first order), WHEN ξ is differenced, THEN it matches ξ̇.
  constexpr float kError = 1.2F;
  constexpr float kErrorRate = 0.4F;
  constexpr float kH = 1e-3F;
  auto at = [&](float t) {
    const FunnelSample funnel{kFunnel.delta + kFunnel.delta_dot * t, kFunnel.delta_dot, 0.0F};
    return transformError(kError + kErrorRate * t, kErrorRate, funnel, kGuard);
  };
  const float numeric = (at(kH).xi - at(-kH).xi) / (2.0F * kH);
  // ξ ≈ 0.69: float rounding of ξ (≈ 6e-8) over 2h gives ≈ 6e-5; truncation is O(h²).
  EXPECT_NEAR(numeric, at(0.0F).xi_dot, 2e-4F);
}

TEST(ErrorTransform, SmallErrorKeepsItsRelativePrecision) {
  constexpr FunnelSample kUnitFunnel{1.0F, 0.0F, 0.0F};
  for (const float e : {1e-6F, -1e-6F, 1e-12F, 1e-30F}) {
    const TransformedError tr = transformError(e, 0.0F, kUnitFunnel, kGuard);
    EXPECT_NEAR(tr.xi, e, 1e-5F * std::fabs(e)) << "e = " << e;  // atanh z = z + z³/3 + ...
  }
}

TEST(ErrorTransform, ExactlyZeroErrorGivesZeroTransformedError) {
  constexpr float kErrorRate = 0.7F;
  const TransformedError tr = transformError(0.0F, kErrorRate, kFunnel, kGuard);
  EXPECT_FLOAT_EQ(tr.z, 0.0F);
  EXPECT_FLOAT_EQ(tr.xi, 0.0F);
  EXPECT_FLOAT_EQ(tr.one_minus_z2, 1.0F);
  EXPECT_FLOAT_EQ(tr.z_dot, kErrorRate / kFunnel.delta);
  EXPECT_FLOAT_EQ(tr.xi_dot, kErrorRate / kFunnel.delta);
  EXPECT_FALSE(tr.at_guard);
}

TEST(ErrorTransform, ErrorAtOrBeyondTheFunnelEdgeIsClampedToTheGuard) {
  const float edge = kGuard * kFunnel.delta;  // exact: δ is a power of two
  for (const float e : {edge, kFunnel.delta, 1.5F * kFunnel.delta, 1e30F, kInf}) {
    for (const float sign : {1.0F, -1.0F}) {
      const TransformedError tr = transformError(sign * e, 0.1F, kFunnel, kGuard);
      expectFinite(tr);
      EXPECT_FLOAT_EQ(tr.z, sign * kGuard) << "e = " << sign * e;
      EXPECT_NEAR(tr.xi, sign * std::atanh(static_cast<double>(kGuard)), 1e-5) << "e = " << sign * e;
      EXPECT_TRUE(tr.at_guard) << "e = " << sign * e;
    }
  }
}

TEST(ErrorTransform, NaNErrorStaysNaNForTheCallerToCatchAndIsNoFunnelEvent) {
  // A NaN is not an error at the funnel edge: clamping it would turn it into a full-scale command of an
  // arbitrary sign. It propagates, and the task's output check puts the vehicle in failsafe.
  const TransformedError tr = transformError(kNaN, 0.1F, kFunnel, kGuard);
  EXPECT_TRUE(std::isnan(tr.z));
  EXPECT_TRUE(std::isnan(tr.xi));
  EXPECT_FALSE(tr.at_guard);
}

TEST(ErrorTransform, ErrorJustInsideTheGuardIsNotAnEvent) {
  const float edge = kGuard * kFunnel.delta;
  const float inside = std::nextafter(edge, 0.0F);
  for (const float e : {inside, -inside}) {
    const TransformedError tr = transformError(e, 0.0F, kFunnel, kGuard);
    EXPECT_FALSE(tr.at_guard) << "e = " << e;
    EXPECT_LT(std::fabs(tr.z), kGuard);
    expectFinite(tr);
  }
}

// atanhOf against atanh in double over the whole open interval, densely (every 2^-16 and, near 0 and near ±1, on
// a geometric grid, both signs): within 5 float ulp of the exact value (the worst, 4.4 ulp, is just past the series'
// limit, z ≈ ±0.174, where ½·k·ln 2 and the series of the reduced mantissa nearly cancel; the ½·log1pf(2z/(1 − z))
// form it replaced reached 70 ulp near the guard); exact for zero, tiny and subnormal z; NaN stays NaN.
TEST(ErrorTransform, AtanhOfIsWithinFiveUlpOverTheOpenInterval) {
  auto check = [](float z) {
    const float got = atanhOf(z);
    const double exact = std::atanh(static_cast<double>(z));
    const double ulp =
        std::nextafter(static_cast<float>(std::fabs(exact)), 1e30F) - static_cast<float>(std::fabs(exact));
    ASSERT_LE(std::fabs(static_cast<double>(got) - exact), 5.0 * ulp) << "z = " << z;
  };
  for (int i = -65535; i <= 65535; ++i) {
    check(static_cast<float>(i) / 65536.0F);
  }
  for (float d = 1e-7F; d < 0.5F; d *= 1.01F) {
    check(1.0F - d);    // towards the edge
    check(d * 1e-30F);  // tiny
    check(d);
  }
  check(0.99F);  // the paper's guard
  EXPECT_EQ(atanhOf(0.0F), 0.0F);
  EXPECT_TRUE(std::signbit(atanhOf(-0.0F)));
  EXPECT_EQ(atanhOf(1e-40F), 1e-40F);  // subnormal: atanh z = z to the last bit
  EXPECT_TRUE(std::isnan(atanhOf(std::numeric_limits<float>::quiet_NaN())));
}

}  // namespace
}  // namespace funnelfc::control
