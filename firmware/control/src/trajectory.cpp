#include "funnelfc/control/trajectory.hpp"

#include <cmath>

namespace funnelfc::control {

AxisReference Trajectory::evaluate(int axis, float t_s) const {
  const AxisTrajectory& a = axes[static_cast<unsigned>(axis)];
  if (std::fpclassify(a.amplitude) == FP_ZERO) {
    return {a.offset + a.slope * t_s, a.slope, 0.0F};
  }
  const float angle = a.omega * t_s + a.phase;
  const float s = a.amplitude * std::sin(angle);
  const float c = a.amplitude * std::cos(angle);
  return {a.offset + a.slope * t_s + s, a.slope + a.omega * c, -a.omega * a.omega * s};
}

}  // namespace funnelfc::control
