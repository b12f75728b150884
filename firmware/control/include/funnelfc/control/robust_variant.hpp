#pragma once
/// @file
/// The robust variant of the paper's law (docs/design.md, "Robust variants"): its settings derived by rule from a
/// configuration's gains, so that every place that flies it (`[controller] variant = "robust"`: the default
/// campaign's `ppc_robust`, the scenario paper_robust.toml; the M4F benchmark) flies the same numbers.

#include <array>
#include <cstdint>

#include "funnelfc/control/control_chain.hpp"

namespace funnelfc::control {

/// The rule's constants for one channel.
struct RobustChannelRule {
  float integral_share;   ///< s_d: γ_d = s_d·(k_s + K/φ)² of the variant's gains
  float gain_rate_share;  ///< s_K: γ_K = s_K·K/φ [1/s]
  float k_s_scale;        ///< the variant's k_s over the configuration's
  float k_robust_scale;   ///< the variant's K over the configuration's
  float boundary_scale;   ///< the variant's φ over the configuration's
};

/// The rule: per channel, and for all channels the leak of K̂, where yaw is given up and the thrust reserve.
struct RobustRule {
  std::array<RobustChannelRule, kChannelCount> channels;
  float k_leak;          ///< σ [1/s]
  float yaw_rebase_rad;  ///< yaw given up beyond this error
  float thrust_reserve;  ///< share of the believed thrust kept for the torques
};

/// The rule's constants (x = y, roll = pitch: the vehicle is symmetric), from the search of tools/tune_robust.py on
/// the tuning campaign (seed 7, 60 runs, 272 candidates from s_d = 1/16, s_K = 0.2, scales 1, each first held to the
/// paper runs' bounds and SPEC §4; docs/design.md, "Robust variants").
inline constexpr RobustChannelRule kRobustXy{0.12890625F, 0.2F, 1.0F, 1.0F, 1.0F};
inline constexpr RobustChannelRule kRobustZ{1.0F / 16.0F, 0.2F, 1.0F, 1.0F, 1.0F};
inline constexpr RobustChannelRule kRobustRollPitch{1.0F / 16.0F, 0.2F, 1.5F, 1.5F, 2.0F / 3.0F};
inline constexpr RobustChannelRule kRobustYaw{1.0F / 16.0F, 0.2F, 1.0F, 1.0F, 1.0F};
inline constexpr RobustRule kRobustRule{
    {kRobustXy, kRobustXy, kRobustZ, kRobustRollPitch, kRobustRollPitch, kRobustYaw}, 0.5F, 1.0F, 0.25F};

/// A channel's gains under the rule: k_s, K and φ scaled, the funnel and the surface as configured.
[[nodiscard]] constexpr ChannelGains robustGains(ChannelGains g, const RobustChannelRule& r) {
  g.k_s *= r.k_s_scale;
  g.k_robust *= r.k_robust_scale;
  g.boundary *= r.boundary_scale;
  return g;
}

/// A channel's learning rates under the rule, of its variant gains @p g (robustGains()): the integral pole pair of
/// ḋ̂ = γ_d·δ·S against the loop's own gain inside the boundary layer, k_s + K/φ; K̂ grows at s_K·K/φ.
[[nodiscard]] constexpr ChannelAdaptation robustAdaptation(const ChannelGains& g, const RobustChannelRule& r,
                                                           float k_leak) {
  const float loop_gain = g.k_s + g.k_robust / g.boundary;
  return ChannelAdaptation{loop_gain * loop_gain * r.integral_share, r.gain_rate_share * g.k_robust / g.boundary,
                           k_leak};
}

/// @p paper with the robust variant's settings: its gains, integral action and adaptive K on every channel, the
/// measured heading, yaw given up beyond the rule's error, the acceleration limits from the thrust margin. Built
/// without assigning to array elements (GCC 12's constant evaluation can corrupt a default-initialized std::array
/// member so).
[[nodiscard]] constexpr ControllerConfig robustVariant(ControllerConfig paper, const RobustRule& rule = kRobustRule) {
  const std::array<ChannelGains, kChannelCount> g = paper.gains;
  const std::array<RobustChannelRule, kChannelCount>& r = rule.channels;
  paper.gains = std::array<ChannelGains, kChannelCount>{
      robustGains(g[kX], r[kX]),       robustGains(g[kY], r[kY]),         robustGains(g[kZ], r[kZ]),
      robustGains(g[kRoll], r[kRoll]), robustGains(g[kPitch], r[kPitch]), robustGains(g[kYaw], r[kYaw])};
  const std::array<ChannelGains, kChannelCount>& v = paper.gains;
  paper.adaptation = std::array<ChannelAdaptation, kChannelCount>{
      robustAdaptation(v[kX], r[kX], rule.k_leak),         robustAdaptation(v[kY], r[kY], rule.k_leak),
      robustAdaptation(v[kZ], r[kZ], rule.k_leak),         robustAdaptation(v[kRoll], r[kRoll], rule.k_leak),
      robustAdaptation(v[kPitch], r[kPitch], rule.k_leak), robustAdaptation(v[kYaw], r[kYaw], rule.k_leak)};
  paper.measured_heading = true;
  paper.yaw_rebase_rad = rule.yaw_rebase_rad;
  paper.limits.accel_from_thrust = true;
  paper.limits.thrust_reserve = rule.thrust_reserve;
  return paper;
}

/// One learning law of the robust variant alone (the default campaign's `ppc_integral` and `ppc_adaptive`).
enum class RobustPart : std::uint8_t { IntegralOnly, AdaptiveOnly };

/// A channel's learning rates of the variant with only @p part's rate kept.
[[nodiscard]] constexpr ChannelAdaptation partAdaptation(const ChannelAdaptation& a, RobustPart part) {
  return ChannelAdaptation{part == RobustPart::IntegralOnly ? a.bias_rate : 0.0F,
                           part == RobustPart::AdaptiveOnly ? a.k_rate : 0.0F, a.k_leak};
}

/// @p paper with the robust variant's gains and one of its learning laws, nothing else: the paper's heading, yaw
/// kept, the fixed acceleration limits. Built without assigning to array elements (see robustVariant()).
[[nodiscard]] constexpr ControllerConfig robustPart(ControllerConfig paper, RobustPart part,
                                                    const RobustRule& rule = kRobustRule) {
  const ControllerConfig robust = robustVariant(paper, rule);
  const std::array<ChannelAdaptation, kChannelCount>& a = robust.adaptation;
  paper.gains = robust.gains;
  paper.adaptation = std::array<ChannelAdaptation, kChannelCount>{
      partAdaptation(a[kX], part),    partAdaptation(a[kY], part),     partAdaptation(a[kZ], part),
      partAdaptation(a[kRoll], part), partAdaptation(a[kPitch], part), partAdaptation(a[kYaw], part)};
  return paper;
}

/// Which law a vehicle file flies (`[controller] variant`): the paper's as written, or the robust variant, which
/// the loaders turn into numbers with robustVariant() on the configuration as read. Kind PpcNftsmc only: the
/// variant is of the paper's law; the other kinds fly as configured whatever the variant.
enum class LawVariant : std::uint8_t { Paper, Robust };

/// Whether variant @p v changes @p config (kind PpcNftsmc with the robust variant).
[[nodiscard]] constexpr bool variantApplies(const ControllerConfig& config, LawVariant v) {
  return v == LawVariant::Robust && config.kind == ControllerKind::PpcNftsmc;
}

/// @p config as variant @p v flies it.
[[nodiscard]] constexpr ControllerConfig withVariant(const ControllerConfig& config, LawVariant v) {
  return variantApplies(config, v) ? robustVariant(config) : config;
}

}  // namespace funnelfc::control
