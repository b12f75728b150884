// The paper's reference run (SPEC §4) in lockstep SITL, and its variants.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

const std::filesystem::path kPaper = std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml";

// SPEC §4 bounds.
constexpr double kMaxFunnelRatio = 0.9;
constexpr double kNominalRmsM = 0.005;
constexpr double kPostFaultRmsM = 0.025;
constexpr double kMaxErrorAfterFaultM = 0.05;

RunMetrics run(const RunOptions& options = {}, const Scenario& scenario = loadScenario(kPaper)) {
  return runScenario(scenario, options).metrics;
}

/// One run of the default paper scenario, shared by the tests that read its metrics.
const RunMetrics& paperRun() {
  static const RunMetrics metrics = run();
  return metrics;
}

void expectEveryChannelInsideItsFunnel(const RunMetrics& m) {
  for (std::size_t c = 0; c < 6; ++c) {
    EXPECT_LT(m.channels[c].max_funnel_ratio, kMaxFunnelRatio) << kChannelNames[c];
    EXPECT_EQ(m.channels[c].funnel_events, 0U) << kChannelNames[c];
  }
}

TEST(PaperScenario, ErrorStaysInsideFunnelOnAllSixChannelsThroughRotorFaultAndDisturbance) {
  const RunMetrics& m = paperRun();
  ASSERT_EQ(m.steps, 80'000U);
  expectEveryChannelInsideItsFunnel(m);
  EXPECT_EQ(m.funnel_events, 0U);
}

TEST(PaperScenario, TracksWithinFiveMillimetresBeforeTheFault) {
  EXPECT_LE(paperRun().position_rms_nominal_10_40, kNominalRmsM);
}

TEST(PaperScenario, TracksWithinTwentyFiveMillimetresAfterTheFault) {
  EXPECT_LE(paperRun().position_rms_post_fault_45_80, kPostFaultRmsM);
  EXPECT_LE(paperRun().position_max_error_after_fault, kMaxErrorAfterFaultM);
}

TEST(PaperScenario, NeverProducesNaNOrCommandsOutsideTheRotorRange) {
  const RunMetrics& m = paperRun();
  EXPECT_EQ(m.non_finite_steps, 0U);
  EXPECT_EQ(m.failsafe_steps, 0U);
  EXPECT_GE(m.motor_command_min, 0.0);
  EXPECT_LE(m.motor_command_max, 1.0);
  EXPECT_TRUE(m.spec4Failures().empty());
}

TEST(PaperScenario, FaultActuallyDisturbsTheVehicle) {
  // The faulted run must differ from the clean one: otherwise the criteria above prove nothing.
  RunOptions clean;
  clean.faults = false;
  clean.disturbances = false;
  const RunMetrics nominal = run(clean);
  EXPECT_LT(nominal.position_rms_post_fault_45_80, 0.1 * paperRun().position_rms_post_fault_45_80);
  EXPECT_GT(paperRun().channels[3].rms_error, nominal.channels[3].rms_error);
  expectEveryChannelInsideItsFunnel(nominal);
}

TEST(PaperScenario, RotorFaultAloneIsRejected) {
  RunOptions faults_only;
  faults_only.disturbances = false;
  const RunMetrics m = run(faults_only);
  expectEveryChannelInsideItsFunnel(m);
  EXPECT_LE(m.position_rms_post_fault_45_80, kPostFaultRmsM);
  EXPECT_LE(m.position_max_error_after_fault, kMaxErrorAfterFaultM);
  EXPECT_EQ(m.non_finite_steps, 0U);
}

TEST(PaperScenario, DisturbanceAloneIsRejected) {
  RunOptions disturbance_only;
  disturbance_only.faults = false;
  const RunMetrics m = run(disturbance_only);
  expectEveryChannelInsideItsFunnel(m);
  EXPECT_LE(m.position_rms_post_fault_45_80, kPostFaultRmsM);
  EXPECT_LE(m.position_max_error_after_fault, kMaxErrorAfterFaultM);
  EXPECT_EQ(m.non_finite_steps, 0U);
}

TEST(PaperScenario, SignSwitchingChattersMoreThanTheBoundaryLayerAndStaysFinite) {
  // SPEC §3: the paper's pure sign chatters at 1 kHz; the project measures it rather than hiding it.
  RunOptions sign;
  sign.switching = control::Switching::Sign;
  const RunMetrics m = run(sign);
  for (std::size_t i = 0; i < kOutputNames.size(); ++i) {
    EXPECT_GT(m.chattering_iadu[i], paperRun().chattering_iadu[i]) << kOutputNames[i];
  }
  EXPECT_EQ(m.non_finite_steps, 0U);  // funnel events are caught and recovered, never NaN
  EXPECT_GE(m.motor_command_min, 0.0);
  EXPECT_LE(m.motor_command_max, 1.0);
}

TEST(PaperScenario, PlantSubstepsHaveConvergedAtTheDefault) {
  // The default substep count must not change the result: compare with four times as many.
  Scenario fine = loadScenario(kPaper);
  fine.plant_substeps *= 4;
  const RunMetrics m = run({}, fine);
  EXPECT_NEAR(m.position_rms_nominal_10_40, paperRun().position_rms_nominal_10_40, 1e-7);
  EXPECT_NEAR(m.position_rms_post_fault_45_80, paperRun().position_rms_post_fault_45_80, 1e-7);
  EXPECT_NEAR(m.position_max_error_after_fault, paperRun().position_max_error_after_fault, 1e-7);
}

TEST(PaperScenario, SameInputsGiveTheSameMetrics) {
  const RunMetrics again = run();
  EXPECT_EQ(again.position_rms_post_fault_45_80, paperRun().position_rms_post_fault_45_80);
  EXPECT_EQ(again.chattering_iadu, paperRun().chattering_iadu);
}

TEST(PaperScenario, MetricsJsonHoldsTheSpecKeys) {
  const nlohmann::json j = paperRun().toJson();
  for (const char* key : {"scenario", "duration_s", "control_rate_hz", "position_max_error_after_fault_m",
                          "recovery_time_s", "chattering_iadu", "saturated_steps", "wall_time_s", "realtime_factor"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* ch : kChannelNames) {
    for (const char* key : {"max_funnel_ratio", "funnel_events", "rms_error"}) {
      EXPECT_TRUE(j["channels"][ch].contains(key)) << ch << "." << key;
    }
  }
  EXPECT_TRUE(j["position_rms_m"].contains("nominal_10_40"));
  EXPECT_TRUE(j["position_rms_m"].contains("post_fault_45_80"));
  EXPECT_EQ(j["control_rate_hz"], 1000);
  EXPECT_EQ(j["fault_onset_s"], 40.0);
}

}  // namespace
}  // namespace funnelfc::sim

namespace funnelfc::sim {
namespace {

std::string fileBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(PaperScenarioRates, MeetsSpecFourAtFiveHundredHertz) {
  RunOptions options;
  options.rate_hz = 500;
  const RunMetrics m = run(options);
  EXPECT_EQ(m.steps, 40'000U);
  EXPECT_TRUE(m.spec4Failures().empty()) << ::testing::PrintToString(m.spec4Failures());
}

TEST(PaperScenarioRates, MeetsSpecFourAtTwoKilohertz) {
  RunOptions options;
  options.rate_hz = 2000;
  const RunMetrics m = run(options);
  EXPECT_EQ(m.steps, 160'000U);
  EXPECT_TRUE(m.spec4Failures().empty()) << ::testing::PrintToString(m.spec4Failures());
}

TEST(PaperScenarioRates, MeetsSpecFourWithThePositionLoopAtHalfRate) {
  RunOptions options;
  options.position_divider = 2;
  const RunMetrics m = run(options);
  EXPECT_TRUE(m.spec4Failures().empty()) << ::testing::PrintToString(m.spec4Failures());
  EXPECT_NE(m.control_output_hash, paperRun().control_output_hash);  // the divider really changed the loop
}

TEST(Determinism, TwoLockstepRunsGiveBitIdenticalTelemetry) {
  const std::filesystem::path base = std::filesystem::temp_directory_path() / "funnelfc_determinism";
  std::filesystem::remove_all(base);
  RunOptions a;
  a.out_dir = base / "a";
  RunOptions b;
  b.out_dir = base / "b";
  const RunMetrics ma = runScenario(loadScenario(kPaper), a).metrics;
  const RunMetrics mb = runScenario(loadScenario(kPaper), b).metrics;
  EXPECT_EQ(ma.control_output_hash, mb.control_output_hash);
  const std::string csv_a = fileBytes(a.out_dir / "telemetry.csv");
  ASSERT_GT(csv_a.size(), 1'000'000U);
  EXPECT_TRUE(csv_a == fileBytes(b.out_dir / "telemetry.csv"));  // byte for byte, 80,000 rows
  std::filesystem::remove_all(base);
}

TEST(Determinism, TelemetrySinkOnOrOffLeavesEveryControlOutputBitIdentical) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "funnelfc_sink_on";
  RunOptions with_sink;
  with_sink.out_dir = out;  // the CSV recorder is the task's telemetry sink
  RunOptions without_sink;  // no run folder: the null sink
  const RunMetrics on = runScenario(loadScenario(kPaper), with_sink).metrics;
  const RunMetrics off = runScenario(loadScenario(kPaper), without_sink).metrics;
  EXPECT_EQ(on.control_output_hash, off.control_output_hash);
  EXPECT_EQ(on.telemetry_drops, 0U);
  std::filesystem::remove_all(out);
}

TEST(Determinism, OutputHashSeesASingleChangedGain) {
  // The hash comparisons above can fail: one gain changed by 1% changes the hash.
  Scenario changed = loadScenario(kPaper);
  changed.task.controller.gains[control::kRoll].k_s *= 1.01F;
  EXPECT_NE(run({}, changed).control_output_hash, paperRun().control_output_hash);
}

}  // namespace
}  // namespace funnelfc::sim

namespace funnelfc::sim {
namespace {

TEST(RealtimeMode, PacesTheTaskByTheMonotonicClockAndReportsItsTiming) {
  // Behaviour only, no wall-clock bound: the machines are shared. One second of the paper run at 1 kHz.
  RunOptions options;
  options.realtime = true;
  options.duration_s = 1.0;
  const RunMetrics m = run(options);
  ASSERT_TRUE(m.realtime.has_value());
  EXPECT_EQ(m.steps + m.realtime->skipped_periods, 1000U);  // every period either ran or was skipped, counted
  EXPECT_EQ(m.loop.periods, m.steps);
  EXPECT_GT(m.loop.exec_max_ns, 0U);  // a real clock: execution takes time
  EXPECT_GE(m.loop.exec_max_ns, m.loop.exec_min_ns);
  EXPECT_GT(m.wall_time_s, 0.9);  // paced: one simulated second takes about one second
  EXPECT_EQ(m.failsafe_steps, 0U);
  EXPECT_EQ(m.realtime->notes.size(), 2U);  // SCHED_FIFO and mlockall: used or skipped, said either way
  std::uint64_t histogram_total = 0;
  for (const std::uint32_t count : m.loop.jitter_histogram) {
    histogram_total += count;
  }
  EXPECT_EQ(histogram_total, m.loop.periods - 1);  // one interval per pair of steps
}

}  // namespace
}  // namespace funnelfc::sim
