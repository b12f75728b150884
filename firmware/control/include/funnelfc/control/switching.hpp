#pragma once
/// @file
/// Switching functions of the robust term, paper eq. (16).

#include <cstdint>

namespace funnelfc::control {

/// How the robust term switches on the sliding variable.
enum class Switching : std::uint8_t {
  Sign,  ///< the paper's sign(S): chatters at a finite rate
  Sat,   ///< saturation with a boundary layer of width φ (default)
  Tanh,  ///< tanh(S/φ)
};

/// sw(s) ∈ [−1, 1]; @p width is the boundary layer φ (> 0) used by Sat and Tanh, ignored by Sign.
[[nodiscard]] float switchingFunction(Switching kind, float s, float width);

}  // namespace funnelfc::control
