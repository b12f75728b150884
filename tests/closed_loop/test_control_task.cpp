// The control task against a fake board that records what crosses the HAL boundary.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::task {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint64_t kPeriodUs = 1000;

struct FakeClock {
  std::uint64_t now_us = 0;
  [[nodiscard]] std::uint64_t nowNs() const { return now_us * 1000U; }
};

struct ScriptedSensors {
  hal::SensorSnapshot sample{};
  bool available = true;
  bool read(hal::SensorSnapshot& out) {
    if (available) {
      out = sample;
    }
    return available;
  }
};

struct RecordingMotors {
  std::vector<hal::MotorCommand> written;
  void write(const hal::MotorCommand& command) { written.push_back(command); }
};

struct RecordingTelemetry {
  std::vector<hal::TelemetrySnapshot> published;
  bool accept = true;
  bool publish(const hal::TelemetrySnapshot& snapshot) {
    if (accept) {
      published.push_back(snapshot);
    }
    return accept;
  }
};

struct FakeBoard {
  FakeClock clock_;
  ScriptedSensors sensors_;
  RecordingMotors motors_;
  RecordingTelemetry telemetry_;
  FakeClock& clock() { return clock_; }
  ScriptedSensors& sensors() { return sensors_; }
  RecordingMotors& motors() { return motors_; }
  RecordingTelemetry& telemetry() { return telemetry_; }
};
static_assert(hal::Board<FakeBoard>);

TaskConfig paperConfig() {
  return sim::loadScenario(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml").task;
}

/// A task started at rest at the origin (the paper's start), one period done.
class ControlTaskTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(task.configure(paperConfig()), TaskError::None);
    ASSERT_EQ(task.arm(), TaskError::None);
  }
  /// One period with a fresh sample (timestamped now), unless the sensor is frozen.
  void period() {
    if (!frozen) {
      board.sensors_.sample.timestamp_us = board.clock_.now_us;
    }
    task.step();
    board.clock_.now_us += kPeriodUs;
  }
  static bool finiteAndSafe(const hal::MotorCommand& c) {
    for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
      if (!std::isfinite(c.rotor_speed_rad_s[i]) || !std::isfinite(c.normalized[i]) || c.normalized[i] < 0.0F ||
          c.normalized[i] > 1.0F) {
        return false;
      }
    }
    return true;
  }
  FakeBoard board;
  ControlTask<FakeBoard> task{board};
  bool frozen = false;
};

TEST(ControlTaskConfig, RefusesRatesOutsideTheSupportedRange) {
  FakeBoard board;
  ControlTask<FakeBoard> task(board);
  TaskConfig cfg = paperConfig();
  for (const std::uint32_t rate : {0U, 100U, 249U, 999U, 8001U, 9000U}) {
    cfg.rate_hz = rate;
    EXPECT_EQ(task.configure(cfg), TaskError::InvalidRate) << rate;
  }
  for (const std::uint32_t rate : {250U, 500U, 1000U, 2000U, 4000U, 8000U}) {
    cfg.rate_hz = rate;
    EXPECT_EQ(task.configure(cfg), TaskError::None) << rate;
    EXPECT_EQ(task.periodUs(), 1'000'000U / rate);
  }
}

TEST(ControlTaskConfig, StartNeedsAFiniteSampleInsideEveryFunnel) {
  FakeBoard board;
  ControlTask<FakeBoard> task(board);
  ASSERT_EQ(task.configure(paperConfig()), TaskError::None);
  board.sensors_.available = false;
  EXPECT_EQ(task.arm(), TaskError::SensorUnavailable);
  board.sensors_.available = true;
  board.sensors_.sample.velocity_m_s[1] = kNaN;
  EXPECT_EQ(task.arm(), TaskError::NonFiniteInput);
  board.sensors_.sample.velocity_m_s[1] = 0.0F;
  board.sensors_.sample.position_m[0] = 5.0F;  // x_d(0) = 1, δ0 = 2: |e(0)| = 4 ≥ δ0
  EXPECT_EQ(task.arm(), TaskError::InitialErrorOutsideFunnel);
  EXPECT_EQ(task.startResult().channel, control::kX);
  EXPECT_FLOAT_EQ(task.startResult().error, 4.0F);
  EXPECT_EQ(task.mode(), hal::TaskMode::Disarmed);
}

TEST(ControlTaskConfig, IdleTaskKeepsTheMotorsStopped) {
  FakeBoard board;
  ControlTask<FakeBoard> task(board);
  ASSERT_EQ(task.configure(paperConfig()), TaskError::None);
  task.step();
  ASSERT_EQ(board.motors_.written.size(), 1U);
  for (const float v : board.motors_.written[0].normalized) {
    EXPECT_EQ(v, 0.0F);
  }
}

TEST_F(ControlTaskTest, WritesOneMotorCommandAndOneSnapshotPerPeriod) {
  for (int k = 0; k < 10; ++k) {
    period();
  }
  EXPECT_EQ(board.motors_.written.size(), 10U);
  ASSERT_EQ(board.telemetry_.published.size(), 10U);
  EXPECT_EQ(board.telemetry_.published.back().step, 10U);
  EXPECT_EQ(board.telemetry_.published.back().timestamp_us, 9 * kPeriodUs);
  for (const hal::MotorCommand& c : board.motors_.written) {
    EXPECT_TRUE(finiteAndSafe(c));
  }
}

TEST_F(ControlTaskTest, SnapshotCarriesErrorsFunnelsAndCommands) {
  period();
  const hal::TelemetrySnapshot& s = board.telemetry_.published.at(0);
  EXPECT_EQ(s.mode, hal::TaskMode::Armed);
  EXPECT_FLOAT_EQ(s.error[control::kX], -1.0F);  // x = 0, x_d(0) = cos 0 = 1
  EXPECT_FLOAT_EQ(s.error[control::kZ], -1.0F);  // z = 0, z_d(0) = 1
  EXPECT_FLOAT_EQ(s.delta[control::kX], 2.0F);   // δ(0) = δ0
  EXPECT_FLOAT_EQ(s.reference[control::kY], 0.0F);
  EXPECT_GT(s.thrust_n, 0.0F);
  EXPECT_NE(s.xi[control::kX], 0.0F);
  EXPECT_EQ(s.motors.normalized, board.motors_.written.at(0).normalized);
}

void expectFailsafeWithinOnePeriod(FakeBoard& board, ControlTask<FakeBoard>& task) {
  const std::size_t before = board.motors_.written.size();
  task.step();
  ASSERT_EQ(board.motors_.written.size(), before + 1);
  EXPECT_EQ(task.mode(), hal::TaskMode::Failsafe);
  const hal::MotorCommand& c = board.motors_.written.back();
  for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
    EXPECT_EQ(c.rotor_speed_rad_s[i], 0.0F);
    EXPECT_EQ(c.normalized[i], 0.0F);
  }
  EXPECT_EQ(board.telemetry_.published.back().mode, hal::TaskMode::Failsafe);
}

TEST_F(ControlTaskTest, NaNPositionGoesToFailsafeWithinOnePeriodAndNeverReachesTheMotors) {
  period();
  board.sensors_.sample.position_m[2] = kNaN;
  expectFailsafeWithinOnePeriod(board, task);
}

TEST_F(ControlTaskTest, InfiniteRateGoesToFailsafeWithinOnePeriod) {
  period();
  board.sensors_.sample.attitude_rate_rad_s[0] = kInf;
  expectFailsafeWithinOnePeriod(board, task);
}

TEST_F(ControlTaskTest, StaleSampleGoesToFailsafeWithinOnePeriod) {
  period();
  frozen = true;  // the sensor keeps returning the sample of the period before
  expectFailsafeWithinOnePeriod(board, task);
  EXPECT_EQ(task.snapshot().failsafe_reason, hal::FailsafeReason::SensorStale);
}

TEST_F(ControlTaskTest, ImplausibleTiltGoesToFailsafeWithinOnePeriod) {
  period();
  board.sensors_.sample.attitude_rad[0] = 1.5F;  // beyond max_tilt_rad = 1.3
  expectFailsafeWithinOnePeriod(board, task);
  EXPECT_EQ(task.snapshot().failsafe_reason, hal::FailsafeReason::SensorOutOfRange);
}

TEST_F(ControlTaskTest, MissingSampleGoesToFailsafeWithinOnePeriod) {
  period();
  board.sensors_.available = false;
  expectFailsafeWithinOnePeriod(board, task);
}

TEST_F(ControlTaskTest, FailsafeHoldsUntilRestartedEvenWhenTheInputRecovers) {
  period();
  board.sensors_.sample.attitude_rad[1] = kNaN;
  period();
  board.sensors_.sample.attitude_rad[1] = 0.0F;
  for (int k = 0; k < 5; ++k) {
    period();
  }
  EXPECT_EQ(task.mode(), hal::TaskMode::Failsafe);
  for (const float v : board.motors_.written.back().normalized) {
    EXPECT_EQ(v, 0.0F);
  }
  EXPECT_EQ(task.arm(), TaskError::NotDisarmed);  // failsafe is left through disarm()
  task.disarm();
  ASSERT_EQ(task.arm(), TaskError::None);
  period();
  EXPECT_EQ(task.mode(), hal::TaskMode::Armed);
  EXPECT_GT(board.motors_.written.back().normalized[0], 0.0F);
}

TEST_F(ControlTaskTest, RefusedSnapshotsAreCountedNotBlocking) {
  board.telemetry_.accept = false;
  for (int k = 0; k < 3; ++k) {
    period();
  }
  EXPECT_EQ(task.snapshot().telemetry_drops, 3U);
  EXPECT_EQ(board.motors_.written.size(), 3U);  // control went on
  board.telemetry_.accept = true;
  period();
  EXPECT_EQ(board.telemetry_.published.back().telemetry_drops, 3U);
}

TEST_F(ControlTaskTest, ANewReferenceStartsNewFunnelsFromTheErrorsAgainstItWithoutAFunnelEvent) {
  // GIVEN a task that has flown long enough for its funnels to have narrowed, the vehicle held where it is
  for (int k = 0; k < 5000; ++k) {
    period();
  }
  const hal::TelemetrySnapshot before = task.snapshot();
  const float narrow_x = before.delta[control::kX];
  // WHEN the reference jumps 3 m away in x (far outside the narrowed funnel)
  const float x_target = board.sensors_.sample.position_m[0] + 3.0F;
  task.setTrajectory(control::holdAt(x_target, 0.0F, 1.0F, 0.0F));
  period();
  // THEN the step starts a funnel around the new error instead of counting an event, and the motors stay sane
  const hal::TelemetrySnapshot& s = task.snapshot();
  EXPECT_EQ(s.funnel_events, before.funnel_events);
  EXPECT_EQ(s.funnel_event_mask, 0U);
  EXPECT_FLOAT_EQ(s.reference[control::kX], x_target);
  EXPECT_GT(s.delta[control::kX], std::fabs(s.error[control::kX]));  // inside the new funnel
  EXPECT_GT(s.delta[control::kX], narrow_x);
  EXPECT_TRUE(finiteAndSafe(board.motors_.written.back()));
  // and only that step: the next one keeps the new funnel shrinking from there
  const float delta_after = s.delta[control::kX];
  period();
  EXPECT_LT(task.snapshot().delta[control::kX], delta_after);
}

TEST_F(ControlTaskTest, ANewReferenceKeepsTheFunnelEventsCountedSoFar) {
  // GIVEN a funnel event (a position jump the funnel cannot hold)
  period();
  board.sensors_.sample.position_m[0] += 5.0F;
  period();
  const std::uint32_t events = task.snapshot().funnel_events;
  ASSERT_GT(events, 0U);
  // WHEN the reference changes THEN the count since arming stays
  task.setTrajectory(control::holdAt(0.0F, 0.0F, 1.0F, 0.0F));
  period();
  EXPECT_GE(task.snapshot().funnel_events, events);
}

TEST_F(ControlTaskTest, ANewReferenceWhileInFailsafeChangesNothingUntilRearmed) {
  period();
  board.sensors_.sample.position_m[0] = kNaN;
  period();
  ASSERT_EQ(task.mode(), hal::TaskMode::Failsafe);
  task.setTrajectory(control::holdAt(1.0F, 1.0F, 1.0F, 0.0F));
  period();
  EXPECT_EQ(task.mode(), hal::TaskMode::Failsafe);
  EXPECT_EQ(board.motors_.written.back().normalized, hal::MotorCommand{}.normalized);
}

}  // namespace
}  // namespace funnelfc::task
