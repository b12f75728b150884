#pragma once
/// @file
/// powf for images on a single-precision FPU. newlib's powf on the Cortex-M4F (the fdlibm float code behind the
/// errno wrapper) costs about 250 instructions; the control chain calls it six times per step (the terminal term
/// |ξ|^γ, paper eq. (13)), a third of the chain's cost. This one costs about 50 and stays within 3 ulp of the
/// exact result (tests/firmware/test_fast_powf.cpp checks it against double precision), by keeping the parts
/// that cancel exact:
///
///   x = 2^e · m, m ∈ [√½, √2);   log2 m = s·P(s²), s = (m − 1)/(m + 1)   (odd series, |s| ≤ 0.172);
///   y·log2 x = y·e + y·log2 m;   n = round(y·log2 x);   f = fma(y, e, −n) + y·log2 m, |f| ≤ ½ + ε;
///   x^y = 2^n · 2^f,  2^f by a degree-7 polynomial.
///
/// Anything outside the fast domain (x not a positive normal number, y not finite, a result that would not be a
/// normal number) goes to @p Fallback, the library's own powf core, so special cases keep their IEEE results.

#include <bit>
#include <cmath>
#include <cstdint>

namespace funnelfc::app {

template <float (*Fallback)(float, float)>
[[nodiscard]] inline float fastPowf(float x, float y) {
  const auto xbits = std::bit_cast<std::uint32_t>(x);
  const auto ybits = std::bit_cast<std::uint32_t>(y) & 0x7FFF'FFFFU;
  // Positive normal x (excludes 0, negatives, subnormals, inf, NaN) and finite y.
  if (xbits - 0x0080'0000U >= 0x7F00'0000U || ybits >= 0x7F80'0000U) {
    return Fallback(x, y);
  }
  std::int32_t e = static_cast<std::int32_t>(xbits >> 23U) - 127;
  std::uint32_t mbits = (xbits & 0x007F'FFFFU) | 0x3F80'0000U;  // m ∈ [1, 2)
  if (mbits > 0x3FB5'04F3U) {                                   // m > √2: halve it, so that |log2 m| ≤ ½
    mbits -= 0x0080'0000U;
    ++e;
  }
  const float m = std::bit_cast<float>(mbits);
  const float s = (m - 1.0F) / (m + 1.0F);  // m − 1 is exact
  const float z = s * s;
  // log2 m = s · Σ 2/((2k+1)·ln 2) · z^k, k = 0..4: truncation below 1e-9 relative for |s| ≤ 0.172.
  constexpr float kC1 = 2.885390081777927F;
  constexpr float kC3 = 0.961796693925976F;
  constexpr float kC5 = 0.577078016355585F;
  constexpr float kC7 = 0.412198583111132F;
  constexpr float kC9 = 0.320598897975325F;
  const float log2m = s * (kC1 + z * (kC3 + z * (kC5 + z * (kC7 + z * kC9))));

  const auto ef = static_cast<float>(e);
  const float ylog2m = y * log2m;
  const float t = std::fma(y, ef, ylog2m);  // y·log2 x, only to choose n
  if (!(std::fabs(t) < 125.0F)) {
    return Fallback(x, y);  // overflow, or a result near or below the smallest normal number
  }
  constexpr float kRound = 12582912.0F;  // 1.5·2^23: adding and subtracting it rounds to the nearest integer
  const float nf = (t + kRound) - kRound;
  // y·e − n with one rounding (nothing cancels), plus y·log2 m with its rounding error put back.
  const float f = (std::fma(y, ef, -nf) + ylog2m) + std::fma(y, log2m, -ylog2m);

  // 2^f = e^(f·ln 2), Taylor to degree 7: truncation 5e-9 relative for |f| ≤ ½.
  constexpr float kP1 = 0.6931471805599453F;
  constexpr float kP2 = 0.2402265069591007F;
  constexpr float kP3 = 0.05550410866482158F;
  constexpr float kP4 = 0.009618129107628477F;
  constexpr float kP5 = 0.0013333558146428443F;
  constexpr float kP6 = 0.00015403530393381608F;
  constexpr float kP7 = 1.525273380405984e-05F;
  const float p = 1.0F + f * (kP1 + f * (kP2 + f * (kP3 + f * (kP4 + f * (kP5 + f * (kP6 + f * kP7))))));
  const auto n = static_cast<std::int32_t>(nf);
  return std::bit_cast<float>(std::bit_cast<std::uint32_t>(p) + (static_cast<std::uint32_t>(n) << 23U));
}

}  // namespace funnelfc::app
