#include "funnelfc/control/error_transform.hpp"

#include <cmath>

namespace funnelfc::control {

TransformedError transformError(float e, float e_dot, const FunnelSample& funnel, float guard) {
  TransformedError out{};
  const float inv_delta = 1.0F / funnel.delta;
  float z = e * inv_delta;
  // atanh diverges at |z| = 1: clamp below it and report the event. A NaN error stays NaN, so that the
  // command is NaN and the caller's output check catches it, instead of a full-scale command of either sign.
  if (std::fabs(z) >= guard) {
    z = std::copysign(guard, z);
    out.at_guard = true;
  }
  out.z = z;
  out.one_minus_z2 = (1.0F - z) * (1.0F + z);
  const float inv_one_minus_z2 = 1.0F / out.one_minus_z2;                // one division serves ξ and ξ̇
  out.xi = 0.5F * std::log1p(2.0F * z * (1.0F + z) * inv_one_minus_z2);  // 2z/(1 − z)
  out.z_dot = (e_dot - z * funnel.delta_dot) * inv_delta;
  out.xi_dot = out.z_dot * inv_one_minus_z2;
  return out;
}

}  // namespace funnelfc::control
