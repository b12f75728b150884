#pragma once
/// @file
/// Parametric reference trajectory with analytic derivatives.

#include <array>

namespace funnelfc::control {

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
  std::array<AxisTrajectory, 4> axes{};  ///< x, y, z, yaw

  [[nodiscard]] AxisReference evaluate(int axis, float t_s) const;
};

}  // namespace funnelfc::control
