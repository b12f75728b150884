// Processor-in-the-loop: the netduinoplus2 -pil image in QEMU, driven through PilLink. What crosses the link is
// checked frame by frame: sequences, modes, motor commands against the host's own ControlTask, the receiver's
// counters under corrupt frames, the watchdog's unsolicited failsafe, and PilLink's answers to bad inputs.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/pil/pil_link.hpp"
#include "funnelfc/protocol/crc32.hpp"
#include "funnelfc/sim/plant.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/config_fingerprint.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::pil {
namespace {

using namespace std::chrono_literals;
using protocol::SensorCommand;

const std::filesystem::path kPilImage = FUNNELFC_PIL_IMAGE;
const std::filesystem::path kRealisticImage = FUNNELFC_PIL_REALISTIC_IMAGE;
const std::filesystem::path kFlightImage = FUNNELFC_FLIGHT_IMAGE;
const std::filesystem::path kPaperScenario =
    std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml";
const std::filesystem::path kRealisticScenario =
    std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper_realistic.toml";

constexpr std::uint64_t kPeriodUs = 1000;  // the paper scenario's 1 kHz
constexpr double kPeriodS = 1e-3;
/// |firmware − host| of a normalized motor command [0, 1] fed the same samples. The image links its own powf
/// (within 3 ulp, firmware/app/README.md) and newlib's sinf/cosf/atanhf/expf; the host links glibc's. A few ulp in
/// the terminal term's powers and the funnel's exp reach the commands through gains of order 10 and the mixer's
/// square root: observed 3.5e-5 over the first second of the paper run; 1e-4 leaves a margin and is still far
/// below anything the plant could feel (1e-4 of the rotor range is 0.14 rad/s).
constexpr float kMotorTolerance = 1e-4F;

/// The paper image over @p transport (the semihosting console by default, as PilOptions has it).
PilOptions options(std::chrono::milliseconds timeout = 5000ms, PilTransport transport = PilTransport::Semihosting) {
  PilOptions o;
  o.image = kPilImage;
  o.timeout = timeout;
  o.transport = transport;
  return o;
}

PilOptions uartOptions(std::chrono::milliseconds timeout = 5000ms) { return options(timeout, PilTransport::Uart); }

/// The image of the realistic scenario: it flies on its on-board estimator and takes RAW_SENSOR frames.
PilOptions realisticOptions() {
  PilOptions o = options();
  o.image = kRealisticImage;
  return o;
}

const sim::Scenario& paper() {
  static const sim::Scenario sc = sim::loadScenario(kPaperScenario);
  return sc;
}

/// Hovering at the paper reference's start point (x = 1, y = 0, z = 1, level, at rest) at clock time @p t_us,
/// with a small deterministic wobble so that the commands move.
protocol::SensorFrame hoverFrame(SensorCommand command, std::uint64_t t_us) {
  const control::Trajectory& ref = paper().task.trajectory;
  const float t = static_cast<float>(t_us) * 1e-6F;
  protocol::SensorFrame f;
  f.command = command;
  f.sample.timestamp_us = t_us;
  f.sample.position_m = {ref.evaluate(0, 0.0F).value + 0.02F * std::sin(3.0F * t),
                         ref.evaluate(1, 0.0F).value - 0.01F * std::cos(2.0F * t), ref.evaluate(2, 0.0F).value};
  f.sample.velocity_m_s = {0.06F * std::cos(3.0F * t), 0.02F * std::sin(2.0F * t), 0.0F};
  f.sample.attitude_rad = {0.01F * std::sin(5.0F * t), -0.01F * std::sin(4.0F * t), ref.evaluate(3, 0.0F).value};
  f.sample.attitude_rate_rad_s = {0.05F * std::cos(5.0F * t), -0.04F * std::cos(4.0F * t), 0.0F};
  return f;
}

/// The frames of a short run: ARM at t = 0, then @p steps STEP frames, SITL's time line (first step at t = 0).
std::vector<protocol::SensorFrame> hoverRun(std::size_t steps) {
  std::vector<protocol::SensorFrame> frames{hoverFrame(SensorCommand::Arm, 0)};
  for (std::size_t k = 0; k < steps; ++k) {
    frames.push_back(hoverFrame(SensorCommand::Step, k * kPeriodUs));
  }
  return frames;
}

std::vector<std::uint8_t> encoded(const protocol::MotorFrame& m, std::uint32_t sequence) {
  std::vector<std::uint8_t> bytes(protocol::kMotorFrameBytes);
  EXPECT_EQ(protocol::encode(m, sequence, bytes), protocol::kMotorFrameBytes);
  return bytes;
}

std::vector<std::uint8_t> encoded(const protocol::SensorFrame& f, std::uint32_t sequence) {
  std::vector<std::uint8_t> bytes(protocol::kSensorFrameBytes);
  EXPECT_EQ(protocol::encode(f, sequence, bytes), protocol::kSensorFrameBytes);
  return bytes;
}

void resealCrc(std::vector<std::uint8_t>& frame) {
  const std::size_t body = frame.size() - protocol::kCrcBytes;
  const std::uint32_t crc = protocol::crc32(frame.data() + 2, body - 2);
  for (std::size_t i = 0; i < 4; ++i) {
    frame[body + i] = static_cast<std::uint8_t>(crc >> (8U * i));
  }
}

/// The plant's state as the float sample SITL's lockstep board gives the task (sim::sampleFromPlant's rule).
hal::SensorSnapshot sampleOf(const sim::PlantState& state, std::uint64_t timestamp_us) {
  auto f = [](const Eigen::Vector3d& v) {
    return std::array<float, 3>{static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
  };
  return {timestamp_us, f(state.position), f(state.velocity), f(state.attitude), f(state.attitude_rate)};
}

bool oneLine(const std::string& s) { return !s.empty() && s.find('\n') == std::string::npos; }

/// The message of the runtime_error PilLink(@p o) throws; "" when it does not throw.
std::string startError(const PilOptions& o) {
  try {
    PilLink link(o);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(PilLink, TheImageAnnouncesTheFingerprintOfThePaperConfigurationItFlies) {
  // GIVEN the image built from the paper quad and the paper scenario's reference
  PilLink link(options());
  // THEN its HELLO carries what the host computes of the same files
  const task::ConfigFingerprint expected = task::fingerprintOf(paper().task);
  const protocol::HelloFrame& hello = link.hello();
  EXPECT_EQ(hello.rate_hz, 1000U);
  EXPECT_EQ(hello.vehicle, expected.vehicle);
  EXPECT_EQ(hello.limits, expected.limits);
  EXPECT_EQ(hello.gains, expected.gains);
  EXPECT_EQ(hello.settings, expected.settings);
  EXPECT_EQ(hello.failsafe, expected.failsafe);
  EXPECT_EQ(hello.reference, expected.reference);
  EXPECT_EQ(hello.whole, expected.whole());
  EXPECT_EQ(hello.state_source, 0U);  // the true state: SENSOR frames
  EXPECT_EQ(hello.estimator, 0U);
}

TEST(PilLink, TheRealisticImageAnnouncesThatItFliesOnItsEstimatorWithTheScenariosSettings) {
  PilLink link(realisticOptions());
  const task::ConfigFingerprint expected = task::fingerprintOf(sim::loadScenario(kRealisticScenario).task);
  const protocol::HelloFrame& hello = link.hello();
  EXPECT_EQ(hello.state_source, 1U);  // the estimator: RAW_SENSOR frames
  EXPECT_EQ(hello.estimator, expected.estimator);
  EXPECT_EQ(hello.limits, expected.limits);  // the scenario's accel_max, not the vehicle file's
  EXPECT_EQ(hello.gains, expected.gains);
  EXPECT_EQ(hello.settings, expected.settings);
  EXPECT_EQ(hello.whole, expected.whole());
}

/// A RAW_SENSOR frame of the realistic image's vehicle at rest at @p position on its stand at clock time @p t_us:
/// the IMU reads gravity, the fix (number @p fix_sequence, taken a period earlier) the stand's position.
protocol::RawSensorFrame restingFrame(SensorCommand command, std::uint64_t t_us, std::uint32_t fix_sequence,
                                      const std::array<float, 3>& position = {0.0F, 0.0F, 0.0F}) {
  protocol::RawSensorFrame f;
  f.command = command;
  f.timestamp_us = t_us;
  f.imu.timestamp_us = t_us;
  f.imu.accel_m_s2 = {0.0F, 0.0F, 9.81F};
  f.fix_present = 1;
  f.fix.timestamp_us = t_us >= kPeriodUs ? t_us - kPeriodUs : 0;
  f.fix.sequence = fix_sequence;
  f.fix.position_m = position;
  return f;
}

TEST(PilImage, TheRealisticImageTakesRawSensorFramesOnlyAndFusesEachNewFixOnce) {
  PilLink link(realisticOptions());
  // GIVEN a SENSOR frame first: the estimator image's receiver refuses it (a type error), the task never sees it
  ASSERT_TRUE(link.sendRaw(encoded(hoverFrame(SensorCommand::Arm, 0), 1))) << link.error();
  // WHEN it gets ARM at rest on the stand, then STEP frames with a new fix every 10th period
  Answer a;
  ASSERT_TRUE(link.exchange(restingFrame(SensorCommand::Arm, 0, 0), a)) << link.error();
  // THEN it arms on its estimate, and the refused frame shows in the receiver's counters only
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Armed);
  EXPECT_EQ(a.motor.receiver.frames_rejected, 1U);
  EXPECT_EQ(a.motor.receiver.frames_ok, 1U);
  constexpr std::uint32_t kSteps = 50;
  for (std::uint32_t k = 0; k < kSteps; ++k) {
    ASSERT_TRUE(link.exchange(restingFrame(SensorCommand::Step, k * kPeriodUs, k / 10U), a)) << link.error();
    ASSERT_EQ(a.motor.mode, hal::TaskMode::Armed) << "step " << k;
  }
  // AND each new fix was fused once (sequences 1..4; the arming fix 0 aligned the filter), none rejected
  EXPECT_EQ(a.telemetry.snapshot.estimator.fixes_fused, 4U);
  EXPECT_EQ(a.telemetry.snapshot.estimator.fixes_rejected, 0U);
  EXPECT_EQ(a.motor.step, kSteps);
  for (const float m : a.motor.motors.normalized) {
    EXPECT_TRUE(std::isfinite(m) && m >= 0.0F && m <= 1.0F) << m;
  }
}

TEST(PilImage, ARawSensorFrameWithAFlagOutsideItsValuesIsRejectedAndTheTaskUntouched) {
  PilLink link(realisticOptions());
  Answer before;
  ASSERT_TRUE(link.exchange(restingFrame(SensorCommand::Arm, 0, 0), before)) << link.error();
  ASSERT_TRUE(link.exchange(restingFrame(SensorCommand::Step, 0, 0), before)) << link.error();
  for (const auto& edit : {+[](protocol::RawSensorFrame& f) { f.fix_present = 2; },
                           +[](protocol::RawSensorFrame& f) { f.fix.has_velocity = 0x80; },
                           +[](protocol::RawSensorFrame& f) { f.command = static_cast<SensorCommand>(9); }}) {
    protocol::RawSensorFrame bad = restingFrame(SensorCommand::Disarm, kPeriodUs, 1, {5.0F, -5.0F, 3.0F});
    edit(bad);
    Answer a;
    ASSERT_TRUE(link.exchange(bad, a)) << link.error();
    EXPECT_EQ(a.telemetry.answer, protocol::AnswerKind::NotRun);
    EXPECT_EQ(a.motor.mode, hal::TaskMode::Armed);  // not disarmed
    EXPECT_EQ(a.motor.step, before.motor.step);     // no step ran
    EXPECT_EQ(a.telemetry.snapshot.estimator.fixes_fused, before.telemetry.snapshot.estimator.fixes_fused);
    EXPECT_EQ(a.motor.receiver.frames_rejected, before.motor.receiver.frames_rejected + 1U);
    before.motor.receiver = a.motor.receiver;
  }
  EXPECT_EQ(before.motor.receiver.bytes_discarded, 3U * protocol::kRawSensorFrameBytes);
  // A NaN is the task's to refuse: failsafe, as in SITL.
  protocol::RawSensorFrame nan = restingFrame(SensorCommand::Step, kPeriodUs, 0);
  nan.imu.gyro_rad_s[1] = std::numeric_limits<float>::quiet_NaN();
  Answer a;
  ASSERT_TRUE(link.exchange(nan, a)) << link.error();
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Failsafe);
  EXPECT_EQ(a.motor.failsafe_reason, hal::FailsafeReason::SensorNonFinite);
  EXPECT_EQ(a.motor.motors.normalized, (std::array<float, 4>{}));
}

TEST(PilImage, ArmsFromArmFrameAndAnswersEveryStepWithOneMotorAndOneTelemetryFrameOfItsSequence) {
  // GIVEN the image, WHEN it gets an ARM frame and 200 STEP frames hovering at the reference's start
  PilLink link(options());
  const std::vector<protocol::SensorFrame> frames = hoverRun(200);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    Answer a;
    ASSERT_TRUE(link.exchange(frames[i], a)) << link.error();
    // THEN each is answered by its own sequence, armed, with finite commands in [0, 1]
    const auto sequence = static_cast<std::uint32_t>(i + 1);
    ASSERT_EQ(a.sequence, sequence);
    EXPECT_EQ(a.telemetry.snapshot.step, a.motor.step);
    EXPECT_EQ(a.motor.mode, hal::TaskMode::Armed) << "frame " << sequence;
    EXPECT_EQ(a.telemetry.snapshot.mode, hal::TaskMode::Armed);
    EXPECT_EQ(a.motor.step, i == 0 ? 0U : static_cast<std::uint32_t>(i));  // ARM runs no step
    for (const float m : a.motor.motors.normalized) {
      EXPECT_TRUE(std::isfinite(m) && m >= 0.0F && m <= 1.0F) << "frame " << sequence << ": " << m;
    }
    EXPECT_EQ(a.telemetry.snapshot.timestamp_us, i == 0 ? 0U : frames[i].sample.timestamp_us);
    EXPECT_EQ(a.motor.receiver.frames_ok, sequence);
    EXPECT_EQ(a.motor.receiver.frames_rejected, 0U);
  }
  // Lockstep: controller time is the host's plant time.
  Answer last;
  ASSERT_TRUE(link.exchange(hoverFrame(SensorCommand::Step, 200 * kPeriodUs), last)) << link.error();
  EXPECT_FLOAT_EQ(last.telemetry.snapshot.time_s, 0.2F);
  EXPECT_GT(last.telemetry.exec_last_ns, 0U);
  EXPECT_EQ(link.lastSequence(), 202U);
  // Every frame that arrived answered the pending sequence: none skipped, none refused.
  EXPECT_EQ(link.hostCounters().frames_ok, 2U * 202U);
  EXPECT_EQ(link.hostCounters().out_of_order, 0U);
  EXPECT_EQ(link.hostCounters().rejected(), 0U);
}

TEST(PilImage, AnswersTheSameSensorFramesWithBitIdenticalFramesAcrossQemuRunsAndTransports) {
  // GIVEN the same 300 frames, sent in two QEMU runs over the semihosting console and one over the UART
  const std::vector<protocol::SensorFrame> frames = hoverRun(300);
  const std::array<PilTransport, 3> transports = {PilTransport::Semihosting, PilTransport::Semihosting,
                                                  PilTransport::Uart};
  std::array<std::vector<std::vector<std::uint8_t>>, 3> runs;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    PilLink link(options(5000ms, transports[r]));
    for (const protocol::SensorFrame& f : frames) {
      Answer a;
      ASSERT_TRUE(link.exchange(f, a)) << link.error();
      // The MOTOR frame and the TELEMETRY frame but its execution time (the cycle timer follows the host's clock)
      a.telemetry.exec_last_ns = 0;
      std::vector<std::uint8_t> bytes = encoded(a.motor, a.sequence);
      std::vector<std::uint8_t> telemetry(protocol::kTelemetryFrameBytes);
      ASSERT_EQ(protocol::encode(a.telemetry, a.sequence, telemetry), protocol::kTelemetryFrameBytes);
      bytes.insert(bytes.end(), telemetry.begin(), telemetry.end());
      runs[r].push_back(std::move(bytes));
    }
  }
  // THEN every answer is the same, byte for byte: the transport moves the bytes, nothing else
  for (std::size_t r = 1; r < runs.size(); ++r) {
    ASSERT_EQ(runs[0].size(), runs[r].size());
    for (std::size_t i = 0; i < runs[0].size(); ++i) {
      ASSERT_EQ(runs[0][i], runs[r][i]) << "answer " << i + 1 << " differs in run " << r << " (over "
                                        << transportName(transports[r]) << ")";
    }
  }
}

TEST(PilImage, MotorCommandsAgreeWithTheHostControlTaskFedTheSameSamplesInAClosedPaperLoop) {
  // GIVEN the paper scenario's plant, closed through the image for 1 s from the paper's initial state
  const sim::Scenario& sc = paper();
  sim::Plant plant(sc.plant, sc.initial);
  const sim::PlantEnvironment env{};
  // AND the host's own ControlTask (SITL's code) with the paper's configuration, fed the same samples
  hal::host::NullTelemetry sink;
  hal::host::LockstepBoard<hal::host::NullTelemetry> board(sink);
  task::ControlTask<hal::host::LockstepBoard<hal::host::NullTelemetry>> host(board);
  ASSERT_EQ(host.configure(sc.task), task::TaskError::None);

  PilLink link(options());
  protocol::SensorFrame f;
  f.command = SensorCommand::Arm;
  f.sample = sampleOf(plant.state(), 0);
  Answer a;
  ASSERT_TRUE(link.exchange(f, a)) << link.error();
  board.sensors().set(f.sample);
  ASSERT_EQ(host.arm(), task::TaskError::None);
  ASSERT_EQ(a.motor.mode, hal::TaskMode::Armed);

  constexpr int kSteps = 1000;
  float max_diff = 0.0F;
  f.command = SensorCommand::Step;
  for (int k = 0; k < kSteps; ++k) {
    const std::uint64_t now_us = static_cast<std::uint64_t>(k) * kPeriodUs;
    f.sample = sampleOf(plant.state(), now_us);
    ASSERT_TRUE(link.exchange(f, a)) << link.error();
    board.clock().setUs(now_us);
    board.sensors().set(f.sample);
    host.step();
    const hal::TelemetrySnapshot& s = host.snapshot();
    ASSERT_EQ(a.motor.mode, s.mode) << "step " << k;
    ASSERT_EQ(a.motor.step, s.step);
    for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
      const float diff = std::fabs(a.motor.motors.normalized[i] - s.motors.normalized[i]);
      max_diff = std::max(max_diff, diff);
      ASSERT_LE(diff, kMotorTolerance) << "step " << k << " motor " << i;
    }
    // THEN the plant follows the firmware's command (the image closes the loop, not the host task)
    sim::RotorArray omega{};
    for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
      omega[i] = a.motor.motors.rotor_speed_rad_s[i];
    }
    plant.step(omega, static_cast<double>(k) * kPeriodS, kPeriodS, sc.plant_substeps, env);
  }
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Armed);
  EXPECT_EQ(a.telemetry.snapshot.funnel_events, 0U);
  std::printf("[ PIL      ] max |firmware - host| of the normalized motor commands over %d steps: %.3g\n", kSteps,
              static_cast<double>(max_diff));
  RecordProperty("max_motor_difference", std::to_string(max_diff));
}

/// Sends @p frames[0..n) with corrupt frames slipped in after frame @p corrupt_after, when @p with_corruption.
/// Returns the answers to the valid frames.
std::vector<Answer> runWithCorruption(const std::vector<protocol::SensorFrame>& frames, std::size_t corrupt_after,
                                      bool with_corruption, PilLink& link) {
  std::vector<Answer> answers;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    Answer a;
    EXPECT_TRUE(link.exchange(frames[i], a)) << link.error();
    answers.push_back(a);
    if (!with_corruption || i != corrupt_after) {
      continue;
    }
    const std::uint32_t next = link.lastSequence() + 1U;
    // Each carries a sample far off the hover point and a DISARM: had any reached the task, it would show.
    protocol::SensorFrame bad = hoverFrame(SensorCommand::Disarm, frames[i].sample.timestamp_us);
    bad.sample.position_m = {5.0F, -5.0F, 3.0F};
    std::vector<std::uint8_t> flipped = encoded(bad, next);
    flipped[40] ^= 0x10U;  // one bit of the payload
    std::vector<std::uint8_t> truncated = encoded(bad, next);
    truncated.resize(40);
    std::vector<std::uint8_t> wrong_version = encoded(bad, next);
    wrong_version[2] = protocol::kProtocolVersion + 1U;
    resealCrc(wrong_version);  // a well-formed frame of another version
    for (const auto& bytes : {flipped, truncated, wrong_version, encoded(bad, next - 1U) /* repeated */,
                              encoded(bad, next + 5U) /* ahead */, encoded(bad, next - 3U) /* stale */}) {
      EXPECT_TRUE(link.sendRaw(bytes)) << link.error();
    }
  }
  return answers;
}

TEST(PilImage, CorruptTruncatedWrongVersionAndOutOfOrderFramesAreCountedAndNeverReachTheTask) {
  constexpr std::size_t kCorruptAfter = 20;
  constexpr std::uint32_t kCorruptFrames = 6;
  const std::vector<protocol::SensorFrame> frames = hoverRun(60);
  std::vector<Answer> clean;
  {
    PilLink link(options());
    clean = runWithCorruption(frames, kCorruptAfter, false, link);
  }
  // Over both transports: the UART takes the bytes one by one, the console as many as have arrived.
  for (const PilTransport transport : {PilTransport::Semihosting, PilTransport::Uart}) {
    SCOPED_TRACE(transportName(transport));
    PilLink link(options(5000ms, transport));
    const std::vector<Answer> dirty = runWithCorruption(frames, kCorruptAfter, true, link);
    ASSERT_EQ(clean.size(), dirty.size());
    // THEN every valid frame got the answer it gets without the corrupt ones: same motors, mode, step, telemetry
    for (std::size_t i = 0; i < clean.size(); ++i) {
      ASSERT_EQ(dirty[i].sequence, clean[i].sequence);
      EXPECT_EQ(dirty[i].motor.mode, clean[i].motor.mode) << "frame " << i + 1;
      EXPECT_EQ(dirty[i].motor.step, clean[i].motor.step) << "frame " << i + 1;
      EXPECT_EQ(dirty[i].motor.motors.normalized, clean[i].motor.motors.normalized) << "frame " << i + 1;
      EXPECT_EQ(dirty[i].motor.motors.rotor_speed_rad_s, clean[i].motor.motors.rotor_speed_rad_s);
      EXPECT_EQ(dirty[i].telemetry.snapshot.error, clean[i].telemetry.snapshot.error) << "frame " << i + 1;
    }
    // AND the receiver counted each corrupt frame once as rejected and all their bytes as discarded
    const protocol::ReceiverCounters& before = dirty[kCorruptAfter].motor.receiver;
    const protocol::ReceiverCounters& after = dirty.back().motor.receiver;
    EXPECT_EQ(before.frames_rejected, 0U);
    EXPECT_EQ(after.frames_rejected, kCorruptFrames);
    EXPECT_EQ(after.frames_ok, static_cast<std::uint32_t>(frames.size()));
    EXPECT_EQ(after.bytes_discarded, 5U * protocol::kSensorFrameBytes + 40U);
    // AND the firmware answered none of them: every frame the host got answered a valid one
    EXPECT_EQ(link.hostCounters().out_of_order, 0U);
    EXPECT_EQ(link.hostCounters().frames_ok, 2U * frames.size());
  }
}

TEST(PilImage, AFrameWithAnUnknownCommandIsRejectedAndAnsweredWithTheCurrentState) {
  PilLink link(options());
  const std::vector<protocol::SensorFrame> frames = hoverRun(10);
  Answer before;
  for (const protocol::SensorFrame& f : frames) {
    ASSERT_TRUE(link.exchange(f, before)) << link.error();
  }
  protocol::SensorFrame unknown = hoverFrame(SensorCommand::Step, 10 * kPeriodUs);
  unknown.command = static_cast<SensorCommand>(7);
  Answer a;
  ASSERT_TRUE(link.exchange(unknown, a)) << link.error();
  EXPECT_EQ(a.sequence, before.sequence + 1U);
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Armed);
  EXPECT_EQ(a.motor.step, before.motor.step);  // no step ran
  EXPECT_EQ(a.motor.motors.normalized, before.motor.motors.normalized);
  EXPECT_EQ(a.motor.receiver.frames_rejected, before.motor.receiver.frames_rejected + 1U);
  EXPECT_EQ(a.motor.receiver.frames_ok, before.motor.receiver.frames_ok);
  // The next valid frame steps as usual.
  ASSERT_TRUE(link.exchange(hoverFrame(SensorCommand::Step, 10 * kPeriodUs), a)) << link.error();
  EXPECT_EQ(a.motor.step, before.motor.step + 1U);
}

TEST(PilImage, DisarmStopsTheMotorsAndArmStartsAgain) {
  PilLink link(options());
  Answer a;
  for (const protocol::SensorFrame& f : hoverRun(20)) {
    ASSERT_TRUE(link.exchange(f, a)) << link.error();
  }
  ASSERT_TRUE(link.exchange(hoverFrame(SensorCommand::Disarm, 20 * kPeriodUs), a)) << link.error();
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Disarmed);
  EXPECT_EQ(a.motor.motors.normalized, (std::array<float, 4>{}));
  ASSERT_TRUE(link.exchange(hoverFrame(SensorCommand::Arm, 21 * kPeriodUs), a)) << link.error();
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Armed);
  EXPECT_EQ(a.motor.step, 0U);
}

TEST(PilImage, WithoutSensorFramesForLongerThanTheWatchdogTheFirmwareSendsOneUnsolicitedFailsafeFrame) {
  // The UART's: on the semihosting console the image waits inside its read (PilLink's file comment).
  PilLink link(uartOptions());
  Answer a;
  for (const protocol::SensorFrame& f : hoverRun(10)) {
    ASSERT_TRUE(link.exchange(f, a)) << link.error();
  }
  ASSERT_EQ(a.motor.mode, hal::TaskMode::Armed);
  ASSERT_GT(a.motor.motors.normalized[0], 0.0F);
  // WHEN the host goes quiet
  const auto quiet = std::chrono::steady_clock::now();
  Answer failsafe;
  ASSERT_TRUE(link.waitUnsolicited(failsafe, 3000ms)) << link.error();
  const auto waited = std::chrono::steady_clock::now() - quiet;
  // THEN after the watchdog's 100 ms the firmware stops the motors in failsafe and says so, with the last sequence
  EXPECT_GE(waited, 90ms);
  EXPECT_EQ(failsafe.sequence, link.lastSequence());
  EXPECT_EQ(failsafe.motor.mode, hal::TaskMode::Failsafe);
  EXPECT_EQ(failsafe.motor.failsafe_reason, hal::FailsafeReason::SensorMissing);
  EXPECT_EQ(failsafe.telemetry.snapshot.mode, hal::TaskMode::Failsafe);
  EXPECT_EQ(failsafe.motor.motors.normalized, (std::array<float, 4>{}));
  EXPECT_EQ(failsafe.motor.motors.rotor_speed_rad_s, (std::array<float, 4>{}));
  // AND only once
  Answer again;
  EXPECT_FALSE(link.waitUnsolicited(again, 300ms));
  // AND the task stays in failsafe for the next STEP, until DISARM and ARM
  ASSERT_TRUE(link.exchange(hoverFrame(SensorCommand::Step, 10 * kPeriodUs), a)) << link.error();
  EXPECT_EQ(a.motor.mode, hal::TaskMode::Failsafe);
  EXPECT_EQ(a.motor.motors.normalized, (std::array<float, 4>{}));
}

TEST(PilLink, ExchangeFailsWithOneLineWhenQemuDies) {
  PilLink link(options());
  Answer a;
  ASSERT_TRUE(link.exchange(hoverFrame(SensorCommand::Arm, 0), a)) << link.error();
  ASSERT_EQ(::kill(link.qemuPid(), SIGKILL), 0);
  const auto begin = std::chrono::steady_clock::now();
  EXPECT_FALSE(link.exchange(hoverFrame(SensorCommand::Step, 0), a));
  EXPECT_LT(std::chrono::steady_clock::now() - begin, 3s);
  EXPECT_TRUE(oneLine(link.error())) << link.error();
  EXPECT_NE(link.error().find("QEMU"), std::string::npos) << link.error();
}

TEST(PilLink, RefusesAMissingImageWithOneLine) {
  PilOptions o = options();
  o.image = "/nonexistent/funnelfc-pil.elf";
  const std::string e = startError(o);
  EXPECT_TRUE(oneLine(e)) << e;
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
}

TEST(PilLink, RefusesAFileThatIsNotAnElfImageWithOneLine) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "funnelfc_test_pil_not_elf.bin";
  std::ofstream(file) << "FUNNELFC this is not an image\n";
  PilOptions o = options();
  o.image = file;
  const std::string e = startError(o);
  std::filesystem::remove(file);
  EXPECT_TRUE(oneLine(e)) << e;
  EXPECT_NE(e.find("not an ELF file"), std::string::npos) << e;
}

TEST(PilLink, RefusesAMissingQemuWithOneLine) {
  PilOptions o = options();
  o.qemu = "/nonexistent/qemu";
  const std::string e = startError(o);
  EXPECT_TRUE(oneLine(e)) << e;
  EXPECT_NE(e.find("/nonexistent/qemu"), std::string::npos) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
}

TEST(PilLink, ReportsQemusOwnLineWhenQemuExitsAtStartUp) {
  PilOptions o = options();
  o.machine = "no-such-board";
  const std::string e = startError(o);
  EXPECT_TRUE(oneLine(e)) << e;
  EXPECT_NE(e.find("QEMU exited with status"), std::string::npos) << e;
  EXPECT_NE(e.find("qemu-system-arm: unsupported machine type"), std::string::npos) << e;  // QEMU's own line
}

TEST(PilLink, RefusesAFirmwareImageThatIsNotAPilImageWithinTheTimeout) {
  for (const PilTransport transport : {PilTransport::Uart, PilTransport::Semihosting}) {
    SCOPED_TRACE(transportName(transport));
    PilOptions o = options(1000ms, transport);
    o.image = kFlightImage;
    const auto begin = std::chrono::steady_clock::now();
    const std::string e = startError(o);
    EXPECT_LT(std::chrono::steady_clock::now() - begin, 4s);
    EXPECT_TRUE(oneLine(e)) << e;
    EXPECT_NE(e.find("no hello from the firmware within 1000 ms"), std::string::npos) << e;
    if (transport == PilTransport::Uart) {
      EXPECT_NE(e.find("FUNNELFC BOOT image=flight"), std::string::npos) << e;  // what it printed on its UART
    }
  }
}

TEST(PilLink, CapturesEveryByteInBothDirections) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  PilOptions o = options();
  o.capture_to_firmware = dir / "funnelfc_test_pil_to.bin";
  o.capture_from_firmware = dir / "funnelfc_test_pil_from.bin";
  {
    PilLink link(o);
    Answer a;
    for (const protocol::SensorFrame& f : hoverRun(5)) {
      ASSERT_TRUE(link.exchange(f, a)) << link.error();
    }
  }
  EXPECT_EQ(std::filesystem::file_size(o.capture_to_firmware), 6U * protocol::kSensorFrameBytes);
  // The HELLO frame, the boot MOTOR and TELEMETRY pair and six answers.
  EXPECT_EQ(std::filesystem::file_size(o.capture_from_firmware),
            protocol::kHelloFrameBytes + 7U * (protocol::kMotorFrameBytes + protocol::kTelemetryFrameBytes));
  std::filesystem::remove(o.capture_to_firmware);
  std::filesystem::remove(o.capture_from_firmware);
}

/// The round trip per exchange on each transport, from the first byte sent to the last byte of the answer: what
/// decides how long an 80 s paper run at 1 kHz (80 000 exchanges) takes. FUNNELFC_PIL_EXCHANGES sets the count,
/// FUNNELFC_PIL_ANY_CPU lets QEMU's threads run on any CPU (for comparison). A figure, not a bound.
TEST(PilLink, RoundTripPerExchange) {
  const char* env = std::getenv("FUNNELFC_PIL_EXCHANGES");
  const std::size_t count = env != nullptr ? std::strtoul(env, nullptr, 10) : 1000;
  for (const PilTransport transport : {PilTransport::Semihosting, PilTransport::Uart}) {
    PilOptions o = options(5000ms, transport);
    o.qemu_on_one_cpu = std::getenv("FUNNELFC_PIL_ANY_CPU") == nullptr;
    PilLink link(o);
    std::vector<double> us;
    Answer a;
    const std::vector<protocol::SensorFrame> frames = hoverRun(count);
    for (const protocol::SensorFrame& f : frames) {
      ASSERT_TRUE(link.exchange(f, a)) << link.error();
      us.push_back(static_cast<double>(link.lastRoundTrip().count()) * 1e-3);
    }
    std::sort(us.begin(), us.end());
    const double p50 = us[us.size() / 2];
    const double p99 = us[static_cast<std::size_t>(0.99 * static_cast<double>(us.size() - 1))];
    const std::string name = transportName(transport);
    std::printf(
        "[ PIL      ] %s: round trip over %zu exchanges: p50 %.0f us, p99 %.0f us, max %.0f us; "
        "80 000 exchanges at p50: %.0f s\n",
        name.c_str(), us.size(), p50, p99, us.back(), p50 * 80'000 * 1e-6);
    RecordProperty(name + "_round_trip_p50_us", std::to_string(p50));
    RecordProperty(name + "_round_trip_p99_us", std::to_string(p99));
  }
}

}  // namespace
}  // namespace funnelfc::pil
