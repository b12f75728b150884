#pragma once
/// @file
/// Prescribed-performance funnel, paper eq. (11).

namespace funnelfc::control {

/// Shape of one channel's funnel δ(t) = (δ0 − δ∞)·e^(−l·t) + δ∞.
struct FunnelParams {
  float delta0 = 1.0F;     ///< initial half-width δ0 [channel unit]
  float delta_inf = 0.1F;  ///< steady-state half-width δ∞ [channel unit], 0 < δ∞ ≤ δ0
  float rate = 1.0F;       ///< decay rate l [1/s], > 0
};

/// The funnel and its first two time derivatives at one instant.
struct FunnelSample {
  float delta = 1.0F;       ///< δ [channel unit]
  float delta_dot = 0.0F;   ///< δ̇ [channel unit/s]
  float delta_ddot = 0.0F;  ///< δ̈ [channel unit/s²]
};

/// Funnel with its own time origin, so that a recovery can re-widen it from the current error.
class Funnel {
 public:
  /// Starts the funnel of @p params at time @p start_s [s].
  void reset(const FunnelParams& params, float start_s);

  /// Restarts the funnel at @p start_s with initial half-width @p delta0 (≥ δ∞), same δ∞ and rate.
  void rewiden(float delta0, float start_s);

  /// δ, δ̇, δ̈ in closed form at time @p t_s [s]; times before the origin give the origin's values.
  [[nodiscard]] FunnelSample evaluate(float t_s) const;

  [[nodiscard]] float deltaInf() const { return delta_inf_; }

 private:
  float span_ = 0.0F;  // δ0 − δ∞
  float delta_inf_ = 1.0F;
  float rate_ = 1.0F;
  float start_s_ = 0.0F;
};

}  // namespace funnelfc::control
