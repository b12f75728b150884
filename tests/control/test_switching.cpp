// Switching functions of the robust term, paper eq. (16): sign, sat with boundary layer φ, tanh.
#include "funnelfc/control/switching.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace funnelfc::control {
namespace {

constexpr float kWidth = 0.05F;  // boundary layer φ
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(Switching, SignGivesTheSignOfTheSurface) {
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sign, 2.0F, kWidth), 1.0F);
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sign, 1e-30F, kWidth), 1.0F);
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sign, -1e-30F, kWidth), -1.0F);
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sign, -7.0F, kWidth), -1.0F);
}

TEST(Switching, SignOfExactlyZeroIsZero) {
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sign, 0.0F, kWidth), 0.0F);
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sign, -0.0F, kWidth), 0.0F);
}

TEST(Switching, SatIsLinearInsideTheBoundaryLayer) {
  for (const float s : {-0.04F, -0.01F, 0.0F, 0.0125F, 0.025F, 0.049F}) {
    EXPECT_FLOAT_EQ(switchingFunction(Switching::Sat, s, kWidth), s / kWidth) << "s = " << s;
  }
}

TEST(Switching, SatSaturatesAtTheBoundaryLayerEdge) {
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sat, kWidth, kWidth), 1.0F);
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sat, -kWidth, kWidth), -1.0F);
  for (const float s : {0.0501F, 1.0F, 1e30F, std::numeric_limits<float>::infinity()}) {
    EXPECT_FLOAT_EQ(switchingFunction(Switching::Sat, s, kWidth), 1.0F) << "s = " << s;
    EXPECT_FLOAT_EQ(switchingFunction(Switching::Sat, -s, kWidth), -1.0F) << "s = " << -s;
  }
}

TEST(Switching, SatOfNaNGivesNoSwitchingAction) {
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Sat, kNaN, kWidth), 0.0F);
}

TEST(Switching, TanhIsTheHyperbolicTangentOfTheScaledSurface) {
  for (const float s : {-0.2F, -0.05F, -0.01F, 0.0F, 0.01F, 0.05F, 0.2F}) {
    EXPECT_NEAR(switchingFunction(Switching::Tanh, s, kWidth), std::tanh(static_cast<double>(s) / kWidth), 1e-6)
        << "s = " << s;
  }
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Tanh, 1e30F, kWidth), 1.0F);
  EXPECT_FLOAT_EQ(switchingFunction(Switching::Tanh, -1e30F, kWidth), -1.0F);
}

TEST(Switching, EveryKindStaysWithinPlusMinusOne) {
  for (const Switching kind : {Switching::Sign, Switching::Sat, Switching::Tanh}) {
    for (int k = -100; k <= 100; ++k) {
      const float s = static_cast<float>(k) * 0.003F;
      const float sw = switchingFunction(kind, s, kWidth);
      EXPECT_LE(std::fabs(sw), 1.0F) << "s = " << s;
      EXPECT_GE(sw * s, 0.0F) << "sw must share the sign of s = " << s;
    }
  }
}

}  // namespace
}  // namespace funnelfc::control
