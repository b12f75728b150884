#include "funnelfc/control/switching.hpp"

#include <cmath>

namespace funnelfc::control {

float switchingFunction(Switching kind, float s, float width) {
  switch (kind) {
    case Switching::Sign:
      return s > 0.0F ? 1.0F : (s < 0.0F ? -1.0F : 0.0F);
    case Switching::Tanh:
      return std::tanh(s / width);
    case Switching::Sat:
    default: {
      const float scaled = s / width;
      if (scaled > 1.0F) {
        return 1.0F;
      }
      if (scaled < -1.0F) {
        return -1.0F;
      }
      return std::isnan(scaled) ? 0.0F : scaled;  // NaN maps to no switching action
    }
  }
}

}  // namespace funnelfc::control
