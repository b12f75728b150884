#pragma once
/// @file
/// Family-independent drivers: clock enables, GPIO alternate functions and the timer registers, which are laid
/// out the same on the F4 and the H7. @p Family is the family's operations struct (f4::Family, h7::Family).

#include <cstdint>

#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/mmio.hpp"

namespace funnelfc::hal::stm32 {

/// Turns on a peripheral clock; the read-back waits out the RCC's two-cycle delay before first access.
template <class Family>
void enableClock(const RccBit& bit) {
  volatile std::uint32_t& r = reg(Family::kRccBase, bit.offset);
  setBits(r, 1U << bit.bit);
  const std::uint32_t read_back = r;
  (void)read_back;
}

/// Puts @p pin in alternate function @p alternate, push-pull, high speed.
template <class Family>
void configureAlternate(const Pin& pin, std::uint8_t alternate) {
  enableClock<Family>(Family::gpioClock(pin.port));
  const std::uintptr_t base = Family::gpioBase(pin.port);
  const std::uint32_t n = pin.number;
  constexpr std::uint32_t kModer = 0x00;
  constexpr std::uint32_t kOtyper = 0x04;
  constexpr std::uint32_t kOspeedr = 0x08;
  constexpr std::uint32_t kAfrl = 0x20;
  writeField(reg(base, kAfrl + 4U * (n / 8U)), 0xFU << (4U * (n % 8U)),
             static_cast<std::uint32_t>(alternate) << (4U * (n % 8U)));
  clearBits(reg(base, kOtyper), 1U << n);
  writeField(reg(base, kOspeedr), 0x3U << (2U * n), 0x2U << (2U * n));
  writeField(reg(base, kModer), 0x3U << (2U * n), 0x2U << (2U * n));
}

/// General-purpose and advanced timer registers (RM0090 §17–18, RM0433 §39–40).
namespace tim {
inline constexpr std::uint32_t kCr1 = 0x00;
inline constexpr std::uint32_t kDier = 0x0C;
inline constexpr std::uint32_t kSr = 0x10;
inline constexpr std::uint32_t kEgr = 0x14;
inline constexpr std::uint32_t kCcmr1 = 0x18;
inline constexpr std::uint32_t kCcmr2 = 0x1C;
inline constexpr std::uint32_t kCcer = 0x20;
inline constexpr std::uint32_t kCnt = 0x24;
inline constexpr std::uint32_t kPsc = 0x28;
inline constexpr std::uint32_t kArr = 0x2C;
inline constexpr std::uint32_t kCcr1 = 0x34;
inline constexpr std::uint32_t kBdtr = 0x44;

inline constexpr std::uint32_t kCr1Cen = 1U << 0;
inline constexpr std::uint32_t kCr1Urs = 1U << 2;  ///< only overflow raises the update interrupt
inline constexpr std::uint32_t kCr1Arpe = 1U << 7;
inline constexpr std::uint32_t kDierUie = 1U << 0;
inline constexpr std::uint32_t kSrUif = 1U << 0;
inline constexpr std::uint32_t kEgrUg = 1U << 0;
inline constexpr std::uint32_t kBdtrMoe = 1U << 15;
inline constexpr std::uint32_t kOcModePwm1 = 0x6U;  ///< OCxM = 110: active while CNT < CCRx
inline constexpr std::uint32_t kOcPreload = 1U << 3;

/// Offset of CCRn, n = 1..4.
[[nodiscard]] constexpr std::uint32_t ccr(std::uint8_t channel) { return kCcr1 + 4U * (channel - 1U); }
}  // namespace tim

}  // namespace funnelfc::hal::stm32
