#include "funnelfc/sim/environment.hpp"

#include <cmath>

namespace funnelfc::sim {

double DisturbanceTerm::value(double t_s) const {
  if (t_s < start_s || t_s >= end_s) {
    return 0.0;
  }
  const double tau = t_s - start_s;
  double v = offset;
  if (exp_amplitude != 0.0) {
    v += exp_amplitude * std::exp(-tau / exp_time_constant_s);
  }
  if (sine_amplitude != 0.0) {
    v += sine_amplitude * std::sin(sine_omega * tau + sine_phase);
  }
  return v;
}

DisturbanceVector DisturbanceProfile::evaluate(double t_s) const {
  DisturbanceVector d = DisturbanceVector::Zero();
  for (const DisturbanceTerm& term : terms) {
    const double v = term.value(t_s);
    for (int c = 0; c < 6; ++c) {
      if (term.channels[c]) {
        d(c) += v;
      }
    }
  }
  return d;
}

RotorArray EfficiencySchedule::evaluate(double t_s) const {
  RotorArray rho{1.0, 1.0, 1.0, 1.0};
  for (const EfficiencyStep& step : steps) {
    if (t_s + 1e-12 < step.time_s) {  // a step at a period boundary applies from that period on
      break;
    }
    rho = step.efficiency;
  }
  return rho;
}

}  // namespace funnelfc::sim
