#pragma once
/// @file
/// The processor-in-the-loop (PIL) wire protocol, version 4: the frames the host simulator and the firmware image
/// exchange over a UART in lockstep, their encoder, and a streaming decoder. Firmware code: no heap, no
/// exceptions, fixed sizes; shared by the image and the host.
///
/// Per control period the host sends one SENSOR frame (an image that flies on the true state) or one RAW_SENSOR
/// frame (an image that flies on its on-board estimator); the firmware answers with one MOTOR and one TELEMETRY
/// frame that carry its sequence number. An image takes the one kind its configuration reads
/// (task::TaskConfig::state_source, announced in its HELLO): kFirmwareReceiver or kFirmwareRawReceiver below; the
/// other kind is a type error there.
///
/// Why two kinds and not one SENSOR frame with every field: each path's frame carries only what its task reads,
/// so the true state never reaches an image that estimates its own (the plant's truth stays on the host), the
/// truth path's frame is the same 74 bytes as in version 3, and every type keeps one fixed size, which the
/// decoder's per-type CRC windows rely on.
///
/// Frame = header | payload | crc. Every integer is little-endian, every float is its IEEE-754 bit pattern as a
/// little-endian u32 (NaN payloads and −0 survive), written field by field: no struct is copied to the wire.
///
///     offset  field            type   value
///          0  sync             2 × u8 0xA5 0x5A
///          2  version          u8     kProtocolVersion = 4
///          3  type             u8     1 SENSOR, 5 RAW_SENSOR (host → firmware), 2 MOTOR, 3 TELEMETRY, 4 HELLO
///                                     (firmware → host)
///          4  sequence         u32    SENSOR, RAW_SENSOR: the host's period counter, 1 for the first period, +1
///                                     per frame. MOTOR and TELEMETRY: the sequence of the frame they answer.
///          8  payload_length   u16    the fixed payload size of the type (anything else is a rejected frame)
///         10  payload          payload_length bytes, below
///     10 + n  crc              u32    CRC-32 (crc32.hpp) of bytes [2, 10 + n): version through payload
///
/// SENSOR payload, 60 bytes (frame 74):
///      0 command u8 (SensorCommand), 1 reserved 3 × u8, 4 timestamp_us u64 (the period's clock time, also the
///      sample's timestamp), 12 position_m 3 × f32, 24 velocity_m_s 3 × f32, 36 attitude_rad 3 × f32,
///     48 attitude_rate_rad_s 3 × f32. Nothing of the plant's truth goes to the firmware: the host pairs each
///     TELEMETRY frame with its own truth of the period (version 1 carried the true rotor efficiencies here and
///     had the firmware echo them).
/// RAW_SENSOR payload, 88 bytes (frame 102): what the on-board estimator reads (hal::RawSensorInput)
///      0 command u8 (SensorCommand), 1 fix_present u8 (1: `fix` is the latest pose fix delivered, 0: none has been
///      yet), 2 reserved 2 × u8, 4 timestamp_us u64 (the period's clock time), 12 imu.timestamp_us u64,
///     20 imu.gyro_rad_s 3 × f32, 32 imu.accel_m_s2 3 × f32, 44 fix.timestamp_us u64, 52 fix.sequence u32,
///     56 fix.position_m 3 × f32, 68 fix.yaw_rad f32, 72 fix.velocity_m_s 3 × f32, 84 fix.has_velocity u8,
///     85 reserved 3 × u8. The latest fix rides along every period (a repeated fix.sequence is no new fix), so a
///     lost frame never loses a fix for good.
/// MOTOR payload, 52 bytes (frame 66):
///      0 mode u8 (hal::TaskMode), 1 failsafe_reason u8 (hal::FailsafeReason), 2 saturated u8, 3 reserved u8,
///      4 step u32, 8 rotor_speed_rad_s 4 × f32, 24 normalized 4 × f32, 40 rx_frames_ok u32,
///     44 rx_frames_rejected u32, 48 rx_bytes_discarded u32 (the firmware receiver's counters)
/// TELEMETRY payload, 296 bytes (frame 310):
///      0 answer u8 (AnswerKind), 1 reserved 3 × u8, 4 exec_last_ns u32, then from 8 the snapshot's fields that
///      hal/telemetry_schema.hpp marks kWire, in schema order, laid out by protocol/telemetry_codec.hpp (a field
///      of 4-byte or wider elements starts on a multiple of 4, zero padding). Today that gives:
///      8 timestamp_us u64, 16 step u32, 20 time_s f32, 24 mode u8, 25 failsafe_reason u8, 26 padding 2,
///     28 sample_timestamp_us u64, 36 position_m 3 × f32, 48 velocity_m_s 3 × f32, 60 attitude_rad 3 × f32,
///     72 attitude_rate_rad_s 3 × f32, 84 fixes_fused u32, 88 fixes_rejected u32 (the estimator's, since arming;
///     zero on the truth path), 92 reference 6 × f32, 116 error, 140 delta, 164 xi, 188 surface (6 × f32 each),
///    212 accel_cmd_m_s2 3 × f32, 224 thrust_n f32, 228 torque_nm 3 × f32, 240 rotor_speed_rad_s 4 × f32,
///    256 motor_command (normalized) 4 × f32, 272 funnel_events u32, 276 funnel_event_mask u8, 277 saturated u8,
///    278 tilt_limited u8, 279 padding 1, 280 saturated_steps u32, 284 telemetry_drops u32, 288 exec_max_ns u32,
///    292 overruns u32. A field added to the schema with kWire moves what follows it (and the version).
/// HELLO payload, 56 bytes (frame 70), sent once at boot with sequence 0 before the boot MOTOR and TELEMETRY:
///      0 rate_hz u32, 4 vehicle u32, 8 limits u32, 12 gains u32, 16 settings u32, 20 failsafe u32,
///     24 reference u32, 28 whole u32 (task::ConfigFingerprint of the configuration the image flies),
///     32 state_source u8 (task::StateSource: 0 truth, SENSOR frames; 1 estimator, RAW_SENSOR frames),
///     33 reserved 3 × u8, 36 estimator u32 (the estimator's settings and raw-sensor limits; 0 with truth),
///     40 reserved 16 × u8
///
/// Transports: the same byte stream over the image's UART (as on a vehicle), or, under QEMU, over the semihosting
/// console, QEMU's stdin and stdout (a whole frame per call): the host asks for the latter with
/// kSemihostingTransportArg on the semihosting command line (-semihosting-config arg=...), which the image reads
/// at boot.
///
/// Reserved and padding bytes are sent as zero, ignored on receipt. Field values (command, fix_present,
/// has_velocity, mode, failsafe_reason, state_source) are delivered as received: the decoder checks the framing,
/// the receiver checks the meaning (unknownEnumerator() below; a non-finite sample is the control task's to refuse).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>

#include "funnelfc/hal/types.hpp"
#include "funnelfc/protocol/telemetry_codec.hpp"

namespace funnelfc::protocol {

inline constexpr std::uint8_t kSyncByte0 = 0xA5;
inline constexpr std::uint8_t kSyncByte1 = 0x5A;
inline constexpr std::uint8_t kProtocolVersion = 4;
/// The semihosting command-line word that selects the semihosting console as the PIL transport.
inline constexpr char kSemihostingTransportArg[] = "funnelfc-pil-transport=semihosting";

/// What a frame carries; the value is the `type` byte.
enum class FrameType : std::uint8_t { Sensor = 1, Motor = 2, Telemetry = 3, Hello = 4, RawSensor = 5 };
inline constexpr std::size_t kFrameTypeCount = 5;

/// What a TELEMETRY frame answers: whether the task ran a step for it (a row of telemetry.csv) or not.
enum class AnswerKind : std::uint8_t {
  Step = 0,    ///< the task stepped: a STEP, a DISARM (which steps with the motors stopped), the watchdog's step
  Armed = 1,   ///< the answer to ARM: armed (or refused), no step run
  Hello = 2,   ///< the image's boot frame, sequence 0
  NotRun = 3,  ///< a SENSOR frame with an unknown command: the task was not touched
};

/// What the host asks of the firmware in a SENSOR frame.
enum class SensorCommand : std::uint8_t {
  Step = 0,    ///< run one control period with this sample
  Arm = 1,     ///< arm the task from this sample and answer with the armed state
  Disarm = 2,  ///< disarm the task
};

inline constexpr std::size_t kHeaderBytes = 10;  ///< sync, version, type, sequence, payload_length
inline constexpr std::size_t kCrcBytes = 4;
inline constexpr std::size_t kFrameOverheadBytes = kHeaderBytes + kCrcBytes;

inline constexpr std::size_t kSensorPayloadBytes = 60;
inline constexpr std::size_t kRawSensorPayloadBytes = 88;
inline constexpr std::size_t kMotorPayloadBytes = 52;
inline constexpr std::size_t kTelemetryHeadBytes = 8;  ///< answer, reserved, exec_last_ns: before the schema's fields
inline constexpr std::size_t kTelemetryPayloadBytes = kTelemetryHeadBytes + telemetryBytes<hal::telemetry::kWire>();
inline constexpr std::size_t kHelloPayloadBytes = 56;

inline constexpr std::size_t kSensorFrameBytes = kFrameOverheadBytes + kSensorPayloadBytes;        // 74
inline constexpr std::size_t kRawSensorFrameBytes = kFrameOverheadBytes + kRawSensorPayloadBytes;  // 102
inline constexpr std::size_t kMotorFrameBytes = kFrameOverheadBytes + kMotorPayloadBytes;          // 66
inline constexpr std::size_t kTelemetryFrameBytes = kFrameOverheadBytes + kTelemetryPayloadBytes;  // 310
inline constexpr std::size_t kHelloFrameBytes = kFrameOverheadBytes + kHelloPayloadBytes;          // 70
inline constexpr std::size_t kMaxFrameBytes = kTelemetryFrameBytes;  ///< the longest frame of any type
inline constexpr std::size_t kMinFrameBytes = kMotorFrameBytes;      ///< the shortest frame of any type

static_assert(kSensorFrameBytes == 74 && kRawSensorFrameBytes == 102 && kMotorFrameBytes == 66 &&
                  kTelemetryFrameBytes == 310 && kHelloFrameBytes == 70,
              "a frame's size changed: update the layout above and bump kProtocolVersion");
static_assert(kMinFrameBytes <= kHelloFrameBytes && kHelloFrameBytes <= kMaxFrameBytes);
static_assert(kMaxFrameBytes >= kSensorFrameBytes && kMaxFrameBytes >= kMotorFrameBytes);
static_assert(kMinFrameBytes <= kSensorFrameBytes && kMinFrameBytes <= kTelemetryFrameBytes);
static_assert(kMinFrameBytes <= kRawSensorFrameBytes && kRawSensorFrameBytes <= kMaxFrameBytes);

/// Payload size [bytes] of @p type; 0 for a value that is no frame type.
constexpr std::size_t payloadBytes(FrameType type) {
  switch (type) {
    case FrameType::Sensor:
      return kSensorPayloadBytes;
    case FrameType::Motor:
      return kMotorPayloadBytes;
    case FrameType::Telemetry:
      return kTelemetryPayloadBytes;
    case FrameType::Hello:
      return kHelloPayloadBytes;
    case FrameType::RawSensor:
      return kRawSensorPayloadBytes;
  }
  return 0;
}

/// Frame size [bytes] of @p type, header and CRC included; 0 for a value that is no frame type.
constexpr std::size_t frameBytes(FrameType type) {
  const std::size_t payload = payloadBytes(type);
  return payload == 0 ? 0 : kFrameOverheadBytes + payload;
}

// --- Frames ------------------------------------------------------------------------------------------------------

/// SENSOR (host → firmware): one period's command, clock time and sample.
struct SensorFrame {
  SensorCommand command = SensorCommand::Step;
  hal::SensorSnapshot sample{};  ///< sample.timestamp_us is the period's clock time [µs]
};

/// RAW_SENSOR (host → firmware): one period's command, clock time and raw sensors, for an image that flies on its
/// on-board estimator (task::StateSource::Estimator): the IMU sample of the period and the latest pose fix.
struct RawSensorFrame {
  SensorCommand command = SensorCommand::Step;
  std::uint8_t fix_present = 0;    ///< 1: `fix` is the latest fix delivered; 0: none yet (`fix` is zero)
  std::uint64_t timestamp_us = 0;  ///< the period's clock time [µs]
  hal::ImuSample imu{};
  hal::PoseFix fix{};
};

/// What the firmware's receiver has counted since it started (FrameDecoder::counters()).
struct ReceiverCounters {
  std::uint32_t frames_ok = 0;        ///< SENSOR frames delivered to the control task
  std::uint32_t frames_rejected = 0;  ///< frames refused: framing errors, truncated, out of order
  std::uint32_t bytes_discarded = 0;  ///< bytes that were part of no delivered frame
};

/// MOTOR (firmware → host): the motor command of one period.
struct MotorFrame {
  hal::TaskMode mode = hal::TaskMode::Disarmed;
  hal::FailsafeReason failsafe_reason = hal::FailsafeReason::None;
  std::uint8_t saturated = 0;  ///< the mixer limited this period's request
  std::uint32_t step = 0;      ///< control periods run since arming
  hal::MotorCommand motors{};
  ReceiverCounters receiver{};
};

/// TELEMETRY (firmware → host): one period's snapshot, as far as the wire carries it (the kWire fields of
/// hal/telemetry_schema.hpp), and what the frame adds.
struct TelemetryFrame {
  AnswerKind answer = AnswerKind::Step;  ///< whether a step ran for this frame (a telemetry.csv row)
  std::uint32_t exec_last_ns = 0;        ///< execution time the sender reports for the last step [ns]
  hal::TelemetrySnapshot snapshot{};     ///< the kWire fields; the others are zero
};

/// The receiver's check of meaning: the first field of @p m or @p t whose value is outside its enumeration
/// ("mode", "failsafe_reason", "answer"), or nullptr when every one is known.
[[nodiscard]] constexpr const char* unknownEnumerator(hal::TaskMode mode, hal::FailsafeReason reason) {
  if (static_cast<std::uint8_t>(mode) > static_cast<std::uint8_t>(hal::TaskMode::Failsafe)) {
    return "mode";
  }
  if (static_cast<std::uint8_t>(reason) > static_cast<std::uint8_t>(hal::kLastFailsafeReason)) {
    return "failsafe_reason";
  }
  return nullptr;
}
[[nodiscard]] constexpr const char* unknownEnumerator(const MotorFrame& m) {
  return unknownEnumerator(m.mode, m.failsafe_reason);
}
/// The first field of @p r whose value is outside its enumeration ("command", "fix_present", "fix.has_velocity"),
/// or nullptr: the image answers such a frame without running the task (AnswerKind::NotRun).
[[nodiscard]] constexpr const char* unknownEnumerator(const RawSensorFrame& r) {
  if (static_cast<std::uint8_t>(r.command) > static_cast<std::uint8_t>(SensorCommand::Disarm)) {
    return "command";
  }
  if (r.fix_present > 1U) {
    return "fix_present";
  }
  if (r.fix.has_velocity > 1U) {
    return "fix.has_velocity";
  }
  return nullptr;
}
[[nodiscard]] constexpr const char* unknownEnumerator(const TelemetryFrame& t) {
  if (static_cast<std::uint8_t>(t.answer) > static_cast<std::uint8_t>(AnswerKind::NotRun)) {
    return "answer";
  }
  return unknownEnumerator(t.snapshot.mode, t.snapshot.failsafe_reason);
}

/// HELLO (firmware → host, once at boot): what the image flies, as task::ConfigFingerprint (the protocol does not
/// depend on the task: the fields are plain values).
struct HelloFrame {
  std::uint32_t rate_hz = 0;  ///< the control rate [Hz]
  std::uint32_t vehicle = 0;
  std::uint32_t limits = 0;
  std::uint32_t gains = 0;
  std::uint32_t settings = 0;
  std::uint32_t failsafe = 0;
  std::uint32_t reference = 0;
  std::uint32_t whole = 0;        ///< all of the sections in one value
  std::uint8_t state_source = 0;  ///< task::StateSource: which sensor frame the image takes
  std::uint32_t estimator = 0;    ///< the estimator's settings and raw-sensor limits; 0 when state_source is truth
};

/// The receiver's check of meaning for a HELLO: "state_source" when it is no task::StateSource, else nullptr.
[[nodiscard]] constexpr const char* unknownEnumerator(const HelloFrame& h) {
  return h.state_source > 1U ? "state_source" : nullptr;
}

static_assert(std::is_trivially_copyable_v<SensorFrame>);
static_assert(std::is_trivially_copyable_v<RawSensorFrame>);
static_assert(std::is_trivially_copyable_v<MotorFrame>);
static_assert(std::is_trivially_copyable_v<TelemetryFrame>);

/// The MOTOR answer to a period: mode, failsafe reason, saturation, step and motors of @p snapshot.
[[nodiscard]] MotorFrame toMotorFrame(const hal::TelemetrySnapshot& snapshot, const ReceiverCounters& receiver);
/// The TELEMETRY frame of @p snapshot (its kWire fields) with @p exec_last_ns [ns].
[[nodiscard]] TelemetryFrame toTelemetryFrame(const hal::TelemetrySnapshot& snapshot, std::uint32_t exec_last_ns);
/// The snapshot a TELEMETRY frame describes; what the frame does not carry (most of LoopStats) is zero.
[[nodiscard]] hal::TelemetrySnapshot toTelemetrySnapshot(const TelemetryFrame& frame);

// --- Encoder -----------------------------------------------------------------------------------------------------

/// Encodes @p frame with @p sequence into @p out. Returns the bytes written (kSensorFrameBytes), or 0 when
/// @p out is shorter than that; a buffer of kMaxFrameBytes always fits.
[[nodiscard]] std::size_t encode(const SensorFrame& frame, std::uint32_t sequence, std::span<std::uint8_t> out);
/// Encodes @p frame; returns kRawSensorFrameBytes, or 0 when @p out is too short.
[[nodiscard]] std::size_t encode(const RawSensorFrame& frame, std::uint32_t sequence, std::span<std::uint8_t> out);
/// Encodes @p frame; returns kMotorFrameBytes, or 0 when @p out is too short.
[[nodiscard]] std::size_t encode(const MotorFrame& frame, std::uint32_t sequence, std::span<std::uint8_t> out);
/// Encodes @p frame; returns kTelemetryFrameBytes, or 0 when @p out is too short.
[[nodiscard]] std::size_t encode(const TelemetryFrame& frame, std::uint32_t sequence, std::span<std::uint8_t> out);
/// Encodes @p frame; returns kHelloFrameBytes, or 0 when @p out is too short.
[[nodiscard]] std::size_t encode(const HelloFrame& frame, std::uint32_t sequence, std::span<std::uint8_t> out);

// --- Decoder -----------------------------------------------------------------------------------------------------

/// The sequence number of a delivered frame against the one expected for its type.
enum class SequenceCheck : std::uint8_t {
  InOrder = 0,    ///< the expected one: 1 for the first frame of a type, then the previous + the type's step
  Duplicate = 1,  ///< the same as the previous frame of its type
  Gap = 2,        ///< later than expected: frames were lost (FrameInfo::missing says how many)
  Reordered = 3,  ///< earlier than expected and not a duplicate (or more than 2³¹ ahead)
};

inline constexpr std::uint32_t kFirstSequence = 1;

/// Which frames a FrameDecoder takes and how it treats their sequence numbers.
struct DecoderConfig {
  bool accept_sensor = true;  ///< a frame of a type not accepted is rejected as a type error
  bool accept_motor = true;
  bool accept_telemetry = true;
  bool accept_hello = true;
  bool accept_raw_sensor = true;
  std::uint32_t sensor_step = 1;  ///< expected sequence increment per frame of the type (0 is taken as 1)
  std::uint32_t motor_step = 1;
  std::uint32_t telemetry_step = 1;
  std::uint32_t hello_step = 1;
  std::uint32_t raw_sensor_step = 1;
  /// false: every valid frame is delivered with its SequenceCheck (the caller decides); the next frame of the type
  /// is expected after the first frame, an InOrder or a Gap one (not after a Duplicate or Reordered one).
  /// true: only InOrder frames are delivered, and only they move the expectation on; any other is withheld and
  /// counted (out_of_order and sequence_rejected).
  bool reject_out_of_order = false;
};

/// The firmware's receiver of an image that flies on the true state: SENSOR frames only, and only in sequence, so
/// that a lost, repeated or late frame never reaches the control chain.
inline constexpr DecoderConfig kFirmwareReceiver{.accept_sensor = true,
                                                 .accept_motor = false,
                                                 .accept_telemetry = false,
                                                 .accept_hello = false,
                                                 .accept_raw_sensor = false,
                                                 .reject_out_of_order = true};
/// The firmware's receiver of an image that flies on its estimator: RAW_SENSOR frames only, in sequence.
inline constexpr DecoderConfig kFirmwareRawReceiver{.accept_sensor = false,
                                                    .accept_motor = false,
                                                    .accept_telemetry = false,
                                                    .accept_hello = false,
                                                    .accept_raw_sensor = true,
                                                    .reject_out_of_order = true};
/// The host's receiver: MOTOR, TELEMETRY and HELLO frames, sequence reported per frame.
inline constexpr DecoderConfig kHostReceiver{.accept_sensor = false,
                                             .accept_motor = true,
                                             .accept_telemetry = true,
                                             .accept_hello = true,
                                             .accept_raw_sensor = false,
                                             .reject_out_of_order = false};

/// What a FrameDecoder has counted since it was made. Counters wrap modulo 2³².
///
/// Every sync pattern (0xA5 0x5A) that does not lie inside a delivered frame starts a *candidate*, and every
/// candidate that is not delivered is counted exactly once, under the first check it fails: version, type,
/// payload_length, CRC. A candidate that passed the header checks but cannot be a frame is counted in
/// `truncated` instead of `crc_errors` when a new sync pattern appeared where its bytes were still expected: its
/// CRC failed and another sync pattern begins within its span (after its own), or a frame that began inside its
/// span was delivered first (it is abandoned), or the stream ended (flush()) before its last byte. A frame cut
/// inside its header is counted by the header check the next frame's bytes then fail (cut after one byte: not at
/// all). frames_ok and the sequence counters count at delivery; the rejections and bytes_discarded once the bytes
/// are settled (FrameDecoder).
struct DecoderCounters {
  std::uint32_t frames_ok = 0;       ///< frames delivered
  std::uint32_t crc_errors = 0;      ///< candidates whose CRC failed, with no other sync pattern inside
  std::uint32_t version_errors = 0;  ///< candidates whose version is not kProtocolVersion
  std::uint32_t type_errors = 0;     ///< unknown type, or a type the decoder does not accept
  std::uint32_t length_errors = 0;   ///< payload_length other than the type's size (a huge one included)
  std::uint32_t truncated = 0;       ///< candidates cut short by a later sync pattern or the end of the stream
  std::uint32_t out_of_order = 0;    ///< valid frames with an unexpected sequence = duplicates + reordered + gaps
  std::uint32_t duplicates = 0;
  std::uint32_t reordered = 0;
  std::uint32_t gaps = 0;
  std::uint32_t missing_sequences = 0;  ///< frames the gaps skipped, summed
  std::uint32_t sequence_rejected = 0;  ///< out-of-order frames withheld (reject_out_of_order only)
  std::uint32_t bytes_discarded = 0;    ///< bytes that are part of no delivered frame: garbage, rejected frames

  /// Frames refused: every framing error, truncated candidates, and withheld out-of-order frames.
  [[nodiscard]] constexpr std::uint32_t rejected() const {
    return crc_errors + version_errors + type_errors + length_errors + truncated + sequence_rejected;
  }
};

/// The firmware's receiver counters for its MOTOR frames.
[[nodiscard]] constexpr ReceiverCounters toReceiverCounters(const DecoderCounters& counters) {
  return {counters.frames_ok, counters.rejected(), counters.bytes_discarded};
}

/// The delivered frame's header and its sequence check.
struct FrameInfo {
  FrameType type = FrameType::Sensor;
  std::uint32_t sequence = 0;
  SequenceCheck sequence_check = SequenceCheck::InOrder;
  std::uint32_t missing = 0;  ///< Gap: (sequence − expected) / step, the frames lost before this one; else 0
};

/// Streaming decoder of one receive direction, fed byte by byte (from a UART interrupt or a capture file).
///
/// A frame is delivered by the push() of its last byte, never later: the decoder keeps the last kMaxFrameBytes + 1
/// bytes and, for each accepted type, a rolling CRC-32 of the window a frame of that type ending at the newest
/// byte would cover, so it checks every possible frame end in O(1) per byte, without waiting for a candidate
/// that a length field or a truncation made wrong. Garbage, truncated and corrupt frames cost only the bytes
/// they occupy: the next valid frame is found wherever it starts. Frames never overlap: a frame that starts
/// inside a delivered frame is not considered. (If a valid frame lies entirely inside another valid frame's
/// payload, the inner one ends first and is delivered; the outer one is abandoned.)
///
/// Rejections and bytes_discarded are settled once no later frame can contain the bytes and every candidate
/// starting at them is judged: as many bytes after they arrived as the longest accepted frame has, or at flush().
/// Until then they are pending (pendingBytes()). After flush(), every byte pushed is in a delivered frame or in
/// bytes_discarded.
///
/// Work per push() is bounded by a constant (no loop over the buffer; flush() settles at most kMaxFrameBytes
/// pending bytes at once), memory is fixed (1384 bytes on Cortex-M4), nothing is allocated.
class FrameDecoder {
 public:
  explicit FrameDecoder(const DecoderConfig& config = DecoderConfig{});

  /// Takes one byte. True when it completed a frame that is delivered: frame(), frameBytes() and
  /// sensorFrame()/rawSensorFrame()/motorFrame()/telemetryFrame()/helloFrame() describe it until the next push.
  bool push(std::uint8_t byte);
  /// Takes bytes from the front of @p bytes until one completes a delivered frame (true; @p bytes is left with
  /// the rest) or none is left (false; @p bytes is empty).
  bool push(std::span<const std::uint8_t>& bytes);
  /// End of stream: settles every pending byte and candidate (an incomplete frame counts as truncated). The
  /// decoder then starts afresh on the next byte; counters and sequence state are kept.
  void flush();
  /// Forgets the previous sequence of every type: the next frame of each type is expected to be kFirstSequence.
  void resetSequence();

  /// The last delivered frame.
  [[nodiscard]] const FrameInfo& frame() const { return frame_; }
  /// The bytes of the frame the last push() delivered; empty after any other push().
  [[nodiscard]] std::span<const std::uint8_t> frameBytes() const;
  /// The payload of the frame the last push() delivered, when it is a frame of that type.
  [[nodiscard]] std::optional<SensorFrame> sensorFrame() const;
  [[nodiscard]] std::optional<RawSensorFrame> rawSensorFrame() const;
  [[nodiscard]] std::optional<MotorFrame> motorFrame() const;
  [[nodiscard]] std::optional<TelemetryFrame> telemetryFrame() const;
  [[nodiscard]] std::optional<HelloFrame> helloFrame() const;

  [[nodiscard]] const DecoderCounters& counters() const { return counters_; }
  /// Bytes taken but not yet settled (at most the longest accepted frame).
  [[nodiscard]] std::uint64_t pendingBytes() const { return count_ - settled_; }
  [[nodiscard]] const DecoderConfig& config() const { return config_; }

 private:
  struct Span {  // a delivered or withheld frame, positions [start, end]
    std::uint64_t start = 0;
    std::uint64_t end = 0;
    bool withheld = false;
  };
  // Bytes kept: a candidate of the longest type is judged one byte after its end (a sync pattern may begin on its
  // last byte), and its first byte is settled then.
  static constexpr std::size_t kHistoryBytes = kMaxFrameBytes + 1;
  // At most this many frames can end within the settling window, plus one that starts before it and the newest.
  static constexpr std::size_t kSpanCapacity = 8;
  static_assert(kMaxFrameBytes / kMinFrameBytes + 2 <= kSpanCapacity);

  [[nodiscard]] std::size_t slot(std::uint64_t position) const;
  [[nodiscard]] std::uint8_t at(std::uint64_t position) const { return ring_[slot(position)]; }
  [[nodiscard]] std::uint32_t littleEndianAt(std::uint64_t position, std::size_t bytes) const;
  [[nodiscard]] bool accepts(std::uint8_t type) const;
  [[nodiscard]] std::uint8_t headerVerdict(std::uint64_t start, std::uint64_t available) const;
  void registerCandidate(std::uint64_t start);
  bool checkEnd(std::size_t type_index, std::uint64_t end);
  bool deliver(std::size_t type_index, std::uint64_t start, std::uint64_t end);
  [[nodiscard]] SequenceCheck checkSequence(std::size_t type_index, std::uint32_t sequence, std::uint32_t& missing);
  void settle(std::uint64_t position, bool final);

  DecoderConfig config_;
  std::array<bool, kFrameTypeCount> accepted_{};
  std::array<std::uint32_t, kFrameTypeCount> step_{};
  std::uint64_t window_ = 0;  // longest accepted frame [bytes]: a byte this old is settled

  // The last kHistoryBytes bytes, each stored twice (slot and slot + kHistoryBytes) so that any frame in the
  // window is contiguous; status_ holds the candidate verdict of the position in that slot.
  std::array<std::uint8_t, 2 * kHistoryBytes> ring_{};
  std::array<std::uint8_t, kHistoryBytes> status_{};
  std::size_t newest_slot_ = kHistoryBytes - 1;
  std::uint64_t count_ = 0;          // bytes taken; the newest is at position count_ − 1
  std::uint64_t next_free_ = 0;      // first position a frame may start at (after the last delivered frame)
  std::uint64_t settled_ = 0;        // positions below are settled
  std::uint64_t last_sync_end_ = 0;  // position of the 0x5A of the newest sync pattern; 0 = none
  std::array<std::uint32_t, kFrameTypeCount> rolling_crc_{};  // raw CRC register of each type's window

  std::array<Span, kSpanCapacity> spans_{};
  std::size_t span_first_ = 0;
  std::size_t span_count_ = 0;

  std::array<std::uint32_t, kFrameTypeCount> last_sequence_{};
  std::array<bool, kFrameTypeCount> has_sequence_{};

  FrameInfo frame_{};
  std::uint64_t frame_start_ = 0;
  std::size_t frame_size_ = 0;  // 0 unless the last push delivered a frame
  DecoderCounters counters_{};
};

}  // namespace funnelfc::protocol
