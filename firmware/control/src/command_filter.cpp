#include "funnelfc/control/command_filter.hpp"

#include <cmath>

namespace funnelfc::control {

void CommandFilter::configure(float natural_frequency, float damping) {
  omega2_ = natural_frequency * natural_frequency;
  two_zeta_omega_ = 2.0F * damping * natural_frequency;
}

void CommandFilter::reset(float value) { state_ = {value, 0.0F, 0.0F}; }

FilteredCommand CommandFilter::update(float input, float dt_s) {
  if (!std::isfinite(input)) {
    return state_;  // a non-finite command would stay in the state for ever: hold the last good one
  }
  state_.accel = omega2_ * (input - state_.value) - two_zeta_omega_ * state_.rate;
  state_.rate += state_.accel * dt_s;
  state_.value += state_.rate * dt_s;
  return state_;
}

}  // namespace funnelfc::control
