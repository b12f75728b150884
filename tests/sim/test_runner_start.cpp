// runScenario refuses a run that cannot start (SPEC §6): one RunError line, and nothing in the run folder that
// looks like a finished result.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "scenario_files.hpp"

namespace funnelfc::sim {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr const char* kShortRunS = "2.0";
constexpr std::uint64_t kShortRunSteps = 2000;  // 2 s at 1 kHz
/// x_d(0) = cos(0) = 1 m and δ0 = 2 m on the board, so x(0) = 5 m gives |e(0)| = 4 m.
constexpr const char* kFarFromReference = "[5.0, 0.0, 0.0]";

class RunnerStart : public test::ScenarioFiles {
 protected:
  RunnerStart() { scenario.set("[scenario]", "duration_s", kShortRunS); }

  /// The RunError line of a run that must not start; a test failure when it runs or throws something else.
  static std::string runErrorOf(const Scenario& sc, const RunOptions& options) {
    try {
      (void)runScenario(sc, options);
    } catch (const RunError& e) {
      return e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "threw something other than RunError: " << e.what();
      return {};
    }
    ADD_FAILURE() << "ran although it must not start";
    return {};
  }

  [[nodiscard]] std::filesystem::path runFolder() const { return dir / "run"; }
  [[nodiscard]] bool inRunFolder(const char* name) const { return std::filesystem::exists(runFolder() / name); }
};

TEST_F(RunnerStart, InitialErrorOutsideTheFunnelIsRefusedNamingDelta0AndTheError) {
  scenario.set("[initial]", "position_m", kFarFromReference);
  const Scenario sc = loadScenario(writeFiles());

  EXPECT_THAT(runErrorOf(sc, {}),
              AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ":"), HasSubstr("'gains.x.delta0'"),
                    HasSubstr("value 2 "), HasSubstr("|e(0)| = 4"), HasSubstr("widen_initial_funnel")));
}

TEST_F(RunnerStart, AnInitialStateBeyondTheFailsafeLimitsNamesTheFieldAndTheLimits) {
  // GIVEN an initial speed above the failsafe limit: the task refuses to arm (InputOutOfRange)
  scenario.set("[initial]", "velocity_m_s", "[0.5, 0.0, 0.0]");
  scenario.set("[failsafe]", "max_speed_m_s", "0.1");
  const Scenario sc = loadScenario(writeFiles());
  EXPECT_THAT(runErrorOf(sc, {}), AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ": field 'initial'"),
                                        HasSubstr("beyond the failsafe limits"), HasSubstr("|velocity| <= 0.1 m/s")));
}

TEST_F(RunnerStart, InitialErrorExactlyAtTheFunnelEdgeIsRefused) {
  scenario.set("[initial]", "position_m", "[3.0, 0.0, 0.0]");  // |e(0)| = 2 m = δ0
  const Scenario sc = loadScenario(writeFiles());

  EXPECT_THAT(runErrorOf(sc, {}), AllOf(HasSubstr("'gains.x.delta0'"), HasSubstr("|e(0)| = 2")));
}

TEST_F(RunnerStart, WidenedInitialFunnelLetsTheSameRunStartAndFinish) {
  scenario.set("[initial]", "position_m", kFarFromReference).set("[controller]", "widen_initial_funnel", "true");
  const Scenario sc = loadScenario(writeFiles());

  const RunResult result = runScenario(sc, {});

  const RunMetrics& m = result.metrics;
  EXPECT_EQ(m.steps, kShortRunSteps);
  EXPECT_EQ(m.non_finite_steps, 0U);
  for (std::size_t c = 0; c < kChannelNames.size(); ++c) {
    SCOPED_TRACE(kChannelNames[c]);
    EXPECT_TRUE(std::isfinite(m.channels[c].rms_error));
    EXPECT_TRUE(std::isfinite(m.channels[c].max_funnel_ratio));
    EXPECT_LT(m.channels[c].max_funnel_ratio, 1.0);
  }
  for (const double iadu : m.chattering_iadu) {
    EXPECT_TRUE(std::isfinite(iadu));
  }
}

TEST_F(RunnerStart, RefusedStartLeavesNothingInTheRunFolder) {
  scenario.set("[initial]", "position_m", kFarFromReference);
  const Scenario sc = loadScenario(writeFiles());
  RunOptions options;
  options.out_dir = runFolder();

  (void)runErrorOf(sc, options);

  EXPECT_FALSE(inRunFolder("metrics.json"));
  EXPECT_FALSE(inRunFolder("metrics.json.partial"));
  EXPECT_FALSE(inRunFolder("telemetry.csv"));
  EXPECT_FALSE(inRunFolder("telemetry.csv.partial"));
}

TEST_F(RunnerStart, RefusedStartIntoAnEarlierRunFolderDoesNotLeaveHalfOfThatRun) {
  // GIVEN a complete earlier run in the folder
  scenario.set("[scenario]", "duration_s", "0.2");
  RunOptions options;
  options.out_dir = runFolder();
  (void)runScenario(loadScenario(writeFiles()), options);
  ASSERT_TRUE(inRunFolder("metrics.json"));
  ASSERT_TRUE(inRunFolder("telemetry.csv"));

  // WHEN a run that cannot start is pointed at the same folder
  scenario.set("[initial]", "position_m", kFarFromReference);
  (void)runErrorOf(loadScenario(writeFiles()), options);

  // THEN the folder holds either the whole earlier run or none of it: never a metrics.json without its telemetry
  EXPECT_EQ(inRunFolder("metrics.json"), inRunFolder("telemetry.csv"));
  EXPECT_FALSE(inRunFolder("telemetry.csv.partial"));
}

TEST_F(RunnerStart, RunFolderThatIsAFileIsRefusedOnOneLine) {
  const Scenario sc = loadScenario(writeFiles());
  test::writeText(runFolder(), "not a folder\n");
  RunOptions options;
  options.out_dir = runFolder();

  EXPECT_THAT(runErrorOf(sc, options), AllOf(Not(HasSubstr("\n")), StartsWith("--out: '" + runFolder().string() + "'"),
                                             HasSubstr("is not a folder"), HasSubstr("run folder")));
  EXPECT_EQ(test::readText(runFolder()), "not a folder\n");
}

TEST_F(RunnerStart, DurationShorterThanOneControlPeriodIsRefused) {
  // 0.1 ms at 1 kHz is zero control steps: there is nothing to measure, so the run must not "complete".
  scenario.set("[scenario]", "duration_s", "0.0001");
  std::string message;
  try {
    const Scenario sc = loadScenario(writeFiles());
    (void)runScenario(sc, {});
  } catch (const ConfigError& e) {
    message = e.what();
  } catch (const RunError& e) {
    message = e.what();
  }
  EXPECT_THAT(message, AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ":"),
                             HasSubstr("'scenario.duration_s'"), HasSubstr("0.0001")));
}

}  // namespace
}  // namespace funnelfc::sim
