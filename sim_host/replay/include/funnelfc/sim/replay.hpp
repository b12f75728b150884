#pragma once
/// @file
/// Bit-exact replay of a flight log (flight_log.hpp: the replay records of a run's flight.ulg) through the control
/// task: `funnel-replay` feeds the recorded samples back to a fresh ControlTask and checks that every motor command
/// is the same bit for bit.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/task/task_config.hpp"

namespace funnelfc::sim {

/// The one-line reason why @p header does not belong to @p scenario_name run with @p config (scenario name,
/// rate, divider, switching, then the fingerprint, the first that differs); nullopt when it does.
[[nodiscard]] std::optional<std::string> headerMismatch(const FlightLogHeader& header, const std::string& scenario_name,
                                                        const task::TaskConfig& config);

/// The first difference found by a replay.
struct ReplayMismatch {
  std::size_t step = 0;  ///< record index (0 = first step after arming)
  std::uint64_t timestamp_us = 0;
  std::string field;     ///< "mode", "failsafe_reason", "motors.rotor_speed_rad_s[2]", "arm", ...
  std::string recorded;  ///< value as in the log, hex and decimal
  std::string replayed;
};

/// Outcome of replayFlightLog().
struct ReplayResult {
  std::size_t steps = 0;       ///< records replayed
  std::size_t mismatches = 0;  ///< steps whose mode, failsafe reason, time_s or any motor value differs
  std::optional<ReplayMismatch> first;
};

/// Replays @p log through a fresh ControlTask configured with @p config on a lockstep board: the clock is set to
/// arming_time_us and the arming sample is given to arm(), then for each record the clock is set to its
/// timestamp_us, the sensor returns its sample, the task steps, and its mode, failsafe reason and controller time
/// and the motor command it wrote (each float by bit pattern) are compared with the record. A time_s that differs
/// in every step means the header's arming_time_us is not the clock time arm() read.
///
/// The task's snapshot does not hold the sample that made it enter failsafe, so in the record where the mode
/// turns from Armed to Failsafe the replay recreates the recorded reason (no sample, a NaN, an implausible
/// value, a stale timestamp) and checks that the task answers with the same mode and motor command. An
/// OutputNonFinite entry cannot be recreated; its sample is given as recorded. A refused configure() or arm()
/// counts as one mismatch with field "configure" or "arm" and ends the replay. @p progress, when set, is told the
/// records done and their total every 1000 records and at the end; @p on_step, when set, gets the task's snapshot
/// after each replayed step (funnel-replay --out records them).
[[nodiscard]] ReplayResult replayFlightLog(const task::TaskConfig& config, const FlightLog& log,
                                           const std::function<void(std::size_t, std::size_t)>& progress = {},
                                           const std::function<void(const hal::TelemetrySnapshot&)>& on_step = {});

/// "0x3f800000 (1)" for a float; used in mismatch reports.
[[nodiscard]] std::string showBits(float value);

}  // namespace funnelfc::sim
