#pragma once
/// @file
/// Prescribed-performance funnel, paper eq. (11).

#include "funnelfc/control/series.hpp"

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
///
/// The decay e^(−l·τ) (τ = t − origin) is kept from an anchor τa: near it, 0 ≤ l·(τ − τa) ≤ kSeriesReach,
/// e^(−l·τ) = e^(−l·τa)·e^(−l·(τ − τa)) with the second factor from its series (expNegSmall); anywhere else
/// (backwards, farther) the exponential is taken anew and becomes the anchor. So a loop that evaluates the
/// funnel at a fixed rate pays one exponential every kSeriesReach/l seconds, not one per period (at 1 kHz and
/// l = 3 /s, one in 42), and each value is the closed form's within a few float ulp, whatever the call history:
/// nothing accumulates from step to step.
class Funnel {
 public:
  /// Starts the funnel of @p params at time @p start_s [s].
  void reset(const FunnelParams& params, float start_s);

  /// Restarts the funnel at @p start_s with initial half-width @p delta0 (≥ δ∞), same δ∞ and rate.
  void rewiden(float delta0, float start_s);

  /// δ, δ̇, δ̈ at time @p t_s [s] (the closed form, from the anchor); times before the origin give the origin's
  /// values. Moves the anchor when @p t_s is not near it.
  [[nodiscard]] FunnelSample evaluate(float t_s);

  [[nodiscard]] float deltaInf() const { return delta_inf_; }

 private:
  float span_ = 0.0F;  // δ0 − δ∞
  float delta_inf_ = 1.0F;
  float rate_ = 1.0F;
  float start_s_ = 0.0F;
  float anchor_tau_ = 0.0F;      // τa [s]
  float anchor_decayed_ = 0.0F;  // (δ0 − δ∞)·e^(−l·τa), 0 once below float's normal range
};

}  // namespace funnelfc::control
