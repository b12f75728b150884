#pragma once
/// @file
/// The encoding of a flight log's records (layout in flight_log.hpp), shared by the format (serializeFlightLog,
/// parseFlightLog) and the replay topics every run's flight.ulg carries. Internal to funnelfc_recording.

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "funnelfc/protocol/crc32.hpp"
#include "funnelfc/protocol/telemetry_codec.hpp"
#include "funnelfc/sim/flight_log.hpp"

namespace funnelfc::sim::detail {

// The record layout holds exactly these sample and motor fields.
static_assert(sizeof(hal::SensorSnapshot) == 56, "update the flight log record for the new sample field");
static_assert(sizeof(hal::MotorCommand) == 32, "update the flight log record for the new motor field");
static_assert(sizeof(hal::ImuSample) == 32, "update the flight log header (replay_topics.cpp) for the new IMU field");
static_assert(sizeof(hal::PoseFix) == 48, "update the flight log header (replay_topics.cpp) for the new fix field");

inline constexpr std::size_t kRecordPayloadBytes = kRecordBytes - 4;  // without its CRC
// A record is the snapshot's fields that hal/telemetry_schema.hpp marks log, laid out by the protocol's codec.
static_assert(protocol::telemetryBytes<hal::telemetry::kLog>() == kRecordPayloadBytes,
              "the schema's log fields changed: update the record layout in flight_log.hpp and its version");
inline constexpr std::uint32_t kCrcInit = 0xFFFFFFFFU;

/// Running CRC-32 (IEEE, as zlib's): start with kCrcInit, finish with ^ kCrcInit. The table-driven one of the
/// wire protocol: on ~100-byte records it is several times faster than zlib's, which is tuned for long buffers.
inline std::uint32_t crcUpdate(std::uint32_t state, const std::uint8_t* bytes, std::size_t size) {
  return protocol::crc32Update(state, bytes, size);
}

/// The snapshot fields a record holds.
inline hal::TelemetrySnapshot snapshotFromRecord(const FlightLogRecord& r) {
  hal::TelemetrySnapshot s{};
  s.timestamp_us = r.timestamp_us;
  s.step = r.step;
  s.time_s = r.time_s;
  s.mode = r.mode;
  s.failsafe_reason = r.failsafe_reason;
  s.sample_timestamp_us = r.sample.timestamp_us;
  s.position_m = r.sample.position_m;
  s.velocity_m_s = r.sample.velocity_m_s;
  s.attitude_rad = r.sample.attitude_rad;
  s.attitude_rate_rad_s = r.sample.attitude_rate_rad_s;
  s.imu = r.imu;
  s.fix = r.fix;
  s.motors = r.motors;
  return s;
}

/// The record of @p s without its CRC: kRecordPayloadBytes written at @p out.
inline void encodePayload(const hal::TelemetrySnapshot& s, std::uint8_t* out) {
  [[maybe_unused]] const std::size_t written = protocol::writeTelemetry<hal::telemetry::kLog>(s, out);
  assert(written == kRecordPayloadBytes);
}

inline void encodePayload(const FlightLogRecord& r, std::uint8_t* out) { encodePayload(snapshotFromRecord(r), out); }

/// The record without its CRC, appended to @p out.
inline void encodePayload(const FlightLogRecord& r, std::vector<std::uint8_t>& out) {
  const std::size_t at = out.size();
  out.resize(at + kRecordPayloadBytes);
  encodePayload(r, out.data() + at);
}

}  // namespace funnelfc::sim::detail
