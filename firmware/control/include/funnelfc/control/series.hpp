#pragma once
/// @file
/// Power series for small arguments: e^(−x), sin x and cos x near 0, within float rounding where the callers use
/// them (|x| ≤ kSeriesReach). They let a fixed-rate loop step an exponential or a rotation from an anchor, where
/// the library function is evaluated once in a while, instead of calling it every period (Funnel, TrajectorySampler).

namespace funnelfc::control {

/// The largest |x| the series below are used for: there the first term left out is below 0.1 float ulp
/// (x⁶/720 ≈ 5e-9 for e^(−x), x⁷/5040 ≈ 4e-11 for sin x, x⁸/40320 ≈ 1.5e-12 for cos x).
inline constexpr float kSeriesReach = 0.125F;

/// e^(−x) for 0 ≤ x ≤ kSeriesReach: Taylor to degree 5 (Horner).
[[nodiscard]] constexpr float expNegSmall(float x) {
  constexpr float k2 = 1.0F / 2.0F;
  constexpr float k3 = 1.0F / 6.0F;
  constexpr float k4 = 1.0F / 24.0F;
  constexpr float k5 = 1.0F / 120.0F;
  return 1.0F - x * (1.0F - x * (k2 - x * (k3 - x * (k4 - x * k5))));
}

struct SinCos {
  float sin = 0.0F;
  float cos = 1.0F;
};

/// sin x and cos x for |x| ≤ kSeriesReach: Taylor to degree 5 and 6.
[[nodiscard]] constexpr SinCos sinCosSmall(float x) {
  const float x2 = x * x;
  constexpr float k2 = 1.0F / 2.0F;
  constexpr float k3 = 1.0F / 6.0F;
  constexpr float k4 = 1.0F / 24.0F;
  constexpr float k5 = 1.0F / 120.0F;
  constexpr float k6 = 1.0F / 720.0F;
  return {x * (1.0F - x2 * (k3 - x2 * k5)), 1.0F - x2 * (k2 - x2 * (k4 - x2 * k6))};
}

}  // namespace funnelfc::control
