#pragma once
/// @file
/// The vehicle's ground interface as plain records, whatever carries them: the commands a ground station sends,
/// and the status the vehicle reports. The run core (sim_host/run) takes commands and gives status through these;
/// the DDS edge (sim_host/dds) carries them over the wire.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>

#include "funnelfc/hal/types.hpp"

namespace funnelfc::ground {

/// Longest scenario path a command can carry (the IDL's string<255>).
inline constexpr std::size_t kMaxScenarioPathChars = 255;
/// Longest rejection reason on status (the IDL's string<255>); longer ones are cut.
inline constexpr std::size_t kMaxReasonChars = 255;

/// Fault flags of the status (StatusReport::fault_flags); the IDL's FAULT_* constants.
inline constexpr std::uint32_t kFaultRotorEfficiency = 1U << 0U;  ///< a rotor's true efficiency is below 1
inline constexpr std::uint32_t kFaultDisturbance = 1U << 1U;      ///< a scenario disturbance is acting
inline constexpr std::uint32_t kFaultFailsafe = 1U << 2U;         ///< the task is in failsafe

/// What a ground command asks for; the IDL's CommandKind, in the same order.
enum class CommandKind : std::uint8_t { Arm = 0, Disarm = 1, Start = 2, Stop = 3, SetScenario = 4, SetSetpoint = 5 };
inline constexpr std::uint32_t kCommandKindCount = 6;

/// "ARM", "DISARM", ... as in the IDL; "?" for a value outside the enumeration.
[[nodiscard]] const char* commandKindName(CommandKind kind);

/// A command as it arrived from the wire: nothing in it is trusted yet.
struct CommandRequest {
  std::uint32_t sequence = 0;         ///< must exceed the last accepted one
  std::uint32_t kind = 0;             ///< raw enumeration value, may be out of range
  std::string scenario_path;          ///< SET_SCENARIO
  std::array<float, 3> position_m{};  ///< SET_SETPOINT: x, y, z [m]
  float yaw_rad = 0.0F;               ///< SET_SETPOINT [rad]
};

/// A validated command, as pollCommand() hands it to the control side. Fixed size and trivially copyable, so it
/// crosses threads through a lock-free queue.
struct Command {
  std::uint32_t sequence = 0;
  CommandKind kind = CommandKind::Disarm;
  std::array<float, 3> position_m{};                            ///< SET_SETPOINT: x, y, z [m], within CommandLimits
  float yaw_rad = 0.0F;                                         ///< SET_SETPOINT [rad], within CommandLimits
  std::array<char, kMaxScenarioPathChars + 1> scenario_path{};  ///< SET_SCENARIO: NUL-terminated, an existing file

  [[nodiscard]] std::string_view scenarioPath() const { return {scenario_path.data()}; }
};
static_assert(std::is_trivially_copyable_v<Command>);

/// The vehicle state the command rules look at.
struct ControlState {
  hal::TaskMode mode = hal::TaskMode::Disarmed;
  bool running = false;  ///< START applied, not yet STOP or DISARM
  friend bool operator==(const ControlState&, const ControlState&) = default;
};

/// What the control side reports to publishStatus(): its own state. The publisher adds the DDS side (queue
/// drops, command counts, last rejection) and publishes the result on rt/<ns>/status.
struct StatusReport {
  std::uint64_t timestamp_us = 0;  ///< task clock [µs]
  hal::TaskMode mode = hal::TaskMode::Disarmed;
  bool running = false;  ///< START applied, not yet STOP or DISARM
  hal::FailsafeReason failsafe_reason = hal::FailsafeReason::None;
  std::uint32_t fault_flags = 0;  ///< kFault* bits
  std::uint32_t funnel_events = 0;
  std::uint32_t saturated_steps = 0;
  std::uint32_t telemetry_drops = 0;  ///< snapshots the task's sink refused
  hal::LoopStats loop{};
  /// Sequence of the last command taken from pollCommand() and carried out (0: none). The validator's view of
  /// the vehicle follows mode and running only once every accepted command has been carried out.
  std::uint32_t last_applied_sequence = 0;
};
static_assert(std::is_trivially_copyable_v<StatusReport>);

/// A StatusReport filled from the task's snapshot; the caller adds what the task does not know.
[[nodiscard]] StatusReport makeStatusReport(const hal::TelemetrySnapshot& snapshot, bool running,
                                            std::uint32_t fault_flags, std::uint32_t last_applied_sequence);

}  // namespace funnelfc::ground
