// The control task never allocates after initialisation (STYLE habit 4): configuration may use the heap,
// every period after arm() must not. The binary replaces the global allocator (counting_allocator.cpp), so
// any operator new, malloc and friends between counting::arm() and counting::disarm() is counted, from the
// firmware, Eigen, the C++ library or glibc alike.
//
// Inside an armed region nothing here may allocate on the test's behalf: no GoogleTest assertions, no
// strings, no containers that grow. Results go into plain variables and are asserted after disarm().

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "counting_allocator.hpp"
#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/control/robust_variant.hpp"
#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/hal/host/spsc_queue.hpp"
#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"

// A named namespace, not an anonymous one: external linkage keeps the names in the exported symbol table, so
// the stack of an unexpected allocation names the test's own frames too.
namespace funnelfc::alloc_test {

namespace counting = test::alloc;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint64_t kMinPeriods = 100'000;  // the proof's length: 100 s of flight at 1 kHz

/// Makes @p pointer escape, so the optimiser cannot drop the allocation that produced it.
void escape(const void* pointer) { asm volatile("" : : "g"(pointer) : "memory"); }

/// Says why the count was not zero: the stack of the first allocation. Call after counting::disarm().
std::string allocationReport() {
  const std::string stack = counting::firstAllocationStack();
  return stack.empty() ? std::string("no allocation") : "first allocation at:\n" + stack;
}

task::TaskConfig paperConfig() { return sim::loadScenario(FUNNELFC_SOURCE_DIR "/sim_host/scenarios/paper.toml").task; }

bool allStopped(const hal::MotorCommand& command) {
  for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
    if (command.rotor_speed_rad_s[i] != 0.0F || command.normalized[i] != 0.0F) {
      return false;
    }
  }
  return true;
}

// ---- the interposer itself: the proofs below can fail ----

[[gnu::noinline]] void allocateOneIntForTheStackReport() {
  int* number = new int(1);
  escape(number);
  delete number;
}

TEST(CountingAllocator, CountsNewVectorAndMallocWhileArmed) {
  std::uint64_t after_three = 0;
  counting::arm();
  {
    int* number = new int(7);
    escape(number);
    std::vector<int> ten(10);
    escape(ten.data());
    void* block = std::malloc(16);
    escape(block);
    after_three = counting::count();
    delete number;
    std::free(block);
  }
  counting::disarm();
  EXPECT_EQ(after_three, 3U);
  EXPECT_EQ(counting::count(), 3U);
  EXPECT_EQ(counting::frees(), 3U);
}

TEST(CountingAllocator, CountsEveryReplaceableFormExactlyOnce) {
  struct alignas(64) OverAligned {
    float value[16];
  };
  constexpr std::size_t kForms = 12;
  std::array<std::uint64_t, kForms> counted{};
  std::size_t form = 0;
  auto counted_since = [&](std::uint64_t before) { counted[form++] = counting::count() - before; };

  counting::arm();
  std::uint64_t before = counting::count();
  int* array = new int[5];
  escape(array);
  counted_since(before);
  delete[] array;

  before = counting::count();
  int* nothrow = new (std::nothrow) int(3);
  escape(nothrow);
  counted_since(before);
  delete nothrow;

  before = counting::count();
  int* nothrow_array = new (std::nothrow) int[5];
  escape(nothrow_array);
  counted_since(before);
  delete[] nothrow_array;

  before = counting::count();
  auto* aligned = new OverAligned{};
  escape(aligned);
  counted_since(before);
  delete aligned;

  before = counting::count();
  auto* aligned_array = new OverAligned[3];
  escape(aligned_array);
  counted_since(before);
  delete[] aligned_array;

  before = counting::count();
  auto* aligned_nothrow = new (std::nothrow) OverAligned{};
  escape(aligned_nothrow);
  counted_since(before);
  delete aligned_nothrow;

  before = counting::count();
  void* zeroed = std::calloc(4, 8);
  escape(zeroed);
  counted_since(before);

  before = counting::count();
  void* grown = std::realloc(zeroed, 4096);
  escape(grown);
  counted_since(before);
  std::free(grown);

  before = counting::count();
  void* c11_aligned = std::aligned_alloc(64, 128);
  escape(c11_aligned);
  counted_since(before);
  std::free(c11_aligned);

  before = counting::count();
  void* posix_aligned = nullptr;
  const int posix_result = posix_memalign(&posix_aligned, 64, 128);
  escape(posix_aligned);
  counted_since(before);
  std::free(posix_aligned);

  before = counting::count();
  void* from_new = ::operator new (24, std::align_val_t{128});
  escape(from_new);
  counted_since(before);
  ::operator delete (from_new, 24, std::align_val_t{128});

  before = counting::count();
  void* sized = ::operator new(24);
  escape(sized);
  counted_since(before);
  ::operator delete(sized, 24);
  counting::disarm();

  ASSERT_EQ(form, kForms);
  for (std::size_t i = 0; i < kForms; ++i) {
    EXPECT_EQ(counted[i], 1U) << "form " << i;
  }
  EXPECT_EQ(posix_result, 0);
  EXPECT_EQ(counting::count(), kForms);
  EXPECT_EQ(counting::frees(), kForms - 1);  // the realloc consumed the calloc block
}

TEST(CountingAllocator, CountsAllocationsMadeInsideTheSharedLibraries) {
  // strdup allocates inside glibc, runtime_error's constructor inside libstdc++: both reach the counter.
  std::uint64_t by_glibc = 0;
  std::uint64_t by_libstdcxx = 0;
  counting::arm();
  char* copy = strdup("a string glibc copies onto its heap");
  escape(copy);
  by_glibc = counting::count();
  std::free(copy);
  {
    const std::runtime_error error("a message longer than any small-string buffer");
    escape(&error);
    by_libstdcxx = counting::count() - by_glibc;
  }
  counting::disarm();
  EXPECT_EQ(by_glibc, 1U);
  EXPECT_GE(by_libstdcxx, 1U);
}

TEST(CountingAllocator, IgnoresAllocationsWhileDisarmed) {
  counting::arm();
  counting::disarm();
  int* number = new int(5);
  escape(number);
  delete number;
  EXPECT_EQ(counting::count(), 0U);
  EXPECT_EQ(counting::frees(), 0U);
  EXPECT_TRUE(counting::firstAllocationStack().empty());
}

TEST(CountingAllocator, ReportsTheStackOfTheFirstAllocation) {
  counting::arm();
  allocateOneIntForTheStackReport();
  counting::disarm();
  EXPECT_EQ(counting::count(), 1U);
  EXPECT_NE(counting::firstAllocationStack().find("allocateOneIntForTheStackReport"), std::string::npos)
      << counting::firstAllocationStack();
}

// ---- the control task on the lockstep host board, with a scripted sensor ----

/// Telemetry sink that keeps the last snapshot and refuses every N-th one, so the drop path runs too.
struct CountingTelemetry {
  static constexpr std::uint64_t kRefuseEvery = 97;
  std::uint64_t offered = 0;
  std::uint64_t refused = 0;
  hal::TelemetrySnapshot last{};
  bool publish(const hal::TelemetrySnapshot& snapshot) {
    ++offered;
    if (offered % kRefuseEvery == 0U) {
      ++refused;
      return false;
    }
    last = snapshot;
    return true;
  }
};

/// Sink that hands each snapshot to an SPSC queue, as the DDS publisher's producer side does (habit 12).
template <std::size_t Capacity>
struct QueueTelemetry {
  hal::host::SpscQueue<hal::TelemetrySnapshot, Capacity>* queue = nullptr;
  std::uint64_t refused = 0;
  bool publish(const hal::TelemetrySnapshot& snapshot) {
    if (!queue->tryPush(snapshot)) {
      ++refused;
      return false;
    }
    return true;
  }
};

/// What the sensor delivers in one period.
enum class Input {
  Tracking,    ///< on the paper reference, with millimetre ripple
  FarOff,      ///< metres and radians off the reference: beyond the funnels, saturates the mixer
  NotANumber,  ///< one field NaN
  Infinite,    ///< one field ±inf
  Stale,       ///< a sample one period old
  OutOfRange,  ///< one field beyond the plausibility limits
  Missing,     ///< no sample at all
};
constexpr std::size_t kInputCount = 7;

/// What a scripted flight saw; plain counters, filled inside the armed region.
struct FlightRecord {
  std::uint64_t steps = 0;
  /// Armed → Failsafe transitions, by FailsafeReason
  std::array<std::uint32_t, static_cast<std::size_t>(hal::kLastFailsafeReason) + 1> failsafe_entries{};
  std::uint32_t rearms = 0;
  std::uint32_t arm_refusals = 0;
  std::uint32_t left_failsafe_alone = 0;  ///< a failsafe period that ended in another mode without disarm()
  std::uint32_t unsafe_motor_writes = 0;  ///< a rotor command other than all-stopped outside Armed
  std::uint64_t funnel_events = 0;        ///< of the armings already ended
  std::uint64_t saturated_steps = 0;      ///< of the armings already ended
  // Armed periods by input, and how many of them saturated the mixer or reached a funnel guard.
  std::array<std::uint64_t, kInputCount> armed_periods{};
  std::array<std::uint64_t, kInputCount> saturated_periods{};
  std::array<std::uint64_t, kInputCount> funnel_event_periods{};
};

/// The control task on a lockstep board whose sensor follows a script. Fixed size; no call after configure()
/// allocates on its own account.
template <hal::TelemetrySink Sink>
class ScriptedFlight {
 public:
  using Board = hal::host::LockstepBoard<Sink>;
  static constexpr std::uint32_t kDisarmedPeriods = 10;  // idle periods between disarm() and arm()

  explicit ScriptedFlight(Sink& sink) : board_(sink) {}

  /// Initialisation, outside any armed region.
  [[nodiscard]] task::TaskError configure(const task::TaskConfig& config) {
    trajectory_ = config.trajectory;
    const task::TaskError error = task_.configure(config);
    period_us_ = task_.periodUs();
    return error;
  }

  /// Arms from a sample on the reference at controller time 0.
  [[nodiscard]] task::TaskError arm() {
    board_.clock().setUs(now_us_);
    board_.sensors().set(onReference(0.0F, false));
    const task::TaskError error = task_.arm();
    armed_at_us_ = now_us_;
    return error;
  }

  /// One control period with input @p input; @p variant picks which field a corrupting input spoils.
  void period(Input input, std::uint32_t variant = 0) {
    board_.clock().setUs(now_us_);
    const float t_s = static_cast<float>(now_us_ - armed_at_us_) * 1e-6F;
    hal::SensorSnapshot sample = onReference(t_s, true);
    spoil(sample, input, variant);
    if (input == Input::Missing) {
      board_.sensors().clear();
    } else {
      board_.sensors().set(sample);
    }
    const hal::TaskMode before = task_.mode();
    task_.step();
    const hal::TaskMode after = task_.mode();
    ++record_.steps;
    if (before == hal::TaskMode::Armed && after == hal::TaskMode::Failsafe) {
      ++record_.failsafe_entries[static_cast<std::size_t>(task_.snapshot().failsafe_reason)];
    }
    if (before == hal::TaskMode::Failsafe && after != hal::TaskMode::Failsafe) {
      ++record_.left_failsafe_alone;
    }
    if (after != hal::TaskMode::Armed && !allStopped(board_.motors().latest())) {
      ++record_.unsafe_motor_writes;
    }
    if (after == hal::TaskMode::Armed) {
      const auto i = static_cast<std::size_t>(input);
      ++record_.armed_periods[i];
      record_.saturated_periods[i] += task_.snapshot().saturated;
      record_.funnel_event_periods[i] += task_.snapshot().funnel_event_mask != 0U ? 1U : 0U;
    }
    now_us_ += period_us_;
  }

  /// disarm(), a few idle periods, arm() again: the way out of failsafe.
  void rearm() {
    record_.funnel_events += task_.snapshot().funnel_events;
    record_.saturated_steps += task_.snapshot().saturated_steps;
    task_.disarm();
    for (std::uint32_t k = 0; k < kDisarmedPeriods; ++k) {
      period(Input::Tracking);
    }
    ++record_.rearms;
    if (arm() != task::TaskError::None) {
      ++record_.arm_refusals;
    }
  }

  [[nodiscard]] const FlightRecord& record() const { return record_; }
  [[nodiscard]] std::uint64_t funnelEvents() const { return record_.funnel_events + task_.snapshot().funnel_events; }
  [[nodiscard]] std::uint64_t saturatedSteps() const {
    return record_.saturated_steps + task_.snapshot().saturated_steps;
  }
  [[nodiscard]] const task::ControlTask<Board>& task() const { return task_; }

 private:
  /// A sample on the reference at controller time @p t_s, stamped now. Roll and pitch follow the task's own
  /// (filtered) attitude reference of the previous period when @p echo_attitude, else they are level.
  hal::SensorSnapshot onReference(float t_s, bool echo_attitude) const {
    hal::SensorSnapshot sample{};
    sample.timestamp_us = now_us_;
    const float ripple = 0.002F * std::sin(static_cast<float>(record_.steps % 1000U) * 0.0377F);
    for (int axis = 0; axis < 3; ++axis) {
      const control::AxisReference ref = trajectory_.evaluate(axis, t_s);
      const auto i = static_cast<std::size_t>(axis);
      sample.position_m[i] = ref.value + ripple;
      sample.velocity_m_s[i] = ref.rate;
    }
    const control::AxisReference yaw = trajectory_.evaluate(3, t_s);
    if (echo_attitude && task_.mode() == hal::TaskMode::Armed) {
      sample.attitude_rad[0] = task_.snapshot().reference[control::kRoll];
      sample.attitude_rad[1] = task_.snapshot().reference[control::kPitch];
    }
    sample.attitude_rad[2] = yaw.value;
    sample.attitude_rate_rad_s[2] = yaw.rate;
    return sample;
  }

  void spoil(hal::SensorSnapshot& sample, Input input, std::uint32_t variant) const {
    const std::size_t field = variant % 4U;
    const std::size_t index = variant % 3U;
    auto pick = [&]() -> std::array<float, 3>& {
      switch (field) {
        case 0:
          return sample.position_m;
        case 1:
          return sample.velocity_m_s;
        case 2:
          return sample.attitude_rad;
        default:
          return sample.attitude_rate_rad_s;
      }
    };
    switch (input) {
      case Input::Tracking:
      case Input::Missing:
        break;
      case Input::FarOff:
        sample.position_m[0] += 3.0F;    // x: beyond δ0 = 2 m, so the guard is reached at once
        sample.position_m[2] -= 2.5F;    // z: below the reference, full climb
        sample.attitude_rad[0] += 0.6F;  // roll: 20 δ∞ off (0.6 + tilt_max 0.5 stays under max_tilt 1.3)
        sample.attitude_rad[2] += 1.0F;  // yaw: beyond δ0 = 0.3 rad; yaw torque the rotors cannot give
        break;
      case Input::NotANumber:
        pick()[index] = kNaN;
        break;
      case Input::Infinite:
        pick()[index] = variant % 2U == 0U ? kInf : -kInf;
        break;
      case Input::Stale:
        sample.timestamp_us = now_us_ - period_us_;  // exactly one stale timeout old
        break;
      case Input::OutOfRange: {
        // Just beyond the paper limits: |x| 1000 m, |v| 50 m/s, |φ| 1.3 rad, |ω| 35 rad/s.
        constexpr std::array<float, 4> kBeyond = {1500.0F, 60.0F, 1.4F, 40.0F};
        std::array<float, 3>& values = pick();
        values[field == 2 ? index % 2U : index] = kBeyond[field];  // tilt: roll or pitch, yaw is unlimited
        break;
      }
    }
  }

  Board board_;
  task::ControlTask<Board> task_{board_};
  control::Trajectory trajectory_{};
  FlightRecord record_{};
  std::uint64_t now_us_ = 1'000'000;  // start away from 0: a stale sample's stamp stays positive
  std::uint64_t armed_at_us_ = 0;
  std::uint32_t period_us_ = 1000;
};

// One cycle of the script: tracking, far off the reference, tracking again, then every failsafe cause once,
// each followed by disarm() and arm().
constexpr std::uint32_t kTrackingPeriods = 4000;
constexpr std::uint32_t kFarOffPeriods = 1500;
constexpr std::uint32_t kRecoveryPeriods = 2000;
constexpr std::uint32_t kFailsafeHoldPeriods = 200;  // good samples again: the task must stay in failsafe
constexpr std::array<Input, 5> kFailsafeCauses = {Input::NotANumber, Input::Infinite, Input::Stale, Input::OutOfRange,
                                                  Input::Missing};
constexpr std::uint32_t kCycles = 12;
constexpr std::uint64_t kLoopPeriodsPerCycle =
    kTrackingPeriods + kFarOffPeriods + kRecoveryPeriods + kFailsafeCauses.size() * (1 + kFailsafeHoldPeriods);
static_assert(kCycles * kLoopPeriodsPerCycle >= kMinPeriods, "the script must run at least kMinPeriods periods");

TEST(ControlTaskAllocation,
     ControlTaskNeverAllocatesOverHundredThousandPeriodsOfTrackingFunnelEventsSaturationAndFailsafe) {
  // GIVEN the paper configuration on the lockstep board, configured and armed (initialisation may allocate)
  CountingTelemetry sink;
  ScriptedFlight<CountingTelemetry> flight(sink);
  ASSERT_EQ(flight.configure(paperConfig()), task::TaskError::None);
  ASSERT_EQ(flight.arm(), task::TaskError::None);

  // WHEN it flies the script with counting armed
  std::uint32_t modes_wrong_after_cause = 0;
  counting::arm();
  for (std::uint32_t cycle = 0; cycle < kCycles; ++cycle) {
    for (std::uint32_t k = 0; k < kTrackingPeriods; ++k) {
      flight.period(Input::Tracking);
    }
    for (std::uint32_t k = 0; k < kFarOffPeriods; ++k) {
      flight.period(Input::FarOff);
    }
    for (std::uint32_t k = 0; k < kRecoveryPeriods; ++k) {
      flight.period(Input::Tracking);
    }
    for (const Input cause : kFailsafeCauses) {
      flight.period(cause, cycle);
      for (std::uint32_t k = 0; k < kFailsafeHoldPeriods; ++k) {
        flight.period(Input::Tracking);
      }
      if (flight.task().mode() != hal::TaskMode::Failsafe) {
        ++modes_wrong_after_cause;
      }
      flight.rearm();
    }
  }
  counting::disarm();

  // THEN nothing was allocated, and the script really reached every condition it was meant to
  EXPECT_EQ(counting::count(), 0U) << allocationReport();
  EXPECT_EQ(counting::frees(), 0U);
  const FlightRecord& r = flight.record();
  EXPECT_GE(r.steps, kMinPeriods);
  EXPECT_GE(flight.task().loopStats().periods, kMinPeriods);
  EXPECT_GT(flight.funnelEvents(), 0U);
  EXPECT_GT(flight.saturatedSteps(), 0U);
  const auto tracking = static_cast<std::size_t>(Input::Tracking);
  const auto far_off = static_cast<std::size_t>(Input::FarOff);
  EXPECT_GE(r.armed_periods[tracking], kCycles * (kTrackingPeriods + kRecoveryPeriods));
  EXPECT_EQ(r.saturated_periods[tracking], 0U) << "on the reference the mixer has room";
  EXPECT_EQ(r.funnel_event_periods[tracking], 0U) << "on the reference no guard is reached";
  EXPECT_EQ(r.armed_periods[far_off], kCycles * kFarOffPeriods) << "far off is not a failsafe";
  EXPECT_GT(r.saturated_periods[far_off], 0U);
  EXPECT_GT(r.funnel_event_periods[far_off], 0U);
  using hal::FailsafeReason;
  EXPECT_EQ(r.failsafe_entries[static_cast<std::size_t>(FailsafeReason::SensorNonFinite)], 2 * kCycles)  // NaN, inf
      << "NaN and inf samples";
  EXPECT_EQ(r.failsafe_entries[static_cast<std::size_t>(FailsafeReason::SensorStale)], kCycles);
  EXPECT_EQ(r.failsafe_entries[static_cast<std::size_t>(FailsafeReason::SensorOutOfRange)], kCycles);
  EXPECT_EQ(r.failsafe_entries[static_cast<std::size_t>(FailsafeReason::SensorMissing)], kCycles);
  EXPECT_EQ(r.failsafe_entries[static_cast<std::size_t>(FailsafeReason::OutputNonFinite)], 0U)
      << "far off the reference the chain must stay finite";
  EXPECT_EQ(modes_wrong_after_cause, 0U);
  EXPECT_EQ(r.left_failsafe_alone, 0U);
  EXPECT_EQ(r.unsafe_motor_writes, 0U);
  EXPECT_EQ(r.rearms, kCycles * kFailsafeCauses.size());
  EXPECT_EQ(r.arm_refusals, 0U);
  EXPECT_EQ(flight.task().mode(), hal::TaskMode::Armed);
  EXPECT_GT(sink.refused, 0U);
  EXPECT_EQ(sink.offered, r.steps);
}

// ---- the task on its estimate: IMU, pose fixes, outliers, lost fixes ----

TEST(ControlTaskAllocation, TheEstimatorPathNeverAllocatesOverHundredThousandPeriodsWithOutliersAndLostFixes) {
  // GIVEN the realistic scenario's configuration (the task flies on its ESKF) on the lockstep board
  CountingTelemetry sink;
  using Board = hal::host::LockstepBoard<CountingTelemetry>;
  Board board(sink);
  task::ControlTask<Board> task(board);
  task::TaskConfig config = sim::loadScenario(FUNNELFC_SOURCE_DIR "/sim_host/scenarios/paper_realistic.toml").task;
  config.trajectory = {};  // hold the origin: the scripted vehicle stays there, level
  // The defaults: 20 rejected fixes in a row (200 ms at 100 Hz) come before a fix timeout of 500 ms.
  ASSERT_LT(config.sensor_limits.max_rejected_fixes * 10'000U, config.sensor_limits.fix_timeout_us);
  ASSERT_EQ(task.configure(config), task::TaskError::None);
  constexpr std::uint32_t kFixEvery = 10;
  constexpr std::uint32_t kSegment = 5000;  // periods per segment of the script
  std::uint64_t now_us = 1'000'000;
  std::uint32_t sequence = 0;
  auto give = [&](bool imu, bool fix, float fix_offset_m, std::uint64_t k) {
    board.clock().setUs(now_us);
    if (imu) {
      hal::ImuSample s;
      s.timestamp_us = now_us;
      const float ripple = 1e-3F * std::sin(static_cast<float>(k % 1000U) * 0.0377F);
      s.gyro_rad_s = {ripple, -ripple, 0.5F * ripple};
      s.accel_m_s2 = {ripple, 0.0F, 9.81F + ripple};
      board.sensors().setImu(s);
    } else {
      board.sensors().clear();
    }
    if (fix && k % kFixEvery == 0U) {
      hal::PoseFix f;
      f.timestamp_us = now_us - 10'000U;  // measured 10 ms before it arrives
      f.sequence = ++sequence;
      f.position_m = {fix_offset_m, 0.0F, 0.0F};
      board.sensors().setPoseFix(f);
    }
  };
  std::array<std::uint32_t, static_cast<std::size_t>(hal::kLastFailsafeReason) + 1> entries{};
  auto rearm = [&]() {
    task.disarm();
    give(true, true, 0.0F, 0);  // a fresh fix to align on
    return task.arm();
  };
  give(true, true, 0.0F, 0);
  ASSERT_EQ(task.arm(), task::TaskError::None);

  // WHEN it flies, counting armed: tracking, fixes 1 m off (gated away until too many in a row), no fixes
  // (lost), no IMU (missing), each failure followed by disarm() and arm()
  std::uint32_t refusals = 0;
  std::uint64_t steps = 0;
  std::uint64_t tracked_fixes = 0;  // fused by the end of each tracking segment
  counting::arm();
  for (std::uint32_t cycle = 0; cycle < 5; ++cycle) {
    for (int phase = 0; phase < 4; ++phase) {
      for (std::uint32_t k = 0; k < kSegment; ++k) {
        now_us += 1000;
        const bool imu = phase != 3 || k < kSegment / 2;
        const bool fix = phase != 2;
        give(imu, fix, phase == 1 ? 1.0F : 0.0F, steps);
        const hal::TaskMode before = task.mode();
        task.step();
        ++steps;
        if (before == hal::TaskMode::Armed && task.mode() == hal::TaskMode::Failsafe) {
          ++entries[static_cast<std::size_t>(task.snapshot().failsafe_reason)];
        }
        tracked_fixes += phase == 0 && task.mode() == hal::TaskMode::Armed && k + 1 == kSegment
                             ? task.estimator().status().fixes_fused
                             : 0U;
      }
      if (task.mode() != hal::TaskMode::Armed) {
        now_us += 1000;
        refusals += rearm() == task::TaskError::None ? 0U : 1U;
      }
    }
  }
  counting::disarm();

  // THEN nothing was allocated, and every estimator failure was met
  EXPECT_EQ(counting::count(), 0U) << allocationReport();
  EXPECT_GE(steps, kMinPeriods);
  using hal::FailsafeReason;
  EXPECT_EQ(entries[static_cast<std::size_t>(FailsafeReason::FixesRejected)], 5U);
  EXPECT_EQ(entries[static_cast<std::size_t>(FailsafeReason::PoseFixLost)], 5U);
  EXPECT_EQ(entries[static_cast<std::size_t>(FailsafeReason::SensorMissing)], 5U);
  EXPECT_EQ(refusals, 0U);
  EXPECT_GE(tracked_fixes, 5U * (kSegment / kFixEvery - 1U));  // every tracking fix but the first was fused
}

// ---- the control chain alone, with hostile states ----

/// States no sensor should deliver, each held for a block of periods after a clean start.
std::array<control::VehicleState, 12> hostileStates(const control::VehicleState& on_reference, float x_funnel_edge_m) {
  constexpr float kHuge = 1e30F;
  constexpr float kMax = std::numeric_limits<float>::max();
  constexpr float kDenormal = 1e-40F;
  std::array<control::VehicleState, 12> states{};
  states.fill(on_reference);
  states[0].position.x() = kNaN;
  states[1].velocity.y() = kNaN;
  states[2].attitude.x() = kNaN;
  states[3].attitude_rate.z() = kNaN;
  states[4].position.z() = kInf;
  states[5].velocity.x() = -kInf;
  states[6].attitude_rate.x() = kInf;
  states[7].position.y() = kHuge;
  states[8].attitude.z() = -kHuge;
  states[9].velocity.z() = kMax;
  states[10].position = Eigen::Vector3f::Constant(kDenormal);
  states[10].attitude_rate = Eigen::Vector3f::Constant(-kDenormal);
  states[11].position.x() += x_funnel_edge_m;  // error exactly at δ0: the guard
  return states;
}

/// Every controller kind the vehicle file can pick, and the robust variant, runs the same hostile script.
struct Flown {
  const char* name;
  control::ControllerKind kind;
  bool robust;  // control::robustVariant() of the paper's controller
};
class ControlChainAllocation : public ::testing::TestWithParam<Flown> {};

TEST_P(ControlChainAllocation, ControlChainNeverAllocatesOnHostileStates) {
  // GIVEN the paper chain flying the kind under test, configured (initialisation), and the states it will be fed
  constexpr float kDt = 1e-3F;
  constexpr std::uint32_t kBlockSteps = 100;  // a clean start, then the block's state
  constexpr std::uint32_t kCleanSteps = 40;   // of each block: zero error before the hostile state
  constexpr std::uint32_t kChainSteps = 200'000;
  task::TaskConfig config = paperConfig();
  config.controller.kind = GetParam().kind;
  if (GetParam().robust) {
    config.controller = control::robustVariant(config.controller);
  }
  control::ControlChain chain;
  chain.configure(config.controller);
  const control::VehicleState on_reference{
      {1.0F, 0.0F, 1.0F}, {0.0F, 0.5F, 0.1F}, {0.0F, 0.0F, 0.0F}, {0.0F, 0.0F, 0.02F}};  // the paper reference at t = 0
  const auto hostile = hostileStates(on_reference, config.controller.gains[control::kX].funnel.delta0);
  const control::Trajectory& trajectory = config.trajectory;
  control::ChainOutput out{};
  control::ChainStatus status{};

  // WHEN it runs 200 000 periods, restarted every block, with counting armed
  std::uint32_t start_refusals = 0;
  std::uint64_t non_finite_outputs = 0;
  std::uint64_t finite_outputs = 0;
  std::uint64_t saturated = 0;
  std::uint64_t funnel_events = 0;
  counting::arm();
  for (std::uint32_t k = 0; k < kChainSteps; ++k) {
    const std::uint32_t in_block = k % kBlockSteps;
    const float t_s = static_cast<float>(k % kBlockSteps) * kDt;  // each block restarts controller time
    if (in_block == 0U) {
      funnel_events += status.funnel_events;
      status = {};
      if (chain.start(0.0F, on_reference, trajectory).result != control::StartResult::Ok) {
        ++start_refusals;
      }
    }
    const control::VehicleState& state =
        in_block < kCleanSteps ? on_reference : hostile[(k / kBlockSteps) % hostile.size()];
    chain.update(t_s, kDt, state, trajectory, out, status, k % 2U == 0U);
    if (out.wrench.allFinite() && !out.mixer.invalid_input) {
      ++finite_outputs;
    } else {
      ++non_finite_outputs;
    }
    if (out.mixer.saturated) {
      ++saturated;
    }
  }
  funnel_events += status.funnel_events;
  counting::disarm();

  // THEN no allocation, and the hostile states did reach the math
  EXPECT_EQ(counting::count(), 0U) << allocationReport();
  EXPECT_EQ(counting::frees(), 0U);
  EXPECT_EQ(start_refusals, 0U);
  EXPECT_GT(non_finite_outputs, 0U);
  EXPECT_GT(finite_outputs, 0U);
  EXPECT_GT(saturated, 0U);
  EXPECT_GT(funnel_events, 0U);
}

INSTANTIATE_TEST_SUITE_P(EveryKind, ControlChainAllocation,
                         ::testing::Values(Flown{"ppc_nftsmc", control::ControllerKind::PpcNftsmc, false},
                                           Flown{"nftsmc", control::ControllerKind::Nftsmc, false},
                                           Flown{"pid_cascade", control::ControllerKind::PidCascade, false},
                                           Flown{"ppc_robust", control::ControllerKind::PpcNftsmc, true}),
                         [](const ::testing::TestParamInfo<Flown>& flown) { return std::string(flown.param.name); });

// ---- the telemetry hand-off through the SPSC queue ----

TEST(TelemetryQueueAllocation, QueueSinkHandsOverHundredThousandSnapshotsWithoutAllocating) {
  // GIVEN a task whose sink pushes into an SPSC ring, drained on the same thread (the ring is made first:
  // initialisation)
  constexpr std::size_t kCapacity = 256;
  constexpr std::uint32_t kPeriods = 120'000;
  constexpr std::uint32_t kStallEvery = 10'000;  // the consumer stops popping for kStallPeriods of these
  constexpr std::uint32_t kStallPeriods = 1000;
  using Queue = hal::host::SpscQueue<hal::TelemetrySnapshot, kCapacity>;
  const auto queue = std::make_unique<Queue>();
  QueueTelemetry<kCapacity> sink{queue.get()};
  ScriptedFlight<QueueTelemetry<kCapacity>> flight(sink);
  ASSERT_EQ(flight.configure(paperConfig()), task::TaskError::None);
  ASSERT_EQ(flight.arm(), task::TaskError::None);

  // WHEN it runs 120 000 periods and the consumer pops what is waiting, except during stalls
  std::uint64_t popped = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t steps_seen = 0;
  std::uint32_t last_step = 0;
  hal::TelemetrySnapshot received{};
  counting::arm();
  for (std::uint32_t k = 0; k < kPeriods; ++k) {
    flight.period(Input::Tracking);
    if (k % kStallEvery >= kStallPeriods) {
      while (queue->tryPop(received)) {
        if (popped > 0 && received.step <= last_step) {
          ++out_of_order;
        }
        last_step = received.step;
        ++popped;
      }
    }
  }
  steps_seen = flight.task().snapshot().step;
  counting::disarm();

  // THEN no allocation; every accepted snapshot arrived in order, the full ring dropped the rest
  EXPECT_EQ(counting::count(), 0U) << allocationReport();
  EXPECT_EQ(counting::frees(), 0U);
  EXPECT_GE(popped, kMinPeriods);
  EXPECT_GT(sink.refused, 0U);
  EXPECT_EQ(popped + queue->size() + sink.refused, kPeriods);
  EXPECT_EQ(flight.task().snapshot().telemetry_drops, sink.refused);
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(steps_seen, kPeriods);
  EXPECT_EQ(flight.task().mode(), hal::TaskMode::Armed);
}

}  // namespace funnelfc::alloc_test
