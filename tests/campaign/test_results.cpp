// runs.csv rows and shard files (hostile ones too), the summary's blocks, the post-fault RMS window of the run
// metrics, and the scripts of the parallel and Slurm engines.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "campaign_files.hpp"
#include "funnelfc/sim/campaign/engine.hpp"
#include "funnelfc/sim/campaign/results.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/metrics.hpp"

namespace funnelfc::test {
namespace {

using sim::campaign::csvHeader;
using sim::campaign::csvLine;
using sim::campaign::parseCsvLine;
using sim::campaign::readShardFile;
using sim::campaign::Row;
using ::testing::HasSubstr;

Row sampleRow() {
  Row r;
  r.run = 12;
  r.controller = "ppc_nftsmc";
  r.seed = 0xDEADBEEFCAFEF00DULL;
  r.draws = {"41.25", "0.1"};
  r.feasible = false;
  r.infeasible_reason = "yaw: peak disturbance torque 0.52 N·m > torque_max 0.5 N·m, \"quoted\"";
  r.contained = true;
  r.max_funnel_ratio = 0.1 + 0.2;  // not short in decimal
  r.funnel_events = 0;
  r.post_fault_rms_m = 1.0 / 3.0;
  r.position_max_error_after_fault_m = 2e-300;
  r.recovery_time_s = sim::RunMetrics::kNone;
  r.chattering = 40.5;
  r.saturated_time_s = 0.155;
  r.lost = true;
  r.control_output_hash = 0xb6d82ca4b643d2eeULL;
  return r;
}

TEST(CampaignResults, ARowRoundTripsThroughItsCsvLineBitForBit) {
  const Row r = sampleRow();
  const std::string line = csvLine(r);
  const std::optional<Row> back = parseCsvLine(line, 2);
  ASSERT_TRUE(back.has_value()) << line;
  EXPECT_EQ(csvLine(*back), line);
  EXPECT_EQ(back->max_funnel_ratio, r.max_funnel_ratio);
  EXPECT_EQ(back->post_fault_rms_m, r.post_fault_rms_m);
  EXPECT_TRUE(std::isnan(back->recovery_time_s));
  EXPECT_EQ(back->infeasible_reason, r.infeasible_reason);
  EXPECT_EQ(back->control_output_hash, r.control_output_hash);
  EXPECT_TRUE(back->lost);
  EXPECT_THAT(line, HasSubstr(",0,1,b6d82ca4b643d2ee"));  // failsafe 0, lost 1, the hash
  EXPECT_THAT(line, HasSubstr(",0.30000000000000004,"));
}

TEST(CampaignResults, AFailedRowKeepsItsReasonAndNoMetrics) {
  Row r;
  r.run = 3;
  r.controller = "nftsmc";
  r.ok = false;
  r.reason = "scenario.toml: field 'gains.x.delta0': value 2 is not allowed (expected > |e(0)| = 2.5, ...)";
  r.draws = {"1", "2"};
  const std::string line = csvLine(r);
  EXPECT_THAT(line, HasSubstr(",failed,"));
  const std::optional<Row> back = parseCsvLine(line, 2);
  ASSERT_TRUE(back.has_value());
  EXPECT_FALSE(back->ok);
  EXPECT_EQ(back->reason, r.reason);
}

TEST(CampaignResults, MalformedLinesAreNotRows) {
  const std::string good = csvLine(sampleRow());
  EXPECT_FALSE(parseCsvLine(good, 3).has_value());                 // another campaign's columns
  EXPECT_FALSE(parseCsvLine(good.substr(0, good.size() / 2), 2));  // torn
  EXPECT_FALSE(parseCsvLine("12,ppc_nftsmc,x,ok" + good.substr(good.find(",ok") + 3), 2));
  EXPECT_FALSE(parseCsvLine("", 2).has_value());
}

class CampaignShardFile : public ::testing::Test {
 protected:
  const std::string header = csvHeader({"a", "b"});
  TempDir dir;
};

TEST_F(CampaignShardFile, ATornLastLineIsLeftOut) {
  const std::string line = csvLine(sampleRow());
  writeText(dir / "0.csv", header + "\n" + line + "\n" + line.substr(0, 20));
  bool torn = false;
  const std::vector<Row> rows = readShardFile(dir / "0.csv", header, 2, &torn);
  EXPECT_EQ(rows.size(), 1U);
  EXPECT_TRUE(torn);
}

TEST_F(CampaignShardFile, AWrongHeaderIsRefusedNamingTheFile) {
  writeText(dir / "0.csv", csvHeader({"a", "c"}) + "\n");
  try {
    (void)readShardFile(dir / "0.csv", header, 2);
    FAIL() << "accepted";
  } catch (const sim::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("0.csv: line 1: the header is not this campaign's"));
  }
}

TEST_F(CampaignShardFile, AGarbledLineInTheMiddleIsRefusedNamingItsLine) {
  const std::string line = csvLine(sampleRow());
  writeText(dir / "0.csv", header + "\n" + line + "\nnot,a,row\n" + line + "\n");
  try {
    (void)readShardFile(dir / "0.csv", header, 2);
    FAIL() << "accepted";
  } catch (const sim::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 3"));
  }
}

TEST(CampaignResults, RowsSortByRunThenByTheFilesControllerOrder) {
  std::vector<Row> rows(4);
  rows[0].run = 1, rows[0].controller = "nftsmc";
  rows[1].run = 0, rows[1].controller = "nftsmc";
  rows[2].run = 1, rows[2].controller = "pid_cascade";
  rows[3].run = 0, rows[3].controller = "pid_cascade";
  sim::campaign::sortRows(rows, {"pid_cascade", "nftsmc"});
  EXPECT_EQ(rows[0].run, 0U);
  EXPECT_EQ(rows[0].controller, "pid_cascade");
  EXPECT_EQ(rows[1].controller, "nftsmc");
  EXPECT_EQ(rows[2].run, 1U);
  EXPECT_EQ(rows[2].controller, "pid_cascade");
}

TEST(CampaignResults, TheSummaryGivesContainmentAndPercentilesOverAllAndFeasibleRuns) {
  const sim::campaign::Campaign c = sim::campaign::loadCampaign(kSmallCampaign, 10);
  std::vector<Row> rows;
  for (std::uint64_t i = 0; i < 10; ++i) {
    Row r = sampleRow();
    r.run = i;
    r.contained = i < 5;
    r.feasible = i % 2 == 0;
    r.post_fault_rms_m = 0.001 * static_cast<double>(i + 1);
    rows.push_back(r);
  }
  rows[9].ok = false;
  const nlohmann::json s = sim::campaign::summarize(c, rows, "small.toml");
  const nlohmann::json& k = s["controllers"]["ppc_nftsmc"];
  EXPECT_DOUBLE_EQ(k["containment"]["rate"].get<double>(), 0.5);
  EXPECT_NEAR(k["containment"]["lower95"].get<double>(), 0.1871, 5e-5);
  EXPECT_NEAR(k["containment"]["upper95"].get<double>(), 0.8129, 5e-5);
  EXPECT_EQ(k["containment"], k["all"]["containment"]);
  EXPECT_EQ(k["post_fault_rms_m"], k["all"]["post_fault_rms_m"]);
  EXPECT_DOUBLE_EQ(k["post_fault_rms_m"]["p50"].get<double>(), 0.005);  // nearest rank of 9 ok rows: the 5th
  EXPECT_DOUBLE_EQ(k["post_fault_rms_m"]["max"].get<double>(), 0.009);
  EXPECT_EQ(k["failed"], 1);
  EXPECT_EQ(k["feasible"]["containment"]["runs"], 5);
  EXPECT_EQ(k["feasible"]["containment"]["contained"], 3);
  EXPECT_EQ(k["failing_runs"].size(), 5U);
  EXPECT_EQ(k["failing_runs"][0]["command"],
            "funnel-campaign --campaign small.toml --out replay-5-ppc_nftsmc --only 5 --controller ppc_nftsmc");
  EXPECT_EQ(s["default_controller"], "ppc_nftsmc");
  EXPECT_EQ(s["controller_order"], nlohmann::json::array({"ppc_nftsmc"}));
}

TEST(CampaignResults, AVehicleIsLostWhenItFailedSafeOrItsRmsIsAboveTheBoundOrUndefined) {
  using sim::campaign::lostVehicle;
  EXPECT_FALSE(lostVehicle(false, 0.0, 0.5));
  EXPECT_FALSE(lostVehicle(false, 0.5, 0.5));  // at the bound: kept
  EXPECT_TRUE(lostVehicle(false, 0.5000001, 0.5));
  EXPECT_TRUE(lostVehicle(true, 0.01, 0.5));  // the motors stopped in flight: lost, however small the RMS before
  EXPECT_TRUE(lostVehicle(false, sim::RunMetrics::kNone, 0.5));  // never reached its window
  EXPECT_TRUE(lostVehicle(false, std::numeric_limits<double>::infinity(), 0.5));
}

TEST(CampaignResults, FillMetricsMarksARunThatFailedSafeAsLost) {
  sim::RunMetrics m{};
  m.ended = sim::RunEnd::Complete;
  m.position_rms_post_fault_window = 0.03;  // what was flown before the failsafe
  m.failsafe_steps = 12642;
  m.control_rate_hz = 1000;
  Row r;
  sim::campaign::fillMetrics(r, m, 0.5);
  EXPECT_TRUE(r.failsafe);
  EXPECT_TRUE(r.lost);
  EXPECT_FALSE(r.contained);
  m.failsafe_steps = 0;
  sim::campaign::fillMetrics(r, m, 0.5);
  EXPECT_FALSE(r.lost);
  sim::campaign::fillMetrics(r, m, 0.01);
  EXPECT_TRUE(r.lost);
}

TEST(CampaignResults, TheSummaryCountsLossesAndTheDrawsLostWhereAnotherControllerKeptTheVehicle) {
  const TempDir dir;
  writeText(dir / "compare.toml", campaignText("", 4, "", "[\"ppc_nftsmc\", \"pid_cascade\"]"));
  const sim::campaign::Campaign c = sim::campaign::loadCampaign(dir / "compare.toml");
  ASSERT_EQ(c.controllers, (std::vector<std::string>{"ppc_nftsmc", "pid_cascade"}));
  std::vector<Row> rows;
  // run: ppc lost, cascade lost — 0: no, no; 1: yes, no; 2: yes, yes; 3: no, failed safe (lost), feasible 0..2.
  const std::array<std::array<bool, 2>, 4> lost = {{{false, false}, {true, false}, {true, true}, {false, true}}};
  for (std::uint64_t i = 0; i < 4; ++i) {
    for (std::size_t k = 0; k < 2; ++k) {
      Row r = sampleRow();
      r.run = i;
      r.controller = c.controllers[k];
      r.feasible = i < 3;
      r.lost = lost[i][k];
      r.failsafe = i == 3 && k == 1;
      r.post_fault_rms_m = r.lost ? 2.0 : 0.001;
      if (r.failsafe) {
        r.post_fault_rms_m = 0.0001;  // flown before the failsafe: smaller than every other row's
      }
      rows.push_back(r);
    }
  }
  const nlohmann::json s = sim::campaign::summarize(c, rows, "compare.toml");
  EXPECT_DOUBLE_EQ(s["lost_rms_m"].get<double>(), 0.5);
  const nlohmann::json& ppc = s["controllers"]["ppc_nftsmc"];
  const nlohmann::json& pid = s["controllers"]["pid_cascade"];
  EXPECT_EQ(ppc["all"]["lost"], 2);
  EXPECT_EQ(pid["all"]["lost"], 2);
  EXPECT_EQ(ppc["feasible"]["lost"], 2);
  EXPECT_EQ(pid["feasible"]["lost"], 1);
  EXPECT_EQ(ppc["all"]["lost_where_kept"], nlohmann::json({{"pid_cascade", 1}}));  // run 1
  EXPECT_EQ(pid["all"]["lost_where_kept"], nlohmann::json({{"ppc_nftsmc", 1}}));   // run 3
  EXPECT_EQ(pid["feasible"]["lost_where_kept"]["ppc_nftsmc"], 0);
  EXPECT_EQ(ppc["lost_where_kept"], ppc["all"]["lost_where_kept"]);  // the all-runs figures at the top level too
  // The run that failed safe ranks above every value: its RMS is not its window's.
  EXPECT_TRUE(pid["all"]["post_fault_rms_m"]["max"].is_null());
  EXPECT_DOUBLE_EQ(pid["all"]["post_fault_rms_m"]["p50"].get<double>(), 0.001);
}

TEST(CampaignMetricsWindow, PostFaultRmsCoversTheWindowFromOnsetPlusItsOffsetToTheEnd) {
  constexpr double kPeriod = 0.1;
  constexpr double kOnset = 2.0;
  constexpr double kWindow = 1.0;
  sim::MetricsAccumulator acc(kOnset, 0.05, kPeriod, kWindow);
  double sum_sq = 0.0;
  int count = 0;
  for (int k = 0; k < 60; ++k) {
    const double t = k * kPeriod;
    hal::TelemetrySnapshot s{};
    const float e = 0.01F * static_cast<float>(k % 7);
    s.error = {e, -e, 0.5F * e, 0.0F, 0.0F, 0.0F};
    s.delta = {1.0F, 1.0F, 1.0F, 1.0F, 1.0F, 1.0F};
    acc.add(s, t);
    if (t >= kOnset + kWindow) {
      const double ed = e;
      sum_sq += ed * ed * 2.25;
      ++count;
    }
  }
  sim::RunMetrics m;
  acc.finish(m);
  EXPECT_EQ(count, 30);
  EXPECT_NEAR(m.position_rms_post_fault_window, std::sqrt(sum_sq / count), 1e-12);
  EXPECT_EQ(m.post_fault_window_s, kWindow);
  EXPECT_TRUE(std::isnan(m.position_rms_post_fault_45_80));  // the fixed windows are not reached
  const nlohmann::json j = m.toJson();
  EXPECT_NEAR(j["position_rms_m"]["post_fault_window"].get<double>(), m.position_rms_post_fault_window, 0.0);
  EXPECT_EQ(j["post_fault_window_s"], kWindow);
}

TEST(CampaignMetricsWindow, ARunThatEndsBeforeTheWindowHasNoPostFaultRms) {
  sim::MetricsAccumulator acc(2.0, 0.05, 0.1, 5.0);
  for (int k = 0; k < 30; ++k) {
    acc.add(hal::TelemetrySnapshot{}, k * 0.1);
  }
  sim::RunMetrics m;
  acc.finish(m);
  EXPECT_TRUE(std::isnan(m.position_rms_post_fault_window));
  EXPECT_TRUE(m.toJson()["position_rms_m"]["post_fault_window"].is_null());
}

TEST(CampaignEngines, TheSbatchScriptIsAnArrayOfTheShardCommand) {
  const std::string s = sim::campaign::sbatchScript("/opt/funnel-campaign", "/data/c.toml", "/data/out dir", "paper", 4,
                                                    std::uint64_t{100});
  EXPECT_THAT(s, HasSubstr("#!/bin/bash\n"));
  EXPECT_THAT(s, HasSubstr("\n#SBATCH --array=0-3\n"));
  EXPECT_THAT(s, HasSubstr("\n#SBATCH --cpus-per-task=1\n"));
  EXPECT_THAT(s, HasSubstr("exec /opt/funnel-campaign --campaign /data/c.toml --out '/data/out dir' --shard "
                           "\"${SLURM_ARRAY_TASK_ID}/4\" --jobs 1 --quiet --runs 100\n"));
  EXPECT_LT(s.find("#SBATCH"), s.find("exec"));  // sbatch reads directives only before the first command
}

TEST(CampaignEngines, TheParallelCommandHasItsJobLogResumeAndOneJobPerShard) {
  const std::vector<std::string> w =
      sim::campaign::parallelCommand("/b/funnel-campaign", "/c.toml", "/out", 3, 2, std::nullopt);
  EXPECT_EQ(sim::campaign::shellLine(w),
            "parallel --joblog /out/parallel.log --resume-failed --halt never --quote -j 2 /b/funnel-campaign "
            "--campaign /c.toml --out /out --shard {}/3 --jobs 1 --quiet ::: 0 1 2");
}

TEST(CampaignEngines, ShardsParseAsKOfN) {
  EXPECT_EQ(sim::campaign::parseShard("2/5").index, 2U);
  EXPECT_EQ(sim::campaign::parseShard("2/5").count, 5U);
  for (const char* bad : {"5/5", "1", "a/2", "1/0", "-1/3", "1/3x", ""}) {
    EXPECT_THROW((void)sim::campaign::parseShard(bad), sim::ConfigError) << bad;
  }
}

}  // namespace
}  // namespace funnelfc::test

namespace funnelfc::test {
namespace {

TEST(CampaignEngines, APoolOfThreadsFliesTheSameRowsAsOneThread) {
  const sim::campaign::Campaign c = sim::campaign::loadCampaign(kSmallCampaign, 4);
  TempDir dir;
  std::string text[2];
  for (unsigned jobs = 1; jobs <= 2; ++jobs) {
    const std::filesystem::path out = dir / ("out" + std::to_string(jobs));
    sim::campaign::prepareOutput(c, out);
    const sim::campaign::Progress p = sim::campaign::runShard(c, out, {}, jobs, nullptr, {});
    EXPECT_EQ(p.done, 4U);
    EXPECT_EQ(p.kept, 0U);
    text[jobs - 1] = sim::campaign::runsCsv(c, sim::campaign::collectRows(c, out));
  }
  EXPECT_EQ(text[0], text[1]);
  EXPECT_EQ(std::count(text[0].begin(), text[0].end(), '\n'), 5);
}

}  // namespace
}  // namespace funnelfc::test
