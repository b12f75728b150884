#include "funnelfc/control/mixer.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace funnelfc::control {

void Mixer::configure(const MixerConfig& config) {
  config_ = config;
  const float d = config.arm_m;
  const float kappa = config.drag_torque_coeff / config.thrust_coeff;
  // SPEC §2: U1 = ΣT, U2 = d(T4 − T2), U3 = d(T3 − T1), U4 = (k/b)(−T1 + T2 − T3 + T4).
  effectiveness_ << 1.0F, 1.0F, 1.0F, 1.0F,  //
      0.0F, -d, 0.0F, d,                     //
      -d, 0.0F, d, 0.0F,                     //
      -kappa, kappa, -kappa, kappa;
  allocation_ = effectiveness_.inverse();
  for (int i = 0; i < kRotorCount; ++i) {
    const float gain = config.efficiency[static_cast<unsigned>(i)] * config.thrust_coeff;
    thrust_min_(i) = gain * config.omega_min * config.omega_min;
    thrust_max_(i) = gain * config.omega_max * config.omega_max;
    inverse_gain_(i) = 1.0F / gain;
  }
  const float span = config.omega_max - config.omega_min;
  inverse_span_ = span > 0.0F ? 1.0F / span : 0.0F;
  // |U| the rotors can produce at most, per component (all thrust on the rotors that help).
  const float total = thrust_max_.sum();
  request_bound_ = Eigen::Vector4f(total, d * total, d * total, kappa * total);
}

MixerOutput Mixer::mix(const Eigen::Vector4f& wrench) const {
  MixerOutput out;
  Eigen::Vector4f thrust = thrust_min_;
  out.roll_pitch_scale = 0.0F;
  out.yaw_scale = 0.0F;
  out.thrust_clipped = false;
  out.invalid_input = !wrench.allFinite();
  out.saturated = true;
  if (!out.invalid_input) {
    // A request beyond what the rotors could ever give is clipped to that first, so that the allocation
    // below cannot overflow (a float near its maximum times the allocation matrix is inf, and inf·0 is NaN).
    const Eigen::Vector4f request = wrench.cwiseMax(-request_bound_).cwiseMin(request_bound_);
    const float c = allocation_(0, 0) * request(0);  // the collective column is uniform: ΣT/4 per rotor
    Eigen::Vector4f roll_pitch = allocation_.col(1) * request(1) + allocation_.col(2) * request(2);
    const Eigen::Vector4f yaw = allocation_.col(3) * request(3);

    // 1. Largest share s of roll/pitch for which some collective level fits every rotor:
    //    max_i(lo_i − s·rp_i) ≤ min_j(hi_j − s·rp_j)  ⇔  s·(rp_j − rp_i) ≤ hi_j − lo_i for all i, j.
    //    Of each pair of rotors only the ordering with the positive spread can bind: six checks, not twelve.
    //    The smallest ratio is kept as numerator/denominator (denominators > 0): one division at the end.
    float rp_num = 1.0F;
    float rp_den = 1.0F;
    for (int i = 0; i < kRotorCount; ++i) {
      for (int j = i + 1; j < kRotorCount; ++j) {
        const float spread = roll_pitch(j) - roll_pitch(i);
        const bool up = spread > 0.0F;
        const float magnitude = up ? spread : -spread;
        const float room = up ? thrust_max_(j) - thrust_min_(i) : thrust_max_(i) - thrust_min_(j);
        if (magnitude > 0.0F && room * rp_den < rp_num * magnitude) {
          rp_num = room;
          rp_den = magnitude;
        }
      }
    }
    const float rp_scale = std::max(rp_num / rp_den, 0.0F);
    roll_pitch *= rp_scale;

    // 2. Collective thrust clipped into the band roll/pitch leaves.
    const float level_lo = (thrust_min_ - roll_pitch).maxCoeff();
    const float level_hi = (thrust_max_ - roll_pitch).minCoeff();
    const float level = std::clamp(c, level_lo, level_hi);
    out.thrust_clipped = level < c || level > c;
    thrust = roll_pitch.array() + level;

    // 3. Yaw: the largest share that keeps every rotor inside its range.
    float yaw_num = 1.0F;
    float yaw_den = 1.0F;
    for (int i = 0; i < kRotorCount; ++i) {
      const bool up = yaw(i) > 0.0F;
      const float magnitude = up ? yaw(i) : -yaw(i);
      const float room = up ? thrust_max_(i) - thrust(i) : thrust(i) - thrust_min_(i);
      if (magnitude > 0.0F && room * yaw_den < yaw_num * magnitude) {
        yaw_num = room;
        yaw_den = magnitude;
      }
    }
    const float yaw_scale = std::max(yaw_num / yaw_den, 0.0F);
    thrust += yaw * yaw_scale;
    thrust = thrust.cwiseMax(thrust_min_).cwiseMin(thrust_max_);  // rounding only

    out.roll_pitch_scale = rp_scale;
    out.yaw_scale = yaw_scale;
    out.saturated = rp_scale < 1.0F || yaw_scale < 1.0F || out.thrust_clipped;
  }

  for (int i = 0; i < kRotorCount; ++i) {
    const auto u = static_cast<unsigned>(i);
    const float speed = std::sqrt(thrust(i) * inverse_gain_(i));  // Ω = sqrt(T / (ρ̂ b))
    out.rotor_speed_rad_s[u] = std::clamp(speed, config_.omega_min, config_.omega_max);
    out.normalized[u] = (out.rotor_speed_rad_s[u] - config_.omega_min) * inverse_span_;
  }
  out.achieved = effectiveness_ * thrust;
  return out;
}

Eigen::Vector4f Mixer::wrenchFromSpeeds(const std::array<float, kRotorCount>& speeds,
                                        const std::array<float, kRotorCount>& efficiency) const {
  Eigen::Vector4f thrust;
  for (int i = 0; i < kRotorCount; ++i) {
    const auto u = static_cast<unsigned>(i);
    thrust(i) = efficiency[u] * config_.thrust_coeff * speeds[u] * speeds[u];
  }
  return effectiveness_ * thrust;
}

}  // namespace funnelfc::control
