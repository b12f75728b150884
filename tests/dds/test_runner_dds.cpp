// funnel-sim's runner publishing on DDS: the control outputs do not depend on it, and the stream arrives.

#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <filesystem>
#include <string>

#include "dds_test_support.hpp"
#include "funnelfc/dds/ground_link.hpp"
#include "funnelfc/dds/run_link.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

const std::filesystem::path kPaper = std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml";
constexpr double kDuration_s = 2.0;  // 2000 steps at 1 kHz

RunOptions shortRun() {
  RunOptions options;
  options.duration_s = kDuration_s;
  return options;
}

TEST(RunnerDds, ControlOutputsAreBitIdenticalWithDdsOnAndOff) {
  RunOptions with_dds = shortRun();
  dds::RunLink dds_link(
      dds::RunLinkOptions{.domain_id = test::dds::testDomain(), .ns = "quad_bits_" + std::to_string(getpid())});
  dds_link.attach(with_dds);
  const RunResult on = runScenario(loadScenario(kPaper), with_dds);
  dds_link.shutdown();
  const RunResult off = runScenario(loadScenario(kPaper), shortRun());
  EXPECT_EQ(on.metrics.control_output_hash, off.metrics.control_output_hash);
  EXPECT_EQ(on.metrics.steps, 2000U);
  // Lockstep: the runner waits for the DDS queue as it does for the recorder, so nothing is dropped.
  EXPECT_EQ(dds_link.publisher().telemetryDrops(), 0U);
  EXPECT_EQ(dds_link.publisher().telemetryPublished(), on.metrics.steps);
}

TEST(RunnerDds, GroundSubscriberReceivesTheRunsTelemetryInStepOrder) {
  dds::GroundConfig ground;
  ground.domain_id = test::dds::testDomain();
  ground.ns = "quad_ground_" + std::to_string(getpid());
  dds::GroundLink link(ground);
  RunOptions options = shortRun();
  options.realtime = true;  // paced: a best-effort stream that the reader can follow
  options.duration_s = 0.5;
  dds::RunLink dds_link(dds::RunLinkOptions{.domain_id = ground.domain_id, .ns = ground.ns});
  dds_link.attach(options);
  (void)runScenario(loadScenario(kPaper), options);
  dds_link.shutdown();
  const std::uint64_t published = dds_link.publisher().telemetryPublished();
  ASSERT_GT(published, 0U);
  std::uint64_t received = 0;
  std::uint32_t last_step = 0;
  bool in_order = true;
  dds::TelemetrySample sample;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(2);  // samples sent before matching are lost
  while (received < published && std::chrono::steady_clock::now() < deadline) {
    if (!link.takeTelemetry(sample)) {
      (void)link.waitForTelemetry(std::chrono::milliseconds(100));
      continue;
    }
    in_order = in_order && (received == 0 || sample.snapshot.step > last_step);
    last_step = sample.snapshot.step;
    ++received;
  }
  EXPECT_GT(received, 0U);  // best effort: the count is reported, loss is not asserted here
  EXPECT_TRUE(in_order);
}

}  // namespace
}  // namespace funnelfc::sim
