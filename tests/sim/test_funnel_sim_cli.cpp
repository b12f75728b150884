// funnel-sim on bad input: exit status 2, exactly one stderr line "funnel-sim: ...", and no run folder that looks
// finished (SPEC §6). A short good run writes a complete folder.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../common/cli_tool.hpp"
#include "scenario_files.hpp"

namespace funnelfc::test {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr int kBadInputStatus = 2;
constexpr std::size_t kRowsPerSecond = 1000;

std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// Dotted path into a JSON object ("channels.x.rms_error").
bool hasPath(const nlohmann::json& j, const std::string& dotted) {
  const nlohmann::json* node = &j;
  std::size_t begin = 0;
  while (begin <= dotted.size()) {
    const std::size_t end = std::min(dotted.find('.', begin), dotted.size());
    const std::string key = dotted.substr(begin, end - begin);
    if (!node->is_object() || !node->contains(key)) {
      return false;
    }
    node = &(*node)[key];
    begin = end + 1;
  }
  return true;
}

class FunnelSimCli : public ScenarioFiles {
 protected:
  FunnelSimCli() { scenario.set("[scenario]", "duration_s", "1.0"); }

  /// Runs funnel-sim with @p args, stdout and stderr captured in files of the test's folder.
  CliResult run(const std::vector<std::string>& args) const { return runTool(FUNNEL_SIM_EXE, args, dir.path()); }

  /// The usual invocation on the test's scenario, quiet, into the run folder.
  CliResult runScenario(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--scenario", writeFiles().string(), "--out", runFolder().string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  }

  [[nodiscard]] std::filesystem::path runFolder() const { return dir / "run"; }
  [[nodiscard]] bool inRunFolder(const char* name) const { return std::filesystem::exists(runFolder() / name); }

  /// SPEC §6 for the command line: status 2, one line on stderr, no finished-looking result.
  void expectRefusedOnOneLine(const CliResult& r) const {
    EXPECT_EQ(r.status, kBadInputStatus) << r.err;
    EXPECT_EQ(lineCount(r.err), 1U) << "stderr: [" << r.err << "]";
    EXPECT_THAT(r.err, StartsWith("funnel-sim: "));
    EXPECT_FALSE(inRunFolder("metrics.json"));
    EXPECT_FALSE(inRunFolder("telemetry.csv"));
    EXPECT_FALSE(inRunFolder("metrics.json.partial"));
    EXPECT_FALSE(inRunFolder("telemetry.csv.partial"));
  }
};

// --- Bad files ---------------------------------------------------------------------------------------------------

TEST_F(FunnelSimCli, UnknownKeyIsRefusedWithStatusTwoAndOneLine) {
  scenario.set("[scenario]", "durations_s", "3.0");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'scenario.durations_s'"), HasSubstr("unknown key")));
}

TEST_F(FunnelSimCli, WrongTypeIsRefusedWithStatusTwoAndOneLine) {
  scenario.set("[scenario]", "plant_substeps", "\"four\"");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'scenario.plant_substeps'"), HasSubstr("\"four\""), HasSubstr("wrong type")));
}

TEST_F(FunnelSimCli, NanGainIsRefusedWithStatusTwoAndOneLine) {
  scenario.set("[gains.roll]", "k_s", "nan");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'gains.roll.k_s'"), HasSubstr("nan")));
}

TEST_F(FunnelSimCli, NegativeMassIsRefusedWithStatusTwoAndOneLine) {
  vehicle.set("[vehicle]", "mass_kg", "-0.8");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr(vehiclePath().string()), HasSubstr("'vehicle.mass_kg'"), HasSubstr("-0.8")));
}

TEST_F(FunnelSimCli, InitialErrorOutsideTheFunnelIsRefusedWithStatusTwoAndOneLine) {
  scenario.set("[initial]", "position_m", "[5.0, 0.0, 0.0]");  // |e_x(0)| = 4 m, δ0 = 2 m
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'gains.x.delta0'"), HasSubstr("|e(0)| = 4")));
}

TEST_F(FunnelSimCli, DurationShorterThanOneControlPeriodIsRefused) {
  scenario.set("[scenario]", "duration_s", "0.0001");  // zero steps at 1 kHz: nothing was run or measured
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("'scenario.duration_s'"));
}

// --- Bad command lines -------------------------------------------------------------------------------------------

TEST_F(FunnelSimCli, UnknownSwitchingFlagValueIsRefusedWithStatusTwoAndOneLine) {
  const CliResult r = runScenario({"--switching", "bangbang"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--switching"), HasSubstr("\"bangbang\""), HasSubstr("\"tanh\"")));
}

TEST_F(FunnelSimCli, AwaitArmWithoutDdsIsRefusedWithStatusTwoAndOneLine) {
  const CliResult r = runScenario({"--await-arm"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--await-arm"), HasSubstr("--dds")));
}

TEST_F(FunnelSimCli, NonPositiveAwaitTimeoutIsRefusedWithStatusTwoAndOneLine) {
  const CliResult r = runScenario({"--dds", "--await-arm", "--await-timeout", "-3"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--await-timeout"), HasSubstr("-3"), HasSubstr("(0, 1e6]")));
}

TEST_F(FunnelSimCli, AwaitTimeoutWithoutAwaitArmIsRefusedWithStatusTwoAndOneLine) {
  const CliResult r = runScenario({"--await-timeout", "5"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--await-timeout"), HasSubstr("--await-arm")));
}

TEST_F(FunnelSimCli, SwitchingFlagValueWithALineBreakIsStillReportedOnOneLine) {
  const CliResult r = runScenario({"--switching", "si\ngn"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--switching"));
}

TEST_F(FunnelSimCli, MissingScenarioFlagIsRefusedWithStatusTwoAndOneLine) {
  const CliResult r = run({"--out", runFolder().string(), "--quiet"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--scenario"));
}

TEST_F(FunnelSimCli, NonexistentScenarioPathIsRefusedWithStatusTwoAndOneLine) {
  const std::string absent = (dir / "absent.toml").string();
  const CliResult r = run({"--scenario", absent, "--out", runFolder().string(), "--quiet"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr(absent), HasSubstr("cannot read")));
}

TEST_F(FunnelSimCli, ScenarioPathThatIsAFolderIsReportedAsUnreadable) {
  const std::filesystem::path folder = dir / "a_folder.toml";
  std::filesystem::create_directory(folder);
  const CliResult r = run({"--scenario", folder.string(), "--out", runFolder().string(), "--quiet"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("missing")));
}

TEST_F(FunnelSimCli, RunFolderThatIsAFileIsRefusedWithStatusTwoAndOneLine) {
  const std::filesystem::path file = dir / "not_a_folder";
  writeText(file, "x\n");
  const CliResult r = run({"--scenario", writeFiles().string(), "--out", file.string(), "--quiet"});
  EXPECT_EQ(r.status, kBadInputStatus);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, AllOf(StartsWith("funnel-sim: "), HasSubstr(file.string())));
}

// --- A good run ------------------------------------------------------------------------------------------------

TEST_F(FunnelSimCli, ShortValidRunWritesCompleteMetricsAndOneCsvRowPerStep) {
  const CliResult r = runScenario();

  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  ASSERT_TRUE(inRunFolder("metrics.json"));
  const nlohmann::json metrics = nlohmann::json::parse(readText(runFolder() / "metrics.json"));
  for (const char* key : {"scenario", "duration_s", "control_rate_hz", "position_rms_m.nominal_10_40",
                          "position_rms_m.post_fault_45_80", "position_max_error_after_fault_m", "recovery_time_s",
                          "chattering_iadu", "saturated_steps", "wall_time_s", "realtime_factor"}) {
    EXPECT_TRUE(hasPath(metrics, key)) << key;
  }
  for (const char* channel : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    for (const char* field : {"max_funnel_ratio", "funnel_events", "rms_error"}) {
      const std::string key = std::string("channels.") + channel + "." + field;
      EXPECT_TRUE(hasPath(metrics, key)) << key;
    }
  }
  EXPECT_EQ(metrics.value("scenario", ""), "paper");
  EXPECT_DOUBLE_EQ(metrics.value("duration_s", 0.0), 1.0);
  EXPECT_EQ(metrics.value("control_rate_hz", 0), 1000);

  ASSERT_TRUE(inRunFolder("telemetry.csv"));
  const std::string csv = readText(runFolder() / "telemetry.csv");
  EXPECT_THAT(csv, StartsWith("t_s,"));
  EXPECT_EQ(lineCount(csv), 1 + kRowsPerSecond);  // header + one row per control step
  EXPECT_FALSE(inRunFolder("telemetry.csv.partial"));
  EXPECT_FALSE(inRunFolder("metrics.json.partial"));
}

TEST_F(FunnelSimCli, RunWithoutCsvIntoAnEarlierRunFolderDoesNotKeepTheEarlierTelemetry) {
  // GIVEN a complete earlier run of 1 s in the folder
  ASSERT_EQ(runScenario().status, 0);
  ASSERT_TRUE(inRunFolder("telemetry.csv"));

  // WHEN a different run is written there without telemetry
  scenario.set("[scenario]", "duration_s", "0.5");
  const CliResult r = runScenario({"--no-csv"});

  // THEN the folder does not pair the new metrics with the earlier run's telemetry
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(inRunFolder("metrics.json"));
  EXPECT_FALSE(inRunFolder("telemetry.csv"));
}

}  // namespace
}  // namespace funnelfc::test
