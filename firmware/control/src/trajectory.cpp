#include "funnelfc/control/trajectory.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "funnelfc/control/series.hpp"

namespace funnelfc::control {
namespace {

/// The axis's value and derivatives at @p t_s from sin and cos of its angle there.
AxisReference fromAngle(const AxisTrajectory& a, float t_s, float sin_angle, float cos_angle) {
  const float s = a.amplitude * sin_angle;
  const float c = a.amplitude * cos_angle;
  return {a.offset + a.slope * t_s + s, a.slope + a.omega * c, -a.omega * a.omega * s};
}

/// The anchor's key: the same float, bit for bit (the default anchor's NaN is no trajectory's).
bool sameBits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

}  // namespace

AxisReference Trajectory::evaluate(int axis, float t_s) const {
  const AxisTrajectory& a = axes[static_cast<unsigned>(axis)];
  if (std::fpclassify(a.amplitude) == FP_ZERO) {
    return {a.offset + a.slope * t_s, a.slope, 0.0F};
  }
  const float angle = a.omega * t_s + a.phase;
  return fromAngle(a, t_s, std::sin(angle), std::cos(angle));
}

AxisReference TrajectorySampler::evaluate(const Trajectory& trajectory, int axis, float t_s) {
  const auto u = static_cast<unsigned>(axis);
  const AxisTrajectory& a = trajectory.axes[u];
  if (std::fpclassify(a.amplitude) == FP_ZERO) {
    return trajectory.evaluate(axis, t_s);  // no angle to step
  }
  Anchor& anchor = anchors_[u];
  const float delta = a.omega * (t_s - anchor.t_s);
  if (sameBits(anchor.omega, a.omega) && sameBits(anchor.phase, a.phase) && std::fabs(delta) <= kSeriesReach) {
    const SinCos d = sinCosSmall(delta);
    return fromAngle(a, t_s, anchor.sin * d.cos + anchor.cos * d.sin, anchor.cos * d.cos - anchor.sin * d.sin);
  }
  const float angle = a.omega * t_s + a.phase;
  anchor = {a.omega, a.phase, t_s, std::sin(angle), std::cos(angle)};
  return fromAngle(a, t_s, anchor.sin, anchor.cos);
}

Trajectory holdAt(float x_m, float y_m, float z_m, float yaw_rad) {
  Trajectory t{};
  t.axes[0].offset = x_m;
  t.axes[1].offset = y_m;
  t.axes[2].offset = z_m;
  t.axes[3].offset = yaw_rad;
  return t;
}

Trajectory smoothMove(const std::array<float, 4>& from, const std::array<float, 4>& to, float t0_s, float duration_s) {
  constexpr float kTwoPi = 2.0F * std::numbers::pi_v<float>;
  Trajectory t{};
  for (std::size_t i = 0; i < t.axes.size(); ++i) {
    const float delta = to[i] - from[i];
    AxisTrajectory& a = t.axes[i];
    a.slope = delta / duration_s;
    a.offset = from[i] - a.slope * t0_s;
    a.omega = kTwoPi / duration_s;
    a.phase = -a.omega * t0_s;
    a.amplitude = -delta / kTwoPi;
  }
  return t;
}

Trajectory delayed(const Trajectory& trajectory, float delay_s) {
  Trajectory out = trajectory;
  for (AxisTrajectory& a : out.axes) {
    a.offset -= a.slope * delay_s;  // offset + slope·(t − d) = (offset − slope·d) + slope·t
    a.phase -= a.omega * delay_s;   // sin(ω(t − d) + φ) = sin(ωt + (φ − ωd))
  }
  return out;
}

}  // namespace funnelfc::control
