#include "funnelfc/sim/config_fingerprint.hpp"

#include <array>
#include <bit>
#include <cstring>

#include "funnelfc/sim/fnv1a.hpp"
#include "funnelfc/task/config_fingerprint.hpp"

namespace funnelfc::sim {
namespace {

using detail::fnvUpdate;
using detail::kFnvOffset;

// configFingerprint() serializes every field by name; the size checks of task/config_fingerprint.hpp (one list
// for both fingerprints) fail when a configuration struct gains a field.

/// FNV-1a over explicitly serialized fields (little-endian, floats by bit pattern).
class Fingerprint {
 public:
  void u8(std::uint8_t v) { bytes(&v, 1); }
  void u32(std::uint32_t v) {
    const std::array<std::uint8_t, 4> b = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8U),
                                           static_cast<std::uint8_t>(v >> 16U), static_cast<std::uint8_t>(v >> 24U)};
    bytes(b.data(), b.size());
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void vec3(const std::array<float, 3>& v) {
    f32(v[0]);
    f32(v[1]);
    f32(v[2]);
  }
  void tag(const char* name) {  // field names keep two layouts that happen to give equal bytes apart
    bytes(reinterpret_cast<const std::uint8_t*>(name), std::strlen(name) + 1);
  }
  [[nodiscard]] std::uint64_t value() const { return state_; }

 private:
  void bytes(const std::uint8_t* b, std::size_t n) { state_ = fnvUpdate(state_, b, n); }
  std::uint64_t state_ = kFnvOffset;
};

}  // namespace

std::uint64_t configFingerprint(const task::TaskConfig& c) {
  Fingerprint f;
  f.tag("funnelfc.TaskConfig.v1");
  const control::ControllerConfig& cc = c.controller;
  f.tag("vehicle");
  f.f32(cc.vehicle.mass_kg);
  f.f32(cc.vehicle.gravity);
  f.vec3(cc.vehicle.inertia);
  f.vec3(cc.vehicle.linear_drag);
  f.vec3(cc.vehicle.angular_drag);
  f.tag("mixer");
  f.f32(cc.mixer.arm_m);
  f.f32(cc.mixer.thrust_coeff);
  f.f32(cc.mixer.drag_torque_coeff);
  f.f32(cc.mixer.omega_min);
  f.f32(cc.mixer.omega_max);
  for (const float e : cc.mixer.efficiency) {
    f.f32(e);
  }
  f.tag("limits");
  f.vec3(cc.limits.accel_max);
  f.vec3(cc.limits.torque_max);
  f.f32(cc.limits.tilt_max_rad);
  f.f32(cc.limits.min_vertical_accel);
  f.tag("gains");
  for (const control::ChannelGains& g : cc.gains) {
    f.f32(g.funnel.delta0);
    f.f32(g.funnel.delta_inf);
    f.f32(g.funnel.rate);
    f.f32(g.alpha);
    f.f32(g.beta);
    f.f32(g.gamma);
    f.f32(g.k_s);
    f.f32(g.k_robust);
    f.f32(g.boundary);
  }
  f.tag("settings");
  task::hashControllerKind(f, cc);
  f.u8(static_cast<std::uint8_t>(cc.settings.switching));
  f.f32(cc.settings.epsilon);
  f.f32(cc.settings.funnel_guard);
  f.f32(cc.settings.recovery_ratio);
  f.u8(cc.settings.widen_initial_funnel ? 1U : 0U);
  f.tag("filter");
  f.f32(cc.filter_natural_frequency);
  f.f32(cc.filter_damping);
  f.tag("trajectory");
  for (const control::AxisTrajectory& a : c.trajectory.axes) {
    f.f32(a.offset);
    f.f32(a.slope);
    f.f32(a.amplitude);
    f.f32(a.omega);
    f.f32(a.phase);
  }
  f.tag("task");
  f.u32(c.rate_hz);
  f.u32(c.position_divider);
  f.tag("sensor_limits");
  f.f32(c.sensor_limits.max_position_m);
  f.f32(c.sensor_limits.max_speed_m_s);
  f.f32(c.sensor_limits.max_tilt_rad);
  f.f32(c.sensor_limits.max_rate_rad_s);
  f.u32(c.sensor_limits.stale_timeout_us);
  if (c.state_source == task::StateSource::Estimator) {  // the ideal path's fingerprint is the one it always had
    f.tag("raw_sensor_limits");
    f.f32(c.sensor_limits.max_gyro_rad_s);
    f.f32(c.sensor_limits.max_accel_m_s2);
    f.u32(c.sensor_limits.fix_timeout_us);
    f.u32(c.sensor_limits.max_rejected_fixes);
    f.tag("estimator");
    const estimation::EstimatorConfig& e = c.estimator;
    for (const float v :
         {e.gyro_noise_density, e.accel_noise_density, e.gyro_bias_walk, e.accel_bias_walk, e.fix_horizontal_sigma_m,
          e.fix_vertical_sigma_m, e.fix_yaw_sigma_rad, e.fix_velocity_sigma_m_s, e.gate_sigma, e.initial_tilt_sigma_rad,
          e.initial_yaw_sigma_rad, e.initial_velocity_sigma_m_s, e.initial_gyro_bias_sigma_rad_s,
          e.initial_accel_bias_sigma_m_s2, e.output_time_constant_s}) {
      f.f32(v);
    }
    f.u32(e.covariance_divider);
  }
  return f.value();
}

}  // namespace funnelfc::sim
