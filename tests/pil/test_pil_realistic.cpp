// The realistic scenario (sim_host/scenarios/paper_realistic.toml: the on-board ESKF on a simulated ICM-42688-P and
// a motion-capture fix, rigid body, 20 ms motor lag, 5 % mismatch) flown by its firmware image under QEMU
// (funnel-sim --pil, RAW_SENSOR frames): the estimator runs on the MCU. The whole 80 s run, fault included (about
// 15 s over the semihosting console; docs/testing.md, "Realistic scenario in PIL"). The bar is SITL's: no funnel
// event, max |e/δ| < 0.9 on every channel, no failsafe, position RMS ≤ 5 mm over [10, 40) s and ≤ 30 mm over
// [45, 80) s, estimated attitude error RMS ≤ 0.5°; and the run is SITL's to within what the image's float library
// explains.

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <nlohmann/json.hpp>

#include "../common/cli_tool.hpp"

namespace funnelfc::test {
namespace {

const std::filesystem::path kImage = FUNNELFC_PIL_REALISTIC_IMAGE;
const std::filesystem::path kPaperImage = FUNNELFC_PIL_IMAGE;
const std::string kRealistic = std::string(FUNNELFC_SOURCE_DIR) + "/sim_host/scenarios/paper_realistic.toml";
const std::string kPaper = std::string(FUNNELFC_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";

constexpr int kSteps = 80'000;
constexpr double kMaxFunnelRatio = 0.9;
constexpr double kNominalRmsM = 0.005;
constexpr double kPostFaultRmsM = 0.030;
constexpr double kAttitudeErrorRmsRad = 0.5 * std::numbers::pi / 180.0;

nlohmann::json metricsOf(const std::filesystem::path& run) {
  std::ifstream in(run / "metrics.json");
  return nlohmann::json::parse(in);
}

TEST(PilRealistic, TheImageFliesTheWholeRunOnItsOnboardEstimatorWithinTheBarAsSitlDoes) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_realistic_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path pil = dir / "pil";
  const std::filesystem::path sitl = dir / "sitl";

  // WHEN the image flies the realistic run, and SITL the same
  const CliResult flown =
      runTool(FUNNEL_SIM_EXE, {"--scenario", kRealistic, "--pil", kImage.string(), "--out", pil.string(), "--quiet"},
              dir, "600");
  ASSERT_EQ(flown.status, 0) << flown.err;
  const CliResult reference =
      runTool(FUNNEL_SIM_EXE, {"--scenario", kRealistic, "--out", sitl.string(), "--quiet"}, dir);
  ASSERT_EQ(reference.status, 0) << reference.err;
  const nlohmann::json m = metricsOf(pil);
  const nlohmann::json s = metricsOf(sitl);

  // THEN every period was one RAW_SENSOR exchange, nothing was rejected either way
  EXPECT_EQ(m["steps"], kSteps);
  EXPECT_EQ(m["pil"]["exchanges"], kSteps + 1);  // ARM and the steps
  EXPECT_EQ(m["pil"]["host_decoder"]["frames_rejected"], 0);
  EXPECT_EQ(m["pil"]["firmware_receiver"]["frames_rejected"], 0);
  EXPECT_EQ(m["pil"]["firmware_receiver"]["frames_ok"], kSteps + 1);

  // AND the bar holds on the true state, with the MCU's estimate
  EXPECT_EQ(m["failsafe_steps"], 0);
  for (const char* channel : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    EXPECT_EQ(m["channels"][channel]["funnel_events"], 0) << channel;
    EXPECT_LT(m["channels"][channel]["max_funnel_ratio"].get<double>(), kMaxFunnelRatio) << channel;
  }
  EXPECT_LE(m["position_rms_m"]["nominal_10_40"].get<double>(), kNominalRmsM);
  EXPECT_LE(m["position_rms_m"]["post_fault_45_80"].get<double>(), kPostFaultRmsM);
  EXPECT_TRUE(m["spec4_failures"].empty()) << m["spec4_failures"].dump();
  ASSERT_TRUE(m.contains("estimation")) << m.dump();
  EXPECT_LE(m["estimation"]["attitude_error_rms_rad"].get<double>(), kAttitudeErrorRmsRad);
  EXPECT_EQ(m["estimation"]["steps"], kSteps);
  // AND the estimator's counters crossed the wire: every delivered fix fused on the MCU, as in SITL
  EXPECT_GT(m["estimation"]["fused_fixes"].get<int>(), 7900);
  EXPECT_EQ(m["estimation"]["fused_fixes"], s["estimation"]["fused_fixes"]);
  EXPECT_EQ(m["estimation"]["rejected_fixes"], s["estimation"]["rejected_fixes"]);

  // AND the run is SITL's to within what the image's float library explains (its own powf within 3 ulp,
  // newlib's sinf/cosf/expf/sqrtf against glibc's, now also in the estimator's propagation)
  for (const char* channel : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    EXPECT_NEAR(m["channels"][channel]["max_funnel_ratio"].get<double>(),
                s["channels"][channel]["max_funnel_ratio"].get<double>(), 0.01)
        << channel;
  }
  const auto near = [](double a, double b, const char* what) { EXPECT_NEAR(a, b, 0.05 * b + 1e-5) << what; };
  near(m["position_rms_m"]["nominal_10_40"], s["position_rms_m"]["nominal_10_40"], "RMS [10, 40) s");
  near(m["position_rms_m"]["post_fault_45_80"], s["position_rms_m"]["post_fault_45_80"], "RMS [45, 80) s");
  near(m["position_max_error_after_fault_m"], s["position_max_error_after_fault_m"], "max error after the fault");
  near(m["estimation"]["attitude_error_rms_rad"], s["estimation"]["attitude_error_rms_rad"], "attitude error RMS");
  std::filesystem::remove_all(dir);
}

TEST(PilRealistic, EachImageRefusesTheOtherScenarioInOneLineNamingTheStateSourceFirst) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_realistic_refused_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  struct Case {
    std::string scenario;
    std::filesystem::path image;
    std::string named;
  };
  for (const Case& c : {Case{kRealistic, kPaperImage,
                             "(state source differs: image flies on the true state, scenario on its estimator; "},
                        Case{kPaper, kImage,
                             "(state source differs: image flies on its estimator, scenario on the "
                             "true state; "}}) {
    const CliResult r = runTool(FUNNEL_SIM_EXE, {"--scenario", c.scenario, "--pil", c.image.string(), "--quiet"}, dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(lines(r.err).size(), 1U) << r.err;
    EXPECT_NE(r.err.find("--pil: the image flies another configuration than " + c.scenario), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << r.err;
  }
  std::filesystem::remove_all(dir);
}

TEST(PilRealistic, TwoRunsOfTheSameStretchFlyTheSameControlOutputsBitForBit) {
  // The first 2 s: the estimator aligns on the stand and the transient begins. The hash covers every period's
  // motor commands, thrust, torques and mode as the image reported them; the plant closes the loop through them,
  // so a difference anywhere in the MCU's estimate or control shows.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_pil_realistic_twice_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::array<std::string, 2> hashes;
  for (std::size_t i = 0; i < hashes.size(); ++i) {
    const std::filesystem::path run = dir / ("run" + std::to_string(i));
    const CliResult flown = runTool(
        FUNNEL_SIM_EXE,
        {"--scenario", kRealistic, "--pil", kImage.string(), "--duration", "2", "--out", run.string(), "--quiet"}, dir,
        "300");
    ASSERT_EQ(flown.status, 0) << flown.err;
    hashes[i] = metricsOf(run)["control_output_hash"].get<std::string>();
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace funnelfc::test
