// One PPC-NFTSMC channel: paper eqs. (11)–(16) in physical units, start checks and funnel-event recovery.
#include "funnelfc/control/channel_law.hpp"
#include "position_gains.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace funnelfc::control {
namespace {

constexpr float kDt = 1e-3F;             // 1 kHz control period [s]
constexpr float kSteadyState_s = 60.0F;  // 30 funnel time constants: δ = δ∞, δ̇ = δ̈ ≈ 0
constexpr float kDelta0 = fixtures::kPositionDelta0;
constexpr float kDeltaInf = fixtures::kPositionDeltaInf;
constexpr float kRefAccel = 1.7F;             // v̈_d
constexpr ChannelPlant kPlant{0.3F, 0.082F};  // f, 1/g (an attitude-like channel)
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// SPEC §3 starting gains of the x channel.
using fixtures::positionGains;

ChannelLaw startedLaw(ChannelSettings settings = {}, float e0 = 0.0F) {
  ChannelLaw law;
  law.configure(positionGains(), settings);
  EXPECT_EQ(law.start(0.0F, e0), StartResult::Ok);
  return law;
}

float feedForward() { return (kRefAccel - kPlant.drift) * kPlant.inverse_gain; }

TEST(ChannelLaw, ZeroErrorAtSteadyStateGivesPureFeedForward) {
  for (const Switching kind : {Switching::Sat, Switching::Tanh, Switching::Sign}) {
    ChannelSettings settings{};
    settings.switching = kind;
    ChannelLaw law = startedLaw(settings);
    ChannelStatus status{};
    const float u = law.update(kSteadyState_s, 0.0F, 0.0F, kRefAccel, kPlant, status);
    EXPECT_FLOAT_EQ(u, feedForward()) << "switching " << static_cast<int>(kind);
    EXPECT_FLOAT_EQ(status.command, u);
    EXPECT_FLOAT_EQ(status.surface, 0.0F);
    EXPECT_FLOAT_EQ(status.surface_phys, 0.0F);
    EXPECT_FLOAT_EQ(status.delta, kDeltaInf);
    EXPECT_FALSE(status.funnel_event);
  }
}

TEST(ChannelLaw, ZeroErrorGivesPureFeedForwardEvenWhileTheFunnelShrinks) {
  ChannelLaw law = startedLaw();
  ChannelStatus status{};
  for (const float t : {0.0F, 0.3F, 1.0F, 4.0F}) {
    EXPECT_FLOAT_EQ(law.update(t, 0.0F, 0.0F, kRefAccel, kPlant, status), feedForward()) << "t = " << t;
  }
}

/// SPEC §3 law in double precision, written from the formula independently of the firmware:
/// U = (1/g)[−f + v̈_d + 2żδ̇ + zδ̈ − 2δzż²/(1 − z²) − δ(1 − z²)(αξ̇ + βsig′(ξ)ξ̇ + k_s·S) − K·sat(S_phys/φ)].
struct ReferenceLaw {
  double command;
  double scale;  // Σ|terms|, for a tolerance relative to what the float code had to add up
};

ReferenceLaw referenceLaw(double t, double e, double e_dot) {
  const ChannelGains g = positionGains();
  const double l = g.funnel.rate;
  const double span = static_cast<double>(g.funnel.delta0) - static_cast<double>(g.funnel.delta_inf);
  const double delta = span * std::exp(-l * t) + static_cast<double>(g.funnel.delta_inf);
  const double delta_dot = -l * span * std::exp(-l * t);
  const double delta_ddot = l * l * span * std::exp(-l * t);
  const double z = e / delta;
  const double xi = std::atanh(z);
  const double z_dot = (e_dot - z * delta_dot) / delta;
  const double one_minus_z2 = 1.0 - z * z;
  const double xi_dot = z_dot / one_minus_z2;
  const double gamma = g.gamma;
  const double eps = ChannelSettings{}.epsilon;
  double sig = 0.0;
  double sig_slope = 0.0;
  if (std::fabs(xi) >= eps) {
    sig = std::copysign(std::pow(std::fabs(xi), gamma), xi);
    sig_slope = gamma * std::pow(std::fabs(xi), gamma - 1.0);
  } else {
    const double l1 = (2.0 - gamma) * std::pow(eps, gamma - 1.0);
    const double l2 = (gamma - 1.0) * std::pow(eps, gamma - 2.0);
    sig = l1 * xi + l2 * xi * std::fabs(xi);
    sig_slope = l1 + 2.0 * l2 * std::fabs(xi);
  }
  const double surface = xi_dot + g.alpha * xi + g.beta * sig;
  const double surface_phys = delta * one_minus_z2 * surface;
  const double sw = std::clamp(surface_phys / static_cast<double>(g.boundary), -1.0, 1.0);
  const double terms[] = {-static_cast<double>(kPlant.drift),
                          kRefAccel,
                          2.0 * z_dot * delta_dot,
                          z * delta_ddot,
                          -2.0 * delta * z * z_dot * z_dot / one_minus_z2,
                          -delta * one_minus_z2 * (g.alpha * xi_dot + g.beta * sig_slope * xi_dot + g.k_s * surface),
                          -static_cast<double>(g.k_robust) * sw};
  double sum = 0.0;
  double scale = 0.0;
  for (const double term : terms) {
    sum += term;
    scale += std::fabs(term);
  }
  return {sum * static_cast<double>(kPlant.inverse_gain), scale * static_cast<double>(kPlant.inverse_gain)};
}

TEST(ChannelLaw, CommandEqualsTheSpecLawWhileTheFunnelMoves) {
  struct Case {
    float t;
    float e;
    float e_dot;
  };
  // Shrinking funnel, both signs, large z, a ξ inside the terminal blend (|ξ| < ε) and one inside the
  // boundary layer (|S_phys| < φ).
  for (const Case c : {Case{0.5F, 0.3F, -0.2F}, Case{2.0F, -0.6F, 0.5F}, Case{1.0F, 1.1F, 0.4F},
                       Case{1.0F, 0.001F, 0.0F}, Case{kSteadyState_s, 0.002F, -0.001F}, Case{3.0F, -0.2F, -1.5F}}) {
    ChannelLaw law = startedLaw();
    ChannelStatus status{};
    const float u = law.update(c.t, c.e, c.e_dot, kRefAccel, kPlant, status);
    ASSERT_FALSE(status.funnel_event) << "t = " << c.t << ", e = " << c.e;
    const ReferenceLaw expected = referenceLaw(c.t, c.e, c.e_dot);
    // Float rounding of each term (a few ulps) plus that of δ, z, ξ feeding them: 2e-5 of Σ|terms|.
    EXPECT_NEAR(u, expected.command, 2e-5 * expected.scale) << "t = " << c.t << ", e = " << c.e << ", ė = " << c.e_dot;
  }
}

TEST(ChannelLaw, StartRefusesAnInitialErrorOnOrOutsideTheFunnel) {
  ChannelLaw law;
  law.configure(positionGains(), ChannelSettings{});
  for (const float e0 : {kDelta0, -kDelta0, 3.0F, -1e30F}) {
    EXPECT_EQ(law.start(0.0F, e0), StartResult::InitialErrorOutsideFunnel) << "e0 = " << e0;
  }
}

TEST(ChannelLaw, StartAcceptsAnInitialErrorInsideTheFunnel) {
  ChannelLaw law;
  law.configure(positionGains(), ChannelSettings{});
  for (const float e0 : {0.0F, 1.0F, -1.9F, std::nextafter(kDelta0, 0.0F)}) {
    EXPECT_EQ(law.start(0.0F, e0), StartResult::Ok) << "e0 = " << e0;
  }
}

TEST(ChannelLaw, StartRefusesANonFiniteInitialError) {
  ChannelSettings widening{};
  widening.widen_initial_funnel = true;
  for (const ChannelSettings& settings : {ChannelSettings{}, widening}) {
    ChannelLaw law;
    law.configure(positionGains(), settings);
    EXPECT_EQ(law.start(0.0F, kNaN), StartResult::NonFiniteError);
    EXPECT_EQ(law.start(0.0F, std::numeric_limits<float>::infinity()), StartResult::NonFiniteError);
  }
}

TEST(ChannelLaw, WideningStartsTheFunnelAtOnePointTwoTimesTheInitialError) {
  // GIVEN widening on and an initial error beyond δ0
  ChannelSettings settings{};
  settings.widen_initial_funnel = true;
  constexpr float kStart_s = 2.0F;
  constexpr float kInitialError = -3.0F;
  ChannelLaw law;
  law.configure(positionGains(), settings);
  // WHEN the channel starts and runs its first update
  ASSERT_EQ(law.start(kStart_s, kInitialError), StartResult::Ok);
  ChannelStatus status{};
  const float u = law.update(kStart_s, kInitialError, 0.0F, 0.0F, ChannelPlant{}, status);
  // THEN δ(t0) = 1.2·|e(0)|, the error sits at z = 1/1.2 and nothing is an event
  EXPECT_FLOAT_EQ(status.delta, 1.2F * std::fabs(kInitialError));
  EXPECT_FLOAT_EQ(status.ratio, kInitialError / (1.2F * std::fabs(kInitialError)));
  EXPECT_FALSE(status.funnel_event);
  EXPECT_TRUE(std::isfinite(u));
}

TEST(ChannelLaw, WideningKeepsTheConfiguredFunnelWhenTheErrorIsInside) {
  ChannelSettings settings{};
  settings.widen_initial_funnel = true;
  ChannelLaw law = startedLaw(settings, 0.5F);
  ChannelStatus status{};
  (void)law.update(0.0F, 0.5F, 0.0F, 0.0F, ChannelPlant{}, status);
  EXPECT_FLOAT_EQ(status.delta, kDelta0);
}

TEST(ChannelLaw, FunnelEventIsCountedOnceAndTheFunnelReWidenedToTheRecoveryRatio) {
  // GIVEN a channel whose funnel has shrunk to ≈ 0.063 by t = 10 s
  const ChannelSettings settings{};
  ChannelLaw law = startedLaw(settings);
  constexpr float kEvent_s = 10.0F;
  constexpr float kError = 0.5F;  // far outside δ(10 s)
  ChannelStatus status{};
  // WHEN the error jumps beyond the guard
  const float u = law.update(kEvent_s, kError, 0.0F, kRefAccel, kPlant, status);
  // THEN the event is reported, the funnel restarts so that |z| = recovery_ratio and the output is finite
  EXPECT_TRUE(status.funnel_event);
  EXPECT_EQ(status.funnel_events, 1U);
  EXPECT_FLOAT_EQ(status.ratio, settings.recovery_ratio);
  EXPECT_FLOAT_EQ(status.delta, kError / settings.recovery_ratio);
  EXPECT_TRUE(std::isfinite(u));
  // AND the same error on the following periods is inside the re-widened funnel: no further event
  for (int k = 1; k <= 100; ++k) {
    const float next = law.update(kEvent_s + static_cast<float>(k) * kDt, kError, 0.0F, kRefAccel, kPlant, status);
    EXPECT_FALSE(status.funnel_event) << "step " << k;
    EXPECT_TRUE(std::isfinite(next)) << "step " << k;
  }
  EXPECT_EQ(status.funnel_events, 1U);
}

TEST(ChannelLaw, ErrorExactlyOnTheFunnelEdgeIsAnEvent) {
  ChannelLaw law = startedLaw();
  ChannelStatus status{};
  const float u = law.update(kSteadyState_s, kDeltaInf, 0.0F, kRefAccel, kPlant, status);
  EXPECT_TRUE(status.funnel_event);
  EXPECT_EQ(status.funnel_events, 1U);
  EXPECT_LT(std::fabs(status.ratio), ChannelSettings{}.funnel_guard);
  EXPECT_TRUE(std::isfinite(u));
}

TEST(ChannelLaw, CommandOpposesTheError) {
  constexpr float kErrorScale = 0.4F;  // e = ±0.4·δ(t)
  for (const float t : {0.0F, 1.0F, 5.0F, kSteadyState_s}) {
    for (const float sign : {1.0F, -1.0F}) {
      ChannelLaw law = startedLaw();
      ChannelStatus status{};
      (void)law.update(t, 0.0F, 0.0F, kRefAccel, kPlant, status);
      const float e = sign * kErrorScale * status.delta;
      const float correction = law.update(t, e, 0.0F, kRefAccel, kPlant, status) - feedForward();
      EXPECT_LT(sign * correction, 0.0F) << "t = " << t << ", e = " << e;
    }
  }
}

TEST(ChannelLaw, CommandOpposesTheErrorRate) {
  constexpr float kErrorRate = 0.2F;
  for (const float sign : {1.0F, -1.0F}) {
    ChannelLaw law = startedLaw();
    ChannelStatus status{};
    const float correction =
        law.update(kSteadyState_s, 0.0F, sign * kErrorRate, kRefAccel, kPlant, status) - feedForward();
    EXPECT_LT(sign * correction, 0.0F) << "ė = " << sign * kErrorRate;
  }
}

TEST(ChannelLaw, LargeErrorNearTheEdgeGivesAFiniteCommand) {
  for (const float t : {0.0F, 2.0F, kSteadyState_s}) {
    for (const float e_dot : {0.0F, 10.0F, -10.0F}) {
      ChannelLaw law = startedLaw();
      ChannelStatus status{};
      (void)law.update(t, 0.0F, 0.0F, 0.0F, kPlant, status);
      const float e = 0.989F * status.delta;  // just inside the 0.99 guard
      const float u = law.update(t, e, e_dot, kRefAccel, kPlant, status);
      EXPECT_FALSE(status.funnel_event) << "t = " << t;
      EXPECT_TRUE(std::isfinite(u)) << "t = " << t << ", ė = " << e_dot;
      EXPECT_TRUE(std::isfinite(status.surface_phys));
    }
  }
}

TEST(ChannelLaw, NaNErrorGivesANaNCommandAndNoEventSoTheTaskCatchesIt) {
  ChannelLaw law = startedLaw();
  ChannelStatus status{};
  const float u = law.update(1.0F, kNaN, 0.0F, kRefAccel, kPlant, status);
  EXPECT_TRUE(std::isnan(u));
  EXPECT_FALSE(status.funnel_event);
  EXPECT_EQ(status.funnel_events, 0U);
  // The next finite error is handled normally: nothing of the NaN stayed in the law.
  const float v = law.update(1.001F, 0.01F, 0.0F, kRefAccel, kPlant, status);
  EXPECT_TRUE(std::isfinite(v));
}

TEST(ChannelLaw, RestartClearsTheEventCount) {
  ChannelLaw law = startedLaw();
  ChannelStatus status{};
  (void)law.update(kSteadyState_s, 1.0F, 0.0F, 0.0F, kPlant, status);
  ASSERT_EQ(status.funnel_events, 1U);
  ASSERT_EQ(law.start(kSteadyState_s, 0.0F), StartResult::Ok);
  (void)law.update(kSteadyState_s, 0.0F, 0.0F, 0.0F, kPlant, status);
  EXPECT_EQ(status.funnel_events, 0U);
}

// ---- LawInput::Raw: the same NFTSMC law on e itself (controller kind "nftsmc") ----

ChannelLaw startedRawLaw(ChannelSettings settings = {}) {
  ChannelLaw law;
  law.configure(positionGains(), settings, LawInput::Raw);
  EXPECT_EQ(law.start(0.0F, 0.0F), StartResult::Ok);
  return law;
}

TEST(ChannelLawRaw, ZeroErrorGivesPureFeedForwardWhileTheFunnelShrinks) {
  ChannelLaw law = startedRawLaw();
  ChannelStatus status{};
  for (const float t : {0.0F, 0.5F, 3.0F, kSteadyState_s}) {
    const float u = law.update(t, 0.0F, 0.0F, kRefAccel, kPlant, status);
    EXPECT_FLOAT_EQ(u, feedForward()) << "t = " << t;  // no funnel motion terms without the transform
    EXPECT_FLOAT_EQ(status.surface, 0.0F);
  }
}

TEST(ChannelLawRaw, CommandIsTheSurfaceLawOnTheErrorItself) {
  ChannelLaw law = startedRawLaw();
  const ChannelGains g = positionGains();
  TerminalFunction terminal;
  terminal.configure(g.gamma, ChannelSettings{}.epsilon);
  for (const float e : {-0.3F, -0.01F, 0.004F, 0.2F}) {
    for (const float e_dot : {-0.5F, 0.0F, 0.7F}) {
      ChannelStatus status{};
      const float u = law.update(1.5F, e, e_dot, kRefAccel, kPlant, status);
      const TerminalFunction::Sample sig = terminal.evaluate(e);
      const float s = e_dot + g.alpha * e + g.beta * sig.value;
      const float sw = std::clamp(s / g.boundary, -1.0F, 1.0F);
      const float expected =
          (-kPlant.drift + kRefAccel - (g.alpha * e_dot + g.beta * sig.slope * e_dot + g.k_s * s) - g.k_robust * sw) *
          kPlant.inverse_gain;
      EXPECT_NEAR(u, expected, 1e-5F * std::max(1.0F, std::fabs(expected))) << "e " << e << " e_dot " << e_dot;
      EXPECT_FLOAT_EQ(status.surface, s);
      EXPECT_FLOAT_EQ(status.surface_phys, s);  // no δ(1 − z²) scale: S is already in channel units
      EXPECT_FLOAT_EQ(status.xi, e);
    }
  }
}

TEST(ChannelLawRaw, TheFunnelStillMonitorsAndAnErrorBeyondItIsAnEventWithALinearCommand) {
  // GIVEN the raw law at steady state (δ = δ∞ = 0.05)
  ChannelLaw law = startedRawLaw();
  ChannelStatus status{};
  // WHEN the error is ten times the funnel
  const float big = law.update(kSteadyState_s, 0.5F, 0.0F, kRefAccel, kPlant, status);
  // THEN the event is counted and the funnel re-widened as for the transformed law
  EXPECT_TRUE(status.funnel_event);
  EXPECT_EQ(status.funnel_events, 1U);
  EXPECT_FLOAT_EQ(status.ratio, ChannelSettings{}.recovery_ratio);
  // AND the command does not blow up near the edge: twice the error gives about twice the linear part
  ChannelLaw twin = startedRawLaw();
  ChannelStatus twin_status{};
  const float bigger = twin.update(kSteadyState_s, 1.0F, 0.0F, kRefAccel, kPlant, twin_status);
  EXPECT_TRUE(std::isfinite(big));
  EXPECT_LT(std::fabs(bigger - feedForward()), 2.5F * std::fabs(big - feedForward()));
  EXPECT_GT(std::fabs(bigger - feedForward()), 1.5F * std::fabs(big - feedForward()));
}

TEST(ChannelLawRaw, NaNErrorGivesANaNCommandSoTheTaskCatchesIt) {
  ChannelLaw law = startedRawLaw();
  ChannelStatus status{};
  EXPECT_TRUE(std::isnan(law.update(1.0F, kNaN, 0.0F, kRefAccel, kPlant, status)));
  EXPECT_FALSE(status.funnel_event);
}

TEST(ChannelLawMonitor, MonitorCountsEventsLikeTheLawAndLeavesTheCommandAlone) {
  ChannelLaw monitored = startedLaw();
  ChannelLaw controlling = startedLaw();
  ChannelStatus a{};
  ChannelStatus b{};
  a.command = 42.0F;
  for (int k = 0; k < 2000; ++k) {
    const float t = static_cast<float>(k) * kDt;
    const float e = 0.3F * std::sin(3.0F * t) + (k == 1500 ? 1.5F : 0.0F);  // one spike beyond the funnel
    monitored.monitor(t, e, 0.0F, a);
    (void)controlling.update(t, e, 0.0F, kRefAccel, kPlant, b);
    ASSERT_EQ(a.funnel_event, b.funnel_event) << "step " << k;
    ASSERT_FLOAT_EQ(a.delta, b.delta) << "step " << k;
    ASSERT_FLOAT_EQ(a.ratio, b.ratio) << "step " << k;
  }
  EXPECT_GE(a.funnel_events, 1U);
  EXPECT_EQ(a.funnel_events, b.funnel_events);
  EXPECT_FLOAT_EQ(a.command, 42.0F);
  EXPECT_FLOAT_EQ(a.surface, 0.0F);
}

}  // namespace
}  // namespace funnelfc::control
