#include "funnelfc/control/terminal.hpp"

#include <cmath>

namespace funnelfc::control {

void TerminalFunction::configure(float gamma, float epsilon) {
  gamma_ = gamma;
  epsilon_ = epsilon;
  l1_ = (2.0F - gamma) * std::pow(epsilon, gamma - 1.0F);
  l2_ = (gamma - 1.0F) * std::pow(epsilon, gamma - 2.0F);
}

TerminalFunction::Sample TerminalFunction::evaluate(float xi) const {
  const float magnitude = std::fabs(xi);
  if (magnitude >= epsilon_) {
    // |ξ|^(γ−1) = |ξ|^γ / |ξ|: one pow for both, and |ξ| ≥ ε > 0 here.
    const float power = std::pow(magnitude, gamma_);
    return {std::copysign(power, xi), gamma_ * power / magnitude};
  }
  return {l1_ * xi + l2_ * xi * magnitude, l1_ + 2.0F * l2_ * magnitude};
}

}  // namespace funnelfc::control
