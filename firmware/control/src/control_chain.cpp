#include "funnelfc/control/control_chain.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace funnelfc::control {

float wrapAngle(float angle_rad) {
  constexpr float kPi = std::numbers::pi_v<float>;
  constexpr float kTwoPi = 2.0F * kPi;
  if (angle_rad > -kPi && angle_rad <= kPi) {
    return angle_rad;  // already in range: untouched, so small errors keep their precision
  }
  float wrapped = std::fmod(angle_rad + kPi, kTwoPi);
  if (wrapped < 0.0F) {
    wrapped += kTwoPi;
  }
  wrapped -= kPi;
  return wrapped <= -kPi ? kPi : wrapped;  // (−π, π]
}

const char* controllerKindName(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::Nftsmc:
      return "nftsmc";
    case ControllerKind::PidCascade:
      return "pid_cascade";
    case ControllerKind::PpcNftsmc:
    default:
      return "ppc_nftsmc";
  }
}

ControlLimits flownLimits(const ControllerConfig& config) {
  ControlLimits limits = config.limits;
  if (!limits.accel_from_thrust) {
    return limits;
  }
  const MixerConfig& m = config.mixer;
  float believed = 0.0F;
  for (const float rho : m.efficiency) {
    believed += rho;
  }
  const float thrust_n = believed * m.thrust_coeff * m.omega_max * m.omega_max;
  const float usable = (1.0F - limits.thrust_reserve) * thrust_n / config.vehicle.mass_kg;  // [m/s²]
  const float g = config.vehicle.gravity;
  constexpr float kLeast = 0.1F;  // a margin below this keeps the configured limits
  if (!(usable - g > kLeast)) {
    return limits;
  }
  limits.accel_max[2] = usable - g;
  const float sideways = std::sqrt(usable * usable - g * g);
  for (unsigned axis = 0; axis < 2; ++axis) {
    limits.accel_max[axis] = std::min(limits.accel_max[axis], sideways);
  }
  return limits;
}

float channelAuthority(const ControlLimits& limits, const VehicleModel& vehicle, Channel c) {
  if (c < kRoll) {
    return limits.accel_max[c];
  }
  const unsigned axis = c - kRoll;
  return limits.torque_max[axis] / vehicle.inertia[axis];
}

void ControlChain::configure(const ControllerConfig& config) {
  config_ = config;
  limits_ = flownLimits(config);
  const LawInput input = config.kind == ControllerKind::Nftsmc ? LawInput::Raw : LawInput::Transformed;
  for (int c = 0; c < kChannelCount; ++c) {
    const auto u = static_cast<unsigned>(c);
    laws_[u].configure(config.gains[u], config.settings, input, config.adaptation[u],
                       channelAuthority(limits_, config.vehicle, static_cast<Channel>(c)));
  }
  limited_.fill(false);
  for (CommandFilter& filter : filters_) {
    filter.configure(config.filter_natural_frequency, config.filter_damping);
  }
  mixer_.configure(config.mixer);
  pid_.configure(config.pid, config.vehicle, limits_);
  mixer_saturated_ = false;
  tan_tilt_max_ = std::tan(limits_.tilt_max_rad);
  const VehicleModel& v = config.vehicle;
  const Eigen::Vector3f in = toEigen(v.inertia);
  drag_per_mass_ = toEigen(v.linear_drag) / v.mass_kg;
  gyro_coupling_ = {(in.y() - in.z()) / in.x(), (in.z() - in.x()) / in.y(), (in.x() - in.y()) / in.z()};
  angular_drag_per_inertia_ = toEigen(v.angular_drag).cwiseQuotient(in);
}

ChainStartResult ControlChain::start(float t_s, const VehicleState& state, const Trajectory& trajectory,
                                     FunnelStart how) {
  ChainStartResult result{};
  reference_ = TrajectorySampler{};  // anchors from this start on: a replay from the start samples the same
  auto startChannel = [&](Channel channel, float e0) -> bool {
    result = {laws_[channel].start(t_s, e0, how), channel, e0};
    return result.result == StartResult::Ok;
  };

  for (int axis = 0; axis < 3; ++axis) {
    const auto channel = static_cast<Channel>(axis);
    const float e0 = state.position(axis) - trajectory.evaluate(axis, t_s).value;
    if (!startChannel(channel, e0)) {
      return result;
    }
  }
  std::array<float, 3> attitude_ref{};
  if (config_.kind == ControllerKind::PidCascade) {
    attitude_ref = startPid(t_s, state, trajectory);
  } else {
    // Roll/pitch references at t0 come from the position loop's first command.
    ChainStatus scratch{};
    held_position_ = positionLoop(t_s, state, trajectory, scratch);
    const PositionResult& position = held_position_;
    const float yaw_ref = trajectory.evaluate(kAxisYaw, t_s).value;
    const ThrustAttitude ta = thrustAttitude(position.accel_cmd, heading(state, yaw_ref), config_.vehicle.mass_kg,
                                             config_.vehicle.gravity, tan_tilt_max_, limits_.min_vertical_accel);
    limited_.fill(false);
    mixer_saturated_ = false;
    if (how == FunnelStart::Arming) {
      yaw_offset_ = 0.0F;
      yaw_authority_ = 1.0F;
    }
    filters_[0].reset(ta.roll_rad);
    filters_[1].reset(ta.pitch_rad);
    attitude_ref = {ta.roll_rad, ta.pitch_rad, wrapAngle(yaw_ref + yaw_offset_)};
  }
  const std::array<float, 3> e0 = {state.attitude.x() - attitude_ref[0], state.attitude.y() - attitude_ref[1],
                                   wrapAngle(state.attitude.z() - attitude_ref[2])};
  for (int axis = 0; axis < 3; ++axis) {
    const auto channel = static_cast<Channel>(kRoll + axis);
    if (!startChannel(channel, e0[static_cast<unsigned>(axis)])) {
      return result;
    }
  }
  return result;
}

std::array<float, 3> ControlChain::startPid(float t_s, const VehicleState& state, const Trajectory& trajectory) {
  // One period of no length gives the setpoint without integrating anything; the reset after it leaves the
  // cascade as it starts.
  pid_.reset(t_s, state, trajectory);
  PidOutput first{};
  pid_.update(t_s, 0.0F, state, trajectory, false, first);
  pid_.reset(t_s, state, trajectory);
  mixer_saturated_ = false;
  return {first.reference[kRoll], first.reference[kPitch], first.reference[kYaw]};
}

ControlChain::PositionResult ControlChain::positionLoop(float t_s, const VehicleState& state,
                                                        const Trajectory& trajectory, ChainStatus& status) {
  PositionResult result{Eigen::Vector3f::Zero(), false};
  for (int axis = 0; axis < 3; ++axis) {
    const auto u = static_cast<unsigned>(axis);
    const AxisReference ref = reference_.evaluate(trajectory, axis, t_s);
    // Position channel: f = −(c/m)·v̇, g = 1; the output is a virtual acceleration.
    const ChannelPlant plant{-drag_per_mass_(axis) * state.velocity(axis), 1.0F};
    const float u_raw = laws_[u].update(t_s, state.position(axis) - ref.value, state.velocity(axis) - ref.rate,
                                        ref.accel, plant, status.channels[u], limited_[u]);
    result.accel_cmd(axis) = limitChannel(static_cast<Channel>(axis), u_raw, limits_.accel_max[u], result.limited);
    status.reference[u] = ref.value;
  }
  return result;
}

Eigen::Vector3f ControlChain::attitudeLoop(float t_s, const VehicleState& state,
                                           const std::array<AxisReference, 3>& ref, ChainStatus& status,
                                           bool& limited) {
  const VehicleModel& v = config_.vehicle;
  const Eigen::Vector3f& rate = state.attitude_rate;
  const Vec3& inertia = v.inertia;
  const Eigen::Vector3f& gyro = gyro_coupling_;
  const Eigen::Vector3f& drag = angular_drag_per_inertia_;
  // Eqs. (4)–(6) without the control term: gyroscopic coupling and rotational drag.
  const std::array<float, 3> drift = {
      rate.y() * rate.z() * gyro.x() - drag.x() * rate.x(),
      rate.x() * rate.z() * gyro.y() - drag.y() * rate.y(),
      rate.x() * rate.y() * gyro.z() - drag.z() * rate.z(),
  };
  Eigen::Vector3f torque;
  for (int axis = 0; axis < 3; ++axis) {
    const auto u = static_cast<unsigned>(axis);
    const auto channel = static_cast<unsigned>(kRoll + axis);
    float e = state.attitude(axis) - ref[u].value;
    if (axis == 2) {
      e = wrapAngle(e);  // yaw error on the shortest way round
    }
    const ChannelPlant plant{drift[u], inertia[u]};
    const float u_raw = laws_[channel].update(t_s, e, rate(axis) - ref[u].rate, ref[u].accel, plant,
                                              status.channels[channel], limited_[channel] || mixer_saturated_);
    const float limit = axis == 2 ? limits_.torque_max[u] * yaw_authority_ : limits_.torque_max[u];
    torque(axis) = limitChannel(static_cast<Channel>(channel), u_raw, limit, limited);
    status.reference[channel] = ref[u].value;
  }
  return torque;
}

AxisReference ControlChain::shiftedYaw(AxisReference yaw, const VehicleState& state, float dt_s) {
  if (!(config_.yaw_rebase_rad > 0.0F)) {
    return yaw;
  }
  const float error = wrapAngle(state.attitude.z() - wrapAngle(yaw.value + yaw_offset_));
  if (std::fabs(error) > config_.yaw_rebase_rad) {
    yaw_offset_ = wrapAngle(yaw_offset_ + error);  // given up: the reference is where the vehicle points
  } else if (dt_s > 0.0F) {
    const float step = config_.yaw_return_rad_s * dt_s;  // back to ψ_d, no faster than the law can follow
    yaw_offset_ = yaw_offset_ > step ? yaw_offset_ - step : (yaw_offset_ < -step ? yaw_offset_ + step : 0.0F);
  }
  yaw.value = wrapAngle(yaw.value + yaw_offset_);
  return yaw;
}

void ControlChain::yieldYaw(bool lift_short, float dt_s) {
  if (!(config_.yaw_rebase_rad > 0.0F) || !(dt_s > 0.0F)) {
    return;
  }
  const float next =
      lift_short ? yaw_authority_ - dt_s * (1.0F / kYawYieldTimeS) : yaw_authority_ + dt_s * (1.0F / kYawRegainTimeS);
  yaw_authority_ = std::clamp(next, kYawYieldFloor, 1.0F);
}

float ControlChain::limitChannel(Channel c, float u, float limit, bool& limited) {
  bool clamped = false;
  const float out = clampAbs(u, limit, clamped);
  limited_[c] = clamped;
  limited = limited || clamped;
  return out;
}

void ControlChain::update(float t_s, float dt_s, const VehicleState& state, const Trajectory& trajectory,
                          ChainOutput& out, ChainStatus& status, bool position_due) {
  if (config_.kind == ControllerKind::PidCascade) {
    updatePid(t_s, dt_s, state, trajectory, out, status, position_due);
  } else {
    if (position_due) {
      held_position_ = positionLoop(t_s, state, trajectory, status);
    }
    const PositionResult& position = held_position_;
    yieldYaw(limited_[kZ] && position.accel_cmd.z() > 0.0F, dt_s);
    const AxisReference yaw = shiftedYaw(reference_.evaluate(trajectory, kAxisYaw, t_s), state, dt_s);
    const ThrustAttitude ta = thrustAttitude(position.accel_cmd, heading(state, yaw.value), config_.vehicle.mass_kg,
                                             config_.vehicle.gravity, tan_tilt_max_, limits_.min_vertical_accel);
    if (ta.tilt_limited) {
      limited_[kX] = true;  // the horizontal command was not flown in full
      limited_[kY] = true;
    }
    const FilteredCommand roll = filters_[0].update(ta.roll_rad, dt_s);
    const FilteredCommand pitch = filters_[1].update(ta.pitch_rad, dt_s);
    const std::array<AxisReference, 3> attitude_ref = {AxisReference{roll.value, roll.rate, roll.accel},
                                                       AxisReference{pitch.value, pitch.rate, pitch.accel}, yaw};
    bool limited = position.limited;
    const Eigen::Vector3f torque = attitudeLoop(t_s, state, attitude_ref, status, limited);

    out.accel_cmd = ta.accel;
    out.wrench = Eigen::Vector4f(ta.thrust_n, torque.x(), torque.y(), torque.z());
    out.mixer = mixer_.mix(out.wrench);
    mixer_saturated_ = out.mixer.saturated;
    status.tilt_limited = ta.tilt_limited;
    status.output_limited = limited;
  }

  std::uint32_t events = 0;
  for (const ChannelStatus& channel : status.channels) {
    events += channel.funnel_events;
  }
  status.funnel_events = events;
}

void ControlChain::updatePid(float t_s, float dt_s, const VehicleState& state, const Trajectory& trajectory,
                             ChainOutput& out, ChainStatus& status, bool position_due) {
  PidOutput pid{};
  pid_.update(t_s, dt_s, state, trajectory, mixer_saturated_, pid, position_due);
  // The funnels watch the cascade's errors: positions against the reference, attitudes against its setpoint.
  for (int axis = 0; axis < 3; ++axis) {
    const auto u = static_cast<unsigned>(axis);
    if (position_due) {
      const AxisReference ref = trajectory.evaluate(axis, t_s);
      laws_[u].monitor(t_s, state.position(axis) - ref.value, state.velocity(axis) - ref.rate, status.channels[u]);
      status.channels[u].command = pid.accel_cmd(axis);
      status.reference[u] = pid.reference[u];
    }
    const auto channel = static_cast<unsigned>(kRoll + axis);
    float e = state.attitude(axis) - pid.reference[channel];
    float e_dot = state.attitude_rate(axis);
    if (axis == 2) {
      e = wrapAngle(e);
      e_dot -= trajectory.evaluate(kAxisYaw, t_s).rate;
    }
    laws_[channel].monitor(t_s, e, e_dot, status.channels[channel]);
    status.channels[channel].command = pid.torque_nm(axis);
    status.reference[channel] = pid.reference[channel];
  }
  out.accel_cmd = pid.accel_cmd;
  out.wrench = Eigen::Vector4f(pid.thrust_n, pid.torque_nm.x(), pid.torque_nm.y(), pid.torque_nm.z());
  out.mixer = mixer_.mix(out.wrench);
  mixer_saturated_ = out.mixer.saturated;
  status.tilt_limited = pid.tilt_limited;
  status.output_limited = pid.output_limited;
}

}  // namespace funnelfc::control
