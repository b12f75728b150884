#pragma once
/// @file
/// A fingerprint of what a task flies: FNV-1a (32 bit) over the fields of a TaskConfig in a fixed order, floats
/// by their bit patterns, integers little-endian, one value per section so that a mismatch can say where it
/// lies. `constexpr`: a generated image knows its own at compile time, the host computes the same from a
/// scenario (funnel-sim --pil refuses an image that flies another configuration).
///
/// The estimator's section (its settings and the raw-sensor limits) counts only when the task flies on it
/// (StateSource::Estimator): a configuration on the true state has the fingerprint it had before the estimator
/// existed, whatever its unused estimator settings say.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

#include "funnelfc/task/task_config.hpp"

namespace funnelfc::task {

/// The fingerprint of a configuration by section, and its rate.
struct ConfigFingerprint {
  std::uint32_t rate_hz = 0;    ///< the control rate itself [Hz]
  std::uint32_t vehicle = 0;    ///< VehicleModel and MixerConfig (geometry, coefficients, rotor range, ρ̂)
  std::uint32_t limits = 0;     ///< ControlLimits
  std::uint32_t gains = 0;      ///< the six ChannelGains
  std::uint32_t settings = 0;   ///< ChannelSettings, command filter, position divider
  std::uint32_t failsafe = 0;   ///< SensorLimits of the state sample
  std::uint32_t reference = 0;  ///< Trajectory
  StateSource state_source = StateSource::Truth;
  std::uint32_t estimator = 0;  ///< EstimatorConfig and the raw-sensor SensorLimits; 0 with StateSource::Truth

  /// All sections and the rate in one value (the state source and the estimator's section with Estimator only).
  [[nodiscard]] constexpr std::uint32_t whole() const;
  [[nodiscard]] constexpr bool operator==(const ConfigFingerprint&) const = default;
};

// fingerprintOf() and sim::configFingerprint() hash every field, one by one. When a configuration struct gains a
// field its size changes and these fail: add the field to both, then update the size here (the one list).
template <class T, std::size_t Bytes>
struct FingerprintedSize {
  static_assert(sizeof(T) == Bytes, "update fingerprintOf() and sim::configFingerprint() for the added field");
  static constexpr bool ok = true;
};
static_assert(FingerprintedSize<control::FunnelParams, 12>::ok);
static_assert(FingerprintedSize<control::ChannelGains, 36>::ok);
static_assert(FingerprintedSize<control::ChannelAdaptation, 12>::ok);
static_assert(FingerprintedSize<control::ChannelSettings, 20>::ok);
static_assert(FingerprintedSize<control::VehicleModel, 44>::ok);
static_assert(FingerprintedSize<control::MixerConfig, 36>::ok);
static_assert(FingerprintedSize<control::ControlLimits, 40>::ok);
static_assert(FingerprintedSize<control::ControllerConfig, 616>::ok);
static_assert(FingerprintedSize<control::AxisTrajectory, 20>::ok);
static_assert(FingerprintedSize<control::Trajectory, 80>::ok);
static_assert(FingerprintedSize<SensorLimits, 36>::ok);
static_assert(FingerprintedSize<estimation::EstimatorConfig, 64>::ok);
static_assert(FingerprintedSize<TaskConfig, 808>::ok);

namespace detail {

/// FNV-1a, 32 bit, fed little-endian words.
class Fnv32 {
 public:
  constexpr void u8(std::uint8_t v) {
    state_ ^= v;
    state_ *= 16777619U;
  }
  constexpr void u32(std::uint32_t v) {
    for (unsigned shift = 0; shift < 32U; shift += 8U) {
      u8(static_cast<std::uint8_t>(v >> shift));
    }
  }
  constexpr void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  template <std::size_t N>
  constexpr void f32s(const std::array<float, N>& v) {
    for (const float x : v) {
      f32(x);
    }
  }
  [[nodiscard]] constexpr std::uint32_t value() const { return state_; }

 private:
  std::uint32_t state_ = 2166136261U;
};

}  // namespace detail

/// Feeds what was added to the controller after the paper into @p h, each only when it differs from the paper's:
/// the measured heading, yaw given up, the limits from the thrust margin and the learning rates (ChannelAdaptation)
/// when they are on, the controller kind, and the gains only that kind reads. Nothing for the
/// paper's law as written, so that its fingerprints stay what they were. @p Hasher has u8(uint8) and f32(float);
/// both fingerprints (this one and sim::configFingerprint) use it.
template <class Hasher>
constexpr void hashControllerKind(Hasher& h, const control::ControllerConfig& cc) {
  if (cc.measured_heading) {
    h.u8(0xA5U);  // a tag no kind byte (0, 1, 2) takes, so that heading + kind never reads as another kind
  }
  if (cc.yaw_rebase_rad > 0.0F) {
    h.u8(0xA8U);
    h.f32(cc.yaw_rebase_rad);
    h.f32(cc.yaw_return_rad_s);
  }
  if (cc.limits.accel_from_thrust) {
    h.u8(0xA6U);
    h.f32(cc.limits.thrust_reserve);
  }
  bool learns = false;
  for (const control::ChannelAdaptation& a : cc.adaptation) {
    learns = learns || a.bias_rate > 0.0F || a.k_rate > 0.0F;  // validated >= 0
  }
  if (learns) {
    h.u8(0xA7U);
    for (const control::ChannelAdaptation& a : cc.adaptation) {
      h.f32(a.bias_rate);
      h.f32(a.k_rate);
      h.f32(a.k_leak);
    }
  }
  if (cc.kind == control::ControllerKind::PpcNftsmc) {
    return;
  }
  h.u8(static_cast<std::uint8_t>(cc.kind));
  if (cc.kind != control::ControllerKind::PidCascade) {
    return;
  }
  const control::PidCascadeGains& g = cc.pid;
#define FUNNELFC_PID_HASH_S(field, rule) h.f32(g.field);
#define FUNNELFC_PID_HASH_V(field, rule) \
  for (const float x : g.field) {        \
    h.f32(x);                            \
  }
  FUNNELFC_PID_CASCADE_GAINS(FUNNELFC_PID_HASH_S, FUNNELFC_PID_HASH_V)
#undef FUNNELFC_PID_HASH_S
#undef FUNNELFC_PID_HASH_V
}

constexpr std::uint32_t ConfigFingerprint::whole() const {
  detail::Fnv32 h;
  for (const std::uint32_t v : {rate_hz, vehicle, limits, gains, settings, failsafe, reference}) {
    h.u32(v);
  }
  if (state_source == StateSource::Estimator) {
    h.u8(static_cast<std::uint8_t>(state_source));
    h.u32(estimator);
  }
  return h.value();
}

/// The fingerprint of @p c (fields in declaration order, section by section).
[[nodiscard]] constexpr ConfigFingerprint fingerprintOf(const TaskConfig& c) {
  const control::ControllerConfig& cc = c.controller;
  ConfigFingerprint f{};
  f.rate_hz = c.rate_hz;
  {
    detail::Fnv32 h;
    h.f32(cc.vehicle.mass_kg);
    h.f32(cc.vehicle.gravity);
    h.f32s(cc.vehicle.inertia);
    h.f32s(cc.vehicle.linear_drag);
    h.f32s(cc.vehicle.angular_drag);
    h.f32(cc.mixer.arm_m);
    h.f32(cc.mixer.thrust_coeff);
    h.f32(cc.mixer.drag_torque_coeff);
    h.f32(cc.mixer.omega_min);
    h.f32(cc.mixer.omega_max);
    h.f32s(cc.mixer.efficiency);
    f.vehicle = h.value();
  }
  {
    detail::Fnv32 h;
    h.f32s(cc.limits.accel_max);
    h.f32s(cc.limits.torque_max);
    h.f32(cc.limits.tilt_max_rad);
    h.f32(cc.limits.min_vertical_accel);
    f.limits = h.value();
  }
  {
    detail::Fnv32 h;
    for (const control::ChannelGains& g : cc.gains) {
      h.f32(g.funnel.delta0);
      h.f32(g.funnel.delta_inf);
      h.f32(g.funnel.rate);
      h.f32(g.alpha);
      h.f32(g.beta);
      h.f32(g.gamma);
      h.f32(g.k_s);
      h.f32(g.k_robust);
      h.f32(g.boundary);
    }
    f.gains = h.value();
  }
  {
    detail::Fnv32 h;
    hashControllerKind(h, cc);
    h.u8(static_cast<std::uint8_t>(cc.settings.switching));
    h.f32(cc.settings.epsilon);
    h.f32(cc.settings.funnel_guard);
    h.f32(cc.settings.recovery_ratio);
    h.u8(cc.settings.widen_initial_funnel ? 1U : 0U);
    h.f32(cc.filter_natural_frequency);
    h.f32(cc.filter_damping);
    h.u32(c.position_divider);
    f.settings = h.value();
  }
  {
    detail::Fnv32 h;
    h.f32(c.sensor_limits.max_position_m);
    h.f32(c.sensor_limits.max_speed_m_s);
    h.f32(c.sensor_limits.max_tilt_rad);
    h.f32(c.sensor_limits.max_rate_rad_s);
    h.u32(c.sensor_limits.stale_timeout_us);
    f.failsafe = h.value();
  }
  {
    detail::Fnv32 h;
    for (const control::AxisTrajectory& a : c.trajectory.axes) {
      h.f32(a.offset);
      h.f32(a.slope);
      h.f32(a.amplitude);
      h.f32(a.omega);
      h.f32(a.phase);
    }
    f.reference = h.value();
  }
  f.state_source = c.state_source;
  if (c.state_source == StateSource::Estimator) {
    detail::Fnv32 h;
    h.f32(c.sensor_limits.max_gyro_rad_s);
    h.f32(c.sensor_limits.max_accel_m_s2);
    h.u32(c.sensor_limits.fix_timeout_us);
    h.u32(c.sensor_limits.max_rejected_fixes);
    const estimation::EstimatorConfig& e = c.estimator;
    for (const float v :
         {e.gyro_noise_density, e.accel_noise_density, e.gyro_bias_walk, e.accel_bias_walk, e.fix_horizontal_sigma_m,
          e.fix_vertical_sigma_m, e.fix_yaw_sigma_rad, e.fix_velocity_sigma_m_s, e.gate_sigma, e.initial_tilt_sigma_rad,
          e.initial_yaw_sigma_rad, e.initial_velocity_sigma_m_s, e.initial_gyro_bias_sigma_rad_s,
          e.initial_accel_bias_sigma_m_s2, e.output_time_constant_s}) {
      h.f32(v);
    }
    h.u32(e.covariance_divider);
    f.estimator = h.value();
  }
  return f;
}

}  // namespace funnelfc::task
