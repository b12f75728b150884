// libFuzzer harness: the flight log reader (sim::parseFlightLog) and the replay (sim::replayFlightLog).
//
// Every input is used twice:
//  1. as a file's bytes (a ULog file): parseFlightLog either refuses them with sim::ConfigError (one line) or
//     returns a log; a log it returns serializes to a file that reads back as the same log, and is replayed
//     through the paper scenario's configuration;
//  2. as the values of a log (header fields, then records of any sample, mode and motor bits; timestamps kept
//     rising, the one rule ULog and the format have for values), which the writer serializes: the reader must take
//     back exactly what was written, and the replay must get through it. The CRCs that stop the fuzzer in (1) are
//     the writer's here, so the replay sees arbitrary samples (NaN, infinities, implausible values, failsafe
//     entries the replay has to recreate).
// Anything but ConfigError escaping, a sanitizer report or a broken round trip is a finding.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/replay.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "fuzz_support.hpp"

namespace {

namespace fuzz = funnelfc::fuzz;
namespace sim = funnelfc::sim;
namespace hal = funnelfc::hal;

/// Longest structured log: enough steps to leave arming far behind, few enough to keep an input fast.
constexpr std::size_t kMaxStructuredRecords = 256;
constexpr std::uint8_t kModes = 3;  // hal::TaskMode: Disarmed, Armed, Failsafe
constexpr std::uint8_t kFailsafeReasons = static_cast<std::uint8_t>(hal::kLastFailsafeReason) + 1U;
constexpr std::size_t kMaxNameBytes = 16;

const sim::Scenario& paper() {
  static const sim::Scenario scenario =
      sim::loadScenario(std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml");
  return scenario;
}

/// The paper configuration with the log's switching, when the header names one: what funnel-replay would fly.
funnelfc::task::TaskConfig configFor(const sim::FlightLogHeader& header) {
  funnelfc::task::TaskConfig config = paper().task;
  try {
    config.controller.settings.switching = sim::parseSwitching(header.switching, "switching");
  } catch (const sim::ConfigError&) {
    // not a switching name: the paper's own
  }
  return config;
}

void replay(const sim::FlightLog& log) {
  (void)sim::headerMismatch(log.header, paper().name, paper().task);
  const sim::ReplayResult result = sim::replayFlightLog(configFor(log.header), log);
  if (result.steps > log.records.size() || result.mismatches > log.records.size() + 1) {
    fuzz::finding("replayFlightLog counted more steps or mismatches than the log has records");
  }
  if ((result.mismatches == 0) != !result.first.has_value()) {
    fuzz::finding("replayFlightLog's mismatch count and its first mismatch disagree");
  }
}

hal::SensorSnapshot sampleFrom(fuzz::ByteReader& in, std::uint64_t timestamp_us) {
  hal::SensorSnapshot s{};
  s.timestamp_us = timestamp_us;
  for (auto* field : {&s.position_m, &s.velocity_m_s, &s.attitude_rad, &s.attitude_rate_rad_s}) {
    for (float& v : *field) {
      v = in.f32();
    }
  }
  return s;
}

std::string textFrom(fuzz::ByteReader& in) {
  const std::span<const std::uint8_t> bytes = in.take(in.u8() % (kMaxNameBytes + 1));
  return {bytes.begin(), bytes.end()};
}

sim::FlightLog structuredLog(fuzz::ByteReader& in) {
  static constexpr const char* kSwitching[] = {"sat", "sign", "tanh"};
  sim::FlightLog log;
  sim::FlightLogHeader& h = log.header;
  h.scenario = textFrom(in);
  const std::uint8_t choice = in.u8();
  h.switching = choice < 3 ? kSwitching[choice] : textFrom(in);
  h.rate_hz = in.u8() < 128 ? paper().task.rate_hz : in.u32();
  h.position_divider = in.u8() % 4;
  h.config_fingerprint = in.u64();
  h.arming_time_us = in.u32();
  const bool arming_sample_is_paper = (in.u8() & 1U) == 0;
  h.arming_sample = sampleFrom(in, h.arming_time_us);
  if (arming_sample_is_paper) {
    h.arming_sample = {};  // at rest at the origin, as the paper run starts: replay gets past arm()
    h.arming_sample.timestamp_us = h.arming_time_us;
  }
  std::uint64_t now_us = h.arming_time_us;
  std::uint32_t step = 0;
  while (in.left() > 0 && log.records.size() < kMaxStructuredRecords) {
    sim::FlightLogRecord r;
    now_us += 1U + in.u16();  // the one value rule: ULog's timestamps rise per topic
    r.timestamp_us = now_us;
    r.step = (in.u8() & 1U) != 0 ? in.u32() : ++step;
    r.time_s = in.f32();
    r.mode = static_cast<hal::TaskMode>(in.u8() % kModes);
    r.failsafe_reason = static_cast<hal::FailsafeReason>(in.u8() % kFailsafeReasons);
    r.sample = sampleFrom(in, now_us - in.u8());
    for (auto* field : {&r.motors.rotor_speed_rad_s, &r.motors.normalized}) {
      for (float& v : *field) {
        v = in.f32();
      }
    }
    log.records.push_back(r);
  }
  return log;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  (void)paper();  // a broken paper scenario fails here, once, not as a finding of every input
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);

  // 1. The bytes as a file.
  try {
    const sim::FlightLog log = sim::parseFlightLog(bytes, "fuzz.ulg");
    const sim::FlightLog again = sim::parseFlightLog(sim::serializeFlightLog(log), "again.ulg");
    if (!sim::sameBits(again.header, log.header) || sim::hashRecords(again.records) != sim::hashRecords(log.records)) {
      fuzz::finding("a log parseFlightLog accepted does not serialize back to the same log");
    }
    replay(log);
  } catch (const sim::ConfigError&) {
    // The documented error: one line naming what is wrong and where.
  }

  // 2. The bytes as the values of a log, written by the writer.
  fuzz::ByteReader in(bytes);
  const sim::FlightLog written = structuredLog(in);
  const std::vector<std::uint8_t> file = sim::serializeFlightLog(written);
  sim::FlightLog read;
  try {
    read = sim::parseFlightLog(file, "written.ulg");
  } catch (const sim::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::finding("parseFlightLog refuses a log that serializeFlightLog wrote");
  }
  if (!sim::sameBits(read.header, written.header) || read.records.size() != written.records.size()) {
    fuzz::finding("parseFlightLog reads another header or record count than serializeFlightLog wrote");
  }
  for (std::size_t i = 0; i < read.records.size(); ++i) {
    if (!sim::sameBits(read.records[i], written.records[i])) {
      fuzz::finding("parseFlightLog reads another record than serializeFlightLog wrote");
    }
  }
  replay(read);
  return 0;
}
