// funnel-telemetry against a fake vehicle in another process, over loopback: the recorded CSV equals the rows
// the vehicle offered, formatted as the runner's telemetry.csv; commands are answered (accepted and applied, or
// rejected with the reason, changing nothing); bad arguments give one line and exit 2.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../common/cli_tool.hpp"
#include "../sim/scenario_files.hpp"
#include "dds_test_support.hpp"

namespace funnelfc::test::dds {
namespace {

using test::CliResult;
using test::fileText;
using test::quoted;
using test::runTool;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr int kBadArguments = 2;
constexpr const char* kTimeoutS = "60";  // a hang shows as status 124 instead of a stuck test

std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

class FunnelTelemetryCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = std::filesystem::temp_directory_path() / ("funnelfc_telemetry_cli_" + std::to_string(getpid()) + "_" +
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    ns = testNamespace();
    domain = std::to_string(testDomain());
  }
  void TearDown() override {
    if (!HasFailure()) {
      std::filesystem::remove_all(dir);
    }
  }

  /// A command line of funnel-telemetry with @p args, bounded by timeout.
  [[nodiscard]] std::string telemetry(const std::vector<std::string>& args) const {
    std::string c = "timeout ";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + string
    c.append(kTimeoutS).append(" ").append(quoted(FUNNEL_TELEMETRY_EXE));
    for (const std::string& a : args) {
      c.append(" ").append(quoted(a));
    }
    return c;
  }
  [[nodiscard]] std::string vehicle(const std::vector<std::string>& args) const {
    std::string c = "timeout ";
    c.append(kTimeoutS).append(" ").append(quoted(FAKE_VEHICLE_EXE));
    c.append(" --domain ").append(domain).append(" --namespace ").append(ns);
    for (const std::string& a : args) {
      c.append(" ").append(quoted(a));
    }
    return c;
  }

  /// Runs @p command_line (several processes, each under timeout) with /bin/sh; stdout and stderr in files.
  CliResult runShell(const std::string& command_line) const {
    const auto out = dir / "shell.out";
    const auto err = dir / "shell.err";
    const std::string full = command_line + " >" + quoted(out.string()) + " 2>" + quoted(err.string()) + " </dev/null";
    const int raw = std::system(full.c_str());
    CliResult r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    r.out = fileText(out);
    r.err = fileText(err);
    return r;
  }
  /// funnel-telemetry alone.
  CliResult run(const std::vector<std::string>& args) const {
    return runTool(FUNNEL_TELEMETRY_EXE, args, dir, kTimeoutS);
  }

  std::filesystem::path dir;
  std::string ns;
  std::string domain;
};

TEST_F(FunnelTelemetryCli, RecordsTheRowsTheVehicleOfferedInTheRunnersCsvFormat) {
  constexpr int kSamples = 2000;  // 2 s at 1 kHz
  const auto expected = dir / "expected.csv";
  const auto got = dir / "telemetry.csv";
  // The vehicle waits for the recorder to match, then publishes at 1 kHz.
  std::string both = "(";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + string
  both.append(vehicle(
      {"--samples", std::to_string(kSamples), "--rate-hz", "1000", "--csv", expected.string(), "--wait-reader", "20"}));
  both.append(" >").append(quoted((dir / "vehicle.out").string())).append(" 2>&1 & ");
  both.append(telemetry({"record", "--out", got.string(), "--samples", std::to_string(kSamples), "--domain", domain,
                         "--namespace", ns, "--duration", "30"}));
  both.append("; status=$?; wait; exit $status)");
  const CliResult r = runShell(both);
  ASSERT_EQ(r.status, 0) << r.out << r.err << fileText(dir / "vehicle.out");
  EXPECT_THAT(r.out, HasSubstr("funnel-telemetry: received 2000, lost 0 (0.000 %)"));
  EXPECT_THAT(r.out, HasSubstr("samples/s"));  // the live line, once a second
  EXPECT_TRUE(r.err.empty()) << r.err;
  ASSERT_TRUE(std::filesystem::exists(got));
  EXPECT_FALSE(std::filesystem::exists(dir / "telemetry.csv.partial"));
  const std::string recorded = fileText(got);
  const std::string offered = fileText(expected);
  EXPECT_EQ(lineCount(recorded), static_cast<std::size_t>(kSamples) + 1U);
  EXPECT_TRUE(recorded == offered) << "the recorded CSV differs from the rows the vehicle offered";
}

TEST_F(FunnelTelemetryCli, RecordingWithoutAVehicleWritesNothingAndFails) {
  const auto got = dir / "telemetry.csv";
  const CliResult r =
      run({"record", "--out", got.string(), "--duration", "0.5", "--domain", domain, "--namespace", ns});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, StartsWith("funnel-telemetry: no telemetry received on rt/" + ns + "/telemetry"));
  EXPECT_FALSE(std::filesystem::exists(got));
  EXPECT_FALSE(std::filesystem::exists(dir / "telemetry.csv.partial"));
}

TEST_F(FunnelTelemetryCli, ASubnormalOrZeroAfterRoundingIsStillANumber) {
  // 1e-45 rounds to a subnormal float and 1e-50 to 0: numbers for the vehicle to judge, not "not a number"; with no
  // vehicle on the domain the command then waits for one (exit 1), it is not refused as bad input (exit 2).
  for (const char* tiny : {"1e-45", "1e-50"}) {
    const CliResult r =
        run({"command", "setpoint", tiny, "0", "1", "0", "--timeout", "0.2", "--domain", domain, "--namespace", ns});
    EXPECT_EQ(r.status, 1) << tiny << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr("no vehicle status")) << tiny;
  }
}

TEST_F(FunnelTelemetryCli, TheGroundHearsWhyAScenarioWasNotAppliedAndWhyArmingFailed) {
  // GIVEN funnel-sim awaiting ARM with a scenario whose initial error is outside the x funnel, and a scenario
  // file that exists but does not load
  TomlText far = paperScenario();
  far.set("[initial]", "position_m", "[5.0, 0.0, 0.0]");
  writeText(dir / "vehicle.toml", paperVehicle().str());
  writeText(dir / "far.toml", far.str());
  writeText(dir / "bad.toml", "[scenario]\n");
  std::string script = "timeout 60 " + quoted(FUNNEL_SIM_EXE) + " --scenario " + quoted((dir / "far.toml").string()) +
                       " --dds --dds-domain " + domain + " --dds-namespace " + ns +
                       " --await-arm --await-timeout 40 --quiet --out " + quoted((dir / "run").string()) + " >" +
                       quoted((dir / "sim.out").string()) + " 2>" + quoted((dir / "sim.err").string()) + " & pid=$!\n";
  const std::vector<std::vector<std::string>> commands = {{"scenario", (dir / "bad.toml").string()}, {"arm"}};
  for (std::size_t i = 0; i < commands.size(); ++i) {
    std::vector<std::string> args = {"command"};
    args.insert(args.end(), commands[i].begin(), commands[i].end());
    args.insert(args.end(), {"--domain", domain, "--namespace", ns, "--timeout", "15"});
    const std::string tag = dir.string() + "/step" + std::to_string(i);
    script += telemetry(args) + " >" + quoted(tag + ".out") + " 2>" + quoted(tag + ".err") + "; echo $? >" +
              quoted(tag + ".rc") + "\n";
  }
  script += "wait $pid; echo $? >" + quoted((dir / "sim.rc").string()) + "\n";
  std::ofstream(dir / "script.sh") << script;
  ASSERT_EQ(std::system(("/bin/sh " + quoted((dir / "script.sh").string())).c_str()), 0);

  // THEN SET_SCENARIO is answered as rejected with the loader's line, not as applied
  const std::string set = fileText(dir / "step0.out");
  EXPECT_EQ(std::stoi(fileText(dir / "step0.rc")), 1) << set << fileText(dir / "step0.err");
  EXPECT_THAT(set, HasSubstr("rejected: command 1 (SET_SCENARIO): " + (dir / "bad.toml").string() + ": field"));
  EXPECT_THAT(set, Not(HasSubstr("applied")));
  // AND ARM is answered as failed, with the vehicle's reason
  const std::string arm = fileText(dir / "step1.out");
  EXPECT_EQ(std::stoi(fileText(dir / "step1.rc")), 1) << arm << fileText(dir / "step1.err");
  EXPECT_THAT(arm, HasSubstr("command 2 (ARM) failed: "));
  EXPECT_THAT(arm, HasSubstr("'gains.x.delta0'"));
  // AND the vehicle exits 2 with the same line, and no run folder
  EXPECT_EQ(std::stoi(fileText(dir / "sim.rc")), 2) << fileText(dir / "sim.err");
  EXPECT_THAT(fileText(dir / "sim.err"), HasSubstr("'gains.x.delta0'"));
  EXPECT_FALSE(std::filesystem::exists(dir / "run"));
}

TEST_F(FunnelTelemetryCli, CommandsAreAnsweredAndOnlyAcceptedOnesAreCarriedOut) {
  const auto applied = dir / "applied.txt";
  const auto scenario = dir / "paper.toml";
  std::ofstream(scenario) << "[scenario]\n";
  struct Step {
    std::vector<std::string> words;
    int status;
    const char* says;
  };
  const std::vector<Step> steps = {
      {{"start"}, 1, "rejected: command 1 (START): not allowed while disarmed"},
      {{"arm"}, 0, "command 1 (ARM) applied: mode armed, not running"},
      {{"arm"}, 1, "rejected: command 2 (ARM): not allowed while armed (ARM needs the vehicle disarmed)"},
      {{"scenario", scenario.string()}, 1, "SET_SCENARIO needs the vehicle disarmed"},
      {{"start"}, 0, "command 2 (START) accepted"},
      {{"setpoint", "nan", "0", "1", "0"}, 1, "position_m[0]: value nan is not allowed"},
      {{"setpoint", "0", "0", "-5", "0"}, 1, "position_m[2]: value -5 is not allowed"},
      {{"setpoint", "1.5", "-2", "3", "0.5"}, 0, "command 3 (SET_SETPOINT) applied: mode armed, running"},
      {{"stop"}, 0, "command 4 (STOP) accepted"},
      {{"disarm"}, 0, "command 5 (DISARM) applied: mode disarmed"},
      {{"scenario", scenario.string()}, 0, "command 6 (SET_SCENARIO) accepted"},
  };
  std::string script = vehicle({"--linger", "40", "--applied", applied.string()}) + " >/dev/null 2>&1 & pid=$!\n";
  for (std::size_t i = 0; i < steps.size(); ++i) {
    std::vector<std::string> args = {"command"};
    args.insert(args.end(), steps[i].words.begin(), steps[i].words.end());
    args.insert(args.end(), {"--domain", domain, "--namespace", ns, "--timeout", "10"});
    const std::string tag = dir.string() + "/step" + std::to_string(i);
    script += telemetry(args) + " >" + quoted(tag + ".out") + " 2>" + quoted(tag + ".err") + "; echo $? >" +
              quoted(tag + ".rc") + "\n";
  }
  script += "kill $pid; wait $pid\n";
  std::ofstream(dir / "script.sh") << script;
  ASSERT_EQ(std::system(("/bin/sh " + quoted((dir / "script.sh").string())).c_str()), 0);

  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::string tag = "step" + std::to_string(i);
    const std::string out = fileText(dir / (tag + ".out"));
    const std::string err = fileText(dir / (tag + ".err"));
    EXPECT_EQ(std::stoi(fileText(dir / (tag + ".rc"))), steps[i].status) << steps[i].words[0] << ": " << out << err;
    EXPECT_THAT(out, HasSubstr(steps[i].says)) << out << err;
  }
  // Only the accepted commands reached the vehicle, in order, with their values.
  EXPECT_EQ(fileText(applied),
            "1 ARM 0 0 0 0 \n"
            "2 START 0 0 0 0 \n"
            "3 SET_SETPOINT 1.5 -2 3 0.5 \n"
            "4 STOP 0 0 0 0 \n"
            "5 DISARM 0 0 0 0 \n"
            "6 SET_SCENARIO 0 0 0 0 " +
                scenario.string() + "\n");
}

TEST_F(FunnelTelemetryCli, ACommandWithoutAVehicleTimesOutWithOneLine) {
  const CliResult r = run({"command", "arm", "--domain", domain, "--namespace", ns, "--timeout", "0.5"});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, StartsWith("funnel-telemetry: no vehicle status on rt/" + ns));
}

TEST_F(FunnelTelemetryCli, BadArgumentsGiveOneLineAndExitTwo) {
  const std::string out = (dir / "x.csv").string();
  const std::vector<std::vector<std::string>> cases = {
      {},
      {"bogus"},
      {"record"},
      {"record", "--out", out, "--domain", "233"},
      {"record", "--out", out, "--domain", "-1"},
      {"record", "--out", out, "--namespace", "bad name"},
      {"record", "--out", out, "--namespace", "/quad0"},
      {"record", "--out", (dir / "a_file" / "x.csv").string()},  // a folder that cannot be made
      {"record", "--out", dir.string()},                         // a folder, not a file
      {"record", "--out", (dir / "earlier.csv").string()},       // an earlier recording, without --force
      {"record", "--out", out, "--duration", "0x10"},
      {"record", "--out", out, "--duration", "0"},
      {"record", "--out", out, "--duration", "nan"},
      {"record", "--out", out, "--samples", "0"},
      {"record", "--out", out, "--profile", (dir / "missing.xml").string()},
      {"command"},
      {"command", "fly"},
      {"command", "arm", "now"},
      {"command", "setpoint", "1", "2"},
      {"command", "setpoint", "a", "0", "1", "0"},
      {"command", "setpoint", "1e99", "0", "1", "0"},
      {"command", "scenario"},
      {"command", "scenario", std::string(300, 'a')},
      {"command", "arm", "--timeout", "0"},
      {"command", "arm", "--domain", "999"},
  };
  std::ofstream(dir / "a_file") << "not a folder\n";
  std::ofstream(dir / "earlier.csv") << "an earlier recording\n";
  for (const auto& args : cases) {
    std::string shown;
    for (const auto& a : args) {
      shown += a.substr(0, 40) + " ";
    }
    const CliResult r = run(args);
    EXPECT_EQ(r.status, kBadArguments) << shown << r.out << r.err;
    EXPECT_EQ(lineCount(r.err), 1U) << shown << r.err;
    EXPECT_THAT(r.err, StartsWith("funnel-telemetry: ")) << shown;
    EXPECT_TRUE(r.out.empty()) << shown << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "x.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.csv.partial"));
  EXPECT_EQ(fileText(dir / "earlier.csv"), "an earlier recording\n");
}

}  // namespace
}  // namespace funnelfc::test::dds
