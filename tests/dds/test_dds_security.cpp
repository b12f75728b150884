// DDS Security over loopback (funnel-sim --dds-security, funnel-telemetry --dds-security), on material made by
// tools/dds_security_setup.sh for this test's namespace and domain when the test runs: an authorized ground station
// commands the vehicle and records; an observer receives telemetry and status but may not write a command; a
// participant with a certificate of another CA and one without security receive no sample and get no command
// through, and nothing they send changes a control output (the run's flight log replays bit for bit against the
// uncommanded scenario). Bad material and a forbidden endpoint are refused at start with one line, exit 2.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "../common/cli_tool.hpp"
#include "../sim/scenario_files.hpp"
#include "dds_test_support.hpp"
#include "funnelfc/dds/ground_link.hpp"
#include "funnelfc/dds/run_link.hpp"
#include "funnelfc/dds/security.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/replay.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using std::chrono::seconds;
using test::CliResult;
using test::kPaperScenario;
using test::lines;
using test::runTool;
using test::TempDir;
using ::testing::HasSubstr;

/// The four kinds of participant beside the vehicle.
struct Others {
  std::unique_ptr<dds::GroundLink> ground;    ///< authorized: commands, reads telemetry and status
  std::unique_ptr<dds::GroundLink> observer;  ///< authorized to read only
  std::unique_ptr<dds::GroundLink> stranger;  ///< a certificate of another CA (its own documents allow it all)
  std::unique_ptr<dds::GroundLink> plain;     ///< no security at all
};

/// A real-time run with a secured vehicle on its own thread; the material is made once per test process.
class SecureDds : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // The participants of this process exchange samples through the transport and the crypto plugin, as between
    // processes: intraprocess delivery would hand them over before either.
    eprosima::fastrtps::LibrarySettingsAttributes settings;
    settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
    dir_ = new TempDir();  // NOLINT(cppcoreguidelines-owning-memory): the suite's, freed in TearDownTestSuite
    ns_ = "sec" + std::to_string(getpid());
    ASSERT_EQ(test::dds::runSecuritySetup(dir_->path() / "sec", setupArgs()), 0);
  }
  static void TearDownTestSuite() {
    delete dir_;  // NOLINT(cppcoreguidelines-owning-memory)
    dir_ = nullptr;
  }
  void TearDown() override {
    if (runner_.joinable()) {
      runner_.join();
    }
  }

  /// The set's namespace and domain: this test's.
  static std::string setupArgs() {
    return "--namespace " + ns_ + " --domain " + std::to_string(test::dds::testDomain());
  }

  static fs::path enclave(const std::string& name) { return dir_->path() / "sec/enclaves" / name; }
  static std::string topic(const char* name) { return "rt/" + ns_ + "/" + name; }

  static dds::GroundConfig station(const std::string& enclave_name, bool commands) {
    dds::GroundConfig c;
    c.domain_id = test::dds::testDomain();
    c.ns = ns_;
    c.enclave = enclave_name.empty() ? fs::path() : enclave(enclave_name);
    c.commands = commands;
    return c;
  }

  /// Starts the vehicle: the paper scenario in real time for @p duration_s, DDS with the vehicle's enclave.
  void startVehicle(double duration_s, const std::function<void(sim::RunOptions&)>& configure = {}) {
    options_.realtime = true;
    options_.duration_s = duration_s;
    options_.out_dir =
        dir_->path() / ("run_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    link_ = std::make_unique<dds::RunLink>(
        dds::RunLinkOptions{.domain_id = test::dds::testDomain(), .ns = ns_, .enclave = enclave("vehicle")});
    link_->attach(options_);
    if (configure) {
      configure(options_);
    }
    runner_ = std::thread([this] {
      try {
        result_ = sim::runScenario(sim::loadScenario(kPaperScenario), options_);
        link_->shutdown();
        finished_ = true;
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    });
  }

  /// The four others; the ground station and the observer matched the vehicle's status writer.
  Others joinOthers() {
    Others o;
    o.ground = std::make_unique<dds::GroundLink>(station("ground", true));
    o.observer = std::make_unique<dds::GroundLink>(station("observer", false));
    o.stranger = std::make_unique<dds::GroundLink>(station("stranger", true));
    o.plain = std::make_unique<dds::GroundLink>(station("", true));
    EXPECT_TRUE(o.ground->waitForVehicle(seconds(10)));
    EXPECT_TRUE(test::dds::waitUntil([&] { return o.observer->statusWriters() > 0; }, seconds(10)));
    return o;
  }

  /// The stranger and the unsecured participant send every command kind, @p rounds times.
  static void strangersCommand(Others& o, int rounds) {
    std::uint32_t sequence = 1;
    for (int i = 0; i < rounds; ++i) {
      for (const dds::CommandKind kind : {dds::CommandKind::Arm, dds::CommandKind::Start, dds::CommandKind::Stop,
                                          dds::CommandKind::SetSetpoint, dds::CommandKind::Disarm}) {
        dds::CommandRequest r;
        r.sequence = sequence++;
        r.kind = static_cast<std::uint32_t>(kind);
        r.position_m = {0.5F, 0.5F, 1.5F};
        (void)o.stranger->sendCommand(r);
        (void)o.plain->sendCommand(r);
      }
      std::this_thread::sleep_for(milliseconds(20));
    }
  }

  /// The stranger and the unsecured participant matched nothing and received nothing.
  static void expectNothingReached(Others& o) {
    for (dds::GroundLink* link : {o.stranger.get(), o.plain.get()}) {
      dds::TelemetrySample t;
      dds::StatusSample s;
      EXPECT_FALSE(link->takeTelemetry(t));
      EXPECT_FALSE(link->takeStatus(s));
      EXPECT_EQ(link->telemetryWriters(), 0);
      EXPECT_EQ(link->statusWriters(), 0);
      EXPECT_FALSE(link->waitForVehicle(milliseconds(1)));  // its command writer never matched a reader
    }
  }

  /// Waits (up to 10 s) for a status sample on @p link for which @p holds is true.
  static dds::StatusSample statusWhere(dds::GroundLink& link,
                                       const std::function<bool(const dds::StatusSample&)>& holds) {
    dds::StatusSample s;
    const auto deadline = std::chrono::steady_clock::now() + seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      if (link.waitForStatus(s, milliseconds(200)) && holds(s)) {
        return s;
      }
    }
    ADD_FAILURE() << "no such status within 10 s; last: mode " << static_cast<int>(s.report.mode) << ", running "
                  << s.report.running << ", accepted " << s.commands_accepted << ", rejected " << s.commands_rejected
                  << ", last applied " << s.report.last_applied_sequence << ", status " << s.status_sequence;
    return s;
  }

  /// Telemetry samples @p link takes within @p for_how_long.
  static std::size_t telemetryFor(dds::GroundLink& link, milliseconds for_how_long) {
    std::size_t n = 0;
    dds::TelemetrySample t;
    const auto until = std::chrono::steady_clock::now() + for_how_long;
    while (std::chrono::steady_clock::now() < until) {
      if (link.waitForTelemetry(milliseconds(20))) {
        while (link.takeTelemetry(t)) {
          ++n;
        }
      }
    }
    return n;
  }

  static dds::CommandRequest request(std::uint32_t sequence, dds::CommandKind kind) {
    dds::CommandRequest r;
    r.sequence = sequence;
    r.kind = static_cast<std::uint32_t>(kind);
    return r;
  }

  void finish() {
    runner_.join();
    ASSERT_TRUE(finished_) << error_;
  }

  static TempDir* dir_;
  static std::string ns_;
  sim::RunOptions options_;
  std::unique_ptr<dds::RunLink> link_;
  sim::RunResult result_;
  std::thread runner_;
  bool finished_ = false;
  std::string error_;
};

TempDir* SecureDds::dir_ = nullptr;
std::string SecureDds::ns_;

TEST_F(SecureDds, OnlyTheGroundStationCommandsTheObserverReadsAndTheOthersReceiveNothing) {
  startVehicle(30.0, [](sim::RunOptions& o) {
    o.await_arm = true;
    o.await_timeout_s = 20.0;
  });
  Others o = joinOthers();
  // The observer's permissions do not let it write a command: refused at creation, one line naming the topic.
  try {
    dds::GroundLink writer(station("observer", true));
    ADD_FAILURE() << "the observer created a command writer";
  } catch (const dds::SecurityError& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, HasSubstr("permissions.p7s"));
    EXPECT_THAT(what, HasSubstr("does not allow publishing " + topic("command")));
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
  // WHEN the stranger and the unsecured participant send ARM, START, STOP, SETPOINT and DISARM for a second
  strangersCommand(o, 50);
  // THEN the vehicle still waits, disarmed, having received none of them (neither accepted nor rejected)
  dds::StatusSample s = statusWhere(*o.ground, [](const dds::StatusSample& st) {
    return st.report.mode == hal::TaskMode::Disarmed && !st.report.running;
  });
  EXPECT_EQ(s.commands_accepted, 0U);
  EXPECT_EQ(s.commands_rejected, 0U);
  // and the observer sees the same status
  const dds::StatusSample seen = statusWhere(*o.observer, [](const dds::StatusSample&) { return true; });
  EXPECT_EQ(seen.report.mode, hal::TaskMode::Disarmed);
  // WHEN the ground station arms and starts it
  ASSERT_TRUE(o.ground->sendCommand(request(1, dds::CommandKind::Arm)));
  (void)statusWhere(*o.ground, [](const dds::StatusSample& st) { return st.report.last_applied_sequence == 1; });
  ASSERT_TRUE(o.ground->sendCommand(request(2, dds::CommandKind::Start)));
  s = statusWhere(*o.ground, [](const dds::StatusSample& st) { return st.report.last_applied_sequence == 2; });
  EXPECT_TRUE(s.report.running);
  // THEN it flies, the ground station and the observer receive its telemetry, while the others keep sending
  std::thread noise([&] { strangersCommand(o, 75); });
  const std::size_t observed = telemetryFor(*o.observer, milliseconds(1500));
  noise.join();
  const std::size_t recorded = telemetryFor(*o.ground, milliseconds(100));
  EXPECT_GT(observed, 500U);
  EXPECT_GT(recorded, 500U);  // its reader kept the samples of the same 1.5 s (depth 4096)
  // and only the ground station's DISARM ends the run
  ASSERT_TRUE(o.ground->sendCommand(request(3, dds::CommandKind::Disarm)));
  finish();
  EXPECT_EQ(result_.metrics.ended, sim::RunEnd::Disarmed);
  s = statusWhere(*o.ground, [](const dds::StatusSample& st) { return st.report.last_applied_sequence == 3; });
  EXPECT_EQ(s.commands_accepted, 3U);
  EXPECT_EQ(s.commands_rejected, 0U);
  expectNothingReached(o);
}

TEST_F(SecureDds, NothingTheStrangersSendChangesAControlOutput) {
  startVehicle(4.0);
  Others o = joinOthers();
  (void)statusWhere(*o.ground, [](const dds::StatusSample& st) { return st.report.running; });
  // WHEN the stranger and the unsecured participant command throughout the run, and the ground station sends one
  // command the vehicle refuses (ARM while armed: it reaches the vehicle, which answers it)
  std::thread noise([&] { strangersCommand(o, 100); });
  ASSERT_TRUE(o.ground->sendCommand(request(1, dds::CommandKind::Arm)));
  const dds::StatusSample s =
      statusWhere(*o.ground, [](const dds::StatusSample& st) { return st.commands_rejected == 1; });
  EXPECT_EQ(s.last_rejected_sequence, 1U);
  noise.join();
  finish();
  // THEN the vehicle counted the ground station's command alone
  const dds::StatusSample last = statusWhere(*o.ground, [](const dds::StatusSample&) { return true; });
  EXPECT_EQ(last.commands_accepted, 0U);
  EXPECT_EQ(last.commands_rejected, 1U);
  expectNothingReached(o);
  // and every motor command of the run is what the scenario alone gives, bit for bit
  const sim::FlightLog log = sim::readFlightLog(options_.out_dir / "flight.ulg");
  const sim::ReplayResult replay =
      sim::replayFlightLog(sim::effectiveConfig(sim::loadScenario(kPaperScenario), sim::RunOptions{}), log);
  EXPECT_GT(replay.steps, 3000U);
  EXPECT_EQ(replay.mismatches, 0U) << (replay.first ? replay.first->field : "");
}

TEST_F(SecureDds, AnEnrolledStationCommandsAndARevokedOneGetsNothing) {
  // GIVEN a set of this namespace with a second ground station enrolled and the first one revoked
  const fs::path set = dir_->path() / "changed";
  ASSERT_EQ(test::dds::runSecuritySetup(set, setupArgs()), 0);
  ASSERT_EQ(test::dds::runSecuritySetup(set, "--enrol ground2 --role ground"), 0);
  ASSERT_EQ(test::dds::runSecuritySetup(set, "--revoke ground"), 0);
  dds::PublisherConfig vehicle;
  vehicle.domain_id = test::dds::testDomain();
  vehicle.ns = ns_;
  vehicle.enclave = set / "enclaves/vehicle";
  dds::DdsPublisher pub(vehicle);
  dds::GroundConfig enrolled = station("", true);
  enrolled.enclave = set / "enclaves/ground2";
  dds::GroundConfig revoked = station("", true);
  revoked.enclave = set / "revoked/ground";  // what the revoked station still holds: valid files, an old CA's documents
  dds::GroundLink ground2(enrolled);
  dds::GroundLink old_ground(revoked);
  // WHEN the vehicle reports and both send a command
  ASSERT_TRUE(ground2.waitForVehicle(seconds(10)));
  ground::StatusReport report{};
  report.mode = hal::TaskMode::Armed;
  ASSERT_TRUE(pub.publishStatus(report));
  dds::StatusSample s =
      statusWhere(ground2, [](const dds::StatusSample& st) { return st.report.mode == hal::TaskMode::Armed; });
  ASSERT_TRUE(old_ground.sendCommand(request(7, dds::CommandKind::Disarm)));
  ASSERT_TRUE(ground2.sendCommand(request(1, dds::CommandKind::Start)));  // armed, not running: START is valid
  ASSERT_TRUE(ground2.waitForAcknowledgments(seconds(5)));
  std::this_thread::sleep_for(milliseconds(300));
  // THEN the vehicle has the enrolled station's command alone, and the revoked one matched nothing
  std::vector<std::uint32_t> got;
  for (ground::Command c; pub.pollCommand(c);) {
    got.push_back(c.sequence);
  }
  EXPECT_EQ(got, std::vector<std::uint32_t>{1U});
  EXPECT_FALSE(old_ground.takeStatus(s));
  EXPECT_EQ(old_ground.statusWriters(), 0);
  EXPECT_FALSE(old_ground.waitForVehicle(milliseconds(1)));
}

TEST_F(SecureDds, FunnelTelemetryRecordsASecuredFunnelSimRunInAnotherProcess) {
  const fs::path out = dir_->path() / "two_processes";
  fs::create_directories(out / "sim");
  fs::create_directories(out / "rec");
  const std::string domain = std::to_string(test::dds::testDomain());
  CliResult sim;
  std::thread vehicle([&] {
    sim = runTool(FUNNEL_SIM_EXE,
                  {"--scenario", kPaperScenario.string(), "--realtime", "--duration", "3", "--quiet", "--dds",
                   "--dds-domain", domain, "--dds-namespace", ns_, "--dds-security", enclave("vehicle").string(),
                   "--dds-wait-reader", "20", "--no-csv", "--no-ulog"},
                  out / "sim", "60");
  });
  // The observer's enclave: reading is all it needs.
  const CliResult rec =
      runTool(FUNNEL_TELEMETRY_EXE,
              {"record", "--out", (out / "observed.csv").string(), "--samples", "2000", "--domain", domain,
               "--namespace", ns_, "--dds-security", enclave("observer").string(), "--duration", "30", "--quiet"},
              out / "rec", "60");
  vehicle.join();
  EXPECT_EQ(sim.status, 0) << sim.err;
  EXPECT_EQ(rec.status, 0) << rec.err;
  EXPECT_THAT(rec.err + rec.out, HasSubstr("received 2000"));
  EXPECT_EQ(lines(test::fileText(out / "observed.csv")).size(), 2001U);  // the header and 2000 rows
}

/// One line on standard error, exit 2, naming @p names.
void expectRefused(const CliResult& r, const std::vector<std::string>& names) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(lines(r.err).size(), 1U) << r.err;
  for (const std::string& name : names) {
    EXPECT_THAT(r.err, HasSubstr(name));
  }
}

TEST_F(SecureDds, BadMaterialAndForbiddenEndpointsAreRefusedAtStartWithOneLineAndExit2) {
  const fs::path out = dir_->path() / "cli";
  fs::create_directories(out);
  const std::string domain = std::to_string(test::dds::testDomain());
  const std::string expired = enclave("expired").string();
  const auto sim = [&](std::vector<std::string> args) {
    std::vector<std::string> all = {"--scenario", kPaperScenario.string(), "--duration", "0.1", "--quiet"};
    all.insert(all.end(), args.begin(), args.end());
    return runTool(FUNNEL_SIM_EXE, all, out, "60");
  };
  const auto telemetry = [&](std::vector<std::string> args) { return runTool(FUNNEL_TELEMETRY_EXE, args, out, "60"); };
  // an expired certificate: when it expired, not a silent loss of telemetry
  expectRefused(sim({"--dds", "--dds-domain", domain, "--dds-namespace", ns_, "--dds-security", expired}),
                {"--dds-security", expired + "/cert.pem", "expired"});
  expectRefused(telemetry({"record", "--out", (out / "t.csv").string(), "--duration", "1", "--domain", domain,
                           "--namespace", ns_, "--dds-security", expired}),
                {"--dds-security", expired + "/cert.pem", "expired"});
  // a folder that is not there, a file missing
  expectRefused(sim({"--dds", "--dds-security", (out / "nowhere").string()}), {"--dds-security", "nowhere"});
  const fs::path partial = out / "partial";
  fs::copy(enclave("ground"), partial);
  fs::remove(partial / "governance.p7s");
  expectRefused(telemetry({"record", "--out", (out / "t.csv").string(), "--dds-security", partial.string()}),
                {(partial / "governance.p7s").string(), "missing"});
  // the observer asking to command: its permissions do not allow writing the command topic
  expectRefused(telemetry({"command", "arm", "--domain", domain, "--namespace", ns_, "--dds-security",
                           enclave("observer").string()}),
                {"does not allow publishing " + topic("command")});
  // the flag without DDS, or empty
  expectRefused(sim({"--dds-security", enclave("vehicle").string()}), {"--dds-security: only with --dds"});
  expectRefused(telemetry({"record", "--out", (out / "t.csv").string(), "--dds-security", ""}),
                {"--dds-security: value \"\""});
  EXPECT_FALSE(fs::exists(out / "t.csv"));
}

}  // namespace
}  // namespace funnelfc
