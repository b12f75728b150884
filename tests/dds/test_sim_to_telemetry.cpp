// Two processes over loopback: funnel-sim --realtime --dds publishing, funnel-telemetry recording.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "../common/cli_tool.hpp"
#include "dds_test_support.hpp"

namespace funnelfc::test {
namespace {

TEST(SimToTelemetry, RecorderInAnotherProcessGetsTheRunnersRowsForTheSameSteps) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("funnelfc_sim_to_telemetry_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string domain = std::to_string(dds::testDomain());
  const std::string ns = dds::testNamespace();
  const std::filesystem::path recorded = dir / "recorded.csv";
  const std::filesystem::path run = dir / "run";
  // The recorder starts first and stops 3 s after the run's last sample; the run lasts 10 s at 1 kHz and arms
  // once the recorder's reader has matched (samples written before that would be lost to it).
  std::string shell =
      "(timeout 60 " + quoted(FUNNEL_TELEMETRY_EXE) + " record --out " + quoted(recorded.string()) + " --domain " +
      domain + " --namespace " + quoted(ns) + " --duration 16 --quiet >" + quoted((dir / "recorder.out").string()) +
      " 2>&1 & sleep 1.5; timeout 60 " + quoted(FUNNEL_SIM_EXE) + " --scenario " +
      quoted(std::string(FUNNELFC_SOURCE_DIR) + "/sim_host/scenarios/paper.toml") +
      " --realtime --duration 10 --dds --dds-wait-reader 10 --dds-domain " + domain + " --dds-namespace " + quoted(ns) +
      " --out " + quoted(run.string()) + " --quiet; status=$?; wait; exit $status)";
  ASSERT_EQ(std::system(shell.c_str()), 0) << fileText(dir / "recorder.out");

  const std::vector<std::string> got = lines(fileText(recorded));
  const std::vector<std::string> sent = lines(fileText(run / "telemetry.csv"));
  ASSERT_GT(sent.size(), 9'000U);  // header + ~10000 steps (a few periods may be skipped in real time)
  ASSERT_FALSE(got.empty()) << fileText(dir / "recorder.out");
  EXPECT_EQ(got.front(), sent.front());  // the same columns
  // Every recorded row is the runner's row of that step, byte for byte.
  const std::set<std::string> runner_rows(sent.begin() + 1, sent.end());
  std::size_t identical = 0;
  for (auto it = got.begin() + 1; it != got.end(); ++it) {
    identical += runner_rows.count(*it);
  }
  EXPECT_EQ(identical, got.size() - 1);
  // Documented tolerance (sim_host/dds/README.md): best-effort telemetry at 1 kHz over loopback, target zero loss,
  // at most 1 % on this shared 2-core machine.
  const std::size_t offered = sent.size() - 1;
  const std::size_t received = got.size() - 1;
  EXPECT_GE(received * 100, offered * 99) << "received " << received << " of " << offered;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace funnelfc::test
