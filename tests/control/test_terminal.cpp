// Terminal term sig(ξ) of the sliding surface, paper eq. (13), with its C¹ blend below ε (SPEC §3).
#include "funnelfc/control/terminal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace funnelfc::control {
namespace {

constexpr float kGamma = 0.7F;
constexpr float kEpsilon = 0.02F;
constexpr float kSide = 1e-4F;  // relative offset of the left/right limits around ±ε

TerminalFunction configured() {
  TerminalFunction sig;
  sig.configure(kGamma, kEpsilon);
  return sig;
}

double expectedL1() {
  return (2.0 - static_cast<double>(kGamma)) * std::pow(static_cast<double>(kEpsilon), kGamma - 1.0F);
}

TEST(TerminalFunction, ValueIsContinuousAtTheBlendRadius) {
  const TerminalFunction sig = configured();
  for (const float edge : {kEpsilon, -kEpsilon}) {
    const float inside = sig.value(edge * (1.0F - kSide));
    const float outside = sig.value(edge * (1.0F + kSide));
    // The points are 2e-4·ε apart: a continuous sig differs by ≈ sig′(ε)·4e-6 ≈ 9e-6; a jump would be ~ε^γ.
    EXPECT_NEAR(inside, outside, 2e-5F) << "ξ = " << edge;
    EXPECT_NEAR(sig.value(edge), std::copysign(std::pow(kEpsilon, kGamma), edge), 1e-6F);
  }
}

TEST(TerminalFunction, SlopeIsContinuousAtTheBlendRadius) {
  const TerminalFunction sig = configured();
  for (const float edge : {kEpsilon, -kEpsilon}) {
    const float inside = sig.slope(edge * (1.0F - kSide));
    const float outside = sig.slope(edge * (1.0F + kSide));
    // sig″ ≈ −50 on either side, so over 4e-6 the slope moves by ≈ 3e-4 of its ≈ 2.3.
    EXPECT_NEAR(inside, outside, 1e-3F) << "ξ = " << edge;
  }
}

TEST(TerminalFunction, ZeroGivesZeroValueAndTheFiniteBlendSlope) {
  const TerminalFunction sig = configured();
  const TerminalFunction::Sample at_zero = sig.evaluate(0.0F);
  EXPECT_FLOAT_EQ(at_zero.value, 0.0F);
  EXPECT_TRUE(std::isfinite(at_zero.slope));
  EXPECT_GT(at_zero.slope, 0.0F);
  EXPECT_NEAR(at_zero.slope, expectedL1(), 1e-6 * expectedL1());
}

TEST(TerminalFunction, ValueIsOddAndSlopeIsEven) {
  const TerminalFunction sig = configured();
  for (const float xi : {1e-6F, 0.005F, 0.0199F, 0.02F, 0.3F, 1.0F, 2.65F}) {
    EXPECT_FLOAT_EQ(sig.value(-xi), -sig.value(xi)) << "ξ = " << xi;
    EXPECT_FLOAT_EQ(sig.slope(-xi), sig.slope(xi)) << "ξ = " << xi;
  }
}

TEST(TerminalFunction, OutsideTheBlendItIsThePowerLaw) {
  const TerminalFunction sig = configured();
  for (const float xi : {0.02F, 0.05F, 0.3F, 1.0F, 2.65F, 40.0F}) {
    for (const float sign : {1.0F, -1.0F}) {
      const double magnitude = xi;
      const double value = std::pow(magnitude, static_cast<double>(kGamma));
      const double slope = static_cast<double>(kGamma) * std::pow(magnitude, kGamma - 1.0);
      const TerminalFunction::Sample s = sig.evaluate(sign * xi);
      EXPECT_NEAR(s.value, sign * value, 1e-6 * value) << "ξ = " << sign * xi;
      EXPECT_NEAR(s.slope, slope, 1e-6 * slope) << "ξ = " << sign * xi;
    }
  }
}

TEST(TerminalFunction, SlopeEqualsTheNumericalDerivativeOfTheValue) {
  const TerminalFunction sig = configured();
  for (const float xi : {-1.5F, -0.3F, -0.015F, -0.004F, 0.0F, 0.003F, 0.012F, 0.05F, 0.8F, 2.0F}) {
    const float h = 1e-3F * std::fmax(std::fabs(xi), kEpsilon);
    const float numeric = (sig.value(xi + h) - sig.value(xi - h)) / (2.0F * h);
    const float slope = sig.slope(xi);
    // float rounding of sig (≤ 1e-7) over 2h ≥ 4e-5 is ≤ 3e-3 of the slope; truncation is O(h²).
    EXPECT_NEAR(numeric, slope, 5e-3F * slope) << "ξ = " << xi;
  }
}

TEST(TerminalFunction, SlopeIsPositiveEverywhere) {
  const TerminalFunction sig = configured();
  for (int k = -300; k <= 300; ++k) {
    const float xi = static_cast<float>(k) * 1e-4F;  // spans the blend and beyond
    EXPECT_GT(sig.slope(xi), 0.0F) << "ξ = " << xi;
  }
}

TEST(TerminalFunction, HugeArgumentStaysFinite) {
  const TerminalFunction sig = configured();
  for (const float xi : {1e30F, -1e30F, std::numeric_limits<float>::max(), -std::numeric_limits<float>::max()}) {
    const TerminalFunction::Sample s = sig.evaluate(xi);
    EXPECT_TRUE(std::isfinite(s.value)) << "ξ = " << xi;
    EXPECT_TRUE(std::isfinite(s.slope)) << "ξ = " << xi;
    EXPECT_GE(s.slope, 0.0F) << "ξ = " << xi;
    EXPECT_EQ(std::signbit(s.value), std::signbit(xi)) << "ξ = " << xi;
  }
}

}  // namespace
}  // namespace funnelfc::control
