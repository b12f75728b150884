#pragma once
/// @file
/// One channel of the PPC-NFTSMC law: paper eqs. (11)–(16) in physical units (SPEC §3).

#include <cstdint>

#include "funnelfc/control/error_transform.hpp"
#include "funnelfc/control/funnel.hpp"
#include "funnelfc/control/switching.hpp"
#include "funnelfc/control/terminal.hpp"

namespace funnelfc::control {

/// Gains of one channel.
struct ChannelGains {
  FunnelParams funnel{};
  float alpha = 1.0F;      ///< α > 0, linear surface gain [1/s]
  float beta = 0.3F;       ///< β > 0, terminal surface gain [1/s]
  float gamma = 0.7F;      ///< γ ∈ (0, 1), terminal exponent
  float k_s = 2.0F;        ///< k_s > 0, reaching-law feedback gain [1/s]
  float k_robust = 0.5F;   ///< K > 0, robust bound in physical units [channel unit/s²]
  float boundary = 0.05F;  ///< φ > 0, boundary layer of Sat/Tanh on S_phys [channel unit/s]
};

/// Beyond the paper (docs/design.md, "Robust variants"): what one channel learns in flight. Both rates
/// zero (the default) is the paper's law as written. The learning signal is δ·S, the surface in channel units
/// without the funnel's (1 − z²) weight, so that it does not fade at the funnel edge where S_phys does.
struct ChannelAdaptation {
  float bias_rate = 0.0F;  ///< γ_d ≥ 0 [1/s]: integral action, the lumped load d̂ with ḋ̂ = γ_d·δ·S; 0 = off
  float k_rate = 0.0F;  ///< γ_K ≥ 0 [1/s]: adaptive K, K̂ = K + k̂ with k̂̇ = γ_K·(δ|S| − φ) − σ·k̂ while
                        ///< δ|S| > φ and not shrinking, −σ·k̂ otherwise
  float k_leak = 0.5F;  ///< σ > 0 [1/s]: how fast k̂ leaks back to 0
};

/// Settings shared by all channels.
struct ChannelSettings {
  Switching switching = Switching::Sat;
  float epsilon = 0.02F;              ///< blend radius ε of the terminal function
  float funnel_guard = 0.99F;         ///< |z| clamp; reaching it is a funnel event
  float recovery_ratio = 0.6F;        ///< after an event the funnel is re-widened so that |z| = this ratio
  bool widen_initial_funnel = false;  ///< start: δ0 = max(δ0, 1.2·|e(0)|) instead of refusing
};

/// The channel's dynamics seen by the law: ë = f + g·U + D − v̈_d.
struct ChannelPlant {
  float drift = 0.0F;         ///< f, the known drift [channel unit/s²]
  float inverse_gain = 1.0F;  ///< 1/g > 0: 1 for a position channel, the inertia I for an attitude channel
};

/// What one update computed, for telemetry.
struct ChannelStatus {
  float error = 0.0F;               ///< e = v − v_d
  float delta = 0.0F;               ///< δ(t)
  float ratio = 0.0F;               ///< z = e/δ after the guard
  float xi = 0.0F;                  ///< ξ
  float xi_dot = 0.0F;              ///< ξ̇
  float surface = 0.0F;             ///< S, eq. (13)
  float surface_phys = 0.0F;        ///< S_phys = δ(1 − z²)·S [channel unit/s]
  float command = 0.0F;             ///< U
  float load = 0.0F;                ///< d̂, the learned load [channel unit/s²]; 0 unless bias_rate > 0
  float robust_gain = 0.0F;         ///< K̂ = K + k̂ in use [channel unit/s²]; K unless k_rate > 0
  bool funnel_event = false;        ///< the guard was reached on this update
  std::uint32_t funnel_events = 0;  ///< events since start
};

/// Why a channel could not start.
enum class StartResult : std::uint8_t {
  Ok,
  InitialErrorOutsideFunnel,  ///< δ0 ≤ |e(0)| and widening is off
  NonFiniteError,             ///< e(0) is NaN or infinite
};

/// What the sliding surface is built on: the transformed error ξ = atanh(e/δ) (PPC-NFTSMC, the paper) or the
/// error e itself (NFTSMC: the same law without prescribed performance). With Raw the funnel only monitors: δ,
/// e/δ and funnel events are still reported, and it is re-widened the same way.
enum class LawInput : std::uint8_t { Transformed, Raw };

/// How a funnel starts: at arming (an initial error at δ0 is refused unless widening is on) or in flight after the
/// reference changed (widened as needed, never refused).
enum class FunnelStart : std::uint8_t { Arming, Restart };

/// One PPC-NFTSMC channel. Call start() once, then update() every period.
class ChannelLaw {
 public:
  /// @p adaptation and @p authority (the channel's output limit in channel units, |d̂| ≤ it and K̂ ≤ max(K, it))
  /// are the variants beyond the paper; the defaults fly the paper's law.
  void configure(const ChannelGains& gains, const ChannelSettings& settings, LawInput input = LawInput::Transformed,
                 const ChannelAdaptation& adaptation = {}, float authority = 0.0F);

  /// Starts the funnel at @p t_s with the initial error @p e0; refuses δ0 ≤ |e0| unless widening is on.
  /// With FunnelStart::Restart (in flight, after the reference changed) it widens as needed instead of refusing, and
  /// keeps the funnel-event count and what the channel learned (the load does not change with the reference).
  [[nodiscard]] StartResult start(float t_s, float e0, FunnelStart how = FunnelStart::Arming);

  /// Computes U for error @p e, rate @p e_dot and reference acceleration @p ref_accel at @p t_s.
  /// On a funnel event the funnel is re-widened from the current error (counted in the status).
  /// With @p hold (the last command was not applied in full: a limit or the mixer) and on a funnel event nothing
  /// is learned on this update (anti-windup).
  float update(float t_s, float e, float e_dot, float ref_accel, const ChannelPlant& plant, ChannelStatus& status,
               bool hold = false);

  /// Tracks the funnel only, for a channel that another law controls: δ, e/δ, ξ and funnel events (re-widened as
  /// in update()) in @p status; surface and command untouched but for zeroed surfaces.
  void monitor(float t_s, float e, float e_dot, ChannelStatus& status);

  [[nodiscard]] const ChannelGains& gains() const { return gains_; }

 private:
  /// Evaluates the funnel at @p t_s and transforms @p e; on a funnel event re-widens it (counted). Fills the
  /// status's error, δ, ratio and events.
  TransformedError trackFunnel(float t_s, float e, float e_dot, FunnelSample& funnel, ChannelStatus& status);
  [[nodiscard]] float untransformed(float e, float e_dot, float ref_accel, const ChannelPlant& plant,
                                    ChannelStatus& status) const;
  /// Advances d̂ and k̂ by the time since the last update from @p signal = δ·S (channel units/s), unless @p hold.
  void learn(float t_s, float signal, bool hold);

  ChannelGains gains_{};
  ChannelSettings settings_{};
  LawInput input_ = LawInput::Transformed;
  TerminalFunction terminal_{};
  Funnel funnel_{};
  std::uint32_t events_ = 0;
  ChannelAdaptation adaptation_{};
  bool learning_ = false;  // a rate of adaptation_ is on: learn() runs (the paper's law pays nothing for it)
  float authority_ = 0.0F;
  float load_ = 0.0F;           // d̂
  float k_extra_ = 0.0F;        // k̂
  float last_update_s_ = 0.0F;  // when learn() last ran (start() sets it)
  float last_signal_ = 0.0F;    // δ·S of that update
};

}  // namespace funnelfc::control
