#pragma once
/// @file
/// The mission of a run and what ground commands do to it, as a pure unit: commands and the controller's time
/// in, the reference the task should follow out. No task, no plant, no transport (docs/design.md, "Ground
/// commands").
///
/// The mission is the scenario's reference on its own clock, which runs only while the vehicle is *running*:
///  - STOP holds the reference where it is and stops the mission's clock;
///  - SET_SETPOINT moves the reference smoothly (control::smoothMove) from where it is to the setpoint, then
///    holds it; the mission's clock stops;
///  - START moves back to where the mission's clock stopped and lets the mission go on from there: the reference
///    becomes control::delayed(mission, d), d being the time the clock stood still;
///  - DISARM ends the run;
///  - ARM and SET_SCENARIO are for a disarmed vehicle: during a run they are not applied.

#include <array>
#include <cstdint>

#include "funnelfc/control/trajectory.hpp"
#include "funnelfc/ground/commands.hpp"

namespace funnelfc::sim {

/// What a command did.
enum class CommandEffect : std::uint8_t {
  ReferenceChanged,  ///< reference() is new: hand it to the task (which starts new funnels from it)
  NoChange,          ///< applied, nothing to hand over (START while running)
  Disarm,            ///< stop the motors and end the run after this period
  NotApplied,        ///< ARM or SET_SCENARIO during a run: report it as not applied
  NonFinite,         ///< a setpoint that is not finite (the command rules refuse it first): not applied
};

class Mission {
 public:
  /// Peak speed of a commanded move [m/s] (the paper's path speed).
  static constexpr float kMoveSpeedMS = 0.5F;
  /// Peak yaw rate of a commanded move [rad/s].
  static constexpr float kMoveYawRateRadS = 0.5F;
  /// Shortest move [s].
  static constexpr float kMinMoveS = 1.0F;
  /// Closer than this [m, rad]: no move.
  static constexpr float kMoveEpsilon = 1e-4F;

  /// @p mission: the scenario's reference, its clock from 0 at arming. @p running false (armed by command): the
  /// reference holds the mission's starting point until START.
  Mission(const control::Trajectory& mission, bool running);

  /// The reference the task should follow now.
  [[nodiscard]] const control::Trajectory& reference() const { return reference_; }
  /// The mission's clock runs (START applied, no STOP or setpoint since).
  [[nodiscard]] bool running() const { return running_; }

  /// Before the step at controller time @p t_s [s]: ends a commanded move whose time is up. True when the
  /// reference changed.
  bool advance(float t_s);

  /// Carries out @p command before the step at controller time @p t_s [s].
  CommandEffect apply(const ground::Command& command, float t_s);

  /// Long enough that a move's peak speed 2|Δ|/T stays within kMoveSpeedMS and kMoveYawRateRadS, at least
  /// kMinMoveS; 0 when there is nothing to move. @p from, @p to: x, y, z [m], yaw [rad].
  [[nodiscard]] static float moveDuration(const std::array<float, 4>& from, const std::array<float, 4>& to);
  /// x, y, z [m] and yaw [rad] of @p trajectory at @p t_s.
  [[nodiscard]] static std::array<float, 4> valuesAt(const control::Trajectory& trajectory, float t_s);

 private:
  void pause(float t_s);
  void move(const std::array<float, 4>& from, const std::array<float, 4>& to, float t0_s,
            const control::Trajectory& after);

  control::Trajectory mission_;    // the scenario's reference, with the mission clock from 0
  control::Trajectory reference_;  // what the task follows
  bool running_ = true;
  float paused_at_s_ = 0.0F;      // controller time at which the mission's clock stopped
  float mission_delay_s_ = 0.0F;  // the task follows delayed(mission_, this) while the mission runs
  bool moving_ = false;           // a commanded move is under way
  float move_end_s_ = 0.0F;
  control::Trajectory after_move_{};
};

}  // namespace funnelfc::sim
