#pragma once
/// @file
/// Thrust and attitude reference from the position loop's virtual accelerations, paper eqs. (8)–(9).

#include <Eigen/Core>

namespace funnelfc::control {

/// Thrust magnitude and desired roll/pitch for one virtual acceleration command.
struct ThrustAttitude {
  float thrust_n = 0.0F;                    ///< U1 = m·sqrt(U1x² + U1y² + (U1z + g)²) [N]
  float roll_rad = 0.0F;                    ///< φ_d, eq. (8) [rad]
  float pitch_rad = 0.0F;                   ///< θ_d, eq. (9) [rad]
  Eigen::Vector3f accel{0.0F, 0.0F, 0.0F};  ///< the virtual acceleration actually used [m/s²]
  bool tilt_limited = false;                ///< the horizontal part was scaled down to respect the tilt limit
};

/// Maps @p accel_cmd (U1x, U1y, U1z) [m/s²] to thrust and attitude for yaw reference @p yaw_rad.
/// U1z + g is kept ≥ @p min_vertical_accel (> 0) and the horizontal part is scaled so that the thrust vector
/// tilts at most atan(@p tan_tilt_max) from vertical; asin's argument is clamped to [−1, 1].
[[nodiscard]] ThrustAttitude thrustAttitude(const Eigen::Vector3f& accel_cmd, float yaw_rad, float mass_kg,
                                            float gravity, float tan_tilt_max, float min_vertical_accel);

}  // namespace funnelfc::control
