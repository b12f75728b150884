#pragma once
/// @file
/// The replay records of a flight log (flight_log.hpp) as three ULog topics: their formats, the writing side
/// (FlightUlog and serializeFlightLog() both write through ReplayTopics) and the reading side (decodeReplay()).
/// Internal to funnelfc_recording.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/ulog/reader.hpp"
#include "funnelfc/ulog/ulog.hpp"

namespace funnelfc::sim::detail {

inline constexpr const char* kReplayHeaderTopic = "funnelfc_replay_header";
inline constexpr const char* kReplayTopic = "funnelfc_replay";
inline constexpr const char* kReplayEndTopic = "funnelfc_replay_end";
inline constexpr const char* kReplayScenarioInfo = "replay_scenario";
inline constexpr const char* kReplaySwitchingInfo = "replay_switching";

/// funnelfc_replay_header: the arming records and what the run was configured with, then its CRC.
[[nodiscard]] ulog::Format replayHeaderFormat();
/// funnelfc_replay: the telemetry schema's log fields, laid out by the protocol's codec (its padding as
/// `_paddingN` fields, as PX4 names them), then the CRC of those kRecordBytes − 4 bytes.
[[nodiscard]] ulog::Format replayRecordFormat();
/// funnelfc_replay_end: the record count and the CRCs that tie the records to the header, then its own CRC.
[[nodiscard]] ulog::Format replayEndFormat();

/// The header message's payload for @p header, without its CRC.
[[nodiscard]] std::vector<std::uint8_t> replayHeaderPayload(const FlightLogHeader& header);

/// Writes one log's replay topics onto a ULog writer: define() among the definitions (formats and info), begin()
/// after the other subscriptions (its own and the header message), record() once per control period, end() last.
class ReplayTopics {
 public:
  /// The formats and the scenario and switching info messages of @p header.
  void define(ulog::Writer& writer, const FlightLogHeader& header);
  /// The subscriptions and the header message.
  void begin(ulog::Writer& writer);
  /// The record of @p snapshot; false when the writer refused it (its timestamp did not rise).
  bool record(ulog::Writer& writer, const hal::TelemetrySnapshot& snapshot);
  /// The end message (timestamp: the last record's, or the arming time without records).
  void end(ulog::Writer& writer) const;

  [[nodiscard]] std::uint64_t records() const { return count_; }

 private:
  FlightLogHeader header_{};
  std::array<std::size_t, 3> format_index_{};
  std::uint16_t header_id_ = 0;
  std::uint16_t record_id_ = 0;
  std::uint16_t end_id_ = 0;
  std::uint32_t header_crc_ = 0;
  std::uint32_t records_crc_state_ = 0;
  std::uint64_t count_ = 0;
  std::uint64_t last_us_ = 0;
  std::array<std::uint8_t, kRecordBytes> record_{};
};

/// The flight log held by @p log's replay topics. Throws ConfigError with one line, prefixed by @p source, when
/// they are missing, of another layout, corrupt (a CRC), incomplete (no end message, a record count that
/// differs) or hold values no run writes.
[[nodiscard]] FlightLog decodeReplay(const ulog::Log& log, const std::string& source);

/// Whether ulog::parse() must keep the samples of topic @p name for decodeReplay().
[[nodiscard]] bool isReplayTopic(const std::string& name);

}  // namespace funnelfc::sim::detail
