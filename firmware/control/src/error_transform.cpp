#include "funnelfc/control/error_transform.hpp"

#include <bit>
#include <cmath>
#include <cstdint>

namespace funnelfc::control {
namespace {

/// atanh s = s·(1 + s²/3 + s⁴/5 + s⁶/7 + s⁸/9) for |s| ≤ 3 − 2√2 ≈ 0.1716: the first term left out, s¹⁰/11, is
/// below 2.3e-9 of the result (0.04 ulp).
float atanhSeries(float s) {
  const float s2 = s * s;
  constexpr float k3 = 1.0F / 3.0F;
  constexpr float k5 = 1.0F / 5.0F;
  constexpr float k7 = 1.0F / 7.0F;
  constexpr float k9 = 1.0F / 9.0F;
  return s + s * s2 * (k3 + s2 * (k5 + s2 * (k7 + s2 * k9)));
}

}  // namespace

float atanhOf(float z) {
  constexpr float kSeriesLimit = 0.171572875F;  // 3 − 2√2: there (1 + z)/(1 − z) = √2
  const float a = std::fabs(z);
  if (a <= kSeriesLimit) {
    return atanhSeries(z);  // a NaN fails the test and goes on below
  }
  // Odd: on |z|, so that w ≥ √2 (k ≥ 0) and 1 ± |z| round least.
  // w = (1 + |z|)/(1 − |z|) = 2^k·m with m ∈ [√½, √2); atanh |z| = ½·ln w = ½·k·ln 2 + atanh((m − 1)/(m + 1)).
  const float w = (1.0F + a) / (1.0F - a);
  constexpr std::uint32_t kSqrtHalfBits = 0x3F3504F3U;  // √½
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(w);
  const std::int32_t k = static_cast<std::int32_t>(bits - kSqrtHalfBits) >> 23;  // floor(log2(w/√½))
  const float m = std::bit_cast<float>(bits - (static_cast<std::uint32_t>(k) << 23));
  constexpr float kHalfLn2 = 0.34657359F;
  const float xi = static_cast<float>(k) * kHalfLn2 + atanhSeries((m - 1.0F) / (m + 1.0F));
  return std::copysign(xi, z) + (z - z);  // z − z is 0, or NaN for a NaN z: the bits of a NaN w are no number
}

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
  const float inv_one_minus_z2 = 1.0F / out.one_minus_z2;  // one division serves ξ and ξ̇
  out.xi = atanhOf(z);
  out.z_dot = (e_dot - z * funnel.delta_dot) * inv_delta;
  out.xi_dot = out.z_dot * inv_one_minus_z2;
  return out;
}

}  // namespace funnelfc::control
