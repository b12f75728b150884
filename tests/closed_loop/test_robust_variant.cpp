// The robust variant of the law (docs/design.md, "Robust variants") on the paper run: ideal (paper_robust.toml)
// and on real sensors (paper_realistic_robust.toml). Targets: position RMS ≤ 5 mm over [45, 80) s, max |e/δ| < 0.9
// and no funnel event on the ideal run; ≤ 10 mm over [45, 80) s on the realistic one; SPEC §4 met on both, as the
// paper's law meets it. The scenarios are their base scenarios with variant = "robust", nothing else.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "funnelfc/control/robust_variant.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

const std::filesystem::path kScenarios = std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios";

RunMetrics flown(const char* name) { return runScenario(loadScenario(kScenarios / name), {}).metrics; }

void expectFunnelsHeld(const RunMetrics& m) {
  ASSERT_EQ(m.steps, 80'000U);
  for (std::size_t c = 0; c < 6; ++c) {
    EXPECT_LT(m.channels[c].max_funnel_ratio, 0.9) << kChannelNames[c];
    EXPECT_EQ(m.channels[c].funnel_events, 0U) << kChannelNames[c];
  }
  EXPECT_EQ(m.failsafe_steps, 0U);
  EXPECT_EQ(m.non_finite_steps, 0U);
  EXPECT_EQ(m.spec4Failures(), std::vector<std::string>{}) << "SPEC §4";
}

TEST(RobustVariant, TheIdealPaperRunHoldsEveryFunnelWithin5MillimetresAfterTheFault) {
  const RunMetrics robust = flown("paper_robust.toml");
  expectFunnelsHeld(robust);
  EXPECT_LE(robust.position_rms_post_fault_45_80, 0.005);
  // Against the paper's law on the same run: the standing offset is what the integral action removes.
  const RunMetrics paper = flown("paper.toml");
  EXPECT_LT(robust.position_rms_post_fault_45_80, 0.25 * paper.position_rms_post_fault_45_80);
}

TEST(RobustVariant, TheRealisticPaperRunStaysWithin10MillimetresAfterTheFault) {
  const RunMetrics robust = flown("paper_realistic_robust.toml");
  expectFunnelsHeld(robust);
  EXPECT_LE(robust.position_rms_post_fault_45_80, 0.010);
}

void expectTheRule(const char* variant, const char* base) {
  const control::ControllerConfig flown = loadScenario(kScenarios / variant).task.controller;
  const control::ControllerConfig rule = control::robustVariant(loadScenario(kScenarios / base).task.controller);
  for (unsigned ch = 0; ch < control::kChannelCount; ++ch) {
    EXPECT_EQ(flown.adaptation[ch].bias_rate, rule.adaptation[ch].bias_rate) << variant << " channel " << ch;
    EXPECT_EQ(flown.adaptation[ch].k_rate, rule.adaptation[ch].k_rate) << variant << " channel " << ch;
    EXPECT_EQ(flown.adaptation[ch].k_leak, rule.adaptation[ch].k_leak) << variant << " channel " << ch;
    EXPECT_EQ(flown.gains[ch].k_s, rule.gains[ch].k_s) << variant << " channel " << ch;
    EXPECT_EQ(flown.gains[ch].k_robust, rule.gains[ch].k_robust) << variant << " channel " << ch;
    EXPECT_EQ(flown.gains[ch].boundary, rule.gains[ch].boundary) << variant << " channel " << ch;
    EXPECT_EQ(flown.gains[ch].funnel.delta_inf, rule.gains[ch].funnel.delta_inf) << variant << " channel " << ch;
  }
  EXPECT_EQ(flown.measured_heading, rule.measured_heading);
  EXPECT_EQ(flown.yaw_rebase_rad, rule.yaw_rebase_rad);
  EXPECT_EQ(flown.yaw_return_rad_s, rule.yaw_return_rad_s);
  EXPECT_EQ(flown.limits.accel_from_thrust, rule.limits.accel_from_thrust);
  EXPECT_EQ(flown.limits.thrust_reserve, rule.limits.thrust_reserve);
  EXPECT_EQ(flown.limits.accel_max, rule.limits.accel_max);
  EXPECT_EQ(flown.filter_natural_frequency, rule.filter_natural_frequency);
}

TEST(RobustVariant, TheScenariosAreTheirBasesWithTheRuleAndNothingElse) {
  expectTheRule("paper_robust.toml", "paper.toml");
  expectTheRule("paper_realistic_robust.toml", "paper_realistic.toml");
  const Scenario robust = loadScenario(kScenarios / "paper_robust.toml");
  const Scenario paper = loadScenario(kScenarios / "paper.toml");
  EXPECT_EQ(robust.duration_s, paper.duration_s);
  EXPECT_EQ(robust.faults.steps.size(), paper.faults.steps.size());
  EXPECT_EQ(robust.task.trajectory.axes[0].amplitude, paper.task.trajectory.axes[0].amplitude);
}

}  // namespace
}  // namespace funnelfc::sim
