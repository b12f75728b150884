#include "funnelfc/ground/command_validator.hpp"

#include "funnelfc/text/printable.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string_view>
#include <system_error>

namespace funnelfc::ground {
namespace {

/// The shortest text that reads back as @p v: 0.5, -100, 1e+30, nan, inf.
std::string show(float v) {
  char buf[32];
  return {buf, std::to_chars(buf, buf + sizeof buf, v).ptr};
}

const char* modeName(hal::TaskMode mode) {
  switch (mode) {
    case hal::TaskMode::Disarmed:
      return "disarmed";
    case hal::TaskMode::Armed:
      return "armed";
    case hal::TaskMode::Failsafe:
      return "in failsafe";
  }
  return "in an unknown mode";
}

std::string describe(const ControlState& s) {
  std::string d = modeName(s.mode);
  if (s.running) {
    d += " and running";
  }
  return d;
}

/// Why @p value is outside [lo, hi], or empty.
std::string rangeError(const char* field, float value, float lo, float hi, const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) {
    return {};
  }
  return std::string(field) + ": value " + show(value) + " is not allowed (expected a finite number in [" + show(lo) +
         ", " + show(hi) + "] " + unit + ")";
}

/// Why the state @p s does not allow @p kind, or empty.
std::string stateError(CommandKind kind, const ControlState& s) {
  const char* needs = nullptr;
  switch (kind) {
    case CommandKind::Arm:
      if (s.mode != hal::TaskMode::Disarmed) {
        needs = s.mode == hal::TaskMode::Failsafe
                    ? "ARM needs the vehicle disarmed; leaving failsafe takes DISARM first"
                    : "ARM needs the vehicle disarmed";
      }
      break;
    case CommandKind::Disarm:
      break;
    case CommandKind::Start:
      if (s.mode != hal::TaskMode::Armed || s.running) {
        needs = "START needs the vehicle armed and not running";
      }
      break;
    case CommandKind::Stop:
      if (!s.running) {
        needs = "STOP needs the vehicle running";
      }
      break;
    case CommandKind::SetSetpoint:
      if (s.mode != hal::TaskMode::Armed) {
        needs = "SET_SETPOINT needs the vehicle armed";
      }
      break;
    case CommandKind::SetScenario:
      if (s.mode != hal::TaskMode::Disarmed) {
        needs = "SET_SCENARIO needs the vehicle disarmed";
      }
      break;
  }
  if (needs == nullptr) {
    return {};
  }
  return std::string("not allowed while ") + describe(s) + " (" + needs + ")";
}

std::string scenarioError(const std::string& path) {
  const std::string field = "scenario_path: value \"" + text::printable(path) + "\" is not allowed";
  if (path.empty()) {
    return field + " (expected the path of an existing scenario file)";
  }
  if (path.size() > kMaxScenarioPathChars) {
    return "scenario_path: a value of " + std::to_string(path.size()) +
           " characters is not allowed (expected at most " + std::to_string(kMaxScenarioPathChars) + ")";
  }
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20U || u == 0x7FU) {
      return field + " (expected no control characters)";
    }
  }
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    return field + " (no such file on the vehicle's host)";
  }
  if (!std::filesystem::is_regular_file(status)) {
    return field + " (not a regular file)";
  }
  return {};
}

}  // namespace

CommandValidator::Verdict CommandValidator::evaluate(const CommandRequest& request) const {
  Verdict v;
  std::string prefix = "command " + std::to_string(request.sequence);
  if (request.kind >= kCommandKindCount) {
    v.reason = prefix + ": kind: value " + std::to_string(request.kind) +
               " is not allowed (expected ARM, DISARM, START, STOP, SET_SCENARIO or SET_SETPOINT)";
    return v;
  }
  const auto kind = static_cast<CommandKind>(request.kind);
  prefix += std::string(" (") + commandKindName(kind) + "): ";
  if (request.sequence <= last_accepted_) {
    v.reason = prefix + "sequence_number: value " + std::to_string(request.sequence) + " is not allowed (expected > " +
               std::to_string(last_accepted_) + ", the last accepted)";
    return v;
  }
  Command c;
  c.sequence = request.sequence;
  c.kind = kind;
  std::string error;
  if (kind == CommandKind::SetSetpoint) {
    const CommandLimits& l = limits_;
    const char* axes[3] = {"position_m[0]", "position_m[1]", "position_m[2]"};
    const float lo[3] = {-l.max_horizontal_m, -l.max_horizontal_m, l.min_altitude_m};
    const float hi[3] = {l.max_horizontal_m, l.max_horizontal_m, l.max_altitude_m};
    for (std::size_t i = 0; i < 3 && error.empty(); ++i) {
      error = rangeError(axes[i], request.position_m[i], lo[i], hi[i], "m");
    }
    if (error.empty()) {
      error = rangeError("yaw_rad", request.yaw_rad, -l.max_yaw_rad, l.max_yaw_rad, "rad");
    }
    c.position_m = request.position_m;
    c.yaw_rad = request.yaw_rad;
  } else if (kind == CommandKind::SetScenario) {
    error = scenarioError(request.scenario_path);
    if (error.empty()) {
      request.scenario_path.copy(c.scenario_path.data(), kMaxScenarioPathChars);
    }
  }
  if (error.empty()) {
    error = stateError(kind, view_);
  }
  if (!error.empty()) {
    v.reason = prefix + error;
    return v;
  }
  v.accepted = true;
  v.command = c;
  return v;
}

void CommandValidator::accept(const Command& command) {
  ++accepted_;
  last_accepted_ = command.sequence;
  switch (command.kind) {
    case CommandKind::Arm:
      view_.mode = hal::TaskMode::Armed;
      break;
    case CommandKind::Disarm:
      view_ = ControlState{};
      break;
    case CommandKind::Start:
      view_.running = true;
      break;
    case CommandKind::Stop:
      view_.running = false;
      break;
    case CommandKind::SetScenario:
    case CommandKind::SetSetpoint:
      break;
  }
}

void CommandValidator::reject(std::uint32_t sequence, std::string reason) {
  ++rejected_;
  last_rejected_ = sequence;
  // substr, not resize: GCC 12 warns falsely (-Wstringop-overflow) on an inlined resize here under LTO.
  last_reason_ = reason.size() > kMaxReasonChars ? reason.substr(0, kMaxReasonChars) : std::move(reason);
}

CommandValidator::Verdict CommandValidator::process(const CommandRequest& request) {
  Verdict v = evaluate(request);
  if (v.accepted) {
    accept(v.command);
  } else {
    reject(request.sequence, v.reason);
  }
  return v;
}

void CommandValidator::syncVehicle(const ControlState& reported, std::uint32_t last_applied_sequence) {
  if (last_applied_sequence >= last_accepted_) {
    view_ = reported;
  }
}

}  // namespace funnelfc::ground
