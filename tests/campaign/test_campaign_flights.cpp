// Campaigns flown through funnel-campaign: the engines give byte-identical results, an interrupted or killed
// campaign keeps its rows and resumes without re-flying them, and a run re-flown alone reproduces its row.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <nlohmann/json.hpp>
#include <thread>

#include "../common/cli_tool.hpp"
#include "campaign_files.hpp"
#include "funnelfc/sim/runner.hpp"

namespace funnelfc::test {
namespace {

using ::testing::HasSubstr;

std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

class CampaignFlights : public ::testing::Test {
 protected:
  CliResult run(const std::vector<std::string>& args) const {
    return runTool(FUNNEL_CAMPAIGN_EXE, args, dir.path(), "300");
  }
  CliResult fly(const std::filesystem::path& campaign, const std::filesystem::path& out,
                std::vector<std::string> extra = {}) const {
    std::vector<std::string> args = {"--campaign", campaign.string(), "--out", out.string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  }
  /// A campaign of @p runs runs of @p duration_s seconds of the short scenario, into the test's folder.
  std::filesystem::path longerCampaign(int runs, double duration_s) const {
    const std::filesystem::path file = dir / "longer.toml";
    writeText(file, campaignText("[[dispersions]]\nfield = \"scenario.duration_s\"\nkind = \"choice\"\nvalues = [" +
                                     std::to_string(duration_s) +
                                     "]\n[[dispersions]]\nfield = \"plant.mass_factor\"\nkind = \"uniform\"\n"
                                     "low = 0.9\nhigh = 1.1\n",
                                 runs));
    return file;
  }
  TempDir dir;
};

TEST_F(CampaignFlights, LocalAndParallelEnginesGiveByteIdenticalRunsAndSummary) {
  const CliResult local = fly(kSmallCampaign, dir / "local", {"--jobs", "2"});
  ASSERT_EQ(local.status, 0) << local.err;
  const CliResult parallel = fly(kSmallCampaign, dir / "parallel", {"--engine", "parallel", "--jobs", "2"});
  ASSERT_EQ(parallel.status, 0) << parallel.err << parallel.out;
  const std::string runs = readText(dir / "local" / "runs.csv");
  EXPECT_EQ(lineCount(runs), 7U);  // header and 6 runs × 1 controller
  EXPECT_EQ(readText(dir / "parallel" / "runs.csv"), runs);
  EXPECT_EQ(readText(dir / "parallel" / "summary.json"), readText(dir / "local" / "summary.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "parallel" / "parallel.log"));
  EXPECT_TRUE(std::filesystem::exists(dir / "parallel" / "shards" / "1.csv"));
  // One thread or two: the same rows (runScenario is safe on several threads and the rows do not depend on them).
  ASSERT_EQ(fly(kSmallCampaign, dir / "one", {"--jobs", "1"}).status, 0);
  EXPECT_EQ(readText(dir / "one" / "runs.csv"), runs);
  // The summary holds the documented keys (docs/campaigns.md).
  const nlohmann::json s = nlohmann::json::parse(readText(dir / "local" / "summary.json"));
  for (const char* key : {"rate", "lower95", "upper95"}) {
    EXPECT_TRUE(s["controllers"]["ppc_nftsmc"]["containment"].contains(key)) << key;
  }
  for (const char* key : {"p50", "p95", "p99", "max"}) {
    EXPECT_TRUE(s["controllers"]["ppc_nftsmc"]["post_fault_rms_m"].contains(key)) << key;
  }
  EXPECT_EQ(s["default_controller"], "ppc_nftsmc");
  // A second invocation finds every row flown, flies none and merges the same files.
  ASSERT_EQ(fly(kSmallCampaign, dir / "local", {"--jobs", "2"}).status, 0);
  EXPECT_EQ(readText(dir / "local" / "runs.csv"), runs);
  EXPECT_EQ(lineCount(readText(dir / "local" / "shards" / "0.csv")), 7U);
}

TEST_F(CampaignFlights, AnInterruptedAndAKilledCampaignKeepTheirRowsAndResumeWithoutReflyingThem) {
  constexpr int kRuns = 60;
  const std::filesystem::path campaign = longerCampaign(kRuns, 10.0);
  ASSERT_EQ(fly(campaign, dir / "reference", {"--jobs", "2"}).status, 0);
  const std::string reference = readText(dir / "reference" / "runs.csv");
  const std::filesystem::path out = dir / "resumed";
  const std::filesystem::path shard = out / "shards" / "0.csv";
  auto rowsIn = [&] { return std::filesystem::exists(shard) ? lineCount(readText(shard)) : 0U; };

  // Ctrl-C: the runs in flight end, the finished rows stay, exit 130.
  {
    BackgroundTool tool(FUNNEL_CAMPAIGN_EXE, {"--campaign", campaign.string(), "--out", out.string(), "--jobs", "1"},
                        dir.path(), "sigint");
    ASSERT_TRUE(tool.started());
    while (rowsIn() < 4) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    tool.signal(SIGINT);
    const CliResult r = tool.wait();
    EXPECT_EQ(r.status, 130) << r.err;
    EXPECT_THAT(r.err, HasSubstr("the same command resumes"));
  }
  const std::size_t after_sigint = rowsIn();
  EXPECT_GE(after_sigint, 4U);
  EXPECT_LT(after_sigint, static_cast<std::size_t>(kRuns + 1));
  EXPECT_FALSE(std::filesystem::exists(out / "runs.csv"));

  // kill -9 of a shard: whole lines stay; a torn line (written here) is discarded on resume.
  {
    BackgroundTool tool(FUNNEL_CAMPAIGN_EXE,
                        {"--campaign", campaign.string(), "--out", out.string(), "--shard", "0/1", "--jobs", "1"},
                        dir.path(), "killed");
    ASSERT_TRUE(tool.started());
    while (rowsIn() < after_sigint + 4) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    tool.signal(SIGKILL);
    (void)tool.wait();
  }
  const std::string kept = readText(shard);
  ASSERT_LT(lineCount(kept), static_cast<std::size_t>(kRuns + 1)) << "the shard finished before it was killed";
  {
    std::ofstream torn(shard, std::ios::app | std::ios::binary);
    torn << "59,ppc_nftsmc,123,ok,,10,0.95";
  }
  const CliResult resumed = fly(campaign, out, {"--jobs", "2"});
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(readText(out / "runs.csv"), reference);
  const std::string final_shard = readText(shard);
  EXPECT_EQ(final_shard.substr(0, kept.size()), kept);  // the kept rows were not flown again
  EXPECT_EQ(lineCount(final_shard), static_cast<std::size_t>(kRuns + 1));
}

TEST_F(CampaignFlights, ARunReflownAloneReproducesItsRowAndItsScenarioFliesInFunnelSim) {
  ASSERT_EQ(fly(kSmallCampaign, dir / "campaign", {"--jobs", "2"}).status, 0);
  const std::vector<std::string> rows = lines(readText(dir / "campaign" / "runs.csv"));
  ASSERT_EQ(rows.size(), 7U);
  const std::filesystem::path alone = dir / "alone";
  const CliResult r = run(
      {"--campaign", kSmallCampaign.string(), "--out", alone.string(), "--only", "3", "--controller", "ppc_nftsmc"});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<std::string> mine = lines(readText(alone / "runs.csv"));
  ASSERT_EQ(mine.size(), 2U);
  EXPECT_EQ(mine[0], rows[0]);
  EXPECT_EQ(mine[1], rows[4]);  // run 3
  for (const char* file : {"telemetry.csv", "flight.ulg", "metrics.json", "scenario.toml"}) {
    EXPECT_TRUE(std::filesystem::exists(alone / file)) << file;
  }
  // funnel-sim flies the materialized scenario from its own folder to the same control outputs.
  const CliResult sim = runTool(FUNNEL_SIM_EXE,
                                {"--scenario", (alone / "scenario.toml").string(), "--out", (dir / "sim").string(),
                                 "--quiet", "--no-csv", "--no-ulog"},
                                dir.path());
  ASSERT_EQ(sim.status, 0) << sim.err;
  const nlohmann::json metrics = nlohmann::json::parse(readText(dir / "sim" / "metrics.json"));
  EXPECT_THAT(rows[4], HasSubstr("," + metrics["control_output_hash"].get<std::string>()));
  // The summary's command for a failing run is this one.
  const nlohmann::json s = nlohmann::json::parse(readText(dir / "campaign" / "summary.json"));
  for (const nlohmann::json& f : s["controllers"]["ppc_nftsmc"]["failing_runs"]) {
    EXPECT_THAT(f["command"].get<std::string>(), HasSubstr("--only " + std::to_string(f["run"].get<int>())));
  }
}

}  // namespace
}  // namespace funnelfc::test

namespace funnelfc::test {
namespace {

TEST(CampaignMetricsWindowPaper, ThePaperRunsPostFaultWindowIsItsFixedWindowAndItsHashIsUnchanged) {
  // Onset 40 s + 5 s to the end is [45, 80): the window relative to the onset gives the fixed window's figure.
  const sim::RunResult r = sim::runScenario(sim::loadScenario(kPaperScenario), sim::RunOptions{});
  EXPECT_EQ(r.metrics.position_rms_post_fault_window, r.metrics.position_rms_post_fault_45_80);
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.metrics.control_output_hash));
  EXPECT_STREQ(hash, "19a4e2ecaed276b4");  // as test_realistic_scenario.cpp pins it
}

}  // namespace
}  // namespace funnelfc::test
