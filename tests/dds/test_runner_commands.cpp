// Ground commands carried out by the runner (funnel-sim --dds): rejected ones are answered on status and change no
// control output (proved by replaying the run's flight log against the uncommanded scenario); accepted ones change
// the reference as documented; --await-arm waits for ARM, and DISARM ends the run.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../common/cli_tool.hpp"
#include "dds_test_support.hpp"
#include "funnelfc/dds/ground_link.hpp"
#include "funnelfc/dds/run_link.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/replay.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

const std::filesystem::path kPaper = std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml";

/// A real-time run with DDS on its own thread, and a ground link to it.
class CommandedRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("funnelfc_commands_" + std::to_string(getpid()) + "_" +
                                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    ground_config_.domain_id = test::dds::testDomain();
    ground_config_.ns = test::dds::testNamespace();
    ground_config_.telemetry = false;
    ground_config_.commands = true;
  }
  void TearDown() override {
    if (runner_.joinable()) {
      runner_.join();
    }
    std::filesystem::remove_all(dir_);
  }

  /// Starts the run; @p configure adjusts the options (await mode, duration).
  void start(double duration_s, const std::function<void(RunOptions&)>& configure = {}) {
    options_.realtime = true;
    options_.duration_s = duration_s;
    options_.out_dir = dir_ / "run";
    link_ = std::make_unique<dds::RunLink>(
        dds::RunLinkOptions{.domain_id = ground_config_.domain_id, .ns = ground_config_.ns});
    link_->attach(options_);
    if (configure) {
      configure(options_);
    }
    runner_ = std::thread([this] {
      try {
        result_ = runScenario(loadScenario(kPaper), options_);
        link_->shutdown();
        finished_ = true;
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    });
    ground_ = std::make_unique<dds::GroundLink>(ground_config_);
    ASSERT_TRUE(ground_->waitForVehicle(seconds(10)));
  }

  /// Waits (up to 10 s) for a status sample for which @p holds is true; returns it.
  dds::StatusSample statusWhere(const std::function<bool(const dds::StatusSample&)>& holds) {
    dds::StatusSample s;
    const auto deadline = std::chrono::steady_clock::now() + seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      if (ground_->waitForStatus(s, milliseconds(200)) && holds(s)) {
        return s;
      }
    }
    ADD_FAILURE() << "no such status within 10 s; last: mode " << static_cast<int>(s.report.mode) << ", running "
                  << s.report.running << ", accepted " << s.commands_accepted << ", rejected " << s.commands_rejected
                  << ", last applied " << s.report.last_applied_sequence << ", reason \"" << s.last_rejection_reason
                  << "\"";
    return s;
  }

  /// Sends @p request and waits for its rejection; returns the reason.
  std::string expectRejected(const dds::CommandRequest& request, std::uint32_t rejected_so_far) {
    EXPECT_TRUE(ground_->sendCommand(request));
    const dds::StatusSample s =
        statusWhere([&](const dds::StatusSample& st) { return st.commands_rejected == rejected_so_far + 1; });
    EXPECT_EQ(s.last_rejected_sequence, request.sequence);
    return s.last_rejection_reason;
  }

  static dds::CommandRequest request(std::uint32_t sequence, dds::CommandKind kind) {
    dds::CommandRequest r;
    r.sequence = sequence;
    r.kind = static_cast<std::uint32_t>(kind);
    return r;
  }
  static dds::CommandRequest setpoint(std::uint32_t sequence, float x, float y, float z, float yaw) {
    dds::CommandRequest r = request(sequence, dds::CommandKind::SetSetpoint);
    r.position_m = {x, y, z};
    r.yaw_rad = yaw;
    return r;
  }

  void finish() {
    runner_.join();
    ASSERT_TRUE(finished_) << error_;
  }

  /// Replays the run's flight log against the scenario as given, without any command.
  ReplayResult replayUncommanded() const {
    const FlightLog log = readFlightLog(options_.out_dir / "flight.ulg");
    return replayFlightLog(effectiveConfig(loadScenario(kPaper), RunOptions{}), log);
  }

  std::vector<std::string> csvRows() const {
    std::vector<std::string> rows;
    std::istringstream in(test::fileText(options_.out_dir / "telemetry.csv"));
    for (std::string line; std::getline(in, line);) {
      rows.push_back(line);
    }
    return rows;
  }

  std::filesystem::path dir_;
  dds::GroundConfig ground_config_;
  std::unique_ptr<dds::GroundLink> ground_;
  RunOptions options_;
  std::unique_ptr<dds::RunLink> link_;
  RunResult result_;
  std::thread runner_;
  bool finished_ = false;
  std::string error_;
};

/// Column @p name of CSV @p row under @p header.
double column(const std::string& header, const std::string& row, const std::string& name) {
  std::vector<std::string> names;
  std::vector<std::string> cells;
  std::istringstream h(header);
  std::istringstream r(row);
  for (std::string c; std::getline(h, c, ',');) {
    names.push_back(c);
  }
  for (std::string c; std::getline(r, c, ',');) {
    cells.push_back(c);
  }
  for (std::size_t i = 0; i < names.size() && i < cells.size(); ++i) {
    if (names[i] == name) {
      return std::stod(cells[i]);
    }
  }
  ADD_FAILURE() << "no column " << name;
  return std::numeric_limits<double>::quiet_NaN();
}

TEST_F(CommandedRun, MalformedOutOfRangeAndWrongStateCommandsAreRejectedOnStatusAndChangeNoControlOutput) {
  start(4.0);
  statusWhere([](const dds::StatusSample& s) { return s.report.mode == hal::TaskMode::Armed && s.report.running; });
  std::uint32_t rejected = 0;
  // malformed: a kind outside the enumeration
  dds::CommandRequest bad_kind = request(1, dds::CommandKind::Stop);
  bad_kind.kind = 99;
  EXPECT_NE(expectRejected(bad_kind, rejected++).find("kind"), std::string::npos);
  // out of range: a setpoint 500 m up, a NaN setpoint, a yaw beyond π
  EXPECT_NE(expectRejected(setpoint(1, 0.0F, 0.0F, 500.0F, 0.0F), rejected++).find("500"), std::string::npos);
  EXPECT_NE(
      expectRejected(setpoint(1, std::numeric_limits<float>::quiet_NaN(), 0.0F, 1.0F, 0.0F), rejected++).find("nan"),
      std::string::npos);
  (void)expectRejected(setpoint(1, 0.0F, 0.0F, 1.0F, 4.0F), rejected++);
  // wrong state: ARM and START while armed and running, SET_SCENARIO while armed
  EXPECT_NE(expectRejected(request(1, dds::CommandKind::Arm), rejected++).find("ARM"), std::string::npos);
  (void)expectRejected(request(1, dds::CommandKind::Start), rejected++);
  dds::CommandRequest scenario = request(1, dds::CommandKind::SetScenario);
  scenario.scenario_path = kPaper.string();
  (void)expectRejected(scenario, rejected++);
  // a sequence number that is not above the last accepted one (none yet: it must be at least 1)
  (void)expectRejected(request(0, dds::CommandKind::Stop), rejected++);
  const dds::StatusSample last = statusWhere([](const dds::StatusSample&) { return true; });
  EXPECT_EQ(last.commands_accepted, 0U);
  EXPECT_EQ(last.report.last_applied_sequence, 0U);
  EXPECT_TRUE(last.report.running);
  finish();
  // THEN every motor command of the run is what the scenario alone gives, bit for bit
  const ReplayResult replay = replayUncommanded();
  EXPECT_GT(replay.steps, 3000U);
  EXPECT_EQ(replay.mismatches, 0U) << (replay.first ? replay.first->field : "");
}

TEST_F(CommandedRun, AnAcceptedSetpointMovesTheReferenceThereAndTheReplayShowsTheChangedOutputs) {
  start(5.0);
  statusWhere([](const dds::StatusSample& s) { return s.report.running; });
  std::this_thread::sleep_for(milliseconds(500));
  ASSERT_TRUE(ground_->sendCommand(setpoint(1, 0.5F, 0.5F, 1.5F, 0.0F)));
  const dds::StatusSample s =
      statusWhere([](const dds::StatusSample& st) { return st.report.last_applied_sequence == 1; });
  EXPECT_FALSE(s.report.running);  // the mission's clock stops at a setpoint
  EXPECT_EQ(s.commands_accepted, 1U);
  finish();
  // The move lasts 2|Δ|/0.5 m/s ≈ 2 s, so by the end the reference holds the setpoint.
  const std::vector<std::string> rows = csvRows();
  ASSERT_GT(rows.size(), 2U);
  EXPECT_NEAR(column(rows.front(), rows.back(), "x_ref"), 0.5, 1e-4);
  EXPECT_NEAR(column(rows.front(), rows.back(), "y_ref"), 0.5, 1e-4);
  EXPECT_NEAR(column(rows.front(), rows.back(), "z_ref"), 1.5, 1e-4);
  EXPECT_EQ(result_.metrics.channels[0].funnel_events + result_.metrics.channels[1].funnel_events +
                result_.metrics.channels[2].funnel_events,
            0U);
  // and the replay against the uncommanded scenario sees the difference: the check above can fail
  EXPECT_GT(replayUncommanded().mismatches, 0U);
}

TEST_F(CommandedRun, AwaitArmWaitsDisarmedThenArmStartAndDisarmDriveTheRun) {
  const std::filesystem::path broken = dir_ / "broken.toml";
  std::ofstream(broken) << "[scenario\n";  // exists, does not parse
  start(30.0, [](RunOptions& o) {
    o.await_arm = true;
    o.await_timeout_s = 20.0;
  });
  statusWhere([](const dds::StatusSample& s) { return s.report.mode == hal::TaskMode::Disarmed && !s.report.running; });
  // SET_SCENARIO with a file that does not parse: accepted by the rules, then reported as not applied
  dds::CommandRequest scenario = request(1, dds::CommandKind::SetScenario);
  scenario.scenario_path = broken.string();
  ASSERT_TRUE(ground_->sendCommand(scenario));
  dds::StatusSample s = statusWhere([](const dds::StatusSample& st) { return st.commands_rejected == 1; });
  EXPECT_NE(s.last_rejection_reason.find("SET_SCENARIO"), std::string::npos) << s.last_rejection_reason;
  EXPECT_NE(s.last_rejection_reason.find("broken.toml"), std::string::npos) << s.last_rejection_reason;
  // START before ARM: wrong state
  (void)expectRejected(request(2, dds::CommandKind::Start), 1);
  // ARM: armed, holding the start point, not running
  ASSERT_TRUE(ground_->sendCommand(request(2, dds::CommandKind::Arm)));
  s = statusWhere([](const dds::StatusSample& st) { return st.report.last_applied_sequence == 2; });
  EXPECT_EQ(s.report.mode, hal::TaskMode::Armed);
  EXPECT_FALSE(s.report.running);
  ASSERT_TRUE(ground_->sendCommand(request(3, dds::CommandKind::Start)));
  s = statusWhere([](const dds::StatusSample& st) { return st.report.last_applied_sequence == 3; });
  EXPECT_TRUE(s.report.running);
  std::this_thread::sleep_for(milliseconds(1500));
  ASSERT_TRUE(ground_->sendCommand(request(4, dds::CommandKind::Disarm)));
  finish();  // DISARM ends the run long before its 30 s
  const std::vector<std::string> rows = csvRows();
  EXPECT_GT(rows.size(), 1200U);                              // ≥ 1.5 s of steps between START and DISARM
  EXPECT_LT(rows.size(), 10000U);                             // far less than the 30 s the scenario would run
  EXPECT_EQ(column(rows.front(), rows.back(), "mode"), 0.0);  // the last row: disarmed
  // The mission started at START: the reference stood at its starting point until then, then moved.
  EXPECT_NEAR(column(rows.front(), rows[1], "y_ref"), 0.0, 1e-6);
  EXPECT_GT(std::fabs(column(rows.front(), rows[rows.size() - 2], "y_ref")), 0.1);
  EXPECT_EQ(result_.metrics.failsafe_steps, 0U);
  // The metrics tell the flight that was flown: ended by DISARM, its duration and real-time factor from the
  // periods stepped, not from the scenario's 30 s.
  EXPECT_EQ(result_.metrics.ended, RunEnd::Disarmed);
  EXPECT_DOUBLE_EQ(result_.metrics.scheduled_duration_s, 30.0);
  // Every period is a row, except the ticks the pacer dropped on a loaded machine (the plant ran, the task did
  // not).
  ASSERT_TRUE(result_.metrics.realtime.has_value());
  const auto periods = static_cast<double>(rows.size() - 1 + result_.metrics.realtime->skipped_periods);
  EXPECT_NEAR(result_.metrics.duration_s, periods * 1e-3, 1e-9);
  EXPECT_LT(result_.metrics.realtime_factor, 2.0);  // a real-time run: about 1, never 30 s over a few
}

TEST_F(CommandedRun, AwaitArmGivesUpWithOneLineWhenNoArmComes) {
  // GIVEN an earlier run in the run folder, which the awaited one would replace
  std::filesystem::create_directories(dir_ / "run");
  std::ofstream(dir_ / "run" / "metrics.json") << "the earlier run";
  start(10.0, [](RunOptions& o) {
    o.await_arm = true;
    o.await_timeout_s = 1.0;
    o.replace_output = true;
  });
  runner_.join();
  EXPECT_FALSE(finished_);
  EXPECT_NE(error_.find("--await-timeout"), std::string::npos) << error_;
  EXPECT_EQ(error_.find('\n'), std::string::npos);
  // THEN the earlier run is as it was (the wait did not wipe it), and the ground hears why the vehicle stopped
  EXPECT_EQ(test::fileText(dir_ / "run" / "metrics.json"), "the earlier run");
  EXPECT_FALSE(std::filesystem::exists(dir_ / "run.partial"));
  const dds::StatusSample s = statusWhere([](const dds::StatusSample& st) { return !st.last_failure_reason.empty(); });
  EXPECT_NE(s.last_failure_reason.find("--await-timeout"), std::string::npos) << s.last_failure_reason;
}

}  // namespace
}  // namespace funnelfc::sim
