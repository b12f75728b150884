#include "funnelfc/control/channel_law.hpp"

#include <cmath>

namespace funnelfc::control {

void ChannelLaw::configure(const ChannelGains& gains, const ChannelSettings& settings, LawInput input,
                           const ChannelAdaptation& adaptation, float authority) {
  gains_ = gains;
  settings_ = settings;
  input_ = input;
  adaptation_ = adaptation;
  authority_ = authority;
  learning_ = adaptation.bias_rate > 0.0F || adaptation.k_rate > 0.0F;
  load_ = 0.0F;
  k_extra_ = 0.0F;
  last_update_s_ = 0.0F;
  last_signal_ = 0.0F;
  terminal_.configure(gains.gamma, settings.epsilon);
  funnel_.reset(gains.funnel, 0.0F);
  events_ = 0;
}

StartResult ChannelLaw::start(float t_s, float e0, FunnelStart how) {
  const bool restart = how == FunnelStart::Restart;
  if (!restart) {
    events_ = 0;
    load_ = 0.0F;
    k_extra_ = 0.0F;
  }
  last_update_s_ = t_s;
  last_signal_ = 0.0F;
  if (!std::isfinite(e0)) {
    return StartResult::NonFiniteError;
  }
  FunnelParams params = gains_.funnel;
  const float magnitude = std::fabs(e0);
  if (params.delta0 <= magnitude) {
    if (!settings_.widen_initial_funnel && !restart) {
      return StartResult::InitialErrorOutsideFunnel;
    }
    params.delta0 = 1.2F * magnitude;  // SPEC §3: the documented remedy δ0 = max(δ0, 1.2·|e(0)|)
  }
  funnel_.reset(params, t_s);
  return StartResult::Ok;
}

TransformedError ChannelLaw::trackFunnel(float t_s, float e, float e_dot, FunnelSample& funnel, ChannelStatus& status) {
  funnel = funnel_.evaluate(t_s);
  TransformedError tr = transformError(e, e_dot, funnel, settings_.funnel_guard);
  status.funnel_event = tr.at_guard;
  if (tr.at_guard) {
    // Recovery: restart the funnel from the current error so that |z| = recovery_ratio; δ then shrinks
    // again towards δ∞ at the configured rate.
    ++events_;
    const float widened = std::fabs(e) / settings_.recovery_ratio;
    funnel_.rewiden(widened > funnel.delta ? widened : funnel.delta, t_s);
    funnel = funnel_.evaluate(t_s);
    tr = transformError(e, e_dot, funnel, settings_.funnel_guard);
  }
  status.error = e;
  status.delta = funnel.delta;
  status.ratio = tr.z;
  status.funnel_events = events_;
  return tr;
}

void ChannelLaw::monitor(float t_s, float e, float e_dot, ChannelStatus& status) {
  FunnelSample funnel{};
  const TransformedError tr = trackFunnel(t_s, e, e_dot, funnel, status);
  status.xi = tr.xi;
  status.xi_dot = tr.xi_dot;
  status.surface = 0.0F;
  status.surface_phys = 0.0F;
}

float ChannelLaw::update(float t_s, float e, float e_dot, float ref_accel, const ChannelPlant& plant,
                         ChannelStatus& status, bool hold) {
  FunnelSample funnel{};
  const TransformedError tr = trackFunnel(t_s, e, e_dot, funnel, status);
  status.load = load_;
  status.robust_gain = gains_.k_robust + k_extra_;
  if (input_ == LawInput::Raw) {
    const float u = untransformed(e, e_dot, ref_accel, plant, status);
    if (learning_) {
      learn(t_s, status.surface, hold || tr.at_guard);
    }
    return u;
  }

  const TerminalFunction::Sample terminal = terminal_.evaluate(tr.xi);
  const float sig = terminal.value;
  const float sig_slope = terminal.slope;
  const float surface = tr.xi_dot + gains_.alpha * tr.xi + gains_.beta * sig;  // eq. (13)
  const float scale = funnel.delta * tr.one_minus_z2;                          // δ(1 − z²)
  const float surface_phys = scale * surface;
  const float sw = switchingFunction(settings_.switching, surface_phys, gains_.boundary);

  // Eqs. (15)–(16) multiplied through by δ(1 − z²) (SPEC §3): the first four terms are the funnel's own
  // motion, the bracket the surface dynamics and reaching law, K·sw the robust term with D̄ + η = K·r.
  const float funnel_terms = 2.0F * tr.z_dot * funnel.delta_dot + tr.z * funnel.delta_ddot -
                             2.0F * funnel.delta * tr.z * tr.z_dot * tr.xi_dot;  // ż/(1 − z²) = ξ̇
  const float surface_terms =
      scale * (gains_.alpha * tr.xi_dot + gains_.beta * sig_slope * tr.xi_dot + gains_.k_s * surface);
  // Beyond the paper: K̂ = K + k̂ in place of K and the learned load d̂ taken off (both 0 with adaptation off).
  const float robust = status.robust_gain * sw + load_;
  const float u = (-plant.drift + ref_accel + funnel_terms - surface_terms - robust) * plant.inverse_gain;

  status.xi = tr.xi;
  status.xi_dot = tr.xi_dot;
  status.surface = surface;
  status.surface_phys = surface_phys;
  status.command = u;
  if (learning_) {
    learn(t_s, funnel.delta * surface, hold || tr.at_guard);
  }
  return u;
}

void ChannelLaw::learn(float t_s, float signal, bool hold) {
  const float dt = t_s - last_update_s_;
  last_update_s_ = t_s;
  if (!std::isfinite(signal)) {
    return;  // nothing finite to learn from
  }
  const float previous = last_signal_;
  last_signal_ = signal;
  if (hold || !(dt > 0.0F)) {
    return;  // anti-windup, or no time passed
  }
  const float excess = std::fabs(signal) - gains_.boundary;  // > 0: outside the boundary layer (reaching)
  if (adaptation_.bias_rate > 0.0F && !(excess > 0.0F)) {
    // Conditional integration: only inside the layer, where the loop is linear; in the reaching phase the robust
    // term is at ±K̂ anyway and integrating would wind up.
    const float next = load_ + adaptation_.bias_rate * signal * dt;
    load_ = next > authority_ ? authority_ : (next < -authority_ ? -authority_ : next);  // projection |d̂| ≤ U_max
  }
  if (adaptation_.k_rate > 0.0F) {
    // K̂ grows only where K fails to dominate the load: outside the layer (dead zone) and while |δ·S| is not
    // shrinking (the reaching condition S·Ṡ < 0 fails). A reaching phase that converges, as after the start or a
    // step, leaves K̂ alone.
    const bool reaching = std::fabs(signal) < std::fabs(previous);
    const float growth = excess > 0.0F && !reaching ? adaptation_.k_rate * excess : 0.0F;
    const float grown = k_extra_ + (growth - adaptation_.k_leak * k_extra_) * dt;
    const float ceiling = authority_ > gains_.k_robust ? authority_ - gains_.k_robust : 0.0F;
    k_extra_ = grown < 0.0F ? 0.0F : (grown > ceiling ? ceiling : grown);
  }
}

float ChannelLaw::untransformed(float e, float e_dot, float ref_accel, const ChannelPlant& plant,
                                ChannelStatus& status) const {
  // The same surface and reaching law on e itself: ξ = e, so δ(1 − z²) = 1 and the funnel's own motion drops out.
  const TerminalFunction::Sample terminal = terminal_.evaluate(e);
  const float surface = e_dot + gains_.alpha * e + gains_.beta * terminal.value;
  const float sw = switchingFunction(settings_.switching, surface, gains_.boundary);
  const float surface_terms = gains_.alpha * e_dot + gains_.beta * terminal.slope * e_dot + gains_.k_s * surface;
  const float u = (-plant.drift + ref_accel - surface_terms - status.robust_gain * sw - load_) * plant.inverse_gain;
  status.xi = e;
  status.xi_dot = e_dot;
  status.surface = surface;
  status.surface_phys = surface;
  status.command = u;
  return u;
}

}  // namespace funnelfc::control
