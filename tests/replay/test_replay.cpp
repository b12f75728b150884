// Replay in process: a lockstep run of the paper scenario is logged and fed back to a fresh control task, which
// must command the same motors bit for bit; edits to the log or the configuration show up as mismatches.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include "funnelfc/control/robust_variant.hpp"
#include "funnelfc/sim/replay.hpp"
#include "funnelfc/sim/runner.hpp"
#include "replay_helpers.hpp"

namespace funnelfc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr std::size_t kSteps = 2000;     // 2 s at 1 kHz
constexpr std::size_t kFaultStep = 700;  // where a sensor fault is injected
constexpr std::size_t kFlippedStep = 1234;

class Replay : public ::testing::Test {
 protected:
  Replay() : scenario(sim::loadScenario(kPaperScenario)), config(scenario.task) {}

  sim::FlightLog record(const task::TaskConfig& cfg, const SampleHook& hook = {}, std::size_t steps = kSteps) {
    return recordRun(scenario, cfg, steps, dir / "flight.ulg", hook);
  }

  TempDir dir;
  sim::Scenario scenario;
  task::TaskConfig config;
};

TEST_F(Replay, ReplayOfARecordedRunMatchesEveryStepBitForBit) {
  const sim::FlightLog log = record(config);
  ASSERT_EQ(log.records.size(), kSteps);
  EXPECT_EQ(log.records.back().mode, hal::TaskMode::Armed);
  EXPECT_GT(log.records.back().motors.rotor_speed_rad_s[0], 0.0F) << "the vehicle is flying";
  EXPECT_FALSE(sim::headerMismatch(log.header, scenario.name, config).has_value());
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_EQ(r.steps, kSteps);
  EXPECT_EQ(r.mismatches, 0U) << (r.first ? r.first->field + ": " + r.first->recorded + " vs " + r.first->replayed
                                          : std::string());
  EXPECT_FALSE(r.first.has_value());
}

TEST_F(Replay, ARunOnTheEstimatorReplaysTheEstimateAndTheMotorsBitForBit) {
  // GIVEN 5 s of the realistic scenario (IMU noise, late fixes, rigid body), recorded by the runner
  const sim::Scenario realistic =
      sim::loadScenario(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper_realistic.toml");
  sim::RunOptions options;
  options.duration_s = 5.0;
  options.out_dir = dir / "realistic";
  options.write_csv = false;
  (void)sim::runScenario(realistic, options);
  const sim::FlightLog log = sim::readFlightLog(dir / "realistic" / "flight.ulg");
  ASSERT_EQ(log.records.size(), 5000U);
  EXPECT_NE(log.records.back().imu.timestamp_us, 0U) << "the raw IMU sample is in the log";
  EXPECT_GT(log.records.back().fix.sequence, 400U) << "and the pose fix";
  EXPECT_EQ(log.header.arming_imu.accel_m_s2[2] > 9.0F, true) << "the IMU it aligned on read gravity";
  // WHEN it is replayed THEN the estimator and the controller give the same estimate and commands bit for bit
  const sim::ReplayResult r = sim::replayFlightLog(realistic.task, log);
  EXPECT_EQ(r.steps, 5000U);
  EXPECT_EQ(r.mismatches, 0U) << (r.first ? r.first->field + ": " + r.first->recorded + " vs " + r.first->replayed
                                          : std::string());
  // AND a record whose IMU sample was changed shows as a mismatch at that step
  sim::FlightLog edited = log;
  edited.records[2500].imu.gyro_rad_s[0] += 0.01F;
  const sim::ReplayResult e = sim::replayFlightLog(realistic.task, edited);
  ASSERT_TRUE(e.first.has_value());
  EXPECT_EQ(e.first->step, 2500U);  // the changed sample moves the estimate and the commands of its own step
}

TEST_F(Replay, EveryPositionDividerAndSwitchingReplaysExactly) {
  for (const std::uint32_t divider : {2U, 4U}) {
    for (const control::Switching sw : {control::Switching::Sign, control::Switching::Tanh}) {
      task::TaskConfig cfg = config;
      cfg.position_divider = divider;
      cfg.controller.settings.switching = sw;
      const sim::FlightLog log = record(cfg, {}, 500);
      EXPECT_EQ(sim::replayFlightLog(cfg, log).mismatches, 0U) << divider << " " << sim::switchingName(sw);
    }
  }
}

TEST_F(Replay, EveryControllerKindReplaysExactlyAndIsToldApartByTheHeader) {
  const std::uint64_t paper_law = sim::hashRecords(record(config, {}, 500).records);
  for (const control::ControllerKind kind : {control::ControllerKind::Nftsmc, control::ControllerKind::PidCascade}) {
    task::TaskConfig cfg = config;
    cfg.controller.kind = kind;
    const sim::FlightLog log = record(cfg, {}, 500);
    ASSERT_EQ(log.records.size(), 500U);
    EXPECT_EQ(log.records.back().mode, hal::TaskMode::Armed) << control::controllerKindName(kind);
    EXPECT_NE(sim::hashRecords(log.records), paper_law) << "another law commands other motors";
    const sim::ReplayResult r = sim::replayFlightLog(cfg, log);
    EXPECT_EQ(r.steps, 500U);
    EXPECT_EQ(r.mismatches, 0U) << control::controllerKindName(kind) << ": "
                                << (r.first ? r.first->field + ": " + r.first->recorded + " vs " + r.first->replayed
                                            : std::string());
    // The log of one kind does not replay against the paper law's configuration: the header says why.
    EXPECT_TRUE(sim::headerMismatch(log.header, scenario.name, config).has_value())
        << control::controllerKindName(kind);
  }
}

TEST_F(Replay, TheRobustVariantReplaysExactlyWithWhatItLearnedAndIsToldApartFromThePaperLaw) {
  // The learned loads and gains are state of the law: a replay that did not rebuild them bit for bit would differ.
  task::TaskConfig robust = config;
  robust.controller = control::robustVariant(config.controller);
  const sim::FlightLog log = record(robust, {}, 500);
  ASSERT_EQ(log.records.size(), 500U);
  EXPECT_NE(sim::hashRecords(log.records), sim::hashRecords(record(config, {}, 500).records));
  const sim::ReplayResult r = sim::replayFlightLog(robust, log);
  EXPECT_EQ(r.steps, 500U);
  EXPECT_EQ(r.mismatches, 0U) << (r.first ? r.first->field : std::string());
  EXPECT_TRUE(sim::headerMismatch(log.header, scenario.name, config).has_value());
}

TEST_F(Replay, TwoRecordingsOfTheSameRunHaveTheSameHash) {
  const std::uint64_t first = sim::hashRecords(record(config).records);
  const std::uint64_t second = sim::hashRecords(record(config).records);
  EXPECT_EQ(first, second);
  task::TaskConfig other = config;
  other.controller.gains[0].alpha = 1.5F;
  EXPECT_NE(sim::hashRecords(record(other).records), first);
}

TEST_F(Replay, AFlippedMotorValueIsReportedAsOneMismatchAtItsStep) {
  sim::FlightLog log = record(config);
  float& value = log.records[kFlippedStep].motors.normalized[2];
  const float recorded = std::bit_cast<float>(std::bit_cast<std::uint32_t>(value) ^ 1U);
  const float original = value;
  value = recorded;
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_EQ(r.steps, kSteps);
  EXPECT_EQ(r.mismatches, 1U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_EQ(r.first->step, kFlippedStep);
  EXPECT_EQ(r.first->timestamp_us, kFlippedStep * kPeriodUs);
  EXPECT_EQ(r.first->field, "motors.normalized[2]");
  EXPECT_EQ(r.first->recorded, sim::showBits(recorded));
  EXPECT_EQ(r.first->replayed, sim::showBits(original));
  EXPECT_THAT(r.first->recorded, StartsWith("0x"));
}

TEST_F(Replay, AChangedModeIsReported) {
  sim::FlightLog log = record(config, {}, 100);
  log.records[50].mode = hal::TaskMode::Failsafe;
  log.records[50].failsafe_reason = hal::FailsafeReason::OutputNonFinite;
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_GE(r.mismatches, 1U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_EQ(r.first->step, 50U);
}

TEST_F(Replay, AnotherGainCommandsOtherMotorsAndIsRefusedByTheHeader) {
  const sim::FlightLog log = record(config);
  task::TaskConfig other = config;
  other.controller.gains[0].alpha = 1.5F;
  const std::optional<std::string> why = sim::headerMismatch(log.header, scenario.name, other);
  ASSERT_TRUE(why.has_value());
  EXPECT_THAT(*why, HasSubstr("field 'config_fingerprint'"));
  const sim::ReplayResult r = sim::replayFlightLog(other, log);  // forced past the check, it differs
  EXPECT_GT(r.mismatches, 0U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_THAT(r.first->field, StartsWith("motors."));
}

TEST_F(Replay, HeaderMismatchNamesTheFirstFieldThatDiffers) {
  const sim::FlightLogHeader h = headerFor("paper", config);
  EXPECT_FALSE(sim::headerMismatch(h, "paper", config).has_value());
  EXPECT_THAT(*sim::headerMismatch(h, "other", config),
              HasSubstr("field 'scenario': the log has \"paper\", the configuration has \"other\""));
  task::TaskConfig c = config;
  c.rate_hz = 500;
  EXPECT_THAT(*sim::headerMismatch(h, "paper", c),
              HasSubstr("field 'rate_hz': the log has 1000, the configuration has 500"));
  c = config;
  c.position_divider = 2;
  EXPECT_THAT(*sim::headerMismatch(h, "paper", c), HasSubstr("field 'position_divider'"));
  c = config;
  c.controller.settings.switching = control::Switching::Sign;
  EXPECT_THAT(*sim::headerMismatch(h, "paper", c),
              HasSubstr("field 'switching': the log has \"sat\", the configuration has \"sign\""));
  c = config;
  c.sensor_limits.max_speed_m_s = 10.0F;
  EXPECT_THAT(*sim::headerMismatch(h, "paper", c), HasSubstr("field 'config_fingerprint': the log has 0x"));
}

struct InjectedFault {
  const char* name;
  hal::FailsafeReason reason;
  std::function<void(SampleEdit&)> edit;
};

TEST_F(Replay, EachSensorFailsafeIsRecreatedAndReplaysExactly) {
  const std::vector<InjectedFault> faults = {
      {"missing", hal::FailsafeReason::SensorMissing, [](SampleEdit& e) { e.missing = true; }},
      {"nan", hal::FailsafeReason::SensorNonFinite,
       [](SampleEdit& e) { e.sample.velocity_m_s[1] = std::numeric_limits<float>::quiet_NaN(); }},
      {"implausible", hal::FailsafeReason::SensorOutOfRange, [](SampleEdit& e) { e.sample.position_m[2] = 5000.0F; }},
      {"stale", hal::FailsafeReason::SensorStale, [](SampleEdit& e) { e.sample.timestamp_us -= kPeriodUs; }},
  };
  for (const InjectedFault& f : faults) {
    const sim::FlightLog log = record(config, [&](std::size_t k, SampleEdit& e) {
      if (k >= kFaultStep) {
        f.edit(e);
      }
    });
    ASSERT_EQ(log.records.size(), kSteps) << f.name;
    EXPECT_EQ(log.records[kFaultStep - 1].mode, hal::TaskMode::Armed) << f.name;
    EXPECT_EQ(log.records[kFaultStep].mode, hal::TaskMode::Failsafe) << f.name;
    EXPECT_EQ(log.records[kFaultStep].failsafe_reason, f.reason) << f.name;
    const sim::ReplayResult r = sim::replayFlightLog(config, log);
    EXPECT_EQ(r.steps, kSteps) << f.name;
    EXPECT_EQ(r.mismatches, 0U) << f.name << ": " << (r.first ? r.first->field : std::string());
  }
}

TEST_F(Replay, AFailsafeThatTheTaskWouldNotEnterIsAMismatch) {
  sim::FlightLog log = record(config, {}, 100);
  for (std::size_t k = 60; k < log.records.size(); ++k) {  // a log that claims failsafe on good samples...
    log.records[k].mode = hal::TaskMode::Failsafe;
    log.records[k].failsafe_reason = hal::FailsafeReason::OutputNonFinite;  // ...for a reason not recreated
    log.records[k].motors = {};
  }
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_EQ(r.mismatches, 40U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_EQ(r.first->step, 60U);
  EXPECT_EQ(r.first->field, "mode");
  EXPECT_EQ(r.first->recorded, "2 (Failsafe)");
  EXPECT_EQ(r.first->replayed, "1 (Armed)");
}

TEST_F(Replay, AWrongArmingTimeShowsAsAControllerTimeMismatchFromTheFirstStep) {
  sim::FlightLog log = record(config, {}, 100);
  log.header.arming_time_us += 3;  // the header's clock time is not the one arm() read
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_EQ(r.mismatches, 100U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_EQ(r.first->step, 0U);
  EXPECT_EQ(r.first->field, "time_s");
}

TEST_F(Replay, ALogWithNoStepsReplaysAsZeroSteps) {
  sim::FlightLog log;
  log.header = headerFor(scenario.name, config);
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_EQ(r.steps, 0U);
  EXPECT_EQ(r.mismatches, 0U);
}

TEST_F(Replay, AnArmingSampleTheTaskRefusesEndsTheReplayWithOneMismatch) {
  sim::FlightLog log = record(config, {}, 10);
  log.header.arming_sample.position_m[0] = std::numeric_limits<float>::infinity();
  const sim::ReplayResult r = sim::replayFlightLog(config, log);
  EXPECT_EQ(r.steps, 0U);
  EXPECT_EQ(r.mismatches, 1U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_EQ(r.first->field, "arm");
  EXPECT_EQ(r.first->replayed, "NonFiniteInput");
}

TEST_F(Replay, AConfigurationTheTaskRefusesEndsTheReplayWithOneMismatch) {
  const sim::FlightLog log = record(config, {}, 10);
  task::TaskConfig bad = config;
  bad.rate_hz = 7;
  const sim::ReplayResult r = sim::replayFlightLog(bad, log);
  EXPECT_EQ(r.mismatches, 1U);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_EQ(r.first->field, "configure");
}

}  // namespace
}  // namespace funnelfc::test
