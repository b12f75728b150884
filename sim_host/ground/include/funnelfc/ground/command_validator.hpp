#pragma once
/// @file
/// Validation of ground commands: pure logic, no DDS, no threads (the publisher serializes the calls).
///
/// A command is accepted only if all of these hold, checked in this order (the first failure is the reason):
///  1. kind is one of ARM, DISARM, START, STOP, SET_SCENARIO, SET_SETPOINT;
///  2. sequence is greater than the last accepted sequence (the first accepted one must be ≥ 1), so that a
///     duplicate or replayed command is refused; a rejected command does not consume its number;
///  3. its payload is sound: SET_SETPOINT: x, y, z, yaw finite and within CommandLimits (defaults
///     |x|, |y| ≤ 100 m, 0 ≤ z ≤ 100 m, |yaw| ≤ π); SET_SCENARIO: a path of 1..255 characters without
///     control characters that names an existing regular file on the vehicle's host;
///  4. the vehicle is in a state where it makes sense:
///     | command      | allowed when                           | effect on the validator's view |
///     |--------------|----------------------------------------|--------------------------------|
///     | ARM          | mode Disarmed                          | mode Armed                     |
///     | DISARM       | always                                 | mode Disarmed, not running     |
///     | START        | mode Armed and not running             | running                        |
///     | STOP         | running                                | not running                    |
///     | SET_SETPOINT | mode Armed                             | —                              |
///     | SET_SCENARIO | mode Disarmed                          | —                              |
///     (ARM in Failsafe is refused, as by the task: leaving failsafe takes DISARM first.)
///
/// A rejected command changes nothing but the rejection count, the last rejected sequence and the last reason.
/// The validator's view of the vehicle is the last reported state (syncVehicle) with the effects of the accepted
/// commands the vehicle has not yet carried out, so ARM followed at once by START is judged as the vehicle will
/// see it.

#include <cstdint>
#include <string>

#include "funnelfc/ground/commands.hpp"

namespace funnelfc::ground {

/// Bounds of a SET_SETPOINT; always finite.
struct CommandLimits {
  float max_horizontal_m = 100.0F;  ///< |x|, |y| ≤ this [m]
  float min_altitude_m = 0.0F;      ///< z ≥ this [m] (z up)
  float max_altitude_m = 100.0F;    ///< z ≤ this [m]
  float max_yaw_rad = 3.14159265F;  ///< |yaw| ≤ this [rad] (π, rounded to float)
};

class CommandValidator {
 public:
  struct Verdict {
    bool accepted = false;
    Command command{};   ///< when accepted
    std::string reason;  ///< when rejected: one line naming the command, the field, the value and what is allowed
  };

  explicit CommandValidator(CommandLimits limits = {}) : limits_(limits) {}

  /// Judges @p request against the rules and the current view; changes nothing.
  [[nodiscard]] Verdict evaluate(const CommandRequest& request) const;
  /// Records an accepted command: its sequence and its effect on the view.
  void accept(const Command& command);
  /// Records a rejection (also one decided outside the rules, e.g. a full command queue).
  void reject(std::uint32_t sequence, std::string reason);
  /// evaluate(), then accept() or reject().
  Verdict process(const CommandRequest& request);

  /// The vehicle's reported state. It becomes the view only when @p last_applied_sequence has caught up with
  /// the last accepted command; before that, the view keeps the effects of the commands still in flight.
  void syncVehicle(const ControlState& reported, std::uint32_t last_applied_sequence);

  [[nodiscard]] const ControlState& view() const { return view_; }
  [[nodiscard]] const CommandLimits& limits() const { return limits_; }
  [[nodiscard]] std::uint32_t acceptedCount() const { return accepted_; }
  [[nodiscard]] std::uint32_t rejectedCount() const { return rejected_; }
  [[nodiscard]] std::uint32_t lastAcceptedSequence() const { return last_accepted_; }
  [[nodiscard]] std::uint32_t lastRejectedSequence() const { return last_rejected_; }
  [[nodiscard]] const std::string& lastRejectionReason() const { return last_reason_; }

 private:
  CommandLimits limits_;
  ControlState view_{};
  std::uint32_t accepted_ = 0;
  std::uint32_t rejected_ = 0;
  std::uint32_t last_accepted_ = 0;
  std::uint32_t last_rejected_ = 0;
  std::string last_reason_;
};

}  // namespace funnelfc::ground
