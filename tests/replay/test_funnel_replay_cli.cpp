// funnel-replay from the command line: a log recorded in lockstep replays with 0 mismatches (exit 0), an edited
// motor value is one mismatch (exit 1), bad input is one line and exit 2 (SPEC §6). The end-to-end tests at the
// bottom run funnel-sim, which writes <run folder>/flight.ulg.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <set>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/ulog/reader.hpp"
#include "replay_helpers.hpp"

namespace funnelfc::test {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr std::size_t kSteps = 2000;  // duration_s = 2 at 1 kHz
constexpr std::size_t kFlippedStep = 1000;

class FunnelReplayCli : public ScenarioFiles {
 protected:
  FunnelReplayCli() { scenario.set("[scenario]", "duration_s", "2.0"); }

  CliResult replay(const std::vector<std::string>& args) const { return runTool(FUNNEL_REPLAY_EXE, args, dir.path()); }
  CliResult replayLog(const std::filesystem::path& log, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--scenario", writeFiles().string(), "--log", log.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return replay(args);
  }

  /// A log of the test's scenario recorded in process (the same lockstep loop as the SITL runner).
  std::filesystem::path recordedLog() {
    const sim::Scenario sc = sim::loadScenario(writeFiles());
    (void)recordRun(sc, sc.task, kSteps, logPath());
    return logPath();
  }
  [[nodiscard]] std::filesystem::path logPath() const { return dir / "flight.ulg"; }

  static void expectRefusedOnOneLine(const CliResult& r) {
    EXPECT_EQ(r.status, kBadInputStatus) << r.err;
    EXPECT_EQ(lineCount(r.err), 1U) << "stderr: [" << r.err << "]";
    EXPECT_THAT(r.err, StartsWith("funnel-replay: "));
  }

  /// Flips the lowest bit of one motor value of record @p k and rewrites the log (records keep valid CRCs).
  static void flipMotorBit(const std::filesystem::path& file, std::size_t k) {
    sim::FlightLog log = sim::readFlightLog(file);
    float& v = log.records.at(k).motors.normalized[0];
    v = std::bit_cast<float>(std::bit_cast<std::uint32_t>(v) ^ 1U);
    ASSERT_TRUE(sim::writeFlightLog(file, log));
  }
};

// --- Replays of a log recorded in process ------------------------------------------------------------------------

TEST_F(FunnelReplayCli, RecordedLogReplaysWithZeroMismatches) {
  const CliResult r = replayLog(recordedLog());
  EXPECT_EQ(r.status, kMatchStatus) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("funnel-replay: 2000 steps, 0 mismatches"));
  EXPECT_EQ(r.err, "");
}

TEST_F(FunnelReplayCli, QuietPrintsNothingWhenEveryStepMatches) {
  const CliResult r = replayLog(recordedLog(), {"--quiet"});
  EXPECT_EQ(r.status, kMatchStatus) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
}

TEST_F(FunnelReplayCli, FlippedMotorValueIsOneMismatchWithStatusOne) {
  const std::filesystem::path log = recordedLog();
  flipMotorBit(log, kFlippedStep);
  const CliResult r = replayLog(log, {"--quiet"});
  EXPECT_EQ(r.status, kMismatchStatus) << r.err;
  EXPECT_THAT(r.out, HasSubstr("funnel-replay: 2000 steps, 1 mismatches"));
  EXPECT_THAT(r.out, AllOf(HasSubstr("step 1000"), HasSubstr("motors.normalized[0]"), HasSubstr("recorded 0x"),
                           HasSubstr("replayed 0x")));
}

TEST_F(FunnelReplayCli, ReplayWithAnotherGainIsRefusedNamingTheFingerprint) {
  const std::filesystem::path log = recordedLog();
  scenario.set("[gains.x]", "alpha", "1.5");
  const CliResult r = replayLog(log);
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr(log.string()), HasSubstr("'config_fingerprint'"), HasSubstr("the log has 0x")));
}

TEST_F(FunnelReplayCli, ReplayWithAnotherSwitchingIsRefusedNamingIt) {
  const CliResult r = replayLog(recordedLog(), {"--switching", "sign"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'switching'"), HasSubstr("\"sat\""), HasSubstr("\"sign\"")));
}

TEST_F(FunnelReplayCli, ReplayOfAnotherScenarioIsRefusedNamingIt) {
  const std::filesystem::path log = recordedLog();
  scenario.set("[scenario]", "name", "\"paper_copy\"");
  const CliResult r = replayLog(log);
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("'scenario'"), HasSubstr("\"paper\""), HasSubstr("\"paper_copy\"")));
}

TEST_F(FunnelReplayCli, RunWithRateAndDividerOverridesReplaysWithTheSameOverrides) {
  const sim::Scenario sc = sim::loadScenario(writeFiles());
  task::TaskConfig cfg = sc.task;
  cfg.rate_hz = 500;
  cfg.position_divider = 2;
  (void)recordRun(sc, cfg, 1000, logPath());
  const CliResult plain = replayLog(logPath());
  expectRefusedOnOneLine(plain);
  EXPECT_THAT(plain.err,
              AllOf(HasSubstr("'rate_hz': the log has 500, the configuration has 1000"), HasSubstr("--rate-hz")));
  const CliResult rate_only = replayLog(logPath(), {"--rate-hz", "500"});
  expectRefusedOnOneLine(rate_only);
  EXPECT_THAT(rate_only.err, HasSubstr("'position_divider'"));
  const CliResult both = replayLog(logPath(), {"--rate-hz", "500", "--position-divider", "2"});
  EXPECT_EQ(both.status, kMatchStatus) << both.err;
  EXPECT_THAT(both.out, HasSubstr("1000 steps, 0 mismatches"));
}

// --- Bad input ---------------------------------------------------------------------------------------------------

TEST_F(FunnelReplayCli, UnsupportedRateOverrideIsRefusedWithOneLine) {
  const CliResult r = replayLog(logPath(), {"--rate-hz", "999"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--rate-hz: value 999"), HasSubstr("[250, 8000]")));
}

TEST_F(FunnelReplayCli, DividerOverrideOutOfRangeIsRefusedWithOneLine) {
  const CliResult r = replayLog(logPath(), {"--position-divider", "0"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--position-divider: value 0"), HasSubstr("[1, 8]")));
}

TEST_F(FunnelReplayCli, NonNumericRateIsRefusedWithOneLine) {
  const CliResult r = replayLog(logPath(), {"--rate-hz", "fast"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--rate-hz"));
}

TEST_F(FunnelReplayCli, TruncatedLogIsRefusedWithOneLine) {
  const std::filesystem::path log = recordedLog();
  std::filesystem::resize_file(log, std::filesystem::file_size(log) - 100);
  const CliResult r = replayLog(log);
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr(log.string()), HasSubstr("truncated: a message of")));
}

TEST_F(FunnelReplayCli, CorruptLogIsRefusedWithOneLine) {
  const std::filesystem::path log = recordedLog();
  const std::string text = readText(log);
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  const std::size_t at = layoutOf(bytes).record(kFlippedStep) + LogLayout::kPayload + 60;  // a position float
  bytes[at] ^= 0x40U;
  writeText(log, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  const CliResult r = replayLog(log);
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("CRC mismatch in record " + std::to_string(kFlippedStep)));
}

TEST_F(FunnelReplayCli, ACorruptByteOutsideTheReplayRecordsDoesNotChangeTheReplay) {
  // ULog has no checksum of its own: the user-facing topics are not covered, the replay records are (their CRCs).
  const std::filesystem::path log = recordedLog();
  const std::string text = readText(log);
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  const LogLayout layout = layoutOf(bytes);
  const std::size_t at = layout.record(kFlippedStep) - 20;  // the funnelfc_truth message just before the record
  bytes[at] ^= 0x40U;
  writeText(log, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  const CliResult r = replayLog(log, {"--quiet"});
  EXPECT_EQ(r.status, kMatchStatus) << r.err;
}

TEST_F(FunnelReplayCli, EmptyLogIsRefusedWithOneLine) {
  writeText(logPath(), "");
  const CliResult r = replayLog(logPath());
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("empty file"));
}

TEST_F(FunnelReplayCli, MissingLogFileIsRefusedWithOneLine) {
  const CliResult r = replayLog(dir / "absent.bin");
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("absent.bin"), HasSubstr("cannot open")));
}

TEST_F(FunnelReplayCli, AFolderIsReadAsARunFolder) {
  const CliResult empty = replayLog(dir.path());
  expectRefusedOnOneLine(empty);
  EXPECT_THAT(empty.err, AllOf(HasSubstr((dir / "flight.ulg").string()), HasSubstr("cannot open")));
  (void)recordedLog();
  const CliResult r = replayLog(dir.path(), {"--quiet"});
  EXPECT_EQ(r.status, kMatchStatus) << r.err;
}

TEST_F(FunnelReplayCli, MissingLogFlagIsRefusedWithOneLine) {
  const CliResult r = replay({"--scenario", writeFiles().string()});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--log"));
}

TEST_F(FunnelReplayCli, UnknownFlagIsRefusedWithOneLine) {
  const CliResult r = replay({"--scenario", writeFiles().string(), "--log", "x", "--fast"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--fast"));
}

TEST_F(FunnelReplayCli, UnknownSwitchingIsRefusedWithOneLine) {
  const CliResult r = replayLog(recordedLog(), {"--switching", "bang\nbang"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--switching"), HasSubstr("bang\\nbang"), HasSubstr("\"tanh\"")));
}

TEST_F(FunnelReplayCli, BadScenarioIsRefusedWithOneLine) {
  scenario.set("[gains.roll]", "k_s", "nan");
  const CliResult r = replayLog(logPath());
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("'gains.roll.k_s'"));
}

// --- End to end through funnel-sim (the runner writes <run folder>/flight.ulg) -------------------------------------

class FunnelSimReplay : public FunnelReplayCli {
 protected:
  /// Runs funnel-sim on the test's scenario into @p folder and returns its flight log's path.
  std::filesystem::path simulate(const std::filesystem::path& folder) {
    const CliResult r =
        runTool(FUNNEL_SIM_EXE, {"--scenario", writeFiles().string(), "--out", folder.string(), "--quiet"}, dir.path());
    EXPECT_EQ(r.status, 0) << r.err;
    const std::filesystem::path log = folder / "flight.ulg";
    EXPECT_TRUE(std::filesystem::is_regular_file(log)) << "funnel-sim wrote no " << log;
    return log;
  }
};

TEST_F(FunnelSimReplay, SimulatedRunReplaysWithZeroMismatches) {
  const std::filesystem::path log = simulate(dir / "run");
  const CliResult r = replayLog(log);
  EXPECT_EQ(r.status, kMatchStatus) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("funnel-replay: 2000 steps, 0 mismatches"));
  if (std::filesystem::is_regular_file(log)) {
    const sim::FlightLog read = sim::readFlightLog(log);
    const sim::Scenario sc = sim::loadScenario(scenarioPath());
    EXPECT_EQ(read.records.size(), kSteps);
    EXPECT_EQ(read.header.scenario, "paper");
    EXPECT_EQ(read.header.config_fingerprint, sim::configFingerprint(sc.task));
  }
}

TEST_F(FunnelSimReplay, SimulatedRunReplayedWithAnotherGainIsRefusedNamingTheFingerprint) {
  const std::filesystem::path log = simulate(dir / "run");
  scenario.set("[gains.x]", "alpha", "1.5");
  const CliResult r = replayLog(log);
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("'config_fingerprint'"));
}

TEST_F(FunnelSimReplay, SimulatedRunWithAFlippedMotorValueIsOneMismatch) {
  const std::filesystem::path log = simulate(dir / "run");
  ASSERT_TRUE(std::filesystem::is_regular_file(log));
  flipMotorBit(log, kFlippedStep);
  const CliResult r = replayLog(log);
  EXPECT_EQ(r.status, kMismatchStatus) << r.out << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("1 mismatches"), HasSubstr("motors.normalized[0]")));
}

TEST_F(FunnelSimReplay, RealTimeRunReplaysWithZeroMismatches) {
  // Paced by CLOCK_MONOTONIC: clock times and skipped ticks differ from run to run, the replay still matches.
  const CliResult sim = runTool(FUNNEL_SIM_EXE,
                                {"--scenario", writeFiles().string(), "--out", (dir / "rt").string(), "--quiet",
                                 "--realtime", "--duration", "0.5"},
                                dir.path());
  ASSERT_EQ(sim.status, 0) << sim.err;
  const CliResult r = replayLog(dir / "rt" / "flight.ulg");
  EXPECT_EQ(r.status, kMatchStatus) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr(" 0 mismatches"));
}

TEST_F(FunnelSimReplay, RunWithOverridesReplaysWithTheSameOverrides) {
  const CliResult sim = runTool(FUNNEL_SIM_EXE,
                                {"--scenario", writeFiles().string(), "--out", (dir / "o").string(), "--quiet",
                                 "--rate-hz", "500", "--position-divider", "2", "--switching", "tanh"},
                                dir.path());
  ASSERT_EQ(sim.status, 0) << sim.err;
  const CliResult r =
      replayLog(dir / "o" / "flight.ulg", {"--rate-hz", "500", "--position-divider", "2", "--switching", "tanh"});
  EXPECT_EQ(r.status, kMatchStatus) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("1000 steps, 0 mismatches"));
}

TEST_F(FunnelSimReplay, ReplayOutputIsARunFolderWhoseFlightUlogReplaysToTheSameRecords) {
  const std::filesystem::path log = simulate(dir / "run");
  const CliResult r = replayLog(dir / "run", {"--out", (dir / "replayed").string(), "--quiet"});
  ASSERT_EQ(r.status, kMatchStatus) << r.err;
  const std::filesystem::path out = dir / "replayed" / "flight.ulg";
  ASSERT_TRUE(std::filesystem::is_regular_file(out));
  EXPECT_FALSE(std::filesystem::exists(dir / "replayed.partial"));
  const ulog::Log file = ulog::read(out);  // every ULog rule
  EXPECT_EQ(file.info.at("ver_hw"), "replay");
  std::set<std::string> topics;
  for (const auto& [id, topic] : file.topics) {
    topics.insert(topic.name);
    if (topic.name == "vehicle_local_position") {
      EXPECT_EQ(topic.samples.size(), kSteps);
    }
  }
  EXPECT_TRUE(topics.contains("funnelfc_channel") && topics.contains("actuator_motors"));
  EXPECT_FALSE(topics.contains("funnelfc_truth")) << "a replay has no plant";
  const sim::FlightLog original = sim::readFlightLog(log);
  const sim::FlightLog replayed = sim::readFlightLog(out);
  EXPECT_TRUE(sim::sameBits(replayed.header, original.header));
  EXPECT_EQ(sim::hashRecords(replayed.records), sim::hashRecords(original.records));
  const CliResult again = replayLog(out);
  EXPECT_EQ(again.status, kMatchStatus) << again.err;
  EXPECT_THAT(again.out, HasSubstr("2000 steps, 0 mismatches"));
}

TEST_F(FunnelSimReplay, ReplayOutputKeepsAnExistingFolderUnlessForced) {
  (void)simulate(dir / "run");
  std::filesystem::create_directory(dir / "kept");
  writeText(dir / "kept" / "notes.txt", "mine");
  const CliResult refused = replayLog(dir / "run", {"--out", (dir / "kept").string(), "--quiet"});
  expectRefusedOnOneLine(refused);
  EXPECT_THAT(refused.err, HasSubstr("--force"));
  EXPECT_EQ(readText(dir / "kept" / "notes.txt"), "mine");
  EXPECT_FALSE(std::filesystem::exists(dir / "kept" / "flight.ulg"));
  const CliResult forced = replayLog(dir / "run", {"--out", (dir / "kept").string(), "--quiet", "--force"});
  EXPECT_EQ(forced.status, kMatchStatus) << forced.err;
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "kept" / "flight.ulg"));
  EXPECT_FALSE(std::filesystem::exists(dir / "kept" / "notes.txt"));
}

TEST_F(FunnelSimReplay, ABadLogWritesNoReplayOutput) {
  writeText(logPath(), "not a log");
  const CliResult r = replayLog(logPath(), {"--out", (dir / "replayed").string()});
  expectRefusedOnOneLine(r);
  EXPECT_FALSE(std::filesystem::exists(dir / "replayed"));
  EXPECT_FALSE(std::filesystem::exists(dir / "replayed.partial"));
}

TEST_F(FunnelSimReplay, TwoRunsOfTheSameScenarioLogTheSameRecords) {
  const std::filesystem::path a = simulate(dir / "run_a");
  const std::filesystem::path b = simulate(dir / "run_b");
  ASSERT_TRUE(std::filesystem::is_regular_file(a) && std::filesystem::is_regular_file(b));
  EXPECT_EQ(sim::hashRecords(sim::readFlightLog(a).records), sim::hashRecords(sim::readFlightLog(b).records));
}

TEST_F(FunnelSimReplay, SimulatedRunMatchesTheInProcessRecording) {
  const std::filesystem::path simulated = simulate(dir / "run");
  ASSERT_TRUE(std::filesystem::is_regular_file(simulated));
  const sim::Scenario sc = sim::loadScenario(scenarioPath());
  const sim::FlightLog in_process = recordRun(sc, sc.task, kSteps, dir / "in_process.ulg");
  const sim::FlightLog from_sim = sim::readFlightLog(simulated);
  EXPECT_TRUE(sim::sameBits(from_sim.header, in_process.header));
  EXPECT_EQ(sim::hashRecords(from_sim.records), sim::hashRecords(in_process.records));
}

}  // namespace
}  // namespace funnelfc::test
