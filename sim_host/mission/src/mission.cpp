#include "funnelfc/sim/mission.hpp"

#include <algorithm>
#include <cmath>

#include "funnelfc/control/control_chain.hpp"

namespace funnelfc::sim {
namespace {

control::Trajectory holdAt(const std::array<float, 4>& p) { return control::holdAt(p[0], p[1], p[2], p[3]); }

}  // namespace

Mission::Mission(const control::Trajectory& mission, bool running)
    : mission_(mission), reference_(running ? mission : holdAt(valuesAt(mission, 0.0F))), running_(running) {}

bool Mission::advance(float t_s) {
  if (moving_ && t_s >= move_end_s_) {
    reference_ = after_move_;
    moving_ = false;
    return true;
  }
  return false;
}

CommandEffect Mission::apply(const ground::Command& c, float t_s) {
  switch (c.kind) {
    case ground::CommandKind::Stop:
      pause(t_s);
      reference_ = holdAt(valuesAt(reference_, t_s));
      return CommandEffect::ReferenceChanged;
    case ground::CommandKind::SetSetpoint: {
      // The command rules refuse these already; a NaN here would become the reference and put the task in failsafe.
      if (!std::isfinite(c.position_m[0]) || !std::isfinite(c.position_m[1]) || !std::isfinite(c.position_m[2]) ||
          !std::isfinite(c.yaw_rad)) {
        return CommandEffect::NonFinite;
      }
      pause(t_s);
      const std::array<float, 4> from = valuesAt(reference_, t_s);
      std::array<float, 4> to = {c.position_m[0], c.position_m[1], c.position_m[2], c.yaw_rad};
      to[3] = from[3] + control::wrapAngle(to[3] - from[3]);  // the short way round
      move(from, to, t_s, holdAt(to));
      return CommandEffect::ReferenceChanged;
    }
    case ground::CommandKind::Start: {
      if (running_) {
        return CommandEffect::NoChange;
      }
      const float mission_s = paused_at_s_ - mission_delay_s_;  // where the mission's clock stopped
      const std::array<float, 4> from = valuesAt(reference_, t_s);
      const std::array<float, 4> to = valuesAt(mission_, mission_s);
      const float end_s = t_s + moveDuration(from, to);
      mission_delay_s_ = end_s - mission_s;
      move(from, to, t_s, control::delayed(mission_, mission_delay_s_));
      running_ = true;
      return CommandEffect::ReferenceChanged;
    }
    case ground::CommandKind::Disarm:
      running_ = false;
      return CommandEffect::Disarm;
    case ground::CommandKind::Arm:
    case ground::CommandKind::SetScenario:
      break;
  }
  return CommandEffect::NotApplied;
}

void Mission::pause(float t_s) {
  if (running_) {
    paused_at_s_ = t_s;
    running_ = false;
  }
  moving_ = false;
}

void Mission::move(const std::array<float, 4>& from, const std::array<float, 4>& to, float t0_s,
                   const control::Trajectory& after) {
  const float duration_s = moveDuration(from, to);
  if (duration_s <= 0.0F) {
    reference_ = after;
    return;
  }
  reference_ = control::smoothMove(from, to, t0_s, duration_s);
  after_move_ = after;
  move_end_s_ = t0_s + duration_s;
  moving_ = true;
}

float Mission::moveDuration(const std::array<float, 4>& from, const std::array<float, 4>& to) {
  const float distance_m = std::hypot(to[0] - from[0], to[1] - from[1], to[2] - from[2]);
  const float turn_rad = std::fabs(to[3] - from[3]);
  if (distance_m < kMoveEpsilon && turn_rad < kMoveEpsilon) {
    return 0.0F;
  }
  return std::max({kMinMoveS, 2.0F * distance_m / kMoveSpeedMS, 2.0F * turn_rad / kMoveYawRateRadS});
}

std::array<float, 4> Mission::valuesAt(const control::Trajectory& trajectory, float t_s) {
  return {trajectory.evaluate(control::kAxisX, t_s).value, trajectory.evaluate(control::kAxisY, t_s).value,
          trajectory.evaluate(control::kAxisZ, t_s).value, trajectory.evaluate(control::kAxisYaw, t_s).value};
}

}  // namespace funnelfc::sim
