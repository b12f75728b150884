#pragma once
/// @file
/// The airframe every record, loop and plant is shaped for: a quadrotor in '+' with six controlled channels. The
/// one home of these counts; the control math, the HAL records and the plant take them from here.

#include <cstddef>

namespace funnelfc::hal {

inline constexpr std::size_t kRotorCount = 4;    ///< rotors 1..4 ('+': +x, −y, −x, +y)
inline constexpr std::size_t kChannelCount = 6;  ///< x, y, z, roll, pitch, yaw

}  // namespace funnelfc::hal
