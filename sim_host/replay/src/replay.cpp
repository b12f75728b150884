#include "funnelfc/sim/replay.hpp"

#include <array>
#include <bit>
#include <limits>

#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/sim/config_fingerprint.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/control_task.hpp"
#include "funnelfc/text/printable.hpp"

namespace funnelfc::sim {
namespace {

using text::hex;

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
    case hal::FailsafeReason::PoseFixLost:
      return "PoseFixLost";
    case hal::FailsafeReason::FixesRejected:
      return "FixesRejected";
    case hal::FailsafeReason::EstimateNonFinite:
      return "EstimateNonFinite";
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
    case task::TaskError::AlignmentFailed:
      return "AlignmentFailed";
  }
  return "?";
}

template <class E>
std::string showEnum(E value, const char* name) {
  return std::to_string(static_cast<unsigned>(value)) + " (" + name + ")";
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
      const std::uint64_t timeout = config.sensor_limits.stale_timeout_us != 0U ? config.sensor_limits.stale_timeout_us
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

std::optional<std::string> headerMismatch(const FlightLogHeader& h, const std::string& scenario_name,
                                          const task::TaskConfig& config) {
  auto differs = [](const char* field, const std::string& log, const std::string& cfg, const char* expected) {
    return std::string("field '") + field + "': the log has " + log + ", the configuration has " + cfg + " (expected " +
           expected + ")";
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

ReplayResult replayFlightLog(const task::TaskConfig& config, const FlightLog& log,
                             const std::function<void(std::size_t, std::size_t)>& progress,
                             const std::function<void(const hal::TelemetrySnapshot&)>& on_step) {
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
  const bool estimated = config.state_source == task::StateSource::Estimator;
  if (estimated) {  // the estimator aligns on the raw records the log kept
    board.sensors().setImu(log.header.arming_imu);
    board.sensors().setPoseFix(log.header.arming_fix);
  }
  if (const task::TaskError e = control_task.arm(); e != task::TaskError::None) {
    return refuse("arm", e);
  }

  for (std::size_t k = 0; k < log.records.size(); ++k) {
    if (progress && k % 1000 == 0) {
      progress(k, log.records.size());
    }
    const FlightLogRecord& rec = log.records[k];
    board.clock().setUs(rec.timestamp_us);
    const bool entering_failsafe = control_task.mode() == hal::TaskMode::Armed && rec.mode == hal::TaskMode::Failsafe;
    if (estimated) {
      // The raw records as read, also in the period that failed (they recreate its reason), but for a missing
      // IMU sample, which left no record.
      board.sensors().setPoseFix(rec.fix);
      if (entering_failsafe && rec.failsafe_reason == hal::FailsafeReason::SensorMissing) {
        board.sensors().clear();
      } else {
        board.sensors().setImu(rec.imu);
      }
    } else if (entering_failsafe) {
      provokeFailsafe(board.sensors(), rec, rec.failsafe_reason, config, rec.timestamp_us);
    } else {
      board.sensors().set(rec.sample);
    }
    const std::uint64_t writes = board.motors().writes();
    control_task.step();
    ++result.steps;

    const hal::TelemetrySnapshot& snap = control_task.snapshot();
    if (on_step) {
      on_step(snap);
    }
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
    auto compare = [&](const char* name, const std::array<float, hal::kRotorCount>& recorded,
                       const std::array<float, hal::kRotorCount>& replayed) {
      for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
        if (std::bit_cast<std::uint32_t>(recorded[i]) != std::bit_cast<std::uint32_t>(replayed[i])) {
          note(std::string("motors.") + name + "[" + std::to_string(i) + "]", showBits(recorded[i]),
               showBits(replayed[i]));
        }
      }
    };
    compare("rotor_speed_rad_s", rec.motors.rotor_speed_rad_s, out.rotor_speed_rad_s);
    compare("normalized", rec.motors.normalized, out.normalized);
    if (estimated) {  // the estimate the chain flew on, bit for bit
      auto compare3 = [&](const char* name, const std::array<float, 3>& recorded,
                          const std::array<float, 3>& replayed) {
        for (std::size_t i = 0; i < 3; ++i) {
          if (std::bit_cast<std::uint32_t>(recorded[i]) != std::bit_cast<std::uint32_t>(replayed[i])) {
            note(std::string("estimate.") + name + "[" + std::to_string(i) + "]", showBits(recorded[i]),
                 showBits(replayed[i]));
          }
        }
      };
      compare3("position_m", rec.sample.position_m, snap.position_m);
      compare3("velocity_m_s", rec.sample.velocity_m_s, snap.velocity_m_s);
      compare3("attitude_rad", rec.sample.attitude_rad, snap.attitude_rad);
      compare3("attitude_rate_rad_s", rec.sample.attitude_rate_rad_s, snap.attitude_rate_rad_s);
    }
    if (diff) {
      ++result.mismatches;
      if (!result.first) {
        result.first = std::move(diff);
      }
    }
  }
  if (progress) {
    progress(log.records.size(), log.records.size());
  }
  return result;
}

}  // namespace funnelfc::sim
