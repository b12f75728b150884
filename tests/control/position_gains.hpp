#pragma once
// The paper vehicle's x gains (board_configs/paper_quad/vehicle.toml [gains.x]), the channel the control tests fly.
#include "funnelfc/control/channel_law.hpp"

namespace funnelfc::control::fixtures {

inline constexpr float kPositionDelta0 = 2.0F;     ///< δ0 [m]
inline constexpr float kPositionDeltaInf = 0.05F;  ///< δ∞ [m]

inline ChannelGains positionGains() {
  ChannelGains gains{};
  gains.funnel = {kPositionDelta0, kPositionDeltaInf, 0.5F};
  gains.alpha = 1.0F;
  gains.beta = 0.3F;
  gains.gamma = 0.7F;
  gains.k_s = 2.0F;
  gains.k_robust = 0.5F;
  gains.boundary = 0.05F;
  return gains;
}

}  // namespace funnelfc::control::fixtures
