// The paper run on real sensors (sim_host/scenarios/paper_realistic.toml): the on-board estimator on a simulated
// ICM-42688-P and a motion-capture fix, a rigid-body plant with motor lag and 5 % mismatch. The bar: no funnel
// event, max |e/δ| < 0.9 on all six channels (true errors), no failsafe, position RMS ≤ 5 mm over [10, 40) s and
// ≤ 30 mm over [45, 80) s, estimated attitude error RMS ≤ 0.5°.

#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

const std::filesystem::path kRealistic =
    std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper_realistic.toml";

constexpr double kMaxFunnelRatio = 0.9;
constexpr double kNominalRmsM = 0.005;
constexpr double kPostFaultRmsM = 0.030;
constexpr double kAttitudeErrorRmsRad = 0.5 * std::numbers::pi / 180.0;

RunMetrics run(const Scenario& sc) { return runScenario(sc, {}).metrics; }

const RunMetrics& realisticRun() {
  static const RunMetrics metrics = run(loadScenario(kRealistic));
  return metrics;
}

void expectTheBar(const RunMetrics& m) {
  ASSERT_EQ(m.steps, 80'000U);
  for (std::size_t c = 0; c < 6; ++c) {
    EXPECT_LT(m.channels[c].max_funnel_ratio, kMaxFunnelRatio) << kChannelNames[c];
    EXPECT_EQ(m.channels[c].funnel_events, 0U) << kChannelNames[c];
  }
  EXPECT_EQ(m.failsafe_steps, 0U);
  EXPECT_EQ(m.non_finite_steps, 0U);
  EXPECT_LE(m.position_rms_nominal_10_40, kNominalRmsM);
  EXPECT_LE(m.position_rms_post_fault_45_80, kPostFaultRmsM);
  ASSERT_TRUE(m.estimation.has_value());
  EXPECT_LE(m.estimation->attitude_error_rms_rad, kAttitudeErrorRmsRad);
  EXPECT_EQ(m.estimation->steps, 80'000U);
}

TEST(RealisticScenario, HoldsEveryFunnelOnTheEstimateThroughFaultsMotorLagAndMismatch) {
  const Scenario sc = loadScenario(kRealistic);
  ASSERT_EQ(sc.plant_model, PlantModel::RigidBody);
  ASSERT_EQ(sc.task.state_source, task::StateSource::Estimator);
  expectTheBar(realisticRun());
}

TEST(RealisticScenario, TheEstimateFusesEveryFixAndFollowsTheTruth) {
  const RunMetrics& m = realisticRun();
  ASSERT_TRUE(m.estimation.has_value());
  // 100 Hz for 80 s, the last fix still in flight (10 ms latency) when the run ends.
  EXPECT_GE(m.estimation->fixes_delivered, 7'990U);
  EXPECT_EQ(m.estimation->fused_fixes, m.estimation->fixes_delivered);
  EXPECT_EQ(m.estimation->rejected_fixes, 0U);
  EXPECT_LT(m.estimation->position_error_rms_m, 1e-3);  // the fix's σ is 0.5 mm
  EXPECT_LT(m.estimation->velocity_error_rms_m_s, 0.01);
}

TEST(RealisticScenario, TheSameSeedFliesTheSameRunBitForBitAndAnotherSeedOtherNoise) {
  const Scenario sc = loadScenario(kRealistic);
  Scenario other = sc;
  other.sensors.seed = 2;
  const RunMetrics again = run(sc);
  const RunMetrics reseeded = run(other);
  EXPECT_EQ(again.control_output_hash, realisticRun().control_output_hash);
  EXPECT_NE(reseeded.control_output_hash, realisticRun().control_output_hash);
  expectTheBar(reseeded);
}

TEST(RealisticScenario, TheIdealPathIsUnchangedByTheNewInputs) {
  // The paper run on the true state: its control outputs' hash pins the chain's arithmetic. 0xb6d82ca4b643d2ee from
  // the onset fix (docs/estimation.md) until the chain stepped its funnels and references from anchors and took
  // its own atanh and a six-check mixer (firmware/app/README.md, "Cost of the chain"): the last bits moved, the
  // SPEC §4 metrics did not beyond their fourth digit.
  const RunMetrics m = run(loadScenario(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml"));
  EXPECT_EQ(m.control_output_hash, 0x19a4e2ecaed276b4ULL);
  EXPECT_FALSE(m.estimation.has_value());
}

}  // namespace
}  // namespace funnelfc::sim
