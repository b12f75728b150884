#pragma once
/// @file
/// What every controller of the chain shares: channel indices, the controller's model of the vehicle, its output
/// limits and the measured state.

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace funnelfc::control {

/// Channel indices, in the order used by every per-channel array.
enum Channel : std::uint8_t { kX = 0, kY, kZ, kRoll, kPitch, kYaw, kChannelCount };

/// A vector of the configuration: plain arrays keep every configuration struct a literal type (constexpr data
/// of a generated image, compile-time validation); the math converts with toEigen().
using Vec3 = std::array<float, 3>;

/// @p v as the Eigen vector the math uses (same bits).
[[nodiscard]] inline Eigen::Vector3f toEigen(const Vec3& v) { return {v[0], v[1], v[2]}; }

/// The controller's model of the vehicle (paper Table 1 plus the project's drag defaults, SPEC §2).
struct VehicleModel {
  float mass_kg = 0.8F;
  float gravity = 9.81F;                   ///< [m/s²]
  Vec3 inertia{0.082F, 0.082F, 0.149F};    ///< Ixx, Iyy, Izz [kg·m²]
  Vec3 linear_drag{0.01F, 0.01F, 0.01F};   ///< c_x, c_y, c_z [N·s/m]
  Vec3 angular_drag{0.01F, 0.01F, 0.01F};  ///< c_φ, c_θ, c_ψ [N·m·s/rad]
};

/// Output limits.
struct ControlLimits {
  Vec3 accel_max{3.0F, 3.0F, 3.0F};   ///< |U1x|, |U1y|, |U1z| [m/s²]
  Vec3 torque_max{1.2F, 1.2F, 0.5F};  ///< |U2|, |U3|, |U4| [N·m]
  float tilt_max_rad = 0.5F;          ///< thrust-vector tilt from vertical [rad]
  float min_vertical_accel = 1.0F;    ///< floor of U1z + g [m/s²]
  /// Beyond the paper: |U1z| from the thrust margin of the believed rotors instead of accel_max[2], and |U1x|,
  /// |U1y| no more than that thrust can give sideways (flownLimits()). Vehicle file: `[limits] accel_from_thrust`.
  bool accel_from_thrust = false;
  float thrust_reserve = 0.25F;  ///< share of the believed maximum thrust kept for the torques, [0, 1)
};

/// @p value clamped to [−@p limit, @p limit]; sets @p limited when it had to clamp.
[[nodiscard]] inline float clampAbs(float value, float limit, bool& limited) {
  if (value > limit) {
    limited = true;
    return limit;
  }
  if (value < -limit) {
    limited = true;
    return -limit;
  }
  return value;
}

/// Measured vehicle state (SPEC §2 frame: x, y horizontal, z up; Euler angles and their rates).
struct VehicleState {
  Eigen::Vector3f position{0.0F, 0.0F, 0.0F};       ///< [m]
  Eigen::Vector3f velocity{0.0F, 0.0F, 0.0F};       ///< [m/s]
  Eigen::Vector3f attitude{0.0F, 0.0F, 0.0F};       ///< φ, θ, ψ [rad]
  Eigen::Vector3f attitude_rate{0.0F, 0.0F, 0.0F};  ///< φ̇, θ̇, ψ̇ [rad/s]
};

}  // namespace funnelfc::control
