#pragma once
/// @file
/// The flight log of a run: what funnel-replay needs, as records in the run's flight.ulg (PX4's ULog), and the log
/// in memory (parse, serialize, read, write).
///
/// The log holds, per control period, what the task was given (the clock time, the state sample it used and,
/// when it flies on its estimate, the raw IMU sample and the latest pose fix it read) and what it answered
/// (mode, failsafe reason, motor command). `funnel-replay` feeds the samples back to a fresh ControlTask and
/// checks that every motor command is the same bit for bit (replay.hpp). The run recorder writes the records into
/// flight.ulg beside the field's topics (flight_ulog.hpp); nothing is written as raw struct bytes.
///
/// Three ULog topics hold the log (docs/ulog.md, "Replay records"). Floats are IEEE-754 bit patterns (NaN
/// payloads and −0 survive), integers little-endian, as ULog's are:
///
///     info      replay_scenario, replay_switching        char[n], n <= kMaxTextBytes
///     funnelfc_replay_header  (one message)
///               timestamp             u64   clock time at arm() [µs] (arming_time_us)
///               rate_hz, position_divider             u32
///               config_fingerprint    u64   configFingerprint() of the task configuration
///               the arming sample     u64 timestamp, 12 × f32: position, velocity, attitude, rate
///               the arming IMU        u64 timestamp, 6 × f32: gyro, accel (zeros on the true state)
///               the arming fix        u64 timestamp, u32 sequence, 3 × f32 position, f32 yaw,
///                                     3 × f32 velocity, u8 has_velocity (zeros on the true state)
///               crc                   u32   CRC-32 of the payload before it, then the two info values
///     funnelfc_replay  (one message per control period, in step order)
///               the snapshot's fields that hal/telemetry_schema.hpp marks log, in schema order, laid out by
///               protocol/telemetry_codec.hpp (`_paddingN` fields where the codec pads), timestamp_us first as
///               ULog's `timestamp`; then crc, u32, CRC-32 of those kRecordBytes − 4 bytes
///     funnelfc_replay_end  (one message, written when the log is closed)
///               timestamp             u64   the last record's
///               record_count          u64
///               header_crc            u32   the header's CRC: the end belongs to this header
///               records_crc           u32   CRC-32 of the sequence of the records' CRCs, in order: a missing,
///                                           extra or reordered record changes it
///               crc                   u32   CRC-32 of the 24 bytes before it
///
/// A log without its end message (a run that stopped early) is refused, as is one whose topics have another
/// layout (another version). CRC-32 is the IEEE 802.3 polynomial (reflected 0xEDB88320, init and final xor
/// 0xFFFFFFFF), as in zlib.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {

inline constexpr std::size_t kRecordBytes = 188;             ///< one record's payload, its CRC included
inline constexpr std::size_t kMaxTextBytes = kMaxNameBytes;  ///< longest scenario or switching name
/// Logs larger than this are refused before they are read into memory (an 80 s run at 8 kHz is ~0.4 GB).
inline constexpr std::uintmax_t kMaxFlightLogBytes = std::uintmax_t{1} << 31U;

/// What a log says about the run it comes from.
struct FlightLogHeader {
  std::string scenario;       ///< Scenario::name
  std::uint32_t rate_hz = 0;  ///< control rate [Hz]
  std::uint32_t position_divider = 0;
  std::string switching;                 ///< switchingName() of the configuration used
  std::uint64_t config_fingerprint = 0;  ///< configFingerprint() of the configuration used
  hal::SensorSnapshot arming_sample{};   ///< the sample arm() read
  hal::ImuSample arming_imu{};           ///< the IMU sample the estimator aligned on (zeros on the true state)
  hal::PoseFix arming_fix{};             ///< the fix it aligned on (zeros on the true state)
  /// clock().nowNs() / 1000 as arm() itself read it [µs]: the origin of the controller time time_s. A clock
  /// reading taken before or after arm() differs from it on a real-time board, and the replay then differs.
  std::uint64_t arming_time_us = 0;
};

/// One control period as the replay needs it.
struct FlightLogRecord {
  std::uint64_t timestamp_us = 0;  ///< TelemetrySnapshot::timestamp_us [µs]
  std::uint32_t step = 0;
  float time_s = 0.0F;  ///< TelemetrySnapshot::time_s: controller time since arming [s]
  hal::TaskMode mode = hal::TaskMode::Disarmed;
  hal::FailsafeReason failsafe_reason = hal::FailsafeReason::None;
  /// The sample used: timestamp_us is TelemetrySnapshot::sample_timestamp_us. In a period that entered
  /// failsafe the task did not use its sample, and this is still the previous period's.
  hal::SensorSnapshot sample{};
  hal::ImuSample imu{};        ///< the raw IMU sample read this period (estimator; zeros on the true state)
  hal::PoseFix fix{};          ///< the latest pose fix read this period (estimator; zeros on the true state)
  hal::MotorCommand motors{};  ///< the command written this period
};

/// A whole log in memory.
struct FlightLog {
  FlightLogHeader header;
  std::vector<FlightLogRecord> records;
};

/// The record fields of @p snapshot.
[[nodiscard]] FlightLogRecord recordFromSnapshot(const hal::TelemetrySnapshot& snapshot);

/// Bitwise equality (floats compared by bit pattern: NaN == NaN with the same payload, 0 != −0).
[[nodiscard]] bool sameBits(const FlightLogRecord& a, const FlightLogRecord& b);
[[nodiscard]] bool sameBits(const FlightLogHeader& a, const FlightLogHeader& b);

/// 64-bit FNV-1a (over 64-bit words) of the records' encoded bytes (as in the file, CRCs excluded): two runs that
/// commanded the same motors from the same samples give the same value.
[[nodiscard]] std::uint64_t hashRecords(std::span<const FlightLogRecord> records);

/// CRC-32 (IEEE 802.3, as zlib's crc32) of @p bytes.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes);

/// Writes @p log as a ULog file holding only its replay topics (and the info ULog requires); false on an I/O
/// error. A record whose timestamp is not above the one before is left out (ULog's timestamps rise).
[[nodiscard]] bool writeFlightLog(const std::filesystem::path& path, const FlightLog& log);

/// The bytes writeFlightLog() would write.
[[nodiscard]] std::vector<std::uint8_t> serializeFlightLog(const FlightLog& log);

/// Parses a log from a ULog file's bytes; @p source names it in messages. Any problem throws ConfigError with one
/// line: "<source>: <what is wrong> (expected <what is allowed>)" — a file that breaks a ULog rule (truncated,
/// corrupt: the byte and the rule), no replay topics, another layout, CRC mismatch in record K at byte N, no end
/// message, a record count mismatch.
[[nodiscard]] FlightLog parseFlightLog(std::span<const std::uint8_t> bytes, const std::string& source);

/// Reads and parses @p file; throws ConfigError (one line) when it cannot be read or is not a valid log.
[[nodiscard]] FlightLog readFlightLog(const std::filesystem::path& file);

}  // namespace funnelfc::sim
