#include "replay_topics.hpp"

#include <algorithm>
#include <cstring>
#include <span>

#include "flight_log_codec.hpp"
#include "funnelfc/protocol/telemetry_codec.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/text/printable.hpp"

namespace funnelfc::sim::detail {
namespace {

using text::hex;
using ulog::Field;
using ulog::Format;
using ulog::Type;

constexpr std::uint8_t kMaxMode = static_cast<std::uint8_t>(hal::TaskMode::Failsafe);
constexpr std::uint8_t kMaxReason = static_cast<std::uint8_t>(hal::kLastFailsafeReason);

/// The ULog type of a schema element type.
constexpr Type ulogType(hal::telemetry::ElementType t) {
  switch (t) {
    case hal::telemetry::ElementType::U8:
      return Type::U8;
    case hal::telemetry::ElementType::U16:
      return Type::U16;
    case hal::telemetry::ElementType::U32:
      return Type::U32;
    case hal::telemetry::ElementType::U64:
      return Type::U64;
    case hal::telemetry::ElementType::F32:
      return Type::F32;
  }
  return Type::U8;
}

/// The ULog fields of the codec's log block: each schema field at the offset the codec gives it.
struct RecordFields {
  std::vector<Field>* fields = nullptr;
  std::size_t at = 0;
  int paddings = 0;

  template <class T>
  void field(const hal::telemetry::FieldInfo& f, const T& /*value*/) {
    if (!f.on(hal::telemetry::kLog)) {
      return;
    }
    using E = protocol::codec::Element<T>;
    const std::size_t start = protocol::codec::fieldStart(at, sizeof(E));
    if (start > at) {
      fields->push_back({Type::U8, "_padding" + std::to_string(paddings++), static_cast<std::uint16_t>(start - at)});
    }
    // ULog's first field is the timestamp, which the schema's first log field is (timestamp_us).
    fields->push_back({ulogType(hal::telemetry::elementTypeOf<T>()),
                       at == 0 ? std::string("timestamp") : std::string(f.name),
                       static_cast<std::uint16_t>(hal::telemetry::kElementCount<T>)});
    at = start + sizeof(E) * hal::telemetry::kElementCount<T>;
  }
};

/// Reads a payload's fields in order (the format was checked to be the expected one, so the sizes hold).
class Cursor {
 public:
  explicit Cursor(const std::vector<std::uint8_t>& payload) : p_(payload.data()) {}
  template <class T>
  T take() {
    T v{};
    std::memcpy(&v, p_ + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <std::size_t N>
  void floats(std::array<float, N>& out) {
    for (float& v : out) {
      v = take<float>();
    }
  }
  [[nodiscard]] std::size_t at() const { return at_; }

 private:
  const std::uint8_t* p_;
  std::size_t at_ = 0;
};

std::uint32_t crcOf(const std::uint8_t* bytes, std::size_t size) { return crcUpdate(kCrcInit, bytes, size) ^ kCrcInit; }

/// The header's CRC: its payload before the CRC, then the scenario and switching names.
std::uint32_t headerCrc(std::span<const std::uint8_t> payload, const std::string& scenario,
                        const std::string& switching) {
  std::uint32_t state = crcUpdate(kCrcInit, payload.data(), payload.size());
  state = crcUpdate(state, reinterpret_cast<const std::uint8_t*>(scenario.data()), scenario.size());
  state = crcUpdate(state, reinterpret_cast<const std::uint8_t*>(switching.data()), switching.size());
  return state ^ kCrcInit;
}

void putHeader(ulog::Payload& p, const FlightLogHeader& h) {
  p.put(h.arming_time_us).put(h.rate_hz).put(h.position_divider).put(h.config_fingerprint);
  const hal::SensorSnapshot& s = h.arming_sample;
  p.put(s.timestamp_us).put(s.position_m).put(s.velocity_m_s).put(s.attitude_rad).put(s.attitude_rate_rad_s);
  p.put(h.arming_imu.timestamp_us).put(h.arming_imu.gyro_rad_s).put(h.arming_imu.accel_m_s2);
  const hal::PoseFix& f = h.arming_fix;
  p.put(f.timestamp_us).put(f.sequence).put(f.position_m).put(f.yaw_rad).put(f.velocity_m_s).put(f.has_velocity);
}

bool sameFormat(const Format& a, const Format& b) {
  if (a.fields.size() != b.fields.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.fields.size(); ++i) {
    if (a.fields[i].type != b.fields[i].type || a.fields[i].name != b.fields[i].name ||
        a.fields[i].count != b.fields[i].count) {
      return false;
    }
  }
  return true;
}

/// Decodes one log's replay topics, refusing with one line.
class Decoder {
 public:
  Decoder(const ulog::Log& log, std::string source) : log_(log), source_(std::move(source)) {}

  FlightLog decode() {
    const ulog::Topic& header = topic(kReplayHeaderTopic, replayHeaderFormat());
    const ulog::Topic& records = topic(kReplayTopic, replayRecordFormat());
    const ulog::Topic& end = topic(kReplayEndTopic, replayEndFormat());
    FlightLog out;
    const std::uint32_t header_crc = decodeHeader(header, out.header);
    out.records.reserve(records.samples.size());
    std::uint32_t records_crc = kCrcInit;
    std::uint64_t previous_us = out.header.arming_time_us;
    for (std::size_t k = 0; k < records.samples.size(); ++k) {
      out.records.push_back(decodeRecord(records, k, previous_us));
      previous_us = out.records.back().timestamp_us;
      records_crc = crcUpdate(records_crc, records.samples[k].data() + kRecordPayloadBytes, 4);
    }
    checkEnd(end, records, header_crc, records_crc ^ kCrcInit);
    return out;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw ConfigError(printable(source_) + ": " + what); }

  const ulog::Topic& topic(const char* name, const Format& expected) const {
    const auto format = log_.formats.find(name);
    if (format == log_.formats.end()) {
      fail(std::string("no ") + name +
           " topic (expected a flight.ulg with the replay records, which SITL and real-time runs and funnel-replay "
           "--out write; PIL runs and runs with --no-ulog have none)");
    }
    if (!sameFormat(format->second, expected)) {
      fail("topic " + std::string(name) + " has the format \"" + printable(format->second.text()) + "\" (expected \"" +
           expected.text() + "\", this version's; the log was recorded by another version of funnelfc)");
    }
    const ulog::Topic* found = nullptr;
    for (const auto& [id, t] : log_.topics) {
      if (t.name == name) {
        if (found != nullptr) {
          fail(std::string("topic ") + name + " is subscribed twice (expected one subscription)");
        }
        found = &t;
      }
    }
    if (found == nullptr) {
      fail(std::string("topic ") + name + " has a format but no subscription (expected one)");
    }
    return *found;
  }

  std::string info(const char* key) const {
    const auto it = log_.info.find(key);
    if (it == log_.info.end()) {
      fail(std::string("no info message ") + key + " (expected the replay records' " + key + ")");
    }
    if (it->second.size() > kMaxTextBytes) {
      fail(std::string("info ") + key + ": length " + std::to_string(it->second.size()) +
           " is not allowed (expected at most " + std::to_string(kMaxTextBytes) + " bytes)");
    }
    return it->second;
  }

  std::uint32_t decodeHeader(const ulog::Topic& t, FlightLogHeader& h) const {
    if (t.samples.size() != 1) {
      fail(std::string(kReplayHeaderTopic) + " has " + std::to_string(t.samples.size()) +
           " messages (expected exactly one)");
    }
    const std::vector<std::uint8_t>& payload = t.samples[0];
    Cursor c(payload);
    h.arming_time_us = c.take<std::uint64_t>();
    h.rate_hz = c.take<std::uint32_t>();
    h.position_divider = c.take<std::uint32_t>();
    h.config_fingerprint = c.take<std::uint64_t>();
    h.arming_sample.timestamp_us = c.take<std::uint64_t>();
    c.floats(h.arming_sample.position_m);
    c.floats(h.arming_sample.velocity_m_s);
    c.floats(h.arming_sample.attitude_rad);
    c.floats(h.arming_sample.attitude_rate_rad_s);
    h.arming_imu.timestamp_us = c.take<std::uint64_t>();
    c.floats(h.arming_imu.gyro_rad_s);
    c.floats(h.arming_imu.accel_m_s2);
    h.arming_fix.timestamp_us = c.take<std::uint64_t>();
    h.arming_fix.sequence = c.take<std::uint32_t>();
    c.floats(h.arming_fix.position_m);
    h.arming_fix.yaw_rad = c.take<float>();
    c.floats(h.arming_fix.velocity_m_s);
    h.arming_fix.has_velocity = c.take<std::uint8_t>();
    const std::size_t covered = c.at();
    const auto stored = c.take<std::uint32_t>();
    h.scenario = info(kReplayScenarioInfo);
    h.switching = info(kReplaySwitchingInfo);
    const std::uint32_t computed = headerCrc(std::span(payload).first(covered), h.scenario, h.switching);
    if (stored != computed) {
      fail(std::string(kReplayHeaderTopic) + " at byte " + std::to_string(t.offsets[0]) + ": CRC mismatch: stored " +
           hex(stored, 8) + ", computed " + hex(computed, 8) + " (expected equal; the header is corrupt)");
    }
    return computed;
  }

  FlightLogRecord decodeRecord(const ulog::Topic& t, std::size_t k, std::uint64_t previous_us) const {
    const std::vector<std::uint8_t>& payload = t.samples[k];
    const std::string where = "record " + std::to_string(k) + " at byte " + std::to_string(t.offsets[k]);
    const std::uint32_t computed = crcOf(payload.data(), kRecordPayloadBytes);
    std::uint32_t stored = 0;
    std::memcpy(&stored, payload.data() + kRecordPayloadBytes, sizeof(stored));
    if (stored != computed) {
      fail("CRC mismatch in " + where + ": stored " + hex(stored, 8) + ", computed " + hex(computed, 8) +
           " (expected equal; the record is corrupt)");
    }
    hal::TelemetrySnapshot s{};
    const protocol::ReadResult read = protocol::readTelemetry<hal::telemetry::kLog>(payload.data(), s);
    // A valid CRC over invalid values means a writer bug, not a disk error; refuse it all the same.
    if (static_cast<std::uint8_t>(s.mode) > kMaxMode) {
      fail(where + ": field 'mode' value " + std::to_string(static_cast<unsigned>(s.mode)) +
           " is not allowed (expected 0..2)");
    }
    if (static_cast<std::uint8_t>(s.failsafe_reason) > kMaxReason) {
      fail(where + ": field 'failsafe_reason' value " + std::to_string(static_cast<unsigned>(s.failsafe_reason)) +
           " is not allowed (expected 0.." + std::to_string(kMaxReason) + ")");
    }
    if (!read.padding_zero) {
      fail(where + ": a reserved (padding) byte is not zero (expected 0)");
    }
    if (s.timestamp_us < previous_us) {
      fail(where + ": field 'timestamp_us' value " + std::to_string(s.timestamp_us) + " is before " +
           std::to_string(previous_us) + " (expected clock times that never go back, from the arming time on)");
    }
    return recordFromSnapshot(s);
  }

  void checkEnd(const ulog::Topic& t, const ulog::Topic& records, std::uint32_t header_crc,
                std::uint32_t records_crc) const {
    if (t.samples.empty()) {
      fail(std::string("no ") + kReplayEndTopic + " message after " + std::to_string(records.samples.size()) +
           " records (expected the end message that closing the log writes; the log is truncated or its run did "
           "not finish)");
    }
    if (t.samples.size() > 1) {
      fail(std::string(kReplayEndTopic) + " has " + std::to_string(t.samples.size()) +
           " messages (expected exactly one)");
    }
    const std::size_t at = t.offsets[0];
    const std::string where = std::string(kReplayEndTopic) + " at byte " + std::to_string(at);
    if (!records.offsets.empty() && records.offsets.back() > at) {
      fail(where + ": records follow it (expected the end message after the last record)");
    }
    Cursor c(t.samples[0]);
    (void)c.take<std::uint64_t>();  // timestamp
    const auto count = c.take<std::uint64_t>();
    const auto stored_header_crc = c.take<std::uint32_t>();
    const auto stored_records_crc = c.take<std::uint32_t>();
    const std::size_t covered = c.at();
    const auto stored = c.take<std::uint32_t>();
    const std::uint32_t computed = crcOf(t.samples[0].data(), covered);
    if (stored != computed) {
      fail(where + ": CRC mismatch: stored " + hex(stored, 8) + ", computed " + hex(computed, 8) +
           " (expected equal; the end message is corrupt)");
    }
    if (count != records.samples.size()) {
      fail("record count mismatch: the " + where + " says " + std::to_string(count) + ", the file holds " +
           std::to_string(records.samples.size()) + " (expected equal; records are missing or were added)");
    }
    if (stored_header_crc != header_crc) {
      fail(where + ": field 'header_crc' value " + hex(stored_header_crc, 8) + " does not match the header's " +
           hex(header_crc, 8) + " (expected the end of this log)");
    }
    if (stored_records_crc != records_crc) {
      fail(where + ": field 'records_crc' value " + hex(stored_records_crc, 8) + " does not match the records' " +
           hex(records_crc, 8) + " (expected the records in the order they were written)");
    }
  }

  const ulog::Log& log_;
  std::string source_;
};

}  // namespace

Format replayHeaderFormat() {
  return {kReplayHeaderTopic,
          {{Type::U64, "timestamp"},  // arming_time_us: the clock time arm() read
           {Type::U32, "rate_hz"},
           {Type::U32, "position_divider"},
           {Type::U64, "config_fingerprint"},
           {Type::U64, "sample_timestamp_us"},
           {Type::F32, "position_m", 3},
           {Type::F32, "velocity_m_s", 3},
           {Type::F32, "attitude_rad", 3},
           {Type::F32, "attitude_rate_rad_s", 3},
           {Type::U64, "imu_timestamp_us"},
           {Type::F32, "gyro_rad_s", 3},
           {Type::F32, "accel_m_s2", 3},
           {Type::U64, "fix_timestamp_us"},
           {Type::U32, "fix_sequence"},
           {Type::F32, "fix_position_m", 3},
           {Type::F32, "fix_yaw_rad"},
           {Type::F32, "fix_velocity_m_s", 3},
           {Type::U8, "fix_has_velocity"},
           {Type::U32, "crc"}}};
}

Format replayRecordFormat() {
  Format f{kReplayTopic, {}};
  const hal::TelemetrySnapshot any{};
  hal::telemetry::visitTelemetry(RecordFields{&f.fields}, any);
  f.fields.push_back({Type::U32, "crc"});
  return f;
}

Format replayEndFormat() {
  return {kReplayEndTopic,
          {{Type::U64, "timestamp"},
           {Type::U64, "record_count"},
           {Type::U32, "header_crc"},
           {Type::U32, "records_crc"},
           {Type::U32, "crc"}}};
}

std::vector<std::uint8_t> replayHeaderPayload(const FlightLogHeader& header) {
  ulog::Payload p;
  putHeader(p, header);
  return {p.bytes().begin(), p.bytes().end()};
}

bool isReplayTopic(const std::string& name) {
  return name == kReplayHeaderTopic || name == kReplayTopic || name == kReplayEndTopic;
}

void ReplayTopics::define(ulog::Writer& writer, const FlightLogHeader& header) {
  header_ = header;
  format_index_ = {writer.format(replayHeaderFormat()), writer.format(replayRecordFormat()),
                   writer.format(replayEndFormat())};
  writer.info(kReplayScenarioInfo, header.scenario);
  writer.info(kReplaySwitchingInfo, header.switching);
}

void ReplayTopics::begin(ulog::Writer& writer) {
  header_id_ = writer.subscribe(format_index_[0]);
  record_id_ = writer.subscribe(format_index_[1]);
  end_id_ = writer.subscribe(format_index_[2]);
  ulog::Payload p;
  putHeader(p, header_);
  const std::span<const std::uint8_t> covered = p.bytes();
  header_crc_ = headerCrc(covered, header_.scenario, header_.switching);
  p.put(header_crc_);
  (void)writer.data(header_id_, p.bytes());
  records_crc_state_ = kCrcInit;
  count_ = 0;
  last_us_ = header_.arming_time_us;
}

bool ReplayTopics::record(ulog::Writer& writer, const hal::TelemetrySnapshot& snapshot) {
  encodePayload(snapshot, record_.data());
  const std::uint32_t crc = crcOf(record_.data(), kRecordPayloadBytes);
  std::memcpy(record_.data() + kRecordPayloadBytes, &crc, sizeof(crc));
  if (!writer.data(record_id_, record_)) {
    return false;
  }
  records_crc_state_ = crcUpdate(records_crc_state_, record_.data() + kRecordPayloadBytes, 4);
  ++count_;
  last_us_ = snapshot.timestamp_us;
  return true;
}

void ReplayTopics::end(ulog::Writer& writer) const {
  ulog::Payload p;
  p.put(last_us_).put(count_).put(header_crc_).put(records_crc_state_ ^ kCrcInit);
  const std::uint32_t crc = crcOf(p.bytes().data(), p.bytes().size());
  p.put(crc);
  (void)writer.data(end_id_, p.bytes());
}

FlightLog decodeReplay(const ulog::Log& log, const std::string& source) { return Decoder(log, source).decode(); }

}  // namespace funnelfc::sim::detail
