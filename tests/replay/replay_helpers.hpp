#pragma once
/// @file
/// Test helpers for the flight log: synthetic snapshots, a small lockstep recorder that runs the control task
/// against the plant the way the SITL runner does and logs every step into a flight.ulg, the layout and byte
/// patching of a serialized log, and a runner for the command-line tools.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "../common/cli_tool.hpp"
#include "../sim/scenario_files.hpp"
#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/sim/config_fingerprint.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/flight_ulog.hpp"
#include "funnelfc/sim/plant.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::test {

inline constexpr std::uint64_t kPeriodUs = 1000;  // the paper scenario's 1 kHz

/// A sample of the vehicle at rest at the origin, level (the paper scenario's start).
inline hal::SensorSnapshot restSample(std::uint64_t timestamp_us) {
  hal::SensorSnapshot s{};
  s.timestamp_us = timestamp_us;
  return s;
}

inline sim::FlightLogHeader headerFor(const std::string& scenario, const task::TaskConfig& config) {
  sim::FlightLogHeader h;
  h.scenario = scenario;
  h.rate_hz = config.rate_hz;
  h.position_divider = config.position_divider;
  h.switching = sim::switchingName(config.controller.settings.switching);
  h.config_fingerprint = sim::configFingerprint(config);
  h.arming_sample = restSample(0);
  h.arming_time_us = 0;
  return h;
}

/// What the recorder may do to the sample of one step before the task reads it.
struct SampleEdit {
  bool missing = false;  ///< no sample this period
  hal::SensorSnapshot sample{};
};
using SampleHook = std::function<void(std::size_t step, SampleEdit& edit)>;

/// Runs @p config on the plant of @p scenario for @p steps periods in lockstep time (clock k·period, sample
/// timestamped now, as the SITL runner does) and logs the arming sample and every snapshot into @p file, a
/// flight.ulg written as the run recorder writes it. Returns the log as read back from the file.
inline sim::FlightLog recordRun(const sim::Scenario& scenario, const task::TaskConfig& config, std::size_t steps,
                                const std::filesystem::path& file, const SampleHook& hook = {}) {
  using Board = hal::host::LockstepBoard<hal::host::NullTelemetry>;
  hal::host::NullTelemetry sink;
  Board board(sink);
  task::ControlTask<Board> control_task(board);
  EXPECT_EQ(control_task.configure(config), task::TaskError::None);
  sim::Plant plant(scenario.plant, scenario.initial);
  board.clock().setUs(0);
  const hal::SensorSnapshot arming = sim::sampleFromPlant(plant.state(), 0);
  board.sensors().set(arming);
  EXPECT_EQ(control_task.arm(), task::TaskError::None);

  sim::FlightLogHeader header = headerFor(scenario.name, config);
  header.arming_sample = arming;
  sim::FlightUlogInfo info = sim::flightUlogInfo(config, scenario.name, "SITL");
  info.replay = header;
  sim::FlightUlog writer(file.string());
  const std::uint64_t period_us = task::periodUs(config.rate_hz);
  const double period_s = static_cast<double>(period_us) * 1e-6;
  const sim::PlantEnvironment env{};
  for (std::size_t k = 0; k < steps; ++k) {
    const std::uint64_t now_us = k * period_us;
    board.clock().setUs(now_us);
    SampleEdit edit{false, sim::sampleFromPlant(plant.state(), now_us)};
    if (hook) {
      hook(k, edit);
    }
    if (edit.missing) {
      board.sensors().clear();
    } else {
      board.sensors().set(edit.sample);
    }
    control_task.step();
    if (!writer.started()) {
      writer.start(info, control_task.snapshot().timestamp_us);
    }
    writer.write(control_task.snapshot(), sim::PlantTruth{});
    const hal::MotorCommand& cmd = board.motors().latest();
    const sim::RotorArray omega = {cmd.rotor_speed_rad_s[0], cmd.rotor_speed_rad_s[1], cmd.rotor_speed_rad_s[2],
                                   cmd.rotor_speed_rad_s[3]};
    plant.step(omega, static_cast<double>(now_us) * 1e-6, period_s, scenario.plant_substeps, env);
  }
  if (!writer.started()) {
    writer.start(info, 0);
  }
  EXPECT_TRUE(writer.close()) << writer.failure();
  return sim::readFlightLog(file);
}

/// Little-endian u32/u64 at @p at of a serialized log.
inline void putU32(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) {
    bytes[at + i] = static_cast<std::uint8_t>(v >> (8U * i));
  }
}
inline void putU64(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) {
    bytes[at + i] = static_cast<std::uint8_t>(v >> (8U * i));
  }
}

/// One ULog message of a file: where it starts, its body's size and its type.
struct UlogMessage {
  std::size_t at = 0;
  std::size_t size = 0;
  std::uint8_t type = 0;
  [[nodiscard]] std::size_t end() const { return at + 3 + size; }
};

/// The messages of a well-formed ULog file, in order (after the 16-byte header).
inline std::vector<UlogMessage> messagesOf(const std::vector<std::uint8_t>& bytes) {
  std::vector<UlogMessage> out;
  for (std::size_t at = 16; at + 3 <= bytes.size();) {
    const UlogMessage m{at, static_cast<std::size_t>(bytes[at] | (bytes[at + 1] << 8U)), bytes[at + 2]};
    out.push_back(m);
    at = m.end();
  }
  return out;
}

/// Where the replay topics' data messages of a ULog file start (the message, its payload 5 bytes further on).
struct LogLayout {
  static constexpr std::size_t kPayload = 5;  // size, type, msg_id
  std::vector<std::size_t> header;
  std::vector<std::size_t> records;
  std::vector<std::size_t> end;
  [[nodiscard]] std::size_t record(std::size_t k) const { return records.at(k); }
};
inline LogLayout layoutOf(const std::vector<std::uint8_t>& bytes) {
  std::map<std::uint16_t, std::string> names;
  LogLayout layout;
  for (const UlogMessage& m : messagesOf(bytes)) {
    const std::size_t body = m.at + 3;
    if (m.type == 'A') {
      names[static_cast<std::uint16_t>(bytes[body + 1] | (bytes[body + 2] << 8U))] =
          std::string(reinterpret_cast<const char*>(bytes.data() + body + 3), m.size - 3);
    } else if (m.type == 'D') {
      const std::string& name = names[static_cast<std::uint16_t>(bytes[body] | (bytes[body + 1] << 8U))];
      if (name == "funnelfc_replay_header") {
        layout.header.push_back(m.at);
      } else if (name == "funnelfc_replay") {
        layout.records.push_back(m.at);
      } else if (name == "funnelfc_replay_end") {
        layout.end.push_back(m.at);
      }
    }
  }
  return layout;
}

/// Recomputes the CRC of record @p k after its bytes were edited, and the end message's records CRC and own CRC.
inline void resealRecord(std::vector<std::uint8_t>& bytes, const LogLayout& layout, std::size_t k) {
  const std::size_t at = layout.record(k) + LogLayout::kPayload;
  putU32(bytes, at + sim::kRecordBytes - 4, sim::crc32(std::span(bytes).subspan(at, sim::kRecordBytes - 4)));
  std::vector<std::uint8_t> crcs;  // the records CRC covers the sequence of the records' CRCs
  for (const std::size_t r : layout.records) {
    const auto first = bytes.begin() + static_cast<std::ptrdiff_t>(r + LogLayout::kPayload + sim::kRecordBytes - 4);
    crcs.insert(crcs.end(), first, first + 4);
  }
  const std::size_t end = layout.end.at(0) + LogLayout::kPayload;
  putU32(bytes, end + 20, sim::crc32(crcs));
  putU32(bytes, end + 24, sim::crc32(std::span(bytes).subspan(end, 24)));
}

// --- command-line tools ------------------------------------------------------------------------------------------

inline constexpr int kMatchStatus = 0;
inline constexpr int kMismatchStatus = 1;
inline constexpr int kBadInputStatus = 2;
inline std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace funnelfc::test
