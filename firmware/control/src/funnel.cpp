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
  const float decayed = span_ * std::exp(-rate_ * tau);
  return {decayed + delta_inf_, -rate_ * decayed, rate_ * rate_ * decayed};
}

}  // namespace funnelfc::control
