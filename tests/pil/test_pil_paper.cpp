// The paper scenario flown by the firmware image under QEMU (funnel-sim --pil): SPEC §4 holds, the metrics agree
// with SITL's within what the float libraries explain, and the recorded frame stream decodes into the same
// telemetry.csv. One 80 s run, 80 001 exchanges over the semihosting console (~15 s of wall time; over the UART it
// would be ~7 minutes), beside the same stretch over both transports.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../common/cli_tool.hpp"
#include "funnelfc/ulog/reader.hpp"

namespace funnelfc::test {
namespace {

const std::filesystem::path kPilImage = FUNNELFC_PIL_IMAGE;
const std::string kPaper = std::string(FUNNELFC_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

nlohmann::json metricsOf(const std::filesystem::path& run) {
  std::ifstream in(run / "metrics.json");
  return nlohmann::json::parse(in);
}

TEST(PilPaper, TheImageFliesThePaperScenarioWithinSpecAsSitlDoesAndItsFrameStreamDecodesToTheSameCsv) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_paper_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path pil = dir / "pil";
  const std::filesystem::path sitl = dir / "sitl";

  // WHEN the image flies the 80 s paper run, and SITL the same scenario
  const CliResult flown = runTool(
      FUNNEL_SIM_EXE, {"--scenario", kPaper, "--pil", kPilImage.string(), "--out", pil.string(), "--check", "--quiet"},
      dir, "300");
  ASSERT_EQ(flown.status, 0) << flown.err;  // --check: exit 1 when a SPEC §4 criterion is not met
  const CliResult reference =
      runTool(FUNNEL_SIM_EXE, {"--scenario", kPaper, "--out", sitl.string(), "--check", "--quiet"}, dir);
  ASSERT_EQ(reference.status, 0) << reference.err;

  // THEN SPEC §4 holds in PIL, every period was one exchange, nothing was rejected either way
  const nlohmann::json m = metricsOf(pil);
  const nlohmann::json s = metricsOf(sitl);
  EXPECT_TRUE(m["spec4_failures"].empty()) << m["spec4_failures"].dump();
  EXPECT_EQ(m["steps"], 80000);
  EXPECT_EQ(m["pil"]["exchanges"], 80001);  // ARM and 80 000 steps
  EXPECT_EQ(m["pil"]["host_decoder"]["frames_rejected"], 0);
  EXPECT_EQ(m["pil"]["firmware_receiver"]["frames_rejected"], 0);
  EXPECT_EQ(m["pil"]["firmware_receiver"]["frames_ok"], 80001);
  EXPECT_EQ(m["failsafe_steps"], 0);

  // and its metrics are SITL's to within what the image's float library explains (its own powf within 3 ulp,
  // newlib's sinf/expf/log1pf: motor commands differ by ~1e-5 of their range, and the closed loop carries the
  // difference along without amplifying it; see README, "Processor in the loop")
  for (const char* channel : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    const double pil_ratio = m["channels"][channel]["max_funnel_ratio"];
    const double sitl_ratio = s["channels"][channel]["max_funnel_ratio"];
    EXPECT_NEAR(pil_ratio, sitl_ratio, 0.01) << channel;
    EXPECT_EQ(m["channels"][channel]["funnel_events"], 0) << channel;
  }
  const auto near = [](double a, double b, const char* what) {
    EXPECT_NEAR(a, b, 0.02 * b + 1e-5) << what;  // within 2 % (plus 10 µm for the nominal RMS of 0.2 mm)
  };
  near(m["position_rms_m"]["nominal_10_40"], s["position_rms_m"]["nominal_10_40"], "RMS [10, 40) s");
  near(m["position_rms_m"]["post_fault_45_80"], s["position_rms_m"]["post_fault_45_80"], "RMS [45, 80) s");
  near(m["position_max_error_after_fault_m"], s["position_max_error_after_fault_m"], "max error after the fault");

  // and the firmware→host capture decodes into the run's telemetry.csv, byte for byte (the plant's truth,
  // which the wire does not carry, taken from the host's rows of the same steps)
  const std::filesystem::path decoded = dir / "decoded.csv";
  const CliResult d = runTool(FUNNEL_PIL_DECODE_EXE,
                              {"--in", (pil / "uart_from_firmware.bin").string(), "--out", decoded.string(), "--truth",
                               (pil / "telemetry.csv").string()},
                              dir);
  ASSERT_EQ(d.status, 0) << d.err;
  EXPECT_NE(d.out.find("80000 telemetry rows"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("plant truth of 80000 of 80000 rows"), std::string::npos) << d.out;
  EXPECT_TRUE(fileText(decoded) == fileText(pil / "telemetry.csv")) << "decoded CSV differs from the run's";
  std::filesystem::remove_all(dir);
}

TEST(PilRun, RepublishesItsTelemetryOnDdsAsASitlRunDoes) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_dds_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string domain = std::to_string(100U + static_cast<unsigned>(getpid()) % 100U);
  const std::string ns = "pil" + std::to_string(getpid());
  const std::filesystem::path run = dir / "run";
  const std::filesystem::path recorded = dir / "recorded.csv";
  const std::string shell =
      "(timeout 120 " + quoted(FUNNEL_TELEMETRY_EXE) + " record --out " + quoted(recorded.string()) + " --domain " +
      domain + " --namespace " + ns + " --duration 25 --quiet > " + quoted((dir / "recorder.out").string()) +
      " 2>&1 & timeout 120 " + quoted(FUNNEL_SIM_EXE) + " --scenario " + quoted(kPaper) + " --pil " +
      quoted(kPilImage.string()) + " --duration 1 --dds --dds-wait-reader 10" + " --dds-domain " + domain +
      " --dds-namespace " + ns + " --out " + quoted(run.string()) + " --quiet; status=$?; wait; exit $status)";
  ASSERT_EQ(std::system(shell.c_str()), 0) << fileText(dir / "recorder.out");
  const std::vector<std::string> sent = lines(fileText(run / "telemetry.csv"));
  const std::vector<std::string> got = lines(fileText(recorded));
  ASSERT_EQ(sent.size(), 1001U);  // header + 1000 steps
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front(), sent.front());
  // Lockstep PIL over the semihosting console runs at about 5x real time, and the telemetry topic is best effort
  // (as in a SITL run): a row may be dropped on the way, none may change. Every recorded row is the run's row of
  // the same step, in the run's order, once.
  std::size_t next = 1;
  for (std::size_t i = 1; i < got.size(); ++i) {
    while (next < sent.size() && sent[next] != got[i]) {
      ++next;
    }
    ASSERT_LT(next, sent.size()) << "recorded row " << i << " is not a row of the run after the one before: " << got[i];
    ++next;
  }
  RecordProperty("rows_recorded", std::to_string(got.size() - 1));
  EXPECT_GE(got.size() - 1, 500U) << "best effort over loopback lost more than half of 1000 rows";
  // The PIL run's flight.ulg: the tests' own ULog reader accepts it, and it says where the task ran.
  const std::string check = "/usr/bin/python3 " +
                            quoted(std::string(FUNNELFC_SOURCE_DIR) + "/tests/ulog/ulog_check.py") + " " +
                            quoted((run / "flight.ulg").string()) + " > /dev/null";
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
  const ulog::Log log = ulog::read(run / "flight.ulg");
  EXPECT_EQ(log.info.at("ver_hw"), "PIL netduinoplus2");
  std::size_t positions = 0;
  for (const auto& [id, topic] : log.topics) {
    positions += topic.name == "vehicle_local_position" ? topic.samples.size() : 0U;
  }
  EXPECT_EQ(positions, 1000U);
  std::filesystem::remove_all(dir);
}

TEST(PilRun, TheUartAndTheSemihostingConsoleFlyTheSameRunByteForByte) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_transports_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // WHEN the first 2 s of the paper run are flown over each transport (2 001 exchanges: ~10 s on the UART)
  for (const char* transport : {"uart", "semihosting"}) {
    const CliResult r = runTool(FUNNEL_SIM_EXE,
                                {"--scenario", kPaper, "--pil", kPilImage.string(), "--pil-transport", transport,
                                 "--duration", "2", "--out", (dir / transport).string(), "--quiet"},
                                dir, "300");
    ASSERT_EQ(r.status, 0) << transport << ": " << r.err;
    EXPECT_EQ(metricsOf(dir / transport)["pil"]["transport"], transport);
  }
  // THEN the telemetry and the frames sent to the image are the same, byte for byte: only the bytes' way differed
  for (const char* file : {"telemetry.csv", "uart_to_firmware.bin"}) {
    const std::string uart = fileText(dir / "uart" / file);
    EXPECT_FALSE(uart.empty()) << file;
    EXPECT_TRUE(uart == fileText(dir / "semihosting" / file)) << file << " differs between the transports";
  }
  // AND the image's answers are as many bytes (they differ only in exec_last_ns, its cycle timer, which follows the
  // host's clock under QEMU: test_pil compares them with it left out)
  EXPECT_EQ(fileText(dir / "uart" / "uart_from_firmware.bin").size(),
            fileText(dir / "semihosting" / "uart_from_firmware.bin").size());
  std::filesystem::remove_all(dir);
}

TEST(PilRun, SettingsTheImageCannotFollowAreRefusedWithOneLine) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_flags_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  struct Case {
    std::vector<std::string> extra;
    std::string named;  // the flag the line must name
  };
  for (const Case& c :
       {Case{{"--realtime"}, "--realtime"}, Case{{"--switching", "tanh"}, "--switching"},
        Case{{"--rate-hz", "500"}, "--rate-hz"}, Case{{"--position-divider", "2"}, "--position-divider"},
        Case{{"--dds", "--await-arm"}, "--await-arm"}}) {
    std::vector<std::string> args = {"--scenario", kPaper, "--pil", kPilImage.string(), "--quiet"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const CliResult r = runTool(FUNNEL_SIM_EXE, args, dir);
    EXPECT_EQ(r.status, 2) << c.named;
    EXPECT_EQ(lines(r.err).size(), 1U) << r.err;
    EXPECT_NE(r.err.find("--pil: " + c.named + " is not possible"), std::string::npos) << r.err;
  }
  const CliResult transport = runTool(
      FUNNEL_SIM_EXE, {"--scenario", kPaper, "--pil", kPilImage.string(), "--pil-transport", "usb", "--quiet"}, dir);
  EXPECT_EQ(transport.status, 2);
  EXPECT_EQ(lines(transport.err).size(), 1U) << transport.err;
  EXPECT_NE(transport.err.find("--pil-transport: value \"usb\" is not allowed (expected \"semihosting\" or \"uart\")"),
            std::string::npos)
      << transport.err;
  const CliResult missing =
      runTool(FUNNEL_SIM_EXE, {"--scenario", kPaper, "--pil", (dir / "none.elf").string(), "--quiet"}, dir);
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(lines(missing.err).size(), 1U) << missing.err;
  EXPECT_NE(missing.err.find("no such file"), std::string::npos) << missing.err;
  std::filesystem::remove_all(dir);
}

/// The paper scenario with @p replace_old replaced by @p replace_new and @p extra appended, written to @p file.
void writePaperVariant(const std::filesystem::path& file, const std::string& replace_old,
                       const std::string& replace_new, const std::string& extra) {
  std::string text = fileText(kPaper);
  const std::string vehicle_line = "vehicle = \"../../board_configs/paper_quad/vehicle.toml\"";
  ASSERT_NE(text.find(vehicle_line), std::string::npos) << vehicle_line;
  text.replace(text.find(vehicle_line), vehicle_line.size(),
               "vehicle = \"" + std::string(FUNNELFC_SOURCE_DIR) + "/board_configs/paper_quad/vehicle.toml\"");
  if (!replace_old.empty()) {
    ASSERT_NE(text.find(replace_old), std::string::npos) << replace_old;
    text.replace(text.find(replace_old), replace_old.size(), replace_new);
  }
  std::ofstream(file) << text << extra;
}

TEST(PilRun, AScenarioTheImageDoesNotFlyIsRefusedInOneLineNamingWhatDiffers) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_fingerprint_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  struct Case {
    const char* name;
    std::string old_text, new_text, extra;
    std::string named;  // what the line must say differs
  };
  const std::vector<Case> cases = {
      {"another_gain", "", "", "\n[gains.x]\nalpha = 2.0\n", "(gains differ: image 0x"},
      {"another_rate", "", "", "\n[controller]\ncontrol_rate_hz = 500\n",
       "(control rate differs: image 1000 Hz, scenario 500 Hz)"},
      {"another_reference", "offset = 1.0\nslope = 0.1", "offset = 1.5\nslope = 0.1", "",
       "(reference differ: image 0x"},
  };
  for (const Case& c : cases) {
    const std::filesystem::path file = dir / (std::string(c.name) + ".toml");
    writePaperVariant(file, c.old_text, c.new_text, c.extra);
    const auto start = std::chrono::steady_clock::now();

    const CliResult r =
        runTool(FUNNEL_SIM_EXE, {"--scenario", file.string(), "--pil", kPilImage.string(), "--quiet"}, dir);

    const auto took = std::chrono::steady_clock::now() - start;
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.err;
    EXPECT_EQ(lines(r.err).size(), 1U) << r.err;
    EXPECT_NE(r.err.find("--pil: the image flies another configuration than " + file.string()), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << r.err;
    EXPECT_LT(took, std::chrono::seconds(10)) << c.name;
  }
  // The scenario the image was built from is accepted: the same fingerprint (a 0.1 s run).
  const std::filesystem::path same = dir / "same.toml";
  writePaperVariant(same, "duration_s = 80.0", "duration_s = 0.1", "");
  const CliResult ok =
      runTool(FUNNEL_SIM_EXE, {"--scenario", same.string(), "--pil", kPilImage.string(), "--quiet"}, dir);
  EXPECT_EQ(ok.status, 0) << ok.err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace funnelfc::test
