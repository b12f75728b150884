// The Slurm engine on a real cluster: tools/slurm_single_node.sh starts munged, slurmctld and slurmd (Debian's
// munge and slurm-wlm, no systemd) for one funnel-campaign --engine slurm, whose job array must give the local
// engine's runs.csv and summary.json byte for byte; a second submission finds every row flown.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../common/cli_tool.hpp"
#include "campaign_files.hpp"

namespace funnelfc::test {
namespace {

using ::testing::HasSubstr;

const std::string kCluster = (kSourceDir / "tools/slurm_single_node.sh").string();

class CampaignSlurm : public ::testing::Test {
 protected:
  /// funnel-campaign with @p args, on a single-node cluster of its own.
  CliResult onCluster(const std::vector<std::string>& args, const std::string& name) const {
    std::vector<std::string> words = {"--dir", (dir / name).string(), "--", FUNNEL_CAMPAIGN_EXE};
    words.insert(words.end(), args.begin(), args.end());
    return runTool(kCluster, words, dir.path(), "300");
  }
  TempDir dir;
};

TEST_F(CampaignSlurm, AJobArrayOnASingleNodeClusterGivesTheLocalEnginesRunsAndSummary) {
  const std::vector<std::string> slurm = {
      "--campaign", kSmallCampaign.string(), "--out", (dir / "slurm").string(), "--engine", "slurm", "--shards", "3",
      "--quiet"};
  const CliResult flown = onCluster(slurm, "cluster");
  if (flown.status == 77) {
    GTEST_SKIP() << flown.err;
  }
  ASSERT_EQ(flown.status, 0) << flown.err << flown.out;
  const CliResult local =
      runTool(FUNNEL_CAMPAIGN_EXE,
              {"--campaign", kSmallCampaign.string(), "--out", (dir / "local").string(), "--quiet"}, dir.path(), "300");
  ASSERT_EQ(local.status, 0) << local.err;

  EXPECT_EQ(readText(dir / "slurm" / "runs.csv"), readText(dir / "local" / "runs.csv"));
  EXPECT_EQ(readText(dir / "slurm" / "summary.json"), readText(dir / "local" / "summary.json"));
  // The job array ran: its script, one output file and one shard per task.
  EXPECT_THAT(readText(dir / "slurm" / "campaign.sbatch"), HasSubstr("#SBATCH --array=0-2\n"));
  for (const char* shard : {"0.csv", "1.csv", "2.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "slurm" / "shards" / shard)) << shard;
  }
  int outputs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "slurm")) {
    outputs += entry.path().filename().string().rfind("slurm-", 0) == 0 ? 1 : 0;
  }
  EXPECT_EQ(outputs, 3);
  // The cluster's folder is gone once the command ended (daemons stopped, nothing left behind).
  EXPECT_FALSE(std::filesystem::exists(dir / "cluster"));

  // Submitted again on a fresh cluster: every shard finds its rows flown and the merge gives the same files.
  const std::string before = readText(dir / "slurm" / "shards" / "1.csv");
  ASSERT_EQ(onCluster(slurm, "again").status, 0);
  EXPECT_EQ(readText(dir / "slurm" / "shards" / "1.csv"), before);
  EXPECT_EQ(readText(dir / "slurm" / "runs.csv"), readText(dir / "local" / "runs.csv"));
}

TEST_F(CampaignSlurm, TheClusterScriptRefusesBadArgumentsWithOneLineAndPassesOnTheCommandsStatus) {
  const CliResult unknown = runTool(kCluster, {"--nodes", "2", "--", "true"}, dir.path());
  EXPECT_EQ(unknown.status, 2);
  EXPECT_THAT(unknown.err, HasSubstr("argument \"--nodes\" is not allowed"));
  const CliResult none = runTool(kCluster, {"--dir", (dir / "c").string()}, dir.path());
  EXPECT_EQ(none.status, 2);
  EXPECT_THAT(none.err, HasSubstr("COMMAND: missing"));
  const CliResult failing = runTool(kCluster, {"--dir", (dir / "f").string(), "--", "sh", "-c", "exit 5"}, dir.path());
  if (failing.status == 77) {
    GTEST_SKIP() << failing.err;
  }
  EXPECT_EQ(failing.status, 5) << failing.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "f"));
}

}  // namespace
}  // namespace funnelfc::test
