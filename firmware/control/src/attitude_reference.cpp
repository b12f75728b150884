#include "funnelfc/control/attitude_reference.hpp"

#include <algorithm>
#include <cmath>

namespace funnelfc::control {

ThrustAttitude thrustAttitude(const Eigen::Vector3f& accel_cmd, float yaw_rad, float mass_kg, float gravity,
                              float tan_tilt_max, float min_vertical_accel) {
  ThrustAttitude out{};
  // The thrust must point up: keep U1z + g positive, so that (9) never flips the vehicle.
  const float vertical = std::max(accel_cmd.z() + gravity, min_vertical_accel);
  float ax = accel_cmd.x();
  float ay = accel_cmd.y();
  float horizontal = std::sqrt(ax * ax + ay * ay);
  if (!std::isfinite(horizontal)) {
    horizontal = std::hypot(ax, ay);  // squares overflowed: hypot scales instead (rare, so not the default)
  }
  const float horizontal_max = vertical * tan_tilt_max;
  if (horizontal > horizontal_max) {
    const float scale = horizontal_max / horizontal;
    ax *= scale;
    ay *= scale;
    out.tilt_limited = true;
  }
  float norm = std::sqrt(ax * ax + ay * ay + vertical * vertical);
  if (!std::isfinite(norm)) {
    norm = std::hypot(ax, ay, vertical);
  }
  const float s = std::sin(yaw_rad);
  const float c = std::cos(yaw_rad);
  // asin's argument is ≤ 1 in exact arithmetic; clamp it so rounding never yields NaN.
  const float roll_arg = std::clamp((ax * s - ay * c) / norm, -1.0F, 1.0F);
  out.roll_rad = std::asin(roll_arg);                     // eq. (8)
  out.pitch_rad = std::atan2(ax * c + ay * s, vertical);  // eq. (9)
  out.thrust_n = mass_kg * norm;
  out.accel = Eigen::Vector3f(ax, ay, vertical - gravity);
  return out;
}

}  // namespace funnelfc::control
