#include "funnelfc/control/funnel.hpp"

#include <cmath>

namespace funnelfc::control {

void Funnel::reset(const FunnelParams& params, float start_s) {
  span_ = params.delta0 - params.delta_inf;
  delta_inf_ = params.delta_inf;
  rate_ = params.rate;
  start_s_ = start_s;
  anchor_tau_ = 0.0F;  // e^0 = 1: the origin is an anchor without an exponential
  anchor_decayed_ = span_;
}

void Funnel::rewiden(float delta0, float start_s) {
  span_ = delta0 > delta_inf_ ? delta0 - delta_inf_ : 0.0F;
  start_s_ = start_s;
  anchor_tau_ = 0.0F;
  anchor_decayed_ = span_;
}

FunnelSample Funnel::evaluate(float t_s) {
  const float tau = t_s > start_s_ ? t_s - start_s_ : 0.0F;
  // Beyond an exponent of −87 the decay is below float's smallest normal number (e^−87 ≈ 1.6e-38): δ is δ∞ to
  // the last bit, and the derivatives are taken as zero instead of a subnormal. This also keeps expf off its
  // underflow path, which costs several times a normal call, on every channel once its funnel has settled.
  constexpr float kLowestExponent = -87.0F;
  const float exponent = -rate_ * tau;
  if (!(exponent > kLowestExponent)) {
    return {delta_inf_, 0.0F, 0.0F};
  }
  float x = rate_ * (tau - anchor_tau_);
  if (!(x >= 0.0F && x <= kSeriesReach)) {
    anchor_decayed_ = span_ * std::exp(exponent);
    anchor_tau_ = tau;
    x = 0.0F;
  }
  const float decayed = x > 0.0F ? anchor_decayed_ * expNegSmall(x) : anchor_decayed_;
  return {decayed + delta_inf_, -rate_ * decayed, rate_ * rate_ * decayed};
}

}  // namespace funnelfc::control
