// funnel-sim on bad input: exit status 2, exactly one stderr line "funnel-sim: ...", and no run folder that looks
// finished (SPEC §6). A short good run writes a complete folder.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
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

// --- Bad sensor and estimator settings ---------------------------------------------------------------------

/// Turns a scenario into an estimator run on the ICM-42688-P and motion capture.
void flyOnTheEstimator(TomlText& scenario) {
  scenario.set("[estimator]", "source", "\"estimator\"");
  scenario.set("[sensors]", "imu", "\"icm42688p\"");
  scenario.set("[sensors]", "fix", "\"mocap\"");
}

TEST_F(FunnelSimCli, AFixRateAboveTheControlRateIsRefusedNamingTheField) {
  flyOnTheEstimator(scenario);
  scenario.set("[sensors.fix_settings]", "rate_hz", "2000.0");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'sensors.fix_settings.rate_hz'"), HasSubstr("2000")));
}

TEST_F(FunnelSimCli, NegativeImuNoiseIsRefusedNamingTheField) {
  flyOnTheEstimator(scenario);
  scenario.set("[sensors.imu_settings.gyro]", "noise_density", "-1e-4");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'sensors.imu_settings.gyro.noise_density'"), HasSubstr("-0.0001")));
}

TEST_F(FunnelSimCli, AFixLatencyBeyondTheEstimatorsHistoryIsRefusedNamingTheField) {
  flyOnTheEstimator(scenario);
  scenario.set("[sensors.fix_settings]", "latency_s", "0.5");  // the history holds 255 ms at 1 kHz
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'sensors.fix_settings.latency_s'"), HasSubstr("0.5")));
}

TEST_F(FunnelSimCli, AnEstimatorRunWithoutSensorsIsRefused) {
  scenario.set("[estimator]", "source", "\"estimator\"");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("field 'sensors': missing"));
}

TEST_F(FunnelSimCli, AnUnknownImuProfileOrEstimatorSourceIsRefused) {
  flyOnTheEstimator(scenario);
  scenario.set("[sensors]", "imu", "\"mpu6000\"");
  CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'sensors.imu'"), HasSubstr("mpu6000")));
  scenario.set("[sensors]", "imu", "\"icm42688p\"");
  scenario.set("[estimator]", "source", "\"gps\"");
  r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'estimator.source'"), HasSubstr("gps")));
}

TEST_F(FunnelSimCli, ANonPositiveEstimatorSettingOrMismatchFactorIsRefused) {
  flyOnTheEstimator(scenario);
  scenario.set("[estimator]", "gate_sigma", "0.0");
  CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("'estimator.gate_sigma'"));
  scenario.set("[estimator]", "gate_sigma", "5.0");
  scenario.set("[plant]", "mass_factor", "-1.05");
  r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'plant.mass_factor'"), HasSubstr("-1.05")));
}

TEST_F(FunnelSimCli, ProductsOfInertiaNeedTheRigidBodyAndAPositiveDefiniteTensor) {
  scenario.set("[plant]", "inertia_products_kg_m2", "[0.01, 0.0, 0.0]");
  CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'plant.inertia_products_kg_m2'"), HasSubstr("rigid_body")));
  scenario.set("[plant]", "model", "\"rigid_body\"");
  scenario.set("[plant]", "inertia_products_kg_m2", "[0.5, 0.0, 0.0]");  // |J_xy| above Ixx = Iyy = 0.082
  r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'plant.inertia_products_kg_m2'"), HasSubstr("positive definite")));
}

TEST_F(FunnelSimCli, AShortEstimatorRunOnTheRigidBodyWritesItsEstimationMetrics) {
  flyOnTheEstimator(scenario);
  scenario.set("[plant]", "model", "\"rigid_body\"");
  const CliResult r = runScenario();
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(runFolder() / "metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_TRUE(hasPath(m, "estimation.attitude_error_rms_rad"));
  EXPECT_TRUE(hasPath(m, "estimation.rejected_fixes"));
  EXPECT_LT(m["estimation"]["position_error_rms_m"].get<double>(), 0.01);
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
  const CliResult r = runScenario({"--no-csv", "--force"});

  // THEN the folder does not pair the new metrics with the earlier run's telemetry
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(inRunFolder("metrics.json"));
  EXPECT_FALSE(inRunFolder("telemetry.csv"));
}

// --- Run folders that never lose data ----------------------------------------------------------------------------

/// The files of a run folder and their bytes.
std::map<std::string, std::string> folderBytes(const std::filesystem::path& folder) {
  std::map<std::string, std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    out[entry.path().filename().string()] = readText(entry.path());
  }
  return out;
}

class RunFolders : public FunnelSimCli {
 protected:
  /// A finished 1 s run in the run folder; returns its files.
  std::map<std::string, std::string> earlierRun() {
    const CliResult r = runScenario();
    EXPECT_EQ(r.status, 0) << r.err;
    return folderBytes(runFolder());
  }
  [[nodiscard]] bool nothingBeside() const {
    return !std::filesystem::exists(dir / "run.partial") && !std::filesystem::exists(dir / "run.lock");
  }
};

TEST_F(RunFolders, ARefusedRunLeavesTheEarlierRunAsItWas) {
  const auto before = earlierRun();
  ASSERT_EQ(before.size(), 3U);  // metrics.json, telemetry.csv, flight.ulg
  // A run refused after its files are read: the duration holds no control period.
  const CliResult r = runScenario({"--force", "--duration", "1e-9"});
  EXPECT_EQ(r.status, kBadInputStatus);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_EQ(folderBytes(runFolder()), before);
  EXPECT_TRUE(nothingBeside());
}

TEST_F(RunFolders, AFinishedRunIsReplacedOnlyWithForce) {
  const auto before = earlierRun();
  const CliResult r = runScenario();
  EXPECT_EQ(r.status, kBadInputStatus);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("holds a finished run"), HasSubstr("--force")));
  EXPECT_EQ(folderBytes(runFolder()), before);
  EXPECT_TRUE(nothingBeside());
}

TEST_F(RunFolders, AReplacingRunLeavesNothingOfTheOldRun) {
  earlierRun();
  test::writeText(runFolder() / "x_position.png", "a plot of the earlier run");
  scenario.set("[scenario]", "duration_s", "0.5");
  const CliResult r = runScenario({"--force"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(inRunFolder("x_position.png"));
  EXPECT_EQ(lineCount(readText(runFolder() / "telemetry.csv")), 1 + kRowsPerSecond / 2);
  EXPECT_TRUE(nothingBeside());
}

TEST_F(RunFolders, ARefusedRunIntoANewFolderLeavesNoFolderBehind) {
  const std::filesystem::path deep = dir / "new" / "deeper" / "run";
  const CliResult r = run({"--scenario", writeFiles().string(), "--out", deep.string(), "--duration", "1e-9"});
  EXPECT_EQ(r.status, kBadInputStatus) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "new"));
}

TEST_F(RunFolders, ASecondWriterIsRefusedAndASignalKeepsTheEarlierRun) {
  // GIVEN a finished run, and a real-time run replacing it (10 s)
  const auto before = earlierRun();
  scenario.set("[scenario]", "duration_s", "10.0");
  BackgroundTool first(
      FUNNEL_SIM_EXE,
      {"--scenario", writeFiles().string(), "--out", runFolder().string(), "--force", "--realtime", "--quiet"},
      dir.path(), "first");
  ASSERT_TRUE(first.started());
  ASSERT_TRUE(waitForPath(dir / "run.partial" / "flight.ulg.partial"));
  // WHEN a second run wants the same folder THEN it is refused at once, naming the first
  const CliResult second = runScenario({"--force"});
  EXPECT_EQ(second.status, kBadInputStatus);
  EXPECT_EQ(lineCount(second.err), 1U) << second.err;
  EXPECT_THAT(second.err, HasSubstr("is being written by another process (pid"));
  // WHEN the first is interrupted THEN the earlier run is intact and the new one clearly partial
  first.signal(SIGINT);
  const CliResult r = first.wait();
  EXPECT_EQ(r.status, 130) << r.err;
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, AllOf(StartsWith("funnel-sim: interrupted at t = "), HasSubstr("run.partial")));
  EXPECT_EQ(folderBytes(runFolder()), before);
  const nlohmann::json partial = nlohmann::json::parse(readText(dir / "run.partial" / "metrics.json"));
  EXPECT_EQ(partial.value("ended", ""), "interrupted");
  EXPECT_LT(partial.value("duration_s", 99.0), 10.0);
  EXPECT_FALSE(std::filesystem::exists(dir / "run.lock"));
}

TEST_F(RunFolders, SigtermEndsARealtimeRunLikeSigint) {
  scenario.set("[scenario]", "duration_s", "10.0");
  BackgroundTool run(FUNNEL_SIM_EXE,
                     {"--scenario", writeFiles().string(), "--out", runFolder().string(), "--realtime", "--quiet"},
                     dir.path(), "run");
  ASSERT_TRUE(waitForPath(dir / "run.partial" / "flight.ulg.partial"));
  run.signal(SIGTERM);
  const CliResult r = run.wait();
  EXPECT_EQ(r.status, 130) << r.err;
  EXPECT_FALSE(std::filesystem::exists(runFolder()));  // no run folder that looks finished
  EXPECT_TRUE(std::filesystem::exists(dir / "run.partial" / "metrics.json"));
}

TEST_F(RunFolders, NumbersAreDecimalAndEmptyValuesAreRefused) {
  const std::string file = writeFiles().string();
  const CliResult hex = run({"--scenario", file, "--duration", "0x10"});
  EXPECT_EQ(hex.status, kBadInputStatus);
  EXPECT_THAT(hex.err, AllOf(HasSubstr("--duration"), HasSubstr("\"0x10\" is not a decimal number")));
  const CliResult out = run({"--scenario", file, "--out", ""});
  EXPECT_EQ(out.status, kBadInputStatus);
  EXPECT_THAT(out.err, HasSubstr("--out: value \"\" is not allowed"));
  const CliResult switching = run({"--scenario", file, "--switching", ""});
  EXPECT_EQ(switching.status, kBadInputStatus);
  EXPECT_THAT(switching.err, HasSubstr("--switching: value \"\" is not allowed"));
}

TEST_F(RunFolders, AFullDiskNamesTheCauseAndLeavesNothingHalfWritten) {
  // GIVEN an earlier run, and a file size limit that the new run's telemetry.csv exceeds (as a full disk would)
  const auto before = earlierRun();
  const std::string command = "trap '' XFSZ; ulimit -f 64; exec " + quoted(FUNNEL_SIM_EXE) + " --scenario " +
                              quoted(writeFiles().string()) + " --out " + quoted(runFolder().string()) +
                              " --force --quiet 2>" + quoted((dir / "err.txt").string());
  const int raw = std::system(("/bin/sh -c " + quoted(command)).c_str());
  // THEN one line with the file and the system's reason, exit 2, the earlier run intact and nothing beside it
  EXPECT_EQ(WEXITSTATUS(raw), kBadInputStatus);
  const std::string err = readText(dir / "err.txt");
  EXPECT_EQ(lineCount(err), 1U) << err;
  EXPECT_THAT(err, AllOf(HasSubstr(": File too large"), HasSubstr("writing telemetry.csv or flight.ulg failed")));
  EXPECT_EQ(folderBytes(runFolder()), before);
  EXPECT_TRUE(nothingBeside());
}

// --- Honest metrics ------------------------------------------------------------------------------------------------

TEST_F(FunnelSimCli, AFailsafePeriodIsNotReportedAsTracking) {
  // GIVEN a speed limit that the take-off exceeds: the task goes to failsafe and the rotors stop
  scenario.set("[failsafe]", "max_speed_m_s", "0.02");
  const CliResult r = runScenario({"--check"});
  // THEN --check fails, and the metrics say from when the vehicle was not flown
  EXPECT_EQ(r.status, 1) << r.err;
  const nlohmann::json m = nlohmann::json::parse(readText(runFolder() / "metrics.json"));
  const double onset = m.value("failsafe_onset_s", -1.0);
  EXPECT_GT(onset, 0.0);
  EXPECT_LT(onset, 1.0);
  EXPECT_GT(m.value("failsafe_steps", 0), 0);
  bool named = false;
  for (const auto& line : m["spec4_failures"]) {
    named = named || line.get<std::string>().starts_with("failsafe from t = ");
  }
  EXPECT_TRUE(named) << m["spec4_failures"].dump();
}

// --- Smaller ones ------------------------------------------------------------------------------------------------

TEST_F(FunnelSimCli, AVehiclePathThatIsAFolderIsNotReportedAsMissing) {
  std::filesystem::create_directory(dir / "a_folder");
  scenario.set("[scenario]", "vehicle", "\"a_folder\"");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("field 'scenario.vehicle'"), HasSubstr("is not a regular file")));
}

TEST_F(FunnelSimCli, AScenarioNameLongerThanTheFlightLogHoldsIsRefusedBeforeFlying) {
  scenario.set("[scenario]", "name", "\"" + std::string(1025, 'n') + "\"");
  const CliResult r = runScenario();
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("field 'scenario.name'"), HasSubstr("1025 bytes"), HasSubstr("at most 1024")));
  EXPECT_LT(r.err.size(), 600U);
}

}  // namespace
}  // namespace funnelfc::test
