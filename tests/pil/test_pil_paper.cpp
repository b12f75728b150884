// The paper scenario flown by the firmware image under QEMU (funnel-sim --pil): SPEC §4 holds, the metrics agree
// with SITL's within what the float libraries explain, and the recorded UART stream decodes into the same
// telemetry.csv. One 80 s run, 80 001 exchanges: minutes of wall time, so ctest runs it alone.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "../common/cli_tool.hpp"

namespace funnelfc::test {
namespace {

const std::filesystem::path kPilImage = FUNNELFC_PIL_IMAGE;
const std::string kPaper = std::string(FUNNELFC_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

nlohmann::json metricsOf(const std::filesystem::path& run) {
  std::ifstream in(run / "metrics.json");
  return nlohmann::json::parse(in);
}

TEST(PilPaper, TheImageFliesThePaperScenarioWithinSpecAsSitlDoesAndItsUartStreamDecodesToTheSameCsv) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_paper_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path pil = dir / "pil";
  const std::filesystem::path sitl = dir / "sitl";

  // WHEN the image flies the 80 s paper run, and SITL the same scenario
  const CliResult flown = runTool(FUNNEL_SIM_EXE, {"--scenario", kPaper, "--pil", kPilImage.string(), "--out",
                                                   pil.string(), "--check", "--quiet"},
                                  dir, "1500");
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
  for (std::size_t c = 0; c < 6; ++c) {
    const double pil_ratio = m["channels"][c]["max_funnel_ratio"];
    const double sitl_ratio = s["channels"][c]["max_funnel_ratio"];
    EXPECT_NEAR(pil_ratio, sitl_ratio, 0.01) << "channel " << c;
    EXPECT_EQ(m["channels"][c]["funnel_events"], 0) << "channel " << c;
  }
  for (const char* key : {"position_rms_nominal_10_40", "position_rms_post_fault_45_80", "position_max_error_after_fault"}) {
    const double a = m[key];
    const double b = s[key];
    EXPECT_NEAR(a, b, 0.02 * b + 1e-5) << key;  // within 2 % (plus 10 µm for the nominal RMS of 0.2 mm)
  }

  // and the firmware→host UART capture decodes into the run's telemetry.csv, byte for byte
  const std::filesystem::path decoded = dir / "decoded.csv";
  const CliResult d = runTool(FUNNEL_PIL_DECODE_EXE, {"--in", (pil / "uart_from_firmware.bin").string(), "--out",
                                                      decoded.string()},
                              dir);
  ASSERT_EQ(d.status, 0) << d.err;
  EXPECT_NE(d.out.find("80000 telemetry rows"), std::string::npos) << d.out;
  EXPECT_TRUE(fileText(decoded) == fileText(pil / "telemetry.csv")) << "decoded CSV differs from the run's";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace funnelfc::test
