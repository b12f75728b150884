#include "funnelfc/control/funnel.hpp"

#include <cmath>

namespace funnelfc::control {

void Funnel::reset(const FunnelParams& params, float start_s) {
  span_ = params.delta0 - params.delta_inf;
  delta_inf_ = params.delta_inf;
  rate_ = params.rate;
  start_s_ = start_s;
}

void Funnel::rewiden(float delta0, float start_s) {
  span_ = delta0 > delta_inf_ ? delta0 - delta_inf_ : 0.0F;
  start_s_ = start_s;
}

FunnelSample Funnel::evaluate(float t_s) const {
  const float tau = t_s > start_s_ ? t_s - start_s_ : 0.0F;
  // Beyond an exponent of −87 the decay is below float's smallest normal number (e^−87 ≈ 1.6e-38): δ is δ∞ to
  // the last bit, and the derivatives are taken as zero instead of a subnormal. This also keeps expf off its
  // underflow path, which costs several times a normal call, on every channel once its funnel has settled.
  constexpr float kLowestExponent = -87.0F;
  const float exponent = -rate_ * tau;
  const float decayed = exponent > kLowestExponent ? span_ * std::exp(exponent) : 0.0F;
  return {decayed + delta_inf_, -rate_ * decayed, rate_ * rate_ * decayed};
}

}  // namespace funnelfc::control
