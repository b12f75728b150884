#pragma once
/// @file
/// The guarded error transformation, paper eq. (12), and its time derivative.

#include "funnelfc/control/funnel.hpp"

namespace funnelfc::control {

/// The normalized error z = e/δ, the transformed error ξ = atanh z and their time derivatives.
struct TransformedError {
  float z = 0.0F;             ///< e/δ, |z| < 1
  float xi = 0.0F;            ///< ξ = atanh z
  float z_dot = 0.0F;         ///< ż = (ė − z·δ̇)/δ [1/s]
  float xi_dot = 0.0F;        ///< ξ̇ = ż/(1 − z²) [1/s]
  float one_minus_z2 = 1.0F;  ///< 1 − z² = (1 − z)(1 + z), > 0
  bool at_guard = false;      ///< |z| reached the guard: a funnel event
};

/// Transforms the error @p e and its rate @p e_dot through the funnel @p funnel.
/// |z| is clamped to @p guard (< 1) so that atanh stays finite; reaching it sets at_guard. An infinite error
/// reaches the guard; a NaN error gives NaN results (and no event), for the caller to catch.
/// ξ comes from atanhOf (below), which keeps its precision for small z.
[[nodiscard]] TransformedError transformError(float e, float e_dot, const FunnelSample& funnel, float guard);

/// atanh @p z for |z| < 1: for |z| ≤ 3 − 2√2 its series; beyond, ½·ln((1 + |z|)/(1 − |z|)) with the logarithm's
/// argument reduced to a mantissa in [√½, √2) and the same series, the sign put back (odd exactly). Within 5 float
/// ulp of the exact value over (−1, 1) (4.4 measured; tests/control/test_error_transform.cpp), at
/// about half the instructions of ½·log1pf(2z/(1 − z)) on the M4F. NaN stays NaN.
[[nodiscard]] float atanhOf(float z);

}  // namespace funnelfc::control
