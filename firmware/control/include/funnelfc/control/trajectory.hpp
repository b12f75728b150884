#pragma once
/// @file
/// Parametric reference trajectory with analytic derivatives.

#include <array>
#include <cstdint>

namespace funnelfc::control {

/// Axes of a trajectory, in the order of Trajectory::axes: the three positions and yaw. Not the channel order
/// (x, y, z, roll, pitch, yaw: control::Channel), where yaw is 5 and roll and pitch come from the position loop.
enum Axis : std::uint8_t { kAxisX = 0, kAxisY, kAxisZ, kAxisYaw, kAxisCount };

/// v(t) = offset + slope·t + amplitude·sin(ω·t + phase), and its analytic derivatives.
struct AxisTrajectory {
  float offset = 0.0F;     ///< [unit]
  float slope = 0.0F;      ///< [unit/s]
  float amplitude = 0.0F;  ///< [unit]
  float omega = 0.0F;      ///< [rad/s]
  float phase = 0.0F;      ///< [rad]
};

/// Reference value and derivatives of one axis.
struct AxisReference {
  float value = 0.0F;
  float rate = 0.0F;
  float accel = 0.0F;
};

/// Position (x, y, z) [m] and yaw [rad] reference. The paper scenario (SPEC §4): x = cos 0.5t,
/// y = sin 0.5t, z = 1 + 0.1t, ψ = 0.2 sin 0.1t.
struct Trajectory {
  std::array<AxisTrajectory, kAxisCount> axes{};  ///< x, y, z, yaw (control::Axis)

  [[nodiscard]] AxisReference evaluate(int axis, float t_s) const;
};

/// A constant reference: hold x, y, z [m] and yaw [rad] (rates and accelerations zero).
[[nodiscard]] Trajectory holdAt(float x_m, float y_m, float z_m, float yaw_rad);
/// A smooth move from @p from to @p to (x, y, z [m], yaw [rad]) over [t0_s, t0_s + duration_s]:
/// v = from + Δ·(τ − sin(2πτ)/(2π)), τ = (t − t0)/T. Velocity and acceleration are zero at both ends, the
/// peak speed is 2|Δ|/T. Valid on that interval only: afterwards the caller switches to a hold at @p to.
[[nodiscard]] Trajectory smoothMove(const std::array<float, 4>& from, const std::array<float, 4>& to, float t0_s,
                                    float duration_s);
/// @p trajectory held back by @p delay_s: the result at t equals @p trajectory at t − delay_s (offsets and
/// phases absorb the delay, so evaluation costs the same).
[[nodiscard]] Trajectory delayed(const Trajectory& trajectory, float delay_s);

}  // namespace funnelfc::control
