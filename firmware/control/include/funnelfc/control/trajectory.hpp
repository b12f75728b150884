#pragma once
/// @file
/// Parametric reference trajectory with analytic derivatives.

#include <array>
#include <cstdint>
#include <limits>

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

/// Trajectory::evaluate for a loop that samples trajectories at a fixed rate. Per axis, sin and cos of the angle
/// ω·t + phase are stepped from an anchor (the time where sinf and cosf were last called) through the rotation by
/// Δ = ω·(t − t_anchor) from its series (sinCosSmall), while |Δ| ≤ kSeriesReach and the axis's ω and phase are the
/// anchor's; otherwise (another trajectory, a jump in time) the library functions anew and a new anchor. At 1 kHz
/// and ω = 0.5 rad/s that is one sinf/cosf pair in 250 periods. Values equal evaluate's to within a few float ulp
/// of the angle (the anchor's angle is rounded as evaluate's is), whatever was sampled before.
class TrajectorySampler {
 public:
  [[nodiscard]] AxisReference evaluate(const Trajectory& trajectory, int axis, float t_s);

 private:
  struct Anchor {
    float omega = std::numeric_limits<float>::quiet_NaN();  // NaN: no anchor yet (equals nothing)
    float phase = 0.0F;
    float t_s = 0.0F;
    float sin = 0.0F;
    float cos = 1.0F;
  };
  std::array<Anchor, kAxisCount> anchors_{};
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
