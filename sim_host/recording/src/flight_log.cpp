#include "funnelfc/sim/flight_log.hpp"

#include <algorithm>
#include <cassert>
#include <bit>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/protocol/crc32.hpp"
#include "funnelfc/protocol/telemetry_codec.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::sim {
namespace {

// configFingerprint() serializes every field by name. When a configuration struct gains a field its size
// changes and these fail: add the field to configFingerprint() below, then update the size here.
static_assert(sizeof(control::FunnelParams) == 12, "update configFingerprint() for the new field");
static_assert(sizeof(control::ChannelGains) == 36, "update configFingerprint() for the new field");
static_assert(sizeof(control::ChannelSettings) == 20, "update configFingerprint() for the new field");
static_assert(sizeof(control::VehicleModel) == 44, "update configFingerprint() for the new field");
static_assert(sizeof(control::MixerConfig) == 36, "update configFingerprint() for the new field");
static_assert(sizeof(control::ControlLimits) == 32, "update configFingerprint() for the new field");
static_assert(sizeof(control::ControllerConfig) == 356, "update configFingerprint() for the new field");
static_assert(sizeof(control::AxisTrajectory) == 20, "update configFingerprint() for the new field");
static_assert(sizeof(control::Trajectory) == 80, "update configFingerprint() for the new field");
static_assert(sizeof(task::SensorLimits) == 20, "update configFingerprint() for the new field");
static_assert(sizeof(task::TaskConfig) == 464, "update configFingerprint() for the new field");
// The record layout holds exactly these sample and motor fields.
static_assert(sizeof(hal::SensorSnapshot) == 56, "update the flight log record for the new sample field");
static_assert(sizeof(hal::MotorCommand) == 32, "update the flight log record for the new motor field");

constexpr std::size_t kRecordPayloadBytes = kRecordBytes - 4;  // without its CRC
// A record is the snapshot's fields that hal/telemetry_schema.hpp marks log, laid out by the protocol's codec.
static_assert(protocol::telemetryBytes<hal::telemetry::kLog>() == kRecordPayloadBytes,
              "the schema's log fields changed: update the record layout in flight_log.hpp and its version");
constexpr std::size_t kWriteBufferBytes = std::size_t{64} * 1024;
constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;
constexpr std::uint32_t kCrcInit = 0xFFFFFFFFU;
constexpr std::uint8_t kMaxMode = static_cast<std::uint8_t>(hal::TaskMode::Failsafe);
constexpr std::uint8_t kMaxReason = static_cast<std::uint8_t>(hal::FailsafeReason::OutputNonFinite);

/// Running CRC-32 (IEEE, as zlib's): start with kCrcInit, finish with ^ kCrcInit. The table-driven one of the
/// wire protocol: on ~100-byte records it is several times faster than zlib's, which is tuned for long buffers.
std::uint32_t crcUpdate(std::uint32_t state, const std::uint8_t* bytes, std::size_t size) {
  return protocol::crc32Update(state, bytes, size);
}

/// FNV-1a over 64-bit little-endian words (then the remaining bytes one by one): the per-record hash runs on
/// the recorder thread of every run, so it takes a multiplication per word rather than per byte.
std::uint64_t fnvUpdate(std::uint64_t state, const std::uint8_t* bytes, std::size_t size) {
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    std::uint64_t word = 0;
    for (std::size_t b = 0; b < 8; ++b) {
      word |= static_cast<std::uint64_t>(bytes[i + b]) << (8U * b);
    }
    state = (state ^ word) * kFnvPrime;
  }
  for (; i < size; ++i) {
    state = (state ^ bytes[i]) * kFnvPrime;
  }
  return state;
}

/// Little-endian encoder into a caller's growing buffer.
class Encoder {
 public:
  explicit Encoder(std::vector<std::uint8_t>& out) : out_(out) {}
  /// Room for @p bytes more without reallocating: the record path appends ~100 bytes a step.
  void reserve(std::size_t bytes) { out_.reserve(out_.size() + bytes); }
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { uint(v, 2); }
  void u32(std::uint32_t v) { uint(v, 4); }
  void u64(std::uint64_t v) { uint(v, 8); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  template <std::size_t N>
  void f32s(const std::array<float, N>& v) {
    for (const float x : v) {
      f32(x);
    }
  }
  void text(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s);
  }
  // Byte by byte: GCC 12 warns falsely (-Wstringop-overflow) on vector::insert of a few bytes here.
  void raw(std::span<const char> bytes) {
    for (const char c : bytes) {
      out_.push_back(static_cast<std::uint8_t>(c));
    }
  }

 private:
  void uint(std::uint64_t v, int bytes) {
    const std::size_t at = out_.size();
    out_.resize(at + static_cast<std::size_t>(bytes));
    std::uint8_t* p = out_.data() + at;
    for (int i = 0; i < bytes; ++i) {
      p[i] = static_cast<std::uint8_t>(v >> (8 * i));
    }
  }
  std::vector<std::uint8_t>& out_;
};

/// FNV-1a over explicitly serialized fields (little-endian, floats by bit pattern).
class Fingerprint {
 public:
  void u8(std::uint8_t v) { bytes(&v, 1); }
  void u32(std::uint32_t v) {
    const std::array<std::uint8_t, 4> b = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8U),
                                           static_cast<std::uint8_t>(v >> 16U), static_cast<std::uint8_t>(v >> 24U)};
    bytes(b.data(), b.size());
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void vec3(const std::array<float, 3>& v) {
    f32(v[0]);
    f32(v[1]);
    f32(v[2]);
  }
  void tag(const char* name) {  // field names keep two layouts that happen to give equal bytes apart
    bytes(reinterpret_cast<const std::uint8_t*>(name), std::strlen(name) + 1);
  }
  [[nodiscard]] std::uint64_t value() const { return state_; }

 private:
  void bytes(const std::uint8_t* b, std::size_t n) { state_ = fnvUpdate(state_, b, n); }
  std::uint64_t state_ = kFnvOffset;
};

/// Little-endian encoder into a fixed-size record: the per-step path, with no size checks or growth per field.
class RecordEncoder {
 public:
  explicit RecordEncoder(std::uint8_t* out) : p_(out) {}
  void u8(std::uint8_t v) { *p_++ = v; }
  void u16(std::uint16_t v) { uint(v, 2); }
  void u32(std::uint32_t v) { uint(v, 4); }
  void u64(std::uint64_t v) { uint(v, 8); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  template <std::size_t N>
  void f32s(const std::array<float, N>& v) {
    for (const float x : v) {
      f32(x);
    }
  }
  [[nodiscard]] const std::uint8_t* end() const { return p_; }

 private:
  void uint(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) {
      *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
    }
  }
  std::uint8_t* p_;
};

template <typename E>
void writeSample(E& e, const hal::SensorSnapshot& s) {
  e.u64(s.timestamp_us);
  e.f32s(s.position_m);
  e.f32s(s.velocity_m_s);
  e.f32s(s.attitude_rad);
  e.f32s(s.attitude_rate_rad_s);
}

std::vector<std::uint8_t> encodeHeader(const FlightLogHeader& h) {
  std::vector<std::uint8_t> out;
  Encoder e(out);
  e.raw(kFlightLogMagic);
  e.u32(kFlightLogVersion);
  e.u32(static_cast<std::uint32_t>(kRecordBytes));
  e.text(h.scenario);
  e.u32(h.rate_hz);
  e.u32(h.position_divider);
  e.text(h.switching);
  e.u64(h.config_fingerprint);
  e.u64(h.arming_time_us);
  writeSample(e, h.arming_sample);
  e.u32(crc32(out));
  return out;
}

/// The snapshot fields a record holds.
hal::TelemetrySnapshot snapshotFromRecord(const FlightLogRecord& r) {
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
  s.motors = r.motors;
  return s;
}

/// The record of @p s without its CRC: kRecordPayloadBytes written at @p out.
void encodePayload(const hal::TelemetrySnapshot& s, std::uint8_t* out) {
  [[maybe_unused]] const std::size_t written = protocol::writeTelemetry<hal::telemetry::kLog>(s, out);
  assert(written == kRecordPayloadBytes);
}

void encodePayload(const FlightLogRecord& r, std::uint8_t* out) { encodePayload(snapshotFromRecord(r), out); }

/// The record without its CRC, appended to @p out.
void encodePayload(const FlightLogRecord& r, std::vector<std::uint8_t>& out) {
  const std::size_t at = out.size();
  out.resize(at + kRecordPayloadBytes);
  encodePayload(r, out.data() + at);
}

std::vector<std::uint8_t> encodeTrailer(std::uint64_t count, std::uint32_t header_crc, std::uint32_t records_crc) {
  std::vector<std::uint8_t> out;
  Encoder e(out);
  e.raw(kFlightLogTrailerTag);
  e.u64(count);
  e.u32(header_crc);
  e.u32(records_crc);
  e.u32(crc32(out));
  return out;
}

std::string hex(std::uint64_t v, int digits) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%0*llx", digits, static_cast<unsigned long long>(v));
  return buf;
}

std::string quotedBytes(std::span<const std::uint8_t> bytes) {
  return '"' + printable(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size())) + '"';
}

/// Little-endian decoder over the whole file; any read past the end is a one-line "truncated" error.
class Decoder {
 public:
  Decoder(std::span<const std::uint8_t> bytes, std::string source) : bytes_(bytes), source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& what) const { throw ConfigError(printable(source_) + ": " + what); }

  [[nodiscard]] std::size_t pos() const { return pos_; }
  [[nodiscard]] std::size_t left() const { return bytes_.size() - pos_; }
  [[nodiscard]] std::span<const std::uint8_t> span(std::size_t from, std::size_t size) const {
    return bytes_.subspan(from, size);
  }

  void need(std::size_t size, const char* part, const char* field) const {
    if (left() < size) {
      fail("truncated " + std::string(part) + " at byte " + std::to_string(pos_) + ": field '" + field + "' needs " +
           std::to_string(size) + " bytes, " + std::to_string(left()) + " left (expected a complete " + part + ")");
    }
  }
  std::uint64_t uint(int size, const char* part, const char* field) {
    need(static_cast<std::size_t>(size), part, field);
    std::uint64_t v = 0;
    for (int i = 0; i < size; ++i) {
      v |= std::uint64_t{bytes_[pos_ + static_cast<std::size_t>(i)]} << (8 * i);
    }
    pos_ += static_cast<std::size_t>(size);
    return v;
  }
  std::uint8_t u8(const char* part, const char* field) { return static_cast<std::uint8_t>(uint(1, part, field)); }
  std::uint32_t u32(const char* part, const char* field) { return static_cast<std::uint32_t>(uint(4, part, field)); }
  std::uint64_t u64(const char* part, const char* field) { return uint(8, part, field); }
  float f32(const char* part, const char* field) { return std::bit_cast<float>(u32(part, field)); }
  template <std::size_t N>
  void f32s(std::array<float, N>& out, const char* part, const char* field) {
    for (float& v : out) {
      v = f32(part, field);
    }
  }
  std::string text(const char* part, const char* field) {
    const std::size_t at = pos_;
    const std::uint32_t size = u32(part, field);
    if (size > kMaxTextBytes) {
      fail("field '" + std::string(field) + "' at byte " + std::to_string(at) + ": length " + std::to_string(size) +
           " is not allowed (expected at most " + std::to_string(kMaxTextBytes) + " bytes)");
    }
    need(size, part, field);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), size);
    pos_ += size;
    return s;
  }
  void sample(hal::SensorSnapshot& s, const char* part, const char* field) {
    s.timestamp_us = u64(part, field);
    f32s(s.position_m, part, field);
    f32s(s.velocity_m_s, part, field);
    f32s(s.attitude_rad, part, field);
    f32s(s.attitude_rate_rad_s, part, field);
  }
  void skip(std::size_t size) { pos_ += size; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::string source_;
  std::size_t pos_ = 0;
};

bool startsWith(std::span<const std::uint8_t> bytes, std::span<const char> prefix) {
  const std::size_t n = std::min(bytes.size(), prefix.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (bytes[i] != static_cast<std::uint8_t>(prefix[i])) {
      return false;
    }
  }
  return true;
}

FlightLogHeader parseHeader(Decoder& d) {
  const std::span<const std::uint8_t> head = d.span(0, std::min(d.left(), kFlightLogMagic.size()));
  if (!startsWith(head, kFlightLogMagic)) {
    d.fail("bad magic " + quotedBytes(head) + " at byte 0 (expected \"FFCLOG01\", a funnelfc flight log)");
  }
  d.need(kFlightLogMagic.size(), "header", "magic");
  d.skip(kFlightLogMagic.size());
  const std::uint32_t version = d.u32("header", "version");
  if (version != kFlightLogVersion) {
    d.fail("field 'version': value " + std::to_string(version) + " is not supported (expected " +
           std::to_string(kFlightLogVersion) + ")");
  }
  const std::uint32_t record_bytes = d.u32("header", "record_bytes");
  if (record_bytes != kRecordBytes) {
    d.fail("field 'record_bytes': value " + std::to_string(record_bytes) + " is not supported (expected " +
           std::to_string(kRecordBytes) + " in version " + std::to_string(kFlightLogVersion) + ")");
  }
  FlightLogHeader h;
  h.scenario = d.text("header", "scenario");
  h.rate_hz = d.u32("header", "rate_hz");
  h.position_divider = d.u32("header", "position_divider");
  h.switching = d.text("header", "switching");
  h.config_fingerprint = d.u64("header", "config_fingerprint");
  h.arming_time_us = d.u64("header", "arming_time_us");
  d.sample(h.arming_sample, "header", "arming_sample");
  const std::uint32_t computed = crc32(d.span(0, d.pos()));
  const std::uint32_t stored = d.u32("header", "header_crc");
  if (stored != computed) {
    d.fail("header CRC mismatch: stored " + hex(stored, 8) + ", computed " + hex(computed, 8) +
           " (expected equal; the header is corrupt)");
  }
  return h;
}

FlightLogRecord parseRecord(Decoder& d, std::size_t index) {
  const std::size_t at = d.pos();
  const std::string where = "record " + std::to_string(index) + " at byte " + std::to_string(at);
  const std::uint32_t computed = crc32(d.span(at, kRecordPayloadBytes));
  d.need(kRecordPayloadBytes, "record", "timestamp_us");
  hal::TelemetrySnapshot s{};
  const protocol::ReadResult read =
      protocol::readTelemetry<hal::telemetry::kLog>(d.span(at, kRecordPayloadBytes).data(), s);
  d.skip(read.bytes);
  const auto mode = static_cast<std::uint8_t>(s.mode);
  const auto reason = static_cast<std::uint8_t>(s.failsafe_reason);
  const std::uint32_t stored = d.u32("record", "crc");
  if (stored != computed) {
    d.fail("CRC mismatch in " + where + ": stored " + hex(stored, 8) + ", computed " + hex(computed, 8) +
           " (expected equal; the record is corrupt)");
  }
  // A valid CRC over invalid values means a writer bug, not a disk error; refuse it all the same.
  if (mode > kMaxMode) {
    d.fail(where + ": field 'mode' value " + std::to_string(mode) + " is not allowed (expected 0..2)");
  }
  if (reason > kMaxReason) {
    d.fail(where + ": field 'failsafe_reason' value " + std::to_string(reason) + " is not allowed (expected 0..5)");
  }
  if (!read.padding_zero) {
    d.fail(where + ": a reserved (padding) byte is not zero (expected 0)");
  }
  return recordFromSnapshot(s);
}

/// Parses the trailer at the decoder's position and checks it against what was read before it.
void parseTrailer(Decoder& d, std::uint32_t header_crc, std::uint32_t records_crc, std::size_t count) {
  const std::size_t at = d.pos();
  const std::uint32_t computed = crc32(d.span(at, kTrailerBytes - 4));
  d.skip(kFlightLogTrailerTag.size());
  const std::uint64_t stored_count = d.u64("trailer", "record_count");
  const std::uint32_t stored_header_crc = d.u32("trailer", "header_crc");
  const std::uint32_t stored_records_crc = d.u32("trailer", "records_crc");
  const std::uint32_t stored = d.u32("trailer", "trailer_crc");
  const std::string where = "trailer at byte " + std::to_string(at);
  if (stored != computed) {
    d.fail(where + ": CRC mismatch: stored " + hex(stored, 8) + ", computed " + hex(computed, 8) +
           " (expected equal; the trailer is corrupt)");
  }
  if (stored_count != count) {
    d.fail("record count mismatch: the " + where + " says " + std::to_string(stored_count) + ", the file holds " +
           std::to_string(count) + " (expected equal; records are missing or were added)");
  }
  if (stored_header_crc != header_crc) {
    d.fail(where + ": field 'header_crc' value " + hex(stored_header_crc, 8) + " does not match the header's " +
           hex(header_crc, 8) + " (expected the trailer of this log)");
  }
  if (stored_records_crc != records_crc) {
    d.fail(where + ": field 'records_crc' value " + hex(stored_records_crc, 8) + " does not match the records' " +
           hex(records_crc, 8) + " (expected the records in the order they were written)");
  }
  if (d.left() != 0) {
    d.fail(std::to_string(d.left()) + " bytes of trailing garbage at byte " + std::to_string(d.pos()) +
           " (expected the file to end after the trailer)");
  }
}

const char* modeName(hal::TaskMode m) {
  switch (m) {
    case hal::TaskMode::Disarmed:
      return "Disarmed";
    case hal::TaskMode::Armed:
      return "Armed";
    case hal::TaskMode::Failsafe:
      return "Failsafe";
  }
  return "?";
}

const char* reasonName(hal::FailsafeReason r) {
  switch (r) {
    case hal::FailsafeReason::None:
      return "None";
    case hal::FailsafeReason::SensorMissing:
      return "SensorMissing";
    case hal::FailsafeReason::SensorNonFinite:
      return "SensorNonFinite";
    case hal::FailsafeReason::SensorOutOfRange:
      return "SensorOutOfRange";
    case hal::FailsafeReason::SensorStale:
      return "SensorStale";
    case hal::FailsafeReason::OutputNonFinite:
      return "OutputNonFinite";
  }
  return "?";
}

const char* taskErrorName(task::TaskError e) {
  switch (e) {
    case task::TaskError::None:
      return "None";
    case task::TaskError::InvalidRate:
      return "InvalidRate";
    case task::TaskError::InvalidDivider:
      return "InvalidDivider";
    case task::TaskError::InvalidConfig:
      return "InvalidConfig";
    case task::TaskError::NotDisarmed:
      return "NotDisarmed";
    case task::TaskError::SensorUnavailable:
      return "SensorUnavailable";
    case task::TaskError::NonFiniteInput:
      return "NonFiniteInput";
    case task::TaskError::InputOutOfRange:
      return "InputOutOfRange";
    case task::TaskError::InitialErrorOutsideFunnel:
      return "InitialErrorOutsideFunnel";
  }
  return "?";
}

template <class E>
std::string showEnum(E value, const char* name) {
  return std::to_string(static_cast<unsigned>(value)) + " (" + name + ")";
}

bool sameBits(const hal::SensorSnapshot& a, const hal::SensorSnapshot& b) {
  auto same = [](const std::array<float, 3>& x, const std::array<float, 3>& y) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (std::bit_cast<std::uint32_t>(x[i]) != std::bit_cast<std::uint32_t>(y[i])) {
        return false;
      }
    }
    return true;
  };
  return a.timestamp_us == b.timestamp_us && same(a.position_m, b.position_m) &&
         same(a.velocity_m_s, b.velocity_m_s) && same(a.attitude_rad, b.attitude_rad) &&
         same(a.attitude_rate_rad_s, b.attitude_rate_rad_s);
}

/// The sample that makes the task leave Armed with @p reason at @p now_us, when one exists.
void provokeFailsafe(hal::host::SampleSensors& sensors, const FlightLogRecord& record, hal::FailsafeReason reason,
                     const task::TaskConfig& config, std::uint64_t now_us) {
  hal::SensorSnapshot sample = record.sample;
  sample.timestamp_us = now_us;
  switch (reason) {
    case hal::FailsafeReason::SensorMissing:
      sensors.clear();
      return;
    case hal::FailsafeReason::SensorNonFinite:
      sample.position_m[0] = std::numeric_limits<float>::quiet_NaN();
      break;
    case hal::FailsafeReason::SensorOutOfRange:
      sample.position_m[0] = std::numeric_limits<float>::max();  // finite, beyond any finite limit
      break;
    case hal::FailsafeReason::SensorStale: {
      const std::uint64_t timeout = config.sensor_limits.stale_timeout_us != 0U
                                        ? config.sensor_limits.stale_timeout_us
                                        : task::periodUs(config.rate_hz);
      sample.timestamp_us = now_us >= timeout ? now_us - timeout : 0U;
      break;
    }
    case hal::FailsafeReason::None:
    case hal::FailsafeReason::OutputNonFinite:
    default:
      sample = record.sample;  // cannot be recreated from the log: as recorded
      break;
  }
  sensors.set(sample);
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  return crcUpdate(kCrcInit, bytes.data(), bytes.size()) ^ kCrcInit;
}

FlightLogRecord recordFromSnapshot(const hal::TelemetrySnapshot& s) {
  FlightLogRecord r;
  r.timestamp_us = s.timestamp_us;
  r.step = s.step;
  r.time_s = s.time_s;
  r.mode = s.mode;
  r.failsafe_reason = s.failsafe_reason;
  r.sample.timestamp_us = s.sample_timestamp_us;
  r.sample.position_m = s.position_m;
  r.sample.velocity_m_s = s.velocity_m_s;
  r.sample.attitude_rad = s.attitude_rad;
  r.sample.attitude_rate_rad_s = s.attitude_rate_rad_s;
  r.motors = s.motors;
  return r;
}

bool sameBits(const FlightLogRecord& a, const FlightLogRecord& b) {
  std::vector<std::uint8_t> x;
  std::vector<std::uint8_t> y;
  encodePayload(a, x);
  encodePayload(b, y);
  return x == y;
}

bool sameBits(const FlightLogHeader& a, const FlightLogHeader& b) {
  return a.scenario == b.scenario && a.rate_hz == b.rate_hz && a.position_divider == b.position_divider &&
         a.switching == b.switching && a.config_fingerprint == b.config_fingerprint &&
         a.arming_time_us == b.arming_time_us && sameBits(a.arming_sample, b.arming_sample);
}

std::uint64_t configFingerprint(const task::TaskConfig& c) {
  Fingerprint f;
  f.tag("funnelfc.TaskConfig.v1");
  const control::ControllerConfig& cc = c.controller;
  f.tag("vehicle");
  f.f32(cc.vehicle.mass_kg);
  f.f32(cc.vehicle.gravity);
  f.vec3(cc.vehicle.inertia);
  f.vec3(cc.vehicle.linear_drag);
  f.vec3(cc.vehicle.angular_drag);
  f.tag("mixer");
  f.f32(cc.mixer.arm_m);
  f.f32(cc.mixer.thrust_coeff);
  f.f32(cc.mixer.drag_torque_coeff);
  f.f32(cc.mixer.omega_min);
  f.f32(cc.mixer.omega_max);
  for (const float e : cc.mixer.efficiency) {
    f.f32(e);
  }
  f.tag("limits");
  f.vec3(cc.limits.accel_max);
  f.vec3(cc.limits.torque_max);
  f.f32(cc.limits.tilt_max_rad);
  f.f32(cc.limits.min_vertical_accel);
  f.tag("gains");
  for (const control::ChannelGains& g : cc.gains) {
    f.f32(g.funnel.delta0);
    f.f32(g.funnel.delta_inf);
    f.f32(g.funnel.rate);
    f.f32(g.alpha);
    f.f32(g.beta);
    f.f32(g.gamma);
    f.f32(g.k_s);
    f.f32(g.k_robust);
    f.f32(g.boundary);
  }
  f.tag("settings");
  f.u8(static_cast<std::uint8_t>(cc.settings.switching));
  f.f32(cc.settings.epsilon);
  f.f32(cc.settings.funnel_guard);
  f.f32(cc.settings.recovery_ratio);
  f.u8(cc.settings.widen_initial_funnel ? 1U : 0U);
  f.tag("filter");
  f.f32(cc.filter_natural_frequency);
  f.f32(cc.filter_damping);
  f.tag("trajectory");
  for (const control::AxisTrajectory& a : c.trajectory.axes) {
    f.f32(a.offset);
    f.f32(a.slope);
    f.f32(a.amplitude);
    f.f32(a.omega);
    f.f32(a.phase);
  }
  f.tag("task");
  f.u32(c.rate_hz);
  f.u32(c.position_divider);
  f.tag("sensor_limits");
  f.f32(c.sensor_limits.max_position_m);
  f.f32(c.sensor_limits.max_speed_m_s);
  f.f32(c.sensor_limits.max_tilt_rad);
  f.f32(c.sensor_limits.max_rate_rad_s);
  f.u32(c.sensor_limits.stale_timeout_us);
  return f.value();
}

std::uint64_t hashRecords(std::span<const FlightLogRecord> records) {
  std::uint64_t h = kFnvOffset;
  std::vector<std::uint8_t> bytes;
  bytes.reserve(kRecordPayloadBytes);
  for (const FlightLogRecord& r : records) {
    bytes.clear();
    encodePayload(r, bytes);
    h = fnvUpdate(h, bytes.data(), bytes.size());
  }
  return h;
}

FlightLogWriter::~FlightLogWriter() { abandon(); }

void FlightLogWriter::abandon() {
  if (file_ != nullptr) {
    (void)flush();  // what was appended stays readable for a post-mortem; the missing trailer marks it incomplete
    std::fclose(file_);
    file_ = nullptr;
  }
}

bool FlightLogWriter::open(const std::filesystem::path& path, const FlightLogHeader& header) {
  if (file_ != nullptr || header.scenario.size() > kMaxTextBytes || header.switching.size() > kMaxTextBytes) {
    return false;
  }
  path_ = path;
  partial_ = path;
  partial_ += ".partial";
  std::error_code ignored;
  std::filesystem::remove(path_, ignored);  // an earlier run's log must not pass for this one's
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) {
    return false;
  }
  // Touched once here, so that the pages are in place before the first record (not faulted in one by one as
  // the run appends).
  buffer_.assign(kWriteBufferBytes + kRecordBytes, 0);
  buffer_.clear();
  count_ = 0;
  hash_ = kFnvOffset;
  records_crc_state_ = kCrcInit;
  failed_ = false;
  const std::vector<std::uint8_t> head = encodeHeader(header);
  header_crc_ = crc32(std::span(head).first(head.size() - 4));  // the header ends with this CRC
  return put(head.data(), head.size());
}

bool FlightLogWriter::append(const FlightLogRecord& record) { return append(snapshotFromRecord(record)); }

bool FlightLogWriter::append(const hal::TelemetrySnapshot& snapshot) {
  if (file_ == nullptr || failed_) {
    return false;
  }
  // Encoded in place at the end of the buffer: no allocation per step (the buffer's capacity covers a record
  // more than the flush threshold).
  const std::size_t at = buffer_.size();
  buffer_.resize(at + kRecordBytes);
  std::uint8_t* bytes = buffer_.data() + at;
  encodePayload(snapshot, bytes);
  const std::uint32_t crc = crcUpdate(kCrcInit, bytes, kRecordPayloadBytes) ^ kCrcInit;
  hash_ = fnvUpdate(hash_, bytes, kRecordPayloadBytes);
  RecordEncoder(bytes + kRecordPayloadBytes).u32(crc);
  records_crc_state_ = crcUpdate(records_crc_state_, bytes + kRecordPayloadBytes, 4);
  ++count_;
  return buffer_.size() < kWriteBufferBytes || flush();
}

bool FlightLogWriter::put(const std::uint8_t* bytes, std::size_t size) {
  buffer_.insert(buffer_.end(), bytes, bytes + size);
  return buffer_.size() < kWriteBufferBytes || flush();
}

bool FlightLogWriter::flush() {
  if (!buffer_.empty() && !failed_) {
    failed_ = std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size();
  }
  buffer_.clear();
  return !failed_;
}

bool FlightLogWriter::close() {
  if (file_ == nullptr) {
    return false;
  }
  const std::vector<std::uint8_t> trailer = encodeTrailer(count_, header_crc_, records_crc_state_ ^ kCrcInit);
  bool ok = !failed_ && put(trailer.data(), trailer.size()) && flush();
  ok = std::fflush(file_) == 0 && ok;
  ok = std::fclose(file_) == 0 && ok;
  file_ = nullptr;
  if (!ok) {
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  return !ec;
}

std::vector<std::uint8_t> serializeFlightLog(const FlightLog& log) {
  std::vector<std::uint8_t> out = encodeHeader(log.header);
  const std::uint32_t header_crc = crc32(std::span(out).first(out.size() - 4));
  out.reserve(out.size() + log.records.size() * kRecordBytes + kTrailerBytes);
  std::uint32_t records_crc = kCrcInit;
  for (const FlightLogRecord& r : log.records) {
    const std::size_t at = out.size();
    encodePayload(r, out);
    Encoder(out).u32(crc32(std::span(out).subspan(at, kRecordPayloadBytes)));
    records_crc = crcUpdate(records_crc, out.data() + at + kRecordPayloadBytes, 4);
  }
  const std::vector<std::uint8_t> trailer = encodeTrailer(log.records.size(), header_crc, records_crc ^ kCrcInit);
  out.insert(out.end(), trailer.begin(), trailer.end());
  return out;
}

bool writeFlightLog(const std::filesystem::path& path, const FlightLog& log) {
  const std::vector<std::uint8_t> bytes = serializeFlightLog(log);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  return static_cast<bool>(out);
}

FlightLog parseFlightLog(std::span<const std::uint8_t> bytes, const std::string& source) {
  Decoder d(bytes, source);
  if (bytes.empty()) {
    d.fail("empty file (expected a funnelfc flight log starting with \"FFCLOG01\")");
  }
  FlightLog log;
  log.header = parseHeader(d);
  const std::uint32_t header_crc = crc32(bytes.first(d.pos() - 4));
  log.records.reserve(d.left() / kRecordBytes);
  std::uint32_t records_crc = kCrcInit;
  std::uint64_t previous_us = log.header.arming_time_us;
  for (;;) {
    const std::span<const std::uint8_t> rest = bytes.subspan(d.pos());
    const bool trailer_tag = startsWith(rest, kFlightLogTrailerTag);
    if (rest.size() >= kTrailerBytes && trailer_tag) {
      parseTrailer(d, header_crc, records_crc ^ kCrcInit, log.records.size());
      return log;
    }
    if (rest.empty()) {
      d.fail("no trailer at byte " + std::to_string(d.pos()) + " after " + std::to_string(log.records.size()) +
             " records (expected the " + std::to_string(kTrailerBytes) +
             "-byte trailer \"FFCEND01\" that close() writes; the log is truncated or was not closed)");
    }
    if (trailer_tag) {
      d.fail("truncated trailer at byte " + std::to_string(d.pos()) + ": " + std::to_string(rest.size()) + " of " +
             std::to_string(kTrailerBytes) + " bytes (expected a complete trailer)");
    }
    if (rest.size() < kRecordBytes) {
      d.fail("truncated record " + std::to_string(log.records.size()) + " at byte " + std::to_string(d.pos()) + ": " +
             std::to_string(rest.size()) + " of " + std::to_string(kRecordBytes) +
             " bytes (expected whole records followed by the trailer)");
    }
    const std::size_t at = d.pos();
    FlightLogRecord r = parseRecord(d, log.records.size());
    if (r.timestamp_us < previous_us) {
      d.fail("record " + std::to_string(log.records.size()) + " at byte " + std::to_string(at) +
             ": field 'timestamp_us' value " + std::to_string(r.timestamp_us) + " is before " +
             std::to_string(previous_us) + " (expected clock times that never go back, from arming_time_us on)");
    }
    previous_us = r.timestamp_us;
    records_crc = crcUpdate(records_crc, bytes.data() + at + kRecordPayloadBytes, 4);
    log.records.push_back(r);
  }
}

FlightLog readFlightLog(const std::filesystem::path& file) {
  const std::string name = printable(file.string());
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(st)) {
    throw ConfigError(name + ": cannot open (" + (ec ? ec.message() : std::string("no such file")) +
                      "; expected a flight log file)");
  }
  if (std::filesystem::is_directory(st)) {
    throw ConfigError(name + ": is a directory (expected a flight log file, e.g. <run folder>/flight_log.bin)");
  }
  if (!std::filesystem::is_regular_file(st)) {
    throw ConfigError(name + ": is not a regular file (expected a flight log file)");
  }
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) {
    throw ConfigError(name + ": cannot read its size (" + ec.message() + ")");
  }
  if (size > kMaxFlightLogBytes) {
    throw ConfigError(name + ": size " + std::to_string(size) + " bytes is not allowed (expected at most " +
                      std::to_string(kMaxFlightLogBytes) + " bytes)");
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw ConfigError(name + ": cannot open (permission denied or unreadable; expected a readable flight log)");
  }
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) {
    throw ConfigError(name + ": read " + std::to_string(in.gcount()) + " of " + std::to_string(size) +
                      " bytes (expected the whole file; it changed while being read?)");
  }
  return parseFlightLog(bytes, file.string());
}

std::optional<std::string> headerMismatch(const FlightLogHeader& h, const std::string& scenario_name,
                                          const task::TaskConfig& config) {
  auto differs = [](const char* field, const std::string& log, const std::string& cfg, const char* expected) {
    return std::string("field '") + field + "': the log has " + log + ", the configuration has " + cfg +
           " (expected " + expected + ")";
  };
  auto quoted = [](const std::string& s) { return '"' + printable(s) + '"'; };
  if (h.scenario != scenario_name) {
    return differs("scenario", quoted(h.scenario), quoted(scenario_name), "the scenario the log was recorded with");
  }
  if (h.rate_hz != config.rate_hz) {
    return differs("rate_hz", std::to_string(h.rate_hz), std::to_string(config.rate_hz),
                   "the control rate the log was recorded with; see --rate-hz");
  }
  if (h.position_divider != config.position_divider) {
    return differs("position_divider", std::to_string(h.position_divider), std::to_string(config.position_divider),
                   "the position-loop divider the log was recorded with; see --position-divider");
  }
  const std::string switching = switchingName(config.controller.settings.switching);
  if (h.switching != switching) {
    return differs("switching", quoted(h.switching), quoted(switching),
                   "the switching the log was recorded with; see --switching");
  }
  const std::uint64_t fingerprint = configFingerprint(config);
  if (h.config_fingerprint != fingerprint) {
    return differs("config_fingerprint", hex(h.config_fingerprint, 16), hex(fingerprint, 16),
                   "the configuration the log was recorded with: same board, gains, limits and scenario overrides");
  }
  return std::nullopt;
}

std::string showBits(float value) {
  return hex(std::bit_cast<std::uint32_t>(value), 8) + " (" + showNumber(value) + ")";
}

ReplayResult replayFlightLog(const task::TaskConfig& config, const FlightLog& log) {
  using Board = hal::host::LockstepBoard<hal::host::NullTelemetry>;
  hal::host::NullTelemetry sink;
  Board board(sink);
  task::ControlTask<Board> control_task(board);
  ReplayResult result;
  auto refuse = [&](const char* field, task::TaskError error) {
    result.mismatches = 1;
    result.first = ReplayMismatch{0, log.header.arming_time_us, field, "None", taskErrorName(error)};
    return result;
  };
  if (const task::TaskError e = control_task.configure(config); e != task::TaskError::None) {
    return refuse("configure", e);
  }
  board.clock().setUs(log.header.arming_time_us);
  board.sensors().set(log.header.arming_sample);
  if (const task::TaskError e = control_task.arm(); e != task::TaskError::None) {
    return refuse("arm", e);
  }

  for (std::size_t k = 0; k < log.records.size(); ++k) {
    const FlightLogRecord& rec = log.records[k];
    board.clock().setUs(rec.timestamp_us);
    if (control_task.mode() == hal::TaskMode::Armed && rec.mode == hal::TaskMode::Failsafe) {
      provokeFailsafe(board.sensors(), rec, rec.failsafe_reason, config, rec.timestamp_us);
    } else {
      board.sensors().set(rec.sample);
    }
    const std::uint64_t writes = board.motors().writes();
    control_task.step();
    ++result.steps;

    const hal::TelemetrySnapshot& snap = control_task.snapshot();
    const hal::MotorCommand& out = board.motors().latest();
    std::optional<ReplayMismatch> diff;
    auto note = [&](std::string field, std::string recorded, std::string replayed) {
      if (!diff) {
        diff = ReplayMismatch{k, rec.timestamp_us, std::move(field), std::move(recorded), std::move(replayed)};
      }
    };
    if (board.motors().writes() == writes) {
      note("motors", "written", "not written");
    }
    if (snap.mode != rec.mode) {
      note("mode", showEnum(rec.mode, modeName(rec.mode)), showEnum(snap.mode, modeName(snap.mode)));
    }
    if (snap.failsafe_reason != rec.failsafe_reason) {
      note("failsafe_reason", showEnum(rec.failsafe_reason, reasonName(rec.failsafe_reason)),
           showEnum(snap.failsafe_reason, reasonName(snap.failsafe_reason)));
    }
    if (std::bit_cast<std::uint32_t>(snap.time_s) != std::bit_cast<std::uint32_t>(rec.time_s)) {
      note("time_s", showBits(rec.time_s), showBits(snap.time_s));
    }
    auto compare = [&](const char* name, const std::array<float, hal::kMotorCount>& recorded,
                       const std::array<float, hal::kMotorCount>& replayed) {
      for (std::size_t i = 0; i < hal::kMotorCount; ++i) {
        if (std::bit_cast<std::uint32_t>(recorded[i]) != std::bit_cast<std::uint32_t>(replayed[i])) {
          note(std::string("motors.") + name + "[" + std::to_string(i) + "]", showBits(recorded[i]),
               showBits(replayed[i]));
        }
      }
    };
    compare("rotor_speed_rad_s", rec.motors.rotor_speed_rad_s, out.rotor_speed_rad_s);
    compare("normalized", rec.motors.normalized, out.normalized);
    if (diff) {
      ++result.mismatches;
      if (!result.first) {
        result.first = std::move(diff);
      }
    }
  }
  return result;
}

}  // namespace funnelfc::sim
