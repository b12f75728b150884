// The control task flying on its estimate (TaskConfig::state_source = Estimator): arming on the raw sensors and
// the failsafe rules that the sensors and the estimator add. A board whose sensor port records what it is given.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

#include "funnelfc/hal/sample_sensors.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::task {
namespace {

constexpr std::uint64_t kPeriodUs = 1000;
constexpr std::uint32_t kFixEvery = 10;  // a 100 Hz fix at a 1 kHz control rate
constexpr float kGravity = 9.81F;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Clock {
  std::uint64_t now_us = 0;
  [[nodiscard]] std::uint64_t nowNs() const { return now_us * 1000U; }
};
struct Motors {
  hal::MotorCommand last{};
  void write(const hal::MotorCommand& c) { last = c; }
};
struct Telemetry {
  bool publish(const hal::TelemetrySnapshot& /*snapshot*/) { return true; }
};
struct Board {
  Clock clock_;
  hal::SampleSensors sensors_;
  Motors motors_;
  Telemetry telemetry_;
  Clock& clock() { return clock_; }
  hal::SampleSensors& sensors() { return sensors_; }
  Motors& motors() { return motors_; }
  Telemetry& telemetry() { return telemetry_; }
};

/// A board with only the state sample (no raw sensors).
struct StateOnlySensors {
  bool read(hal::SensorSnapshot& out) {
    out = {};
    return true;
  }
};
struct StateOnlyBoard {
  Clock clock_;
  StateOnlySensors sensors_;
  Motors motors_;
  Telemetry telemetry_;
  Clock& clock() { return clock_; }
  StateOnlySensors& sensors() { return sensors_; }
  Motors& motors() { return motors_; }
  Telemetry& telemetry() { return telemetry_; }
};

TaskConfig estimatorConfig() {
  const sim::VehicleConfig vehicle =
      sim::loadVehicle(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "board_configs/paper_quad/vehicle.toml");
  TaskConfig c = vehicle.task;
  c.controller = control::withVariant(c.controller, vehicle.variant);  // what the vehicle flies
  c.state_source = StateSource::Estimator;
  c.trajectory = {};  // hold the origin
  c.sensor_limits.fix_timeout_us = 100'000;
  c.sensor_limits.max_rejected_fixes = 5;
  return c;
}

/// Drives a task on @p board: a level vehicle hovering at the origin, its IMU and a fix every kFixEvery periods.
class Flight {
 public:
  explicit Flight(const TaskConfig& config = estimatorConfig()) : task_(board_) {
    EXPECT_EQ(task_.configure(config), TaskError::None);
    giveImu();
    giveFix(board_.clock_.now_us);
  }
  void giveImu() {
    hal::ImuSample imu;
    imu.timestamp_us = board_.clock_.now_us;
    imu.accel_m_s2 = {0.0F, 0.0F, kGravity};
    board_.sensors_.setImu(imu);
  }
  void giveFix(std::uint64_t measured_us, float x = 0.0F) {
    hal::PoseFix fix;
    fix.timestamp_us = measured_us;
    fix.sequence = ++sequence_;
    fix.position_m = {x, 0.0F, 0.0F};
    board_.sensors_.setPoseFix(fix);
  }
  /// One period: the clock moves on, then the sensors as @p imu and @p fix say, then the step.
  void period(bool imu = true, bool fix = true, float fix_x = 0.0F) {
    board_.clock_.now_us += kPeriodUs;
    ++periods_;
    if (imu) {
      giveImu();
    }
    if (fix && periods_ % kFixEvery == 0) {
      giveFix(board_.clock_.now_us, fix_x);
    }
    task_.step();
  }
  Board board_;
  ControlTask<Board> task_;
  std::uint32_t sequence_ = 0;
  std::uint32_t periods_ = 0;
};

TEST(EstimatorTask, ArmsOnTheImuAndAFixAndFliesOnTheEstimate) {
  Flight f;
  ASSERT_EQ(f.task_.arm(), TaskError::None);
  for (int k = 0; k < 1000; ++k) {
    f.period();
  }
  EXPECT_EQ(f.task_.mode(), hal::TaskMode::Armed);
  EXPECT_TRUE(f.task_.estimator().aligned());
  EXPECT_EQ(f.task_.estimator().status().fixes_fused, 100U);
  // The chain saw the estimate: at the origin, level, so it asks for about the hover thrust m·g.
  EXPECT_NEAR(f.task_.snapshot().position_m[0], 0.0F, 1e-4F);
  EXPECT_NEAR(f.task_.snapshot().thrust_n, 0.8F * kGravity, 0.05F);
}

TEST(EstimatorTask, RefusesToArmWithoutAFixOrWithoutGravity) {
  Board board;
  ControlTask<Board> task(board);
  ASSERT_EQ(task.configure(estimatorConfig()), TaskError::None);
  hal::ImuSample imu;
  imu.accel_m_s2 = {0.0F, 0.0F, kGravity};
  board.sensors_.setImu(imu);
  EXPECT_EQ(task.arm(), TaskError::SensorUnavailable);  // no fix yet
  board.sensors_.setPoseFix(hal::PoseFix{});
  imu.accel_m_s2 = {0.0F, 0.0F, 0.5F};  // falling: no tilt to read off the accelerometer
  board.sensors_.setImu(imu);
  EXPECT_EQ(task.arm(), TaskError::AlignmentFailed);
  imu.accel_m_s2 = {kNaN, 0.0F, kGravity};
  board.sensors_.setImu(imu);
  EXPECT_EQ(task.arm(), TaskError::NonFiniteInput);
  imu.accel_m_s2 = {0.0F, 0.0F, 1e4F};  // beyond max_accel_m_s2
  board.sensors_.setImu(imu);
  EXPECT_EQ(task.arm(), TaskError::InputOutOfRange);
  EXPECT_EQ(task.mode(), hal::TaskMode::Disarmed);
}

TEST(EstimatorTask, AMissingImuSampleIsAFailsafeThatStopsTheRotors) {
  Flight f;
  ASSERT_EQ(f.task_.arm(), TaskError::None);
  f.period();
  f.board_.sensors_.clear();
  f.period(false);
  EXPECT_EQ(f.task_.mode(), hal::TaskMode::Failsafe);
  EXPECT_EQ(f.task_.snapshot().failsafe_reason, hal::FailsafeReason::SensorMissing);
  EXPECT_EQ(f.board_.motors_.last.rotor_speed_rad_s, safeMotorCommand().rotor_speed_rad_s);
}

TEST(EstimatorTask, AStaleImuSampleIsAFailsafe) {
  Flight f;
  ASSERT_EQ(f.task_.arm(), TaskError::None);
  f.period();
  f.period(false);  // the last sample stays in the port, one period old
  EXPECT_EQ(f.task_.snapshot().failsafe_reason, hal::FailsafeReason::SensorStale);
}

TEST(EstimatorTask, ANonFiniteOrOutOfRangeImuSampleIsAFailsafe) {
  for (const float bad : {kNaN, 1e3F}) {
    Flight f;
    ASSERT_EQ(f.task_.arm(), TaskError::None);
    f.period();
    f.board_.clock_.now_us += kPeriodUs;
    hal::ImuSample imu;
    imu.timestamp_us = f.board_.clock_.now_us;
    imu.gyro_rad_s = {bad, 0.0F, 0.0F};
    imu.accel_m_s2 = {0.0F, 0.0F, kGravity};
    f.board_.sensors_.setImu(imu);
    f.task_.step();
    EXPECT_EQ(f.task_.snapshot().failsafe_reason,
              std::isnan(bad) ? hal::FailsafeReason::SensorNonFinite : hal::FailsafeReason::SensorOutOfRange);
  }
}

TEST(EstimatorTask, LosingTheFixForLongerThanItsTimeoutIsAFailsafe) {
  Flight f;
  ASSERT_EQ(f.task_.arm(), TaskError::None);
  for (int k = 0; k < 100; ++k) {
    f.period();
  }
  const std::uint64_t last_fix_us = f.task_.estimator().status().last_fused_fix_us;
  // No more fixes: the task flies on the IMU until fix_timeout_us (100 ms) has passed since the last one fused.
  while (f.task_.mode() == hal::TaskMode::Armed) {
    f.period(true, false);
  }
  EXPECT_EQ(f.task_.snapshot().failsafe_reason, hal::FailsafeReason::PoseFixLost);
  EXPECT_EQ(f.board_.clock_.now_us, last_fix_us + 100'000U);
}

TEST(EstimatorTask, FixesRejectedManyTimesInARowAreAFailsafe) {
  Flight f;
  ASSERT_EQ(f.task_.arm(), TaskError::None);
  for (int k = 0; k < 500; ++k) {
    f.period();
  }
  // Fixes 2 m away from the estimate: every one fails its gate; the fifth in a row is the failsafe.
  int fixes = 0;
  while (f.task_.mode() == hal::TaskMode::Armed && fixes < 50) {
    f.period(true, true, 2.0F);
    fixes = static_cast<int>(f.task_.estimator().status().fixes_rejected);
  }
  EXPECT_EQ(f.task_.snapshot().failsafe_reason, hal::FailsafeReason::FixesRejected);
  EXPECT_EQ(f.task_.estimator().status().consecutive_rejected, 5U);
  EXPECT_NEAR(f.task_.snapshot().position_m[0], 0.0F, 1e-3F);  // the outliers never moved the estimate
}

TEST(EstimatorTask, ABoardWithoutRawSensorsCannotFlyOnAnEstimate) {
  StateOnlyBoard board;
  ControlTask<StateOnlyBoard> task(board);
  EXPECT_EQ(task.configure(estimatorConfig()), TaskError::InvalidConfig);
  EXPECT_TRUE(task.configCheck().key.is("estimator.source"));
  TaskConfig truth = estimatorConfig();
  truth.state_source = StateSource::Truth;
  EXPECT_EQ(task.configure(truth), TaskError::None);
}

TEST(EstimatorTask, TheEstimatorsSettingsAreChecked) {
  TaskConfig c = estimatorConfig();
  c.estimator.gyro_noise_density = -1.0F;
  EXPECT_TRUE(validateConfig(c).key.is("estimator.gyro_noise_density"));
  c = estimatorConfig();
  c.estimator.covariance_divider = 0;
  EXPECT_TRUE(validateConfig(c).key.is("estimator.covariance_divider"));
  c = estimatorConfig();
  c.sensor_limits.max_rejected_fixes = 0;
  EXPECT_TRUE(validateConfig(c).key.is("failsafe.max_rejected_fixes"));
  c = estimatorConfig();
  c.estimator.output_time_constant_s = kNaN;
  EXPECT_TRUE(validateConfig(c).key.is("estimator.output_time_constant_s"));
}

}  // namespace
}  // namespace funnelfc::task
