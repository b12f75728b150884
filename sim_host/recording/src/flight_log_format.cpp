#include "funnelfc/sim/flight_log.hpp"

#include <bit>
#include <fstream>
#include <system_error>

#include "flight_log_codec.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/fnv1a.hpp"
#include "funnelfc/text/printable.hpp"
#include "funnelfc/ulog/reader.hpp"
#include "replay_topics.hpp"

#ifndef FUNNELFC_VERSION
#error "FUNNELFC_VERSION: the build defines it (the project's version)"
#endif

namespace funnelfc::sim {
namespace {

using namespace detail;  // the codec shared with the writer, the replay topics and the records' hash

bool sameBits(const hal::SensorSnapshot& a, const hal::SensorSnapshot& b) {
  auto same = [](const std::array<float, 3>& x, const std::array<float, 3>& y) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (std::bit_cast<std::uint32_t>(x[i]) != std::bit_cast<std::uint32_t>(y[i])) {
        return false;
      }
    }
    return true;
  };
  return a.timestamp_us == b.timestamp_us && same(a.position_m, b.position_m) && same(a.velocity_m_s, b.velocity_m_s) &&
         same(a.attitude_rad, b.attitude_rad) && same(a.attitude_rate_rad_s, b.attitude_rate_rad_s);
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
  r.imu = s.imu;
  r.fix = s.fix;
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
         a.arming_time_us == b.arming_time_us && sameBits(a.arming_sample, b.arming_sample) &&
         replayHeaderPayload(a) == replayHeaderPayload(b);  // the raw arming records, bit for bit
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

std::vector<std::uint8_t> serializeFlightLog(const FlightLog& log) {
  ulog::Writer writer;
  writer.begin(log.header.arming_time_us);
  ReplayTopics replay;
  replay.define(writer, log.header);
  writer.info("sys_name", "funnelfc");
  writer.info("ver_sw", FUNNELFC_VERSION);
  writer.info("ver_hw", "flight log");
  replay.begin(writer);
  for (const FlightLogRecord& r : log.records) {
    (void)replay.record(writer, snapshotFromRecord(r));  // a record whose clock does not rise is left out
  }
  replay.end(writer);
  (void)writer.close();
  return writer.memory();
}

bool writeFlightLog(const std::filesystem::path& path, const FlightLog& log) {
  const std::vector<std::uint8_t> bytes = serializeFlightLog(log);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  return static_cast<bool>(out);
}

FlightLog parseFlightLog(std::span<const std::uint8_t> bytes, const std::string& source) {
  if (bytes.empty()) {
    throw ConfigError(printable(source) + ": empty file (expected a funnelfc flight.ulg, PX4's ULog)");
  }
  ulog::Log log = [&] {
    try {
      return ulog::parse(bytes, isReplayTopic);
    } catch (const ulog::FormatError& e) {
      throw ConfigError(printable(source) + ": " + printable(e.what()) +
                        " (expected a complete flight.ulg, PX4's ULog)");
    }
  }();
  return decodeReplay(log, source);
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
    throw ConfigError(name + ": is a directory (expected a flight log file, e.g. <run folder>/flight.ulg)");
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

}  // namespace funnelfc::sim
