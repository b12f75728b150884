#pragma once
/// @file
/// The robust variant of the paper's law (docs/design.md, "Robust variants"): its settings derived by rule from a
/// configuration's gains, so that every place that flies it (the default campaign's `ppc_robust`, the scenario
/// paper_robust.toml, the M4F benchmark) flies the same numbers; tests hold the files to this rule.

#include <array>

#include "funnelfc/control/control_chain.hpp"

namespace funnelfc::control {

/// The variant's constants.
inline constexpr float kRobustIntegralShare = 1.0F / 16.0F;  ///< γ_d = (k_s + K/φ)²/16: a quarter of critical
inline constexpr float kRobustGainRate = 0.2F;               ///< γ_K = 0.2·K/φ [1/s]
inline constexpr float kRobustGainLeak = 0.5F;               ///< σ [1/s]
inline constexpr float kRobustYawRebase = 1.0F;              ///< yaw given up beyond 1 rad of error
inline constexpr float kRobustThrustReserve = 0.25F;         ///< a quarter of the believed thrust kept for torques

/// Channel @p g's learning rates under the rule: the integral pole pair of ḋ̂ = γ_d·δ·S against the loop's own
/// gain inside the boundary layer, k_s + K/φ, at a quarter of critical damping; K̂ grows at 0.2·K/φ.
[[nodiscard]] constexpr ChannelAdaptation robustAdaptation(const ChannelGains& g) {
  const float loop_gain = g.k_s + g.k_robust / g.boundary;
  return ChannelAdaptation{loop_gain * loop_gain * kRobustIntegralShare, kRobustGainRate * g.k_robust / g.boundary,
                           kRobustGainLeak};
}

/// @p paper with the robust variant's settings: integral action and adaptive K on every channel, the measured
/// heading, yaw given up beyond 1 rad, the acceleration limits from the thrust margin. Built without assigning to
/// array elements (GCC 12's constant evaluation can corrupt a default-initialized std::array member so).
[[nodiscard]] constexpr ControllerConfig robustVariant(ControllerConfig paper) {
  const std::array<ChannelGains, kChannelCount>& g = paper.gains;
  paper.adaptation = std::array<ChannelAdaptation, kChannelCount>{
      robustAdaptation(g[kX]),    robustAdaptation(g[kY]),     robustAdaptation(g[kZ]),
      robustAdaptation(g[kRoll]), robustAdaptation(g[kPitch]), robustAdaptation(g[kYaw])};
  paper.measured_heading = true;
  paper.yaw_rebase_rad = kRobustYawRebase;
  paper.limits.accel_from_thrust = true;
  paper.limits.thrust_reserve = kRobustThrustReserve;
  return paper;
}

}  // namespace funnelfc::control
