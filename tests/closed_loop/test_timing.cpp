// Timing of the control task with fake clocks: pacing policy, loop statistics, overruns, decimation.

#include <gtest/gtest.h>

#include <cmath>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"
#include "funnelfc/task/pacer.hpp"

namespace funnelfc::task {
namespace {

constexpr std::uint32_t kPeriodNs = 1'000'000;  // 1 kHz
constexpr std::uint64_t kStartNs = 5'000'000'000;

TEST(Pacer, OnTimeWakeUpRunsExactlyOneStep) {
  Pacer pacer;
  pacer.start(kStartNs, kPeriodNs, LatePolicy::Skip);
  const PacerTick tick = pacer.due(kStartNs + 20'000);  // 20 µs late, inside the period
  EXPECT_EQ(tick.run, 1U);
  EXPECT_EQ(tick.skipped, 0U);
  EXPECT_EQ(pacer.deadline(), kStartNs + kPeriodNs);
}

TEST(Pacer, EarlyWakeUpRunsNothing) {
  Pacer pacer;
  pacer.start(kStartNs, kPeriodNs, LatePolicy::Skip);
  const PacerTick tick = pacer.due(kStartNs - 1);
  EXPECT_EQ(tick.run, 0U);
  EXPECT_EQ(pacer.deadline(), kStartNs);
}

TEST(Pacer, SkipPolicyRunsOneStepAndDropsTheMissedPeriods) {
  Pacer pacer;
  pacer.start(kStartNs, kPeriodNs, LatePolicy::Skip);
  // Woken 3.5 periods late: deadlines at 0, 1, 2, 3 periods have passed.
  const PacerTick tick = pacer.due(kStartNs + 3 * kPeriodNs + kPeriodNs / 2);
  EXPECT_EQ(tick.run, 1U);
  EXPECT_EQ(tick.skipped, 3U);
  EXPECT_EQ(pacer.skippedTotal(), 3U);
  EXPECT_EQ(pacer.deadline(), kStartNs + 4 * kPeriodNs);  // the next deadline stays on the original grid
}

TEST(Pacer, CatchUpPolicyRunsTheMissedStepsBackToBackUpToItsLimit) {
  Pacer pacer;
  pacer.start(kStartNs, kPeriodNs, LatePolicy::CatchUp, 4);
  PacerTick tick = pacer.due(kStartNs + 2 * kPeriodNs + 10);  // three deadlines passed
  EXPECT_EQ(tick.run, 3U);
  EXPECT_EQ(tick.skipped, 0U);
  tick = pacer.due(kStartNs + 12 * kPeriodNs);  // deadlines 3..12 passed: ten, limit four
  EXPECT_EQ(tick.run, 4U);
  EXPECT_EQ(tick.skipped, 6U);
  EXPECT_EQ(pacer.deadline(), kStartNs + 13 * kPeriodNs);
}

// A board whose clock the test drives, and that advances by a set amount while the task runs (its execution
// time): every nowNs() call after the first of a step adds exec_ns.
struct SteppedClock {
  std::uint64_t now_ns = kStartNs;
  std::uint64_t exec_ns = 0;
  bool in_step = false;
  std::uint64_t nowNs() {
    if (in_step) {
      now_ns += exec_ns;
    }
    in_step = !in_step;  // the task reads the clock at the start and at the end of each step
    return now_ns;
  }
};

struct TimingBoard {
  SteppedClock clock_;
  hal::SensorSnapshot sample_{};
  hal::MotorCommand last_{};
  SteppedClock& clock() { return clock_; }
  struct Sensors {
    TimingBoard* board;
    bool read(hal::SensorSnapshot& out) {
      out = board->sample_;
      return true;
    }
  } sensors_{this};
  Sensors& sensors() { return sensors_; }
  struct Motors {
    TimingBoard* board;
    void write(const hal::MotorCommand& c) { board->last_ = c; }
  } motors_{this};
  Motors& motors() { return motors_; }
  struct Sink {
    bool publish(const hal::TelemetrySnapshot&) { return true; }
  } sink_;
  Sink& telemetry() { return sink_; }
};
static_assert(hal::Board<TimingBoard>);

TaskConfig paperConfig() {
  return sim::loadScenario(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml").task;
}

class TaskTiming : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(task.configure(config), TaskError::None);
    board.clock_.in_step = false;
    board.sample_.timestamp_us = board.clock_.now_ns / 1000U;
    board.clock_.in_step = true;  // arm() reads the clock once: keep the start/end pairing of step()
    ASSERT_EQ(task.arm(), TaskError::None);
    board.clock_.in_step = false;
  }
  /// A step starting at @p start_ns.
  void stepAt(std::uint64_t start_ns) {
    board.clock_.now_ns = start_ns;
    board.sample_.timestamp_us = start_ns / 1000U;
    task.step();
  }
  TaskConfig config = paperConfig();
  TimingBoard board;
  ControlTask<TimingBoard> task{board};
};

TEST_F(TaskTiming, ExecutionTimeIsMeasuredPerStep) {
  board.clock_.exec_ns = 7'000;
  for (int k = 0; k < 5; ++k) {
    stepAt(kStartNs + static_cast<std::uint64_t>(k) * kPeriodNs);
  }
  const hal::LoopStats& s = task.loopStats();
  EXPECT_EQ(s.periods, 5U);
  EXPECT_EQ(s.exec_min_ns, 7'000U);
  EXPECT_EQ(s.exec_max_ns, 7'000U);
  EXPECT_EQ(s.exec_total_ns, 35'000U);
  EXPECT_EQ(s.overruns, 0U);
  EXPECT_NEAR(s.cpu_load, 0.007F, 1e-4F);  // 7 µs of every 1 ms
}

TEST_F(TaskTiming, StepLongerThanThePeriodIsAnOverrun) {
  board.clock_.exec_ns = 400'000;
  stepAt(kStartNs);
  board.clock_.exec_ns = 1'200'000;  // longer than the 1 ms period
  stepAt(kStartNs + kPeriodNs);
  EXPECT_EQ(task.loopStats().overruns, 1U);
  EXPECT_EQ(task.loopStats().exec_max_ns, 1'200'000U);
}

TEST_F(TaskTiming, GapsBetweenStepsCountAsMissedDeadlines) {
  stepAt(kStartNs);
  stepAt(kStartNs + kPeriodNs);
  stepAt(kStartNs + 4 * kPeriodNs);  // periods 2 and 3 had no step
  EXPECT_EQ(task.loopStats().missed_deadlines, 2U);
  EXPECT_EQ(task.loopStats().jitter_max_us, 2'000U);
}

TEST_F(TaskTiming, PeriodJitterFallsIntoItsHistogramBin) {
  stepAt(kStartNs);
  stepAt(kStartNs + kPeriodNs + 3'000);       // 3 µs late: bin [2, 5)
  stepAt(kStartNs + 2 * kPeriodNs + 3'000);   // on period again: bin [0, 1)
  stepAt(kStartNs + 3 * kPeriodNs + 80'000);  // 77 µs: bin [50, 100)
  const auto& h = task.loopStats().jitter_histogram;
  EXPECT_EQ(h[0], 1U);
  EXPECT_EQ(h[2], 1U);
  EXPECT_EQ(h[6], 1U);
  EXPECT_EQ(task.loopStats().jitter_max_us, 77U);
}

TEST_F(TaskTiming, LateTickWithinHalfAPeriodIsNotAMissedDeadline) {
  stepAt(kStartNs);
  stepAt(kStartNs + kPeriodNs + kPeriodNs / 3);
  EXPECT_EQ(task.loopStats().missed_deadlines, 0U);
}

TEST(PositionDivider, PositionLoopRunsEveryNthPeriodAndItsOutputIsHeldBetween) {
  // GIVEN a chain run once per period with the position loop due every 4th period
  control::ControlChain chain;
  const TaskConfig cfg = paperConfig();
  chain.configure(cfg.controller);
  control::VehicleState state;
  ASSERT_EQ(chain.start(0.0F, state, cfg.trajectory).result, control::StartResult::Ok);
  control::ChainOutput out;
  control::ChainStatus status;
  constexpr int kDivider = 4;
  Eigen::Vector3f held = Eigen::Vector3f::Zero();
  float held_error = 0.0F;
  for (int k = 0; k < 12; ++k) {
    const float t = 1e-3F * static_cast<float>(k);
    state.position.x() = 0.01F * static_cast<float>(k);  // the position changes every period
    const bool due = k % kDivider == 0;
    chain.update(t, 1e-3F, state, cfg.trajectory, out, status, due);
    if (due) {
      held = out.accel_cmd;
      held_error = status.channels[control::kX].error;
    } else {
      // THEN between due periods the position loop's outputs and status are the ones of the last due period
      EXPECT_EQ(out.accel_cmd, held) << "period " << k;
      EXPECT_EQ(status.channels[control::kX].error, held_error) << "period " << k;
    }
  }
  EXPECT_NE(held_error, 0.0F);
}

TEST(PositionDivider, TaskRefusesDividersOutsideOneToEight) {
  TimingBoard board;
  ControlTask<TimingBoard> task(board);
  TaskConfig cfg = paperConfig();
  cfg.position_divider = 0;
  EXPECT_EQ(task.configure(cfg), TaskError::InvalidDivider);
  cfg.position_divider = 9;
  EXPECT_EQ(task.configure(cfg), TaskError::InvalidDivider);
  cfg.position_divider = 8;
  EXPECT_EQ(task.configure(cfg), TaskError::None);
}

}  // namespace
}  // namespace funnelfc::task
