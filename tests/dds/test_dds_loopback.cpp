// Publisher → subscriber over DDS in one process, on a domain and namespace of this test process: telemetry in
// order and formatted as the runner's CSV, decimation, a full queue that drops without blocking, commands
// validated and queued or rejected and answered on status, status kept for late joiners, QoS from XML.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "dds_test_support.hpp"
#include "funnelfc/dds/dds_publisher.hpp"
#include "funnelfc/dds/ground_link.hpp"
#include "funnelfc/sim/recorder.hpp"

namespace funnelfc::dds {
namespace {

using test::dds::kWaitLimit;
using test::dds::syntheticSnapshot;
using test::dds::syntheticTruth;
using test::dds::testDomain;
using test::dds::testNamespace;
using test::dds::waitUntil;
using ::testing::HasSubstr;

constexpr std::uint32_t kSamples = 1500;

std::string csvRow(const hal::TelemetrySnapshot& s, const sim::PlantTruth& truth) {
  std::string buf(sim::kMaxCsvRowChars, '\0');
  buf.resize(sim::formatCsvRow(sim::RecordRow{s, truth}, buf.data(), buf.size()));
  return buf;
}

/// Every snapshot field but the loop statistics, which travel on status.
void expectSameSnapshot(const hal::TelemetrySnapshot& got, const hal::TelemetrySnapshot& sent) {
  EXPECT_EQ(got.timestamp_us, sent.timestamp_us);
  EXPECT_EQ(got.step, sent.step);
  EXPECT_EQ(got.mode, sent.mode);
  EXPECT_EQ(got.failsafe_reason, sent.failsafe_reason);
  EXPECT_EQ(got.saturated, sent.saturated);
  EXPECT_EQ(got.funnel_event_mask, sent.funnel_event_mask);
  EXPECT_EQ(got.tilt_limited, sent.tilt_limited);
  EXPECT_EQ(got.velocity_m_s, sent.velocity_m_s);
  EXPECT_EQ(got.attitude_rate_rad_s, sent.attitude_rate_rad_s);
  EXPECT_EQ(got.sample_timestamp_us, sent.sample_timestamp_us);
  EXPECT_EQ(got.saturated_steps, sent.saturated_steps);
  EXPECT_EQ(got.telemetry_drops, sent.telemetry_drops);
  EXPECT_EQ(got.loop.periods, 0U);
}

PublisherConfig config(const std::string& ns) {
  PublisherConfig c;
  c.domain_id = testDomain();
  c.ns = ns;
  return c;
}

GroundConfig ground(const std::string& ns, bool commands = false) {
  GroundConfig g;
  g.domain_id = testDomain();
  g.ns = ns;
  g.commands = commands;
  g.telemetry_depth = static_cast<std::int32_t>(kSamples) + 100;
  return g;
}

bool matched(const DdsPublisher& pub, const GroundLink& link) {
  return waitUntil([&] { return pub.telemetryReaders() > 0 && link.telemetryWriters() > 0; });
}

/// Takes samples until @p count arrived or kWaitLimit passes.
std::vector<TelemetrySample> receive(GroundLink& link, std::size_t count) {
  std::vector<TelemetrySample> got;
  const auto deadline = std::chrono::steady_clock::now() + kWaitLimit;
  TelemetrySample s;
  while (got.size() < count && std::chrono::steady_clock::now() < deadline) {
    if (link.waitForTelemetry(std::chrono::milliseconds(50))) {
      while (got.size() < count && link.takeTelemetry(s)) {
        got.push_back(s);
      }
    }
  }
  return got;
}

/// Waits for a status sample that satisfies @p done; the last one seen is left in @p out.
template <class Predicate>
bool statusUntil(GroundLink& link, StatusSample& out, Predicate done) {
  const auto deadline = std::chrono::steady_clock::now() + kWaitLimit;
  while (std::chrono::steady_clock::now() < deadline) {
    if (link.waitForStatus(out, std::chrono::milliseconds(50)) && done(out)) {
      return true;
    }
  }
  return false;
}

TEST(DdsLoopback, SnapshotsArriveAllInOrderAndFormatAsTheRunnersCsvRows) {
  const std::string ns = testNamespace();
  DdsPublisher pub(config(ns));
  GroundLink link(ground(ns));
  ASSERT_TRUE(matched(pub, link));

  for (std::uint32_t i = 0; i < kSamples; ++i) {
    ASSERT_TRUE(pub.publish(syntheticSnapshot(i), syntheticTruth(i)));
  }
  const std::vector<TelemetrySample> got = receive(link, kSamples);

  ASSERT_EQ(got.size(), kSamples) << "published " << pub.telemetryPublished() << ", dropped " << pub.telemetryDrops();
  for (std::uint32_t i = 0; i < kSamples; ++i) {
    const hal::TelemetrySnapshot sent = syntheticSnapshot(i);
    ASSERT_EQ(got[i].sample_sequence, i);
    EXPECT_EQ(got[i].decimation, 1U);
    EXPECT_EQ(csvRow(got[i].snapshot, got[i].truth), csvRow(sent, syntheticTruth(i))) << "row " << i;
    expectSameSnapshot(got[i].snapshot, sent);
    EXPECT_GT(got[i].enqueue_time_ns, 0U);
    EXPECT_GE(got[i].receive_time_ns, got[i].enqueue_time_ns);
  }
  EXPECT_EQ(pub.telemetryDrops(), 0U);
  EXPECT_EQ(pub.telemetryPublished(), kSamples);
}

TEST(DdsLoopback, DecimationPublishesEveryNthSnapshotAndNumbersThemByOfferedSnapshot) {
  constexpr std::uint32_t kDecimation = 4;
  const std::string ns = testNamespace();
  PublisherConfig c = config(ns);
  c.telemetry_decimation = kDecimation;
  DdsPublisher pub(c);
  GroundLink link(ground(ns));
  ASSERT_TRUE(matched(pub, link));

  for (std::uint32_t i = 0; i < 400; ++i) {
    ASSERT_TRUE(pub.publish(syntheticSnapshot(i), syntheticTruth(i)));  // a skipped one is not a drop
  }
  const std::vector<TelemetrySample> got = receive(link, 100);
  ASSERT_EQ(got.size(), 100U);
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].sample_sequence, k * kDecimation);
    EXPECT_EQ(got[k].decimation, kDecimation);
    EXPECT_EQ(got[k].snapshot.step, k * kDecimation);
  }
  EXPECT_EQ(pub.telemetryDrops(), 0U);
}

TEST(DdsLoopback, AFullQueueDropsAndCountsWithoutBlocking) {
  constexpr std::size_t kExtra = 1000;
  const std::string ns = testNamespace();
  PublisherConfig c = config(ns);
  c.start_thread = false;  // nothing drains: the queue fills
  DdsPublisher pub(c);
  GroundLink link(ground(ns));
  const hal::TelemetrySnapshot snapshot = syntheticSnapshot(1);

  for (std::size_t i = 0; i < DdsPublisher::kTelemetryQueueCapacity; ++i) {
    ASSERT_TRUE(pub.publish(snapshot));
  }
  std::size_t refused = 0;
  const auto begin = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < kExtra; ++i) {
    refused += pub.publish(snapshot) ? 0U : 1U;
  }
  const auto elapsed = std::chrono::steady_clock::now() - begin;

  EXPECT_EQ(refused, kExtra);
  EXPECT_EQ(pub.telemetryDrops(), kExtra);
  // A thousand refusals are a thousand failed compare-and-returns; 50 ms is far beyond any scheduling hiccup.
  EXPECT_LT(elapsed, std::chrono::milliseconds(50));

  // Once the publisher drains, what was queued goes out and the queue takes snapshots again.
  pub.start();
  EXPECT_TRUE(waitUntil([&] { return pub.telemetryPublished() == DdsPublisher::kTelemetryQueueCapacity; }));
  EXPECT_TRUE(pub.publish(snapshot));
  StatusSample status;
  EXPECT_TRUE(statusUntil(link, status, [&](const StatusSample& s) { return s.telemetry_queue_drops == kExtra; }))
      << "status reports " << status.telemetry_queue_drops << " queue drops";
}

TEST(DdsLoopback, WaitForRoomLetsALockstepRunPublishFasterThanTheQueueWithoutDrops) {
  const std::size_t kMany = 3 * DdsPublisher::kTelemetryQueueCapacity;
  DdsPublisher pub(config(testNamespace()));
  const hal::TelemetrySnapshot snapshot = syntheticSnapshot(2);
  for (std::size_t i = 0; i < kMany; ++i) {
    pub.waitForRoom();
    ASSERT_TRUE(pub.publish(snapshot));
  }
  EXPECT_EQ(pub.telemetryDrops(), 0U);
  EXPECT_TRUE(waitUntil([&] { return pub.telemetryPublished() == kMany; }));
}

TEST(DdsLoopback, AcceptedCommandsComeOutOfPollCommandInOrder) {
  const std::string ns = testNamespace();
  DdsPublisher pub(config(ns));
  GroundLink link(ground(ns, true));
  ASSERT_TRUE(link.waitForVehicle(kWaitLimit));
  ASSERT_TRUE(waitUntil([&] { return pub.commandWriters() > 0; }));

  CommandRequest arm;
  arm.sequence = 1;
  arm.kind = static_cast<std::uint32_t>(CommandKind::Arm);
  CommandRequest start = arm;
  start.sequence = 2;
  start.kind = static_cast<std::uint32_t>(CommandKind::Start);
  CommandRequest goal = arm;
  goal.sequence = 3;
  goal.kind = static_cast<std::uint32_t>(CommandKind::SetSetpoint);
  goal.position_m = {1.5F, -2.0F, 3.0F};
  goal.yaw_rad = 0.25F;
  ASSERT_TRUE(link.sendCommand(arm));
  ASSERT_TRUE(link.sendCommand(start));
  ASSERT_TRUE(link.sendCommand(goal));

  std::vector<Command> polled;
  Command c;
  EXPECT_TRUE(waitUntil([&] {
    while (pub.pollCommand(c)) {
      polled.push_back(c);
    }
    return polled.size() >= 3;
  }));
  ASSERT_EQ(polled.size(), 3U);
  EXPECT_EQ(polled[0].kind, CommandKind::Arm);
  EXPECT_EQ(polled[1].kind, CommandKind::Start);
  EXPECT_EQ(polled[2].kind, CommandKind::SetSetpoint);
  EXPECT_EQ(polled[2].sequence, 3U);
  EXPECT_EQ(polled[2].position_m, goal.position_m);
  EXPECT_EQ(polled[2].yaw_rad, goal.yaw_rad);

  StatusSample status;
  EXPECT_TRUE(statusUntil(link, status, [](const StatusSample& s) { return s.last_accepted_sequence == 3; }));
  EXPECT_EQ(status.commands_accepted, 3U);
  EXPECT_EQ(status.commands_rejected, 0U);
}

TEST(DdsLoopback, RejectedCommandsAreCountedAnsweredOnStatusAndNeverQueued) {
  const std::string ns = testNamespace();
  DdsPublisher pub(config(ns));
  GroundLink link(ground(ns, true));
  ASSERT_TRUE(link.waitForVehicle(kWaitLimit));

  struct Case {
    CommandRequest request;
    const char* reason;
  };
  std::vector<Case> cases;
  CommandRequest start;
  start.sequence = 1;
  start.kind = static_cast<std::uint32_t>(CommandKind::Start);
  cases.push_back({start, "command 1 (START): not allowed while disarmed"});
  CommandRequest unknown = start;
  unknown.kind = 99;
  cases.push_back({unknown, "command 1: kind: value 99 is not allowed"});
  CommandRequest nan_goal = start;
  nan_goal.kind = static_cast<std::uint32_t>(CommandKind::SetSetpoint);
  nan_goal.position_m = {std::numeric_limits<float>::quiet_NaN(), 0.0F, 1.0F};
  cases.push_back({nan_goal, "position_m[0]: value nan is not allowed"});
  CommandRequest far_goal = nan_goal;
  far_goal.position_m = {0.0F, 0.0F, 250.0F};
  cases.push_back({far_goal, "position_m[2]: value 250 is not allowed (expected a finite number in [0, 100] m)"});
  CommandRequest scenario = start;
  scenario.kind = static_cast<std::uint32_t>(CommandKind::SetScenario);
  scenario.scenario_path = "/nonexistent/funnelfc/scenario.toml";
  cases.push_back({scenario, "no such file on the vehicle's host"});
  CommandRequest old = start;
  old.kind = static_cast<std::uint32_t>(CommandKind::Disarm);
  old.sequence = 0;
  cases.push_back({old, "sequence_number: value 0 is not allowed (expected > 0, the last accepted)"});

  std::uint32_t rejected = 0;
  for (const Case& c : cases) {
    ASSERT_TRUE(link.sendCommand(c.request));
    ++rejected;
    StatusSample status;
    ASSERT_TRUE(statusUntil(link, status, [&](const StatusSample& s) { return s.commands_rejected == rejected; }))
        << c.reason;
    EXPECT_THAT(status.last_rejection_reason, HasSubstr(c.reason));
    EXPECT_EQ(status.last_rejected_sequence, c.request.sequence);
    EXPECT_EQ(status.commands_accepted, 0U);
    EXPECT_EQ(status.last_accepted_sequence, 0U);
  }
  Command polled;
  EXPECT_FALSE(pub.pollCommand(polled));
  EXPECT_EQ(pub.commandsRejected(), rejected);
  EXPECT_EQ(pub.commandsAccepted(), 0U);
}

TEST(DdsLoopback, TheReportedVehicleStateGatesCommands) {
  const std::string ns = testNamespace();
  DdsPublisher pub(config(ns));
  GroundLink link(ground(ns, true));
  ASSERT_TRUE(link.waitForVehicle(kWaitLimit));

  StatusReport report;
  report.mode = hal::TaskMode::Failsafe;
  report.failsafe_reason = hal::FailsafeReason::SensorNonFinite;
  ASSERT_TRUE(pub.publishStatus(report));
  StatusSample status;
  ASSERT_TRUE(
      statusUntil(link, status, [](const StatusSample& s) { return s.report.mode == hal::TaskMode::Failsafe; }));
  EXPECT_EQ(status.report.failsafe_reason, hal::FailsafeReason::SensorNonFinite);

  CommandRequest arm;
  arm.sequence = 1;
  arm.kind = static_cast<std::uint32_t>(CommandKind::Arm);
  ASSERT_TRUE(link.sendCommand(arm));
  ASSERT_TRUE(statusUntil(link, status, [](const StatusSample& s) { return s.commands_rejected == 1; }));
  EXPECT_THAT(status.last_rejection_reason, HasSubstr("leaving failsafe takes DISARM first"));
}

TEST(DdsLoopback, StatusIsTransientLocalSoALateReaderGetsTheLastOne) {
  const std::string ns = testNamespace();
  PublisherConfig c = config(ns);
  c.status_period_ms = 60'000;  // no heartbeat during the test: what the late reader gets is the kept sample
  DdsPublisher pub(c);
  ASSERT_TRUE(waitUntil([&] { return pub.statusPublished() >= 1; }));  // the initial status
  StatusReport report;
  report.mode = hal::TaskMode::Armed;
  report.running = true;
  report.fault_flags = kFaultRotorEfficiency | kFaultDisturbance;
  report.funnel_events = 3;
  report.loop.periods = 1234;
  report.loop.jitter_histogram[4] = 17;
  ASSERT_TRUE(pub.publishStatus(report));
  ASSERT_TRUE(waitUntil([&] { return pub.statusPublished() >= 2; }));  // and the change
  const std::uint32_t written = pub.statusPublished();

  GroundLink late(ground(ns));
  StatusSample status;
  ASSERT_TRUE(late.waitForStatus(status, kWaitLimit));
  EXPECT_EQ(pub.statusPublished(), written) << "a new status was written: the test proves nothing";
  EXPECT_EQ(status.status_sequence, written);
  EXPECT_EQ(status.report.mode, hal::TaskMode::Armed);
  EXPECT_TRUE(status.report.running);
  EXPECT_EQ(status.report.fault_flags, kFaultRotorEfficiency | kFaultDisturbance);
  EXPECT_EQ(status.report.funnel_events, 3U);
  EXPECT_EQ(status.report.loop.periods, 1234U);
  EXPECT_EQ(status.report.loop.jitter_histogram[4], 17U);
}

TEST(DdsLoopback, StatusHeartbeatKeepsComingWithoutChanges) {
  const std::string ns = testNamespace();
  PublisherConfig c = config(ns);
  c.status_period_ms = 20;
  DdsPublisher pub(c);
  EXPECT_TRUE(waitUntil([&] { return pub.statusPublished() >= 5; }));
}

/// Writes @p xml to a file of this process and returns its path.
std::filesystem::path profileFile(const char* name, const char* xml) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("funnelfc_" + std::to_string(getpid()) + "_" + name + ".xml");
  std::ofstream(file) << xml;
  return file;
}

constexpr const char* kTelemetryDepth7 = R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <data_writer profile_name="funnelfc_telemetry_writer">
    <topic><historyQos><kind>KEEP_LAST</kind><depth>7</depth></historyQos></topic>
    <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
  </data_writer>
</profiles></dds>
)";

// Fast DDS keeps profiles per process, so each profile test runs in a fresh process of its own (a death test
// in the "threadsafe" style re-executes the binary), whether ctest runs the tests one by one or not.
class DdsProfiles : public ::testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

/// In a child process: the QoS summaries of a publisher and a ground link created with @p profile, on stderr.
[[noreturn]] void printQosWith(const std::filesystem::path& profile) {
  std::string qos;
  {
    PublisherConfig c = config(testNamespace());
    c.profile_file = profile;
    GroundConfig g = ground(c.ns, true);
    g.profile_file = profile;
    qos = DdsPublisher(c).qosSummary() + " | " + GroundLink(g).qosSummary();
  }
  std::fprintf(stderr, "qos: %s\n", qos.c_str());
  std::exit(0);
}

constexpr const char* kCodedTransports = "participant transports SHM 4194304 B 4096 messages, UDPv4";
constexpr const char* kCodedGroundQos =
    "participant transports SHM 4194304 B 4096 messages, UDPv4; telemetry reader BEST_EFFORT VOLATILE KEEP_LAST "
    "4096; status reader RELIABLE TRANSIENT_LOCAL KEEP_LAST 1; command writer RELIABLE VOLATILE KEEP_LAST 16";

TEST_F(DdsProfiles, AnXmlProfileReplacesTheCodedQosOfTheEntitiesItDefines) {
  const std::filesystem::path file = profileFile("depth7", kTelemetryDepth7);
  // The status writer and command reader keep the coded QoS: the file does not define them.
  EXPECT_EXIT(printQosWith(file), ::testing::ExitedWithCode(0),
              std::string("qos: ") + kCodedTransports +
                  "; telemetry writer RELIABLE VOLATILE KEEP_LAST 7; status writer RELIABLE TRANSIENT_LOCAL KEEP_LAST "
                  "1; command reader RELIABLE VOLATILE KEEP_LAST 16 \\| " +
                  kCodedTransports + "; telemetry reader BEST_EFFORT VOLATILE KEEP_LAST 1600;");
  std::filesystem::remove(file);
}

TEST_F(DdsProfiles, TheShippedProfileFileGivesTheCodedQos) {
  const std::string coded = DdsPublisher(config(testNamespace())).qosSummary();
  EXPECT_EQ(coded, std::string(kCodedTransports) +
                       "; telemetry writer BEST_EFFORT VOLATILE KEEP_LAST 32; status writer RELIABLE TRANSIENT_LOCAL "
                       "KEEP_LAST 1; command reader RELIABLE VOLATILE KEEP_LAST 16");
  GroundConfig g = ground(testNamespace(), true);
  g.telemetry_depth = kTelemetryReaderDepth;
  EXPECT_EQ(GroundLink(g).qosSummary(), kCodedGroundQos);
  EXPECT_EXIT(printQosWith(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/dds/profiles/default_qos.xml"),
              ::testing::ExitedWithCode(0), "qos: " + coded + " \\| " + kCodedGroundQos);
}

TEST_F(DdsProfiles, ASecondProfileFileInOneProcessIsRefused) {
  const std::filesystem::path first = profileFile("first", kTelemetryDepth7);
  const std::filesystem::path second = profileFile("second", kTelemetryDepth7);
  EXPECT_EXIT(
      {
        {
          PublisherConfig c = config(testNamespace());
          c.profile_file = first;
          const DdsPublisher pub(c);
          c.profile_file = second;
          try {
            const DdsPublisher refused(c);
          } catch (const std::runtime_error& e) {
            std::fprintf(stderr, "%s\n", e.what());
          }
        }  // participants deleted before exit()
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "is not allowed \\(this process already uses");
  std::filesystem::remove(first);
  std::filesystem::remove(second);
}

TEST_F(DdsProfiles, AFileThatIsNotAProfileIsRefused) {
  const std::filesystem::path file = profileFile("broken", "<dds><profiles><data_writer");
  EXPECT_EXIT(
      {
        PublisherConfig c = config(testNamespace());
        c.profile_file = file;
        try {
          DdsPublisher refused(c);
        } catch (const std::runtime_error& e) {
          std::fprintf(stderr, "%s\n", e.what());
        }
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "is not a valid Fast DDS XML profile file");
  std::filesystem::remove(file);
}

TEST(DdsLoopback, BadSettingsAreRefusedWithOneLine) {
  auto message = [](PublisherConfig c) -> std::string {
    try {
      DdsPublisher pub(std::move(c));
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  };
  PublisherConfig c = config(testNamespace());
  c.domain_id = 233;
  EXPECT_EQ(message(c), "domain: value 233 is not allowed (expected an integer in [0, 232])");
  c = config("bad name");
  EXPECT_THAT(message(c), HasSubstr("namespace: value \"bad name\" is not allowed"));
  for (const char* ns : {"", "/quad0", "quad0/", "a//b", "0quad", "a__b"}) {
    EXPECT_TRUE(namespaceError(ns).has_value()) << ns;
  }
  for (const char* ns : {"quad0", "fleet/quad_1", "_x"}) {
    EXPECT_FALSE(namespaceError(ns).has_value()) << ns;
  }
  c = config(testNamespace());
  c.telemetry_decimation = 0;
  EXPECT_EQ(message(c), "telemetry decimation: value 0 is not allowed (expected an integer in [1, 1000])");
  c = config(testNamespace());
  c.profile_file = "/nonexistent/qos.xml";
  EXPECT_EQ(message(c), "profile: value \"/nonexistent/qos.xml\" is not allowed (no such file)");
}

TEST(DdsLoopback, ShutdownPublishesWhatIsQueuedAndIsIdempotent) {
  const std::string ns = testNamespace();
  PublisherConfig c = config(ns);
  c.start_thread = false;
  DdsPublisher pub(c);
  for (std::uint32_t i = 0; i < 100; ++i) {
    ASSERT_TRUE(pub.publish(syntheticSnapshot(i)));
  }
  pub.shutdown();
  EXPECT_EQ(pub.telemetryPublished(), 100U);
  pub.shutdown();
  EXPECT_FALSE(pub.publish(syntheticSnapshot(0)));
  EXPECT_EQ(pub.qosSummary(), "shut down");
}

}  // namespace
}  // namespace funnelfc::dds
