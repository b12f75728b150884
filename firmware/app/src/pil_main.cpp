/// @file
/// The processor-in-the-loop image: the control task of SITL (task::ControlTask, the same firmware/control and
/// firmware/task code) on the target, in lockstep with the host's plant over the UART (PIL wire protocol,
/// firmware/protocol/wire.hpp). The host sends one sensor frame per control period; the image answers each with
/// exactly one MOTOR and one TELEMETRY frame that carry its sequence.
///
/// The board bundle (pil_board.hpp) takes its sensors and its clock from the frame, so controller time is the
/// host's plant time, as in SITL. The configuration is vehicle::kTaskConfig: the vehicle's (generated from its
/// TOML, at its control_rate_hz, as SITL runs) with the reference of the image's scenario (FUNNELFC_SCENARIO, or
/// the scenario's settings as well for an image generated with them, tools/vehicle_gen.py --scenario-settings).
/// Its state source decides the frames it takes: SENSOR frames (the true state sample) when it flies on the
/// truth, RAW_SENSOR frames (the IMU sample of the period and the latest pose fix) when it flies on its
/// on-board estimator; the other kind is refused by the receiver (a type error).
///
/// Commands: ARM sets the sensors and arms the task; STEP sets the sensors and runs one period; DISARM disarms
/// and runs one period (motors stopped); any other value, or a RAW_SENSOR frame with a flag outside its values
/// (protocol::unknownEnumerator), is counted as a rejected frame and answered with the current state, the task
/// untouched. Only frames the decoder delivers (in sequence, CRC good) reach the task; a non-finite value in a
/// delivered frame is the task's to refuse (failsafe), as in SITL.
///
/// At boot, once the UART is up, the image sends one HELLO frame with the fingerprint of the configuration it flies
/// (task::fingerprintOf, computed at compile time), then one MOTOR and one TELEMETRY frame with sequence 0
/// (disarmed, counters zero): the hello that tells the host it may start sending.
///
/// Transports (protocol/wire.hpp). The UART, as on a vehicle: its receive interrupt moves each byte into a ring; the
/// main loop decodes, answers (a blocking write of each frame: in lockstep nothing else waits), and sleeps in WFI
/// when there is nothing left. Spinning on the status register instead works as well but makes every byte slower
/// under QEMU, which hands each byte over between its threads (one byte per register access: about 6 ms an
/// exchange). Under QEMU, when the semihosting command line holds protocol::kSemihostingTransportArg, the
/// semihosting console instead (QEMU's stdin and stdout, which the host connects to its socket): one call reads
/// what the host has sent (QEMU blocks in the read until a byte is there), one call writes a whole frame. The
/// decoder and the frames are the same; only the bytes' way differs.
///
/// Sensor-frame watchdog: while armed, when no SENSOR frame has been delivered for kSensorTimeoutMs of the
/// board's own time (SysTick, which runs whatever the host does), the task is stepped once with no sample: its
/// SensorMissing path puts it in failsafe and stops the motors. That step's MOTOR and TELEMETRY frames are sent
/// unsolicited, with the last sequence received. The watchdog fires once; leaving failsafe takes DISARM, ARM. On
/// the semihosting transport the core waits inside the read, so the watchdog only looks once bytes arrive: a
/// host that goes quiet leaves the task waiting, not in failsafe (the UART is the transport that shows it).

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "funnelfc/app/image.hpp"
#include "funnelfc/app/pil_board.hpp"
#include "funnelfc/hal/stm32/cortex_m.hpp"
#include "funnelfc/protocol/wire.hpp"
#include "funnelfc/task/config_fingerprint.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::app {
namespace {

/// No SENSOR frame for this long while armed: failsafe. 100 periods at 1 kHz; far above a lockstep host's
/// period-to-period gap (a few ms under QEMU), far below what a vehicle survives without control.
constexpr std::uint64_t kSensorTimeoutMs = 100;
constexpr std::uint64_t kSensorTimeoutNs = kSensorTimeoutMs * 1'000'000U;
/// Received bytes the ring holds: two sensor frames, so that the next frame can arrive while one is answered.
constexpr std::size_t kRxBytes = 256;
constexpr std::uint8_t kRxPriority = 1;  ///< below SysTick (0), which keeps the board's time
/// Polls of a busy transmitter per byte before a frame is given up (a few ms on a real board, many byte times at
/// 115200 baud; QEMU's transmitter is always ready).
constexpr std::uint32_t kTxPollsPerByte = 100'000;

/// The image's one kind of sensor frame (see the file comment).
constexpr bool kRawSensors = vehicle::kTaskConfig.state_source == task::StateSource::Estimator;
constexpr protocol::DecoderConfig kReceiver =
    kRawSensors ? protocol::kFirmwareRawReceiver : protocol::kFirmwareReceiver;
constexpr std::uint32_t kSensorFrameBytes =
    static_cast<std::uint32_t>(kRawSensors ? protocol::kRawSensorFrameBytes : protocol::kSensorFrameBytes);

static_assert(kRxBytes >= 2 * kSensorFrameBytes, "the receive ring holds two sensor frames");

using UartReceiver = hal::stm32::UartRx<bsp::kTelemetryUart, Family, kRxBytes>;

PilBoard g_board;
task::ControlTask<PilBoard> g_task{g_board};
protocol::FrameDecoder g_decoder{kReceiver};
UartReceiver g_rx;
std::array<std::uint8_t, protocol::kMaxFrameBytes> g_tx{};

struct LinkState {
  std::uint64_t last_frame_ns = 0;     ///< board time of the last delivered SENSOR frame [ns]
  std::uint32_t last_sequence = 0;     ///< its sequence; 0 before the first
  std::uint32_t unknown_commands = 0;  ///< delivered frames with a command value that is none
};
LinkState g_link;

/// Runs one task step and returns its execution time [ns] on the board's cycle counter (the DWT is not modelled
/// by QEMU; the board's 32-bit timer is the project's cycle counter), interrupts masked so that it is the step's.
/// Under QEMU without -icount the timer follows the host's clock: the time it took to emulate the step.
std::uint32_t timedStep() {
  const hal::stm32::cortex_m::InterruptLock lock;
  const std::uint32_t start = CycleCounter::now();
  g_task.step();
  const std::uint32_t ticks = CycleCounter::now() - start;
  return static_cast<std::uint32_t>(std::uint64_t{ticks} * 1'000'000'000ULL / CycleCounter::kHz);
}

/// The receiver counters for MOTOR frames: frames with an unknown command were delivered by the decoder but
/// refused here, so they count as rejected, their bytes as discarded.
protocol::ReceiverCounters receiverCounters() {
  protocol::ReceiverCounters c = protocol::toReceiverCounters(g_decoder.counters());
  c.frames_ok -= g_link.unknown_commands;
  c.frames_rejected += g_link.unknown_commands;
  c.bytes_discarded += g_link.unknown_commands * kSensorFrameBytes;
  return c;
}

/// The bytes' way to and from the host (see the file comment).
class Transport {
 public:
  /// The semihosting console when the host asks for it (QEMU boards only), else the UART's receiver.
  void start() {
    if constexpr (bsp::kSemihostingExit) {
      std::array<char, 512> line{};
      if (hal::stm32::cortex_m::semihostingCommandLine(line.data(), line.size()) &&
          contains(std::string_view(line.data()), protocol::kSemihostingTransportArg)) {
        in_ = hal::stm32::cortex_m::semihostingOpenConsole(false);
        out_ = hal::stm32::cortex_m::semihostingOpenConsole(true);
        semihosting_ = in_ >= 0 && out_ >= 0;
      }
    }
    if (!semihosting_) {
      g_rx.start(kRxPriority);
    }
  }
  [[nodiscard]] bool semihosting() const { return semihosting_; }

  void send(std::span<const std::uint8_t> bytes) const {
    if (semihosting_) {
      (void)hal::stm32::cortex_m::semihostingWrite(out_, bytes.data(), static_cast<std::uint32_t>(bytes.size()));
    } else {
      (void)uart().writeBlocking(bytes, kTxPollsPerByte);
    }
  }

  /// Hands every byte received so far to @p take; on the semihosting console, waits for at least one. The
  /// console's end (the host closed it) ends the emulation: nothing can arrive any more.
  template <class Take>
  void receive(const Take& take) {
    if (semihosting_) {
      const std::uint32_t n =
          hal::stm32::cortex_m::semihostingRead(in_, in_buffer_.data(), static_cast<std::uint32_t>(in_buffer_.size()));
      if (n == 0) {
        hal::stm32::cortex_m::semihostingExit(true);
      }
      for (std::uint32_t i = 0; i < n; ++i) {
        take(in_buffer_[i]);
      }
      return;
    }
    std::uint8_t byte = 0;
    while (g_rx.read(byte)) {
      take(byte);
    }
  }

 private:
  static bool contains(std::string_view text, std::string_view word) { return text.find(word) != text.npos; }

  bool semihosting_ = false;
  std::int32_t in_ = -1;
  std::int32_t out_ = -1;
  std::array<std::uint8_t, kRxBytes> in_buffer_{};
};
Transport g_transport;

void send(std::size_t bytes) { g_transport.send(std::span{g_tx}.first(bytes)); }

/// The answer to a period: one MOTOR, then one TELEMETRY frame of the task's current snapshot, saying whether a
/// step ran for it (@p kind).
void answer(std::uint32_t sequence, std::uint32_t exec_ns, protocol::AnswerKind kind) {
  const hal::TelemetrySnapshot& s = g_task.snapshot();
  send(protocol::encode(protocol::toMotorFrame(s, receiverCounters()), sequence, g_tx));
  protocol::TelemetryFrame t = protocol::toTelemetryFrame(s, exec_ns);
  t.answer = kind;
  send(protocol::encode(t, sequence, g_tx));
}

/// One delivered sensor frame of @p sequence: its @p command, run with @p takeSample first (which hands the board
/// the frame's time and sensors: the board's clock and sensors are the host's plant). @p meaningful false: a field
/// of the frame is outside its values, the frame is refused as one with an unknown command.
template <class TakeSample>
void onSensorFrame(protocol::SensorCommand command, bool meaningful, std::uint32_t sequence,
                   const TakeSample& takeSample) {
  g_link.last_frame_ns = clock().nowNs();
  g_link.last_sequence = sequence;
  std::uint32_t exec_ns = 0;
  protocol::AnswerKind kind = protocol::AnswerKind::Step;
  if (!meaningful) {
    ++g_link.unknown_commands;
    answer(sequence, exec_ns, protocol::AnswerKind::NotRun);
    return;
  }
  switch (command) {
    case protocol::SensorCommand::Arm:
      kind = protocol::AnswerKind::Armed;
      takeSample();
      (void)g_task.arm();  // refused (not disarmed, bad sample): the answer's mode says so
      break;
    case protocol::SensorCommand::Step:
      takeSample();
      exec_ns = timedStep();
      break;
    case protocol::SensorCommand::Disarm:
      takeSample();
      g_task.disarm();
      exec_ns = timedStep();
      break;
    default:  // not a command: the task is not touched
      ++g_link.unknown_commands;
      kind = protocol::AnswerKind::NotRun;
      break;
  }
  answer(sequence, exec_ns, kind);
}

/// The truth path: the state sample and the clock time.
void onFrame(const protocol::SensorFrame& frame, std::uint32_t sequence) {
  onSensorFrame(frame.command, true, sequence, [&frame] {
    g_board.clock().setUs(frame.sample.timestamp_us);
    g_board.sensors().set(frame.sample);
  });
}

/// The estimator's path: the IMU sample of the period and the latest pose fix, if one has been delivered yet
/// (SampleSensors keeps it, as SITL's port does).
void onFrame(const protocol::RawSensorFrame& frame, std::uint32_t sequence) {
  onSensorFrame(frame.command, protocol::unknownEnumerator(frame) == nullptr, sequence, [&frame] {
    g_board.clock().setUs(frame.timestamp_us);
    g_board.sensors().setImu(frame.imu);
    if (frame.fix_present != 0U) {
      g_board.sensors().setPoseFix(frame.fix);
    }
  });
}

/// Failsafe when the host has gone quiet while the task is armed (see the file comment).
void checkWatchdog() {
  if (g_task.mode() != hal::TaskMode::Armed || clock().nowNs() - g_link.last_frame_ns < kSensorTimeoutNs) {
    return;
  }
  g_board.sensors().clear();
  const std::uint32_t exec_ns = timedStep();  // no sample: SensorMissing, motors stopped
  answer(g_link.last_sequence, exec_ns, protocol::AnswerKind::Step);
}

/// Sleeps until an interrupt is pending (a received byte, SysTick) unless a byte is already waiting. Masked, so
/// that a byte arriving between the check and WFI still wakes it: WFI wakes on a pending interrupt even while
/// PRIMASK masks it, and the handler runs when the lock ends.
void sleepUntilInterrupt() {
  const hal::stm32::cortex_m::InterruptLock lock;
  if (g_rx.empty()) {
    hal::stm32::cortex_m::waitForInterrupt();
  }
}

void receiveInterrupt() { g_rx.onInterrupt(); }

}  // namespace

// SysTick (the watchdog's time) and the UART's receive interrupt; no control timer: the host paces the steps.
[[gnu::section(".isr_vector"), gnu::used]] constinit const auto kVectorTable =
    imageVectorTable(std::array{hal::stm32::IrqHandler{UartReceiver::kIrq, &receiveInterrupt}});

}  // namespace funnelfc::app

extern "C" [[noreturn]] void funnelfcAppMain() {
  using namespace funnelfc;
  using namespace funnelfc::app;
  (void)startImage();  // nothing but frames on the wire: the clock status is not printed

  const task::TaskConfig& config = vehicle::kTaskConfig;
  if (const task::TaskError e = g_task.configure(config); e != task::TaskError::None) {
    failEarly("pil", "configure", static_cast<unsigned>(e));
  }
  g_transport.start();
  constexpr task::ConfigFingerprint kFingerprint = task::fingerprintOf(vehicle::kTaskConfig);
  constexpr protocol::HelloFrame kHello{.rate_hz = kFingerprint.rate_hz,
                                        .vehicle = kFingerprint.vehicle,
                                        .limits = kFingerprint.limits,
                                        .gains = kFingerprint.gains,
                                        .settings = kFingerprint.settings,
                                        .failsafe = kFingerprint.failsafe,
                                        .reference = kFingerprint.reference,
                                        .whole = kFingerprint.whole(),
                                        .state_source = static_cast<std::uint8_t>(kFingerprint.state_source),
                                        .estimator = kFingerprint.estimator};
  send(protocol::encode(kHello, 0, g_tx));
  answer(0, 0, protocol::AnswerKind::Hello);

  for (;;) {
    g_transport.receive([](std::uint8_t byte) {
      if (g_decoder.push(byte)) {
        if constexpr (kRawSensors) {
          if (const std::optional<protocol::RawSensorFrame> frame = g_decoder.rawSensorFrame()) {
            onFrame(*frame, g_decoder.frame().sequence);
          }
        } else if (const std::optional<protocol::SensorFrame> frame = g_decoder.sensorFrame()) {
          onFrame(*frame, g_decoder.frame().sequence);
        }
      }
    });
    checkWatchdog();
    if (!g_transport.semihosting()) {
      sleepUntilInterrupt();
    }
  }
}
