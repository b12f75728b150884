#include "funnelfc/ground/commands.hpp"

namespace funnelfc::ground {

const char* commandKindName(CommandKind kind) {
  switch (kind) {
    case CommandKind::Arm:
      return "ARM";
    case CommandKind::Disarm:
      return "DISARM";
    case CommandKind::Start:
      return "START";
    case CommandKind::Stop:
      return "STOP";
    case CommandKind::SetScenario:
      return "SET_SCENARIO";
    case CommandKind::SetSetpoint:
      return "SET_SETPOINT";
  }
  return "?";
}

StatusReport makeStatusReport(const hal::TelemetrySnapshot& snapshot, bool running, std::uint32_t fault_flags,
                              std::uint32_t last_applied_sequence) {
  StatusReport r;
  r.timestamp_us = snapshot.timestamp_us;
  r.mode = snapshot.mode;
  r.running = running;
  r.failsafe_reason = snapshot.failsafe_reason;
  r.fault_flags = fault_flags | (snapshot.mode == hal::TaskMode::Failsafe ? kFaultFailsafe : 0U);
  r.funnel_events = snapshot.funnel_events;
  r.saturated_steps = snapshot.saturated_steps;
  r.telemetry_drops = snapshot.telemetry_drops;
  r.loop = snapshot.loop;
  r.last_applied_sequence = last_applied_sequence;
  return r;
}

}  // namespace funnelfc::ground
