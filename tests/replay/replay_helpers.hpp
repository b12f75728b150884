#pragma once
/// @file
/// Test helpers for the flight log: synthetic snapshots, a small lockstep recorder that runs the control task
/// against the plant the way the SITL runner does and logs every step, byte patching of a serialized log, and a
/// runner for the command-line tools.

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
#include <string>
#include <vector>

#include "../common/cli_tool.hpp"
#include "../sim/scenario_files.hpp"
#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/sim/config_fingerprint.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/flight_log_writer.hpp"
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
/// timestamped now, as the SITL runner does) and logs the arming sample and every snapshot into @p file.
/// Returns the log as read back from the file.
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
  sim::FlightLogWriter writer;
  EXPECT_TRUE(writer.open(file, header));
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
    EXPECT_TRUE(writer.append(control_task.snapshot()));
    const hal::MotorCommand& cmd = board.motors().latest();
    const sim::RotorArray omega = {cmd.rotor_speed_rad_s[0], cmd.rotor_speed_rad_s[1], cmd.rotor_speed_rad_s[2],
                                   cmd.rotor_speed_rad_s[3]};
    plant.step(omega, static_cast<double>(now_us) * 1e-6, period_s, scenario.plant_substeps, env);
  }
  EXPECT_TRUE(writer.close());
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

/// Where the parts of a serialized log with @p records records start.
struct LogLayout {
  std::size_t header_bytes;
  std::size_t records;
  [[nodiscard]] std::size_t record(std::size_t k) const { return header_bytes + k * sim::kRecordBytes; }
  [[nodiscard]] std::size_t trailer() const { return record(records); }
};
inline LogLayout layoutOf(const std::vector<std::uint8_t>& bytes, std::size_t records) {
  return {bytes.size() - records * sim::kRecordBytes - sim::kTrailerBytes, records};
}

/// Recomputes the CRC of record @p k after its bytes were edited, and the trailer's records CRC and own CRC.
inline void resealRecord(std::vector<std::uint8_t>& bytes, const LogLayout& layout, std::size_t k) {
  const std::size_t at = layout.record(k);
  putU32(bytes, at + sim::kRecordBytes - 4, sim::crc32(std::span(bytes).subspan(at, sim::kRecordBytes - 4)));
  const std::size_t t = layout.trailer();
  std::vector<std::uint8_t> payloads;  // the trailer's records CRC covers each record without its own CRC
  for (std::size_t r = 0; r < layout.records; ++r) {
    const auto first = bytes.begin() + static_cast<std::ptrdiff_t>(layout.record(r));
    payloads.insert(payloads.end(), first, first + static_cast<std::ptrdiff_t>(sim::kRecordBytes - 4));
  }
  putU32(bytes, t + 20, sim::crc32(payloads));
  putU32(bytes, t + 24, sim::crc32(std::span(bytes).subspan(t, 24)));
}

// --- command-line tools ------------------------------------------------------------------------------------------

inline constexpr int kMatchStatus = 0;
inline constexpr int kMismatchStatus = 1;
inline constexpr int kBadInputStatus = 2;
inline std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace funnelfc::test
