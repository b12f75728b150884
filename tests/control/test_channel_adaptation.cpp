// Beyond the paper: what one channel learns in flight (ChannelAdaptation) — integral action on the load and the
// adaptive robust gain, their anti-windup, bounds and hostile inputs. Closed loops are the channel's own dynamics
// ë = U + D (f = 0, g = 1, a position channel), integrated at the control rate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "funnelfc/control/channel_law.hpp"
#include "position_gains.hpp"

namespace funnelfc::control {
namespace {

constexpr float kDt = 1e-3F;
constexpr ChannelPlant kUnit{0.0F, 1.0F};
constexpr float kAuthority = 3.0F;  // |U| limit of the channel [m/s²]
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

using fixtures::positionGains;

/// An integral rate at a quarter of critical damping (docs/design.md, "Robust variants"): (k_s + K/φ)²/16.
ChannelAdaptation integral() {
  ChannelAdaptation a{};
  const ChannelGains g = positionGains();
  const float k = g.k_s + g.k_robust / g.boundary;
  a.bias_rate = k * k / 16.0F;
  return a;
}

ChannelAdaptation adaptiveK(float rate = 20.0F) {
  ChannelAdaptation a{};
  a.k_rate = rate;
  a.k_leak = 0.5F;
  return a;
}

/// A closed loop of one channel under a load that may change with time.
struct Loop {
  ChannelLaw law;
  float e = 0.0F;
  float e_dot = 0.0F;
  float t = 0.0F;
  ChannelStatus status{};
  std::uint32_t events_after_start = 0;
  float max_gain = 0.0F;

  Loop(const ChannelAdaptation& a, float e0 = 0.0F, LawInput input = LawInput::Transformed) : e(e0) {
    law.configure(positionGains(), ChannelSettings{}, input, a, kAuthority);
    EXPECT_EQ(law.start(0.0F, e0), StartResult::Ok);
  }
  template <class Load>
  void fly(float seconds, Load load) {
    const auto steps = static_cast<int>(seconds / kDt + 0.5F);
    for (int i = 0; i < steps; ++i) {
      const float u = std::clamp(law.update(t, e, e_dot, 0.0F, kUnit, status), -kAuthority, kAuthority);
      events_after_start += status.funnel_event ? 1U : 0U;
      max_gain = std::max(max_gain, status.robust_gain);
      e_dot += (u + load(t)) * kDt;
      e += e_dot * kDt;
      t += kDt;
    }
  }
};

TEST(ChannelAdaptation, IntegralActionRemovesTheStandingOffsetOfAConstantLoad) {
  constexpr float kLoad = 0.3F;  // below K: the paper's law holds it with an offset inside its boundary layer
  auto load = [](float) { return kLoad; };
  Loop paper(ChannelAdaptation{});
  paper.fly(60.0F, load);
  Loop learning(integral());
  learning.fly(60.0F, load);
  EXPECT_GT(std::fabs(paper.e), 1e-3F) << "the paper's law leaves an offset (the reason for the variant)";
  EXPECT_LT(std::fabs(learning.e), 2e-5F);
  EXPECT_NEAR(learning.status.load, kLoad, 0.01F * kLoad) << "d̂ carries the load (U = … − d̂)";
  EXPECT_EQ(learning.events_after_start, 0U);
  EXPECT_FLOAT_EQ(paper.status.load, 0.0F);
}

TEST(ChannelAdaptation, TheRawLawLearnsTheLoadToo) {
  auto load = [](float) { return 0.3F; };
  Loop raw(integral(), 0.0F, LawInput::Raw);
  raw.fly(60.0F, load);
  EXPECT_LT(std::fabs(raw.e), 2e-5F);
  EXPECT_NEAR(raw.status.load, 0.3F, 0.003F);
}

TEST(ChannelAdaptation, NothingIsLearnedOutsideTheBoundaryLayer) {
  ChannelLaw law;
  law.configure(positionGains(), ChannelSettings{}, LawInput::Transformed, integral(), kAuthority);
  ASSERT_EQ(law.start(0.0F, 0.0F), StartResult::Ok);
  ChannelStatus status{};
  for (int i = 0; i < 1000; ++i) {
    (void)law.update(static_cast<float>(i) * kDt, 1.0F, 0.0F, 0.0F, kUnit, status);  // δ·S far beyond φ
  }
  EXPECT_FLOAT_EQ(status.load, 0.0F);
}

TEST(ChannelAdaptation, HoldFreezesTheLearning) {
  ChannelLaw law;
  law.configure(positionGains(), ChannelSettings{}, LawInput::Transformed, integral(), kAuthority);
  ASSERT_EQ(law.start(0.0F, 0.0F), StartResult::Ok);
  ChannelStatus status{};
  for (int i = 0; i < 1000; ++i) {
    (void)law.update(static_cast<float>(i) * kDt, 0.01F, 0.0F, 0.0F, kUnit, status, /*hold=*/true);
  }
  EXPECT_FLOAT_EQ(status.load, 0.0F);
  // Released, the same error inside the layer is learned from.
  for (int i = 1000; i < 1100; ++i) {
    (void)law.update(static_cast<float>(i) * kDt, 0.01F, 0.0F, 0.0F, kUnit, status);
  }
  EXPECT_GT(status.load, 0.0F);
}

TEST(ChannelAdaptation, TheLearnedLoadNeverExceedsTheAuthority) {
  ChannelLaw law;
  ChannelAdaptation a = integral();
  a.bias_rate = 1e6F;  // as fast as a file may ask
  law.configure(positionGains(), ChannelSettings{}, LawInput::Transformed, a, kAuthority);
  ASSERT_EQ(law.start(0.0F, 0.0F), StartResult::Ok);
  ChannelStatus status{};
  float u = 0.0F;
  for (int i = 0; i < 5000; ++i) {
    u = law.update(60.0F + static_cast<float>(i) * kDt, -0.01F, 0.0F, 0.0F, kUnit, status);
  }
  ASSERT_TRUE(std::isfinite(u));
  (void)law.update(65.0F, -0.01F, 0.0F, 0.0F, kUnit, status);
  EXPECT_FLOAT_EQ(status.load, -kAuthority);
}

TEST(ChannelAdaptation, AdaptiveGainHoldsALoadAboveKAndLeaksBack) {
  constexpr float kLoad = 1.2F;  // above K = 0.5 from t = 40 s: the paper's law keeps reaching its funnel
  auto load = [](float t) { return t < 40.0F ? 0.0F : kLoad; };
  Loop paper(ChannelAdaptation{});
  paper.fly(60.0F, load);
  Loop adaptive(adaptiveK());
  adaptive.fly(60.0F, load);
  ASSERT_GT(paper.events_after_start, 10U) << "the load must be one the static K cannot hold";
  // K̂ alone: it grows beyond the load, bounded, and the funnel is reached far less often. It does not remove the
  // events: holding d with K̂·sat(S_phys/φ) needs S_phys = φ·d/K̂, which the funnel's (1 − z²) puts near its edge.
  EXPECT_LT(adaptive.events_after_start, paper.events_after_start / 3U);
  EXPECT_GT(adaptive.max_gain, kLoad);
  EXPECT_LE(adaptive.max_gain, kAuthority);
  EXPECT_LT(std::fabs(adaptive.e), 0.05F) << "inside δ∞";
  // With integral action the load goes to d̂ and K̂ only covers the step: no event after the onset.
  ChannelAdaptation both = integral();
  both.k_rate = adaptiveK().k_rate;
  Loop robust(both);
  robust.fly(45.0F, load);
  const std::uint32_t onset = robust.events_after_start;
  robust.fly(15.0F, load);
  EXPECT_LE(onset, adaptive.events_after_start);
  EXPECT_EQ(robust.events_after_start, onset) << "no event after 45 s";
  EXPECT_LT(std::fabs(robust.e), 1e-3F);
  // Fast enough, K̂ alone holds the step from its first instant.
  Loop fast(adaptiveK(400.0F));
  fast.fly(60.0F, load);
  EXPECT_EQ(fast.events_after_start, 0U);
  // The load gone, K̂ leaks back to K (σ = 0.5/s: e^-10 of the excess after 20 s).
  adaptive.fly(20.0F, [](float) { return 0.0F; });
  EXPECT_NEAR(adaptive.status.robust_gain, positionGains().k_robust, 1e-3F);
}

TEST(ChannelAdaptation, AConvergingReachingPhaseLeavesKAlone) {
  Loop loop(adaptiveK(), 1.5F);  // a large initial error inside δ0 = 2, no load: the reaching law converges
  loop.fly(20.0F, [](float) { return 0.0F; });
  EXPECT_LT(std::fabs(loop.e), 1e-3F);
  EXPECT_LT(loop.max_gain, 1.05F * positionGains().k_robust);
}

TEST(ChannelAdaptation, ANonFiniteErrorLearnsNothingAndLeavesNothingBehind) {
  Loop loop(integral());
  loop.fly(10.0F, [](float) { return 0.3F; });
  const float learned = loop.status.load;
  ASSERT_NE(learned, 0.0F);
  ChannelStatus status{};
  (void)loop.law.update(loop.t, kNaN, kNaN, 0.0F, kUnit, status);
  const float u = loop.law.update(loop.t + kDt, loop.e, loop.e_dot, 0.0F, kUnit, status);
  EXPECT_TRUE(std::isfinite(u));
  EXPECT_TRUE(std::isfinite(status.load));
  EXPECT_NEAR(status.load, learned, 1e-3F);
}

TEST(ChannelAdaptation, ZeroRatesFlyThePaperLawBitForBit) {
  ChannelLaw paper;
  paper.configure(positionGains(), ChannelSettings{});
  ChannelLaw off;
  ChannelAdaptation zero{};
  zero.k_leak = 3.0F;  // ignored while the rates are 0
  off.configure(positionGains(), ChannelSettings{}, LawInput::Transformed, zero, kAuthority);
  ASSERT_EQ(paper.start(0.0F, 0.4F), StartResult::Ok);
  ASSERT_EQ(off.start(0.0F, 0.4F), StartResult::Ok);
  ChannelStatus a{};
  ChannelStatus b{};
  const float errors[] = {0.4F, 0.0F, -1.9F, 3.0F, 1e-30F, -0.049F, 0.02F, kNaN, 0.01F};
  float t = 0.0F;
  for (const float e : errors) {
    const float ua = paper.update(t, e, 0.5F * e, 0.2F, kUnit, a);
    const float ub = off.update(t, e, 0.5F * e, 0.2F, kUnit, b, true);
    EXPECT_EQ(std::isnan(ua), std::isnan(ub));
    if (!std::isnan(ua)) {
      EXPECT_EQ(ua, ub) << "e = " << e;
    }
    EXPECT_EQ(b.load, 0.0F);
    EXPECT_EQ(b.robust_gain, positionGains().k_robust);
    t += 0.5F;
  }
}

TEST(ChannelAdaptation, RestartKeepsWhatWasLearnedArmingClearsIt) {
  Loop loop(integral());
  loop.fly(20.0F, [](float) { return 0.3F; });
  ASSERT_GT(loop.status.load, 0.2F);
  ASSERT_EQ(loop.law.start(loop.t, loop.e, FunnelStart::Restart), StartResult::Ok);
  ChannelStatus status{};
  (void)loop.law.update(loop.t, loop.e, loop.e_dot, 0.0F, kUnit, status);
  EXPECT_GT(status.load, 0.2F);
  ASSERT_EQ(loop.law.start(loop.t, 0.0F), StartResult::Ok);
  (void)loop.law.update(loop.t, 0.0F, 0.0F, 0.0F, kUnit, status);
  EXPECT_EQ(status.load, 0.0F);
}

}  // namespace
}  // namespace funnelfc::control
