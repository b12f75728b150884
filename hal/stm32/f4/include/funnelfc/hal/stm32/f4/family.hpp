#pragma once
/// @file
/// STM32F4 (F405/F407): the peripherals the backend uses, the clock tree as data with its limits (RM0090), and
/// the family's register-level operations. Only an F4 image compiles f4/src; a board includes this header to
/// say it is an F4 board.

#include <cstddef>
#include <cstdint>

#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/clock_status.hpp"
#include "funnelfc/hal/stm32/mmio.hpp"

namespace funnelfc::hal::stm32::f4 {

inline constexpr std::uintptr_t kRccBase = 0x4002'3800;
inline constexpr std::uintptr_t kFlashBase = 0x4002'3C00;
inline constexpr std::uintptr_t kPwrBase = 0x4000'7000;
inline constexpr std::uintptr_t kGpioBase = 0x4002'0000;  ///< GPIOA; ports are 0x400 apart

inline constexpr std::uint16_t kRccAhb1Enr = 0x30;
inline constexpr std::uint16_t kRccApb1Enr = 0x40;
inline constexpr std::uint16_t kRccApb2Enr = 0x44;

// Timers: base, update IRQ, number, width, advanced, clock enable.
inline constexpr TimerInstance kTim1{0x4001'0000, 25, 1, 16, true, {kRccApb2Enr, 0}};
inline constexpr TimerInstance kTim2{0x4000'0000, 28, 2, 32, false, {kRccApb1Enr, 0}};
inline constexpr TimerInstance kTim3{0x4000'0400, 29, 3, 16, false, {kRccApb1Enr, 1}};
inline constexpr TimerInstance kTim4{0x4000'0800, 30, 4, 16, false, {kRccApb1Enr, 2}};
inline constexpr TimerInstance kTim5{0x4000'0C00, 50, 5, 32, false, {kRccApb1Enr, 3}};
inline constexpr TimerInstance kTim6{0x4000'1000, 54, 6, 16, false, {kRccApb1Enr, 4}};
inline constexpr TimerInstance kTim7{0x4000'1400, 55, 7, 16, false, {kRccApb1Enr, 5}};
inline constexpr TimerInstance kTim8{0x4001'0400, 44, 8, 16, true, {kRccApb2Enr, 1}};

inline constexpr UartInstance kUsart1{0x4001'1000, 37, 1, {kRccApb2Enr, 4}};
inline constexpr UartInstance kUsart2{0x4000'4400, 38, 2, {kRccApb1Enr, 17}};
inline constexpr UartInstance kUsart3{0x4000'4800, 39, 3, {kRccApb1Enr, 18}};
inline constexpr UartInstance kUsart6{0x4001'1400, 71, 6, {kRccApb2Enr, 5}};

/// The clock tree: HSE → PLL (M, N, P, Q) → SYSCLK → AHB/APB prescalers.
struct ClockTree {
  std::uint32_t hse_hz = 8'000'000;
  std::uint32_t pll_m = 8;     ///< 2..63; VCO input = HSE/M, 1..2 MHz
  std::uint32_t pll_n = 336;   ///< 50..432; VCO = input·N, 100..432 MHz
  std::uint32_t pll_p = 2;     ///< 2, 4, 6, 8; SYSCLK = VCO/P
  std::uint32_t pll_q = 7;     ///< 2..15; USB/SDIO clock = VCO/Q, 48 MHz for USB
  std::uint32_t ahb_div = 1;   ///< HCLK = SYSCLK/ahb_div
  std::uint32_t apb1_div = 4;  ///< PCLK1 ≤ 42 MHz
  std::uint32_t apb2_div = 2;  ///< PCLK2 ≤ 84 MHz
  std::uint32_t flash_wait_states = 5;
};

[[nodiscard]] constexpr std::uint64_t vcoHz(const ClockTree& t) {
  return t.pll_m == 0 ? 0 : std::uint64_t{t.hse_hz} / t.pll_m * t.pll_n;
}
[[nodiscard]] constexpr std::uint32_t coreClockHz(const ClockTree& t) {
  return t.pll_p == 0 ? 0 : static_cast<std::uint32_t>(vcoHz(t) / t.pll_p);
}
[[nodiscard]] constexpr std::uint32_t hclkHz(const ClockTree& t) {
  return t.ahb_div == 0 ? 0 : coreClockHz(t) / t.ahb_div;
}
[[nodiscard]] constexpr std::uint32_t pclk1Hz(const ClockTree& t) {
  return t.apb1_div == 0 ? 0 : hclkHz(t) / t.apb1_div;
}
[[nodiscard]] constexpr std::uint32_t pclk2Hz(const ClockTree& t) {
  return t.apb2_div == 0 ? 0 : hclkHz(t) / t.apb2_div;
}
/// Timers on an APB bus run at twice its clock when the bus is divided (RM0090 §6.2).
[[nodiscard]] constexpr std::uint32_t apb1TimerHz(const ClockTree& t) {
  return t.apb1_div == 1 ? pclk1Hz(t) : 2U * pclk1Hz(t);
}
[[nodiscard]] constexpr std::uint32_t apb2TimerHz(const ClockTree& t) {
  return t.apb2_div == 1 ? pclk2Hz(t) : 2U * pclk2Hz(t);
}

/// The data sheet's limits for the F405 at 2.7–3.6 V, voltage scale 1.
[[nodiscard]] constexpr bool clockTreeValid(const ClockTree& t) {
  const bool divs = (t.ahb_div == 1 || t.ahb_div == 2 || t.ahb_div == 4 || t.ahb_div == 8 || t.ahb_div == 16) &&
                    (t.apb1_div == 1 || t.apb1_div == 2 || t.apb1_div == 4 || t.apb1_div == 8 || t.apb1_div == 16) &&
                    (t.apb2_div == 1 || t.apb2_div == 2 || t.apb2_div == 4 || t.apb2_div == 8 || t.apb2_div == 16);
  if (!divs || t.pll_m < 2 || t.pll_m > 63 || t.pll_n < 50 || t.pll_n > 432 || t.pll_q < 2 || t.pll_q > 15 ||
      !(t.pll_p == 2 || t.pll_p == 4 || t.pll_p == 6 || t.pll_p == 8) || t.hse_hz < 4'000'000 ||
      t.hse_hz > 26'000'000 || t.hse_hz % t.pll_m != 0) {
    return false;
  }
  const std::uint64_t vco_in = t.hse_hz / t.pll_m;
  const std::uint64_t usb = vcoHz(t) / t.pll_q;
  // One flash wait state per 30 MHz of HCLK (RM0090 table 10, 2.7–3.6 V).
  const std::uint32_t needed_ws = (hclkHz(t) - 1U) / 30'000'000U;
  return vco_in >= 1'000'000 && vco_in <= 2'000'000 && vcoHz(t) >= 100'000'000 && vcoHz(t) <= 432'000'000 &&
         coreClockHz(t) <= 168'000'000 && usb <= 48'000'000 && pclk1Hz(t) <= 42'000'000 && pclk2Hz(t) <= 84'000'000 &&
         t.flash_wait_states >= needed_ws && t.flash_wait_states <= 7;
}

/// Starts HSE and the PLL and switches SYSCLK to it, each wait bounded (clock_status.hpp).
[[nodiscard]] ClockStatus configureClocks(const ClockTree& tree);

/// The family's operations, used by the family-independent drivers.
struct Family {
  static constexpr const char* kName = "stm32f4";
  static constexpr std::size_t kIrqCount = 82;  ///< device interrupts of the F405/F407 (up to FPU = 81)
  static constexpr std::uintptr_t kRccBase = f4::kRccBase;

  [[nodiscard]] static constexpr std::uintptr_t gpioBase(Port p) {
    return kGpioBase + 0x400U * static_cast<std::uintptr_t>(p);
  }
  [[nodiscard]] static constexpr RccBit gpioClock(Port p) { return {kRccAhb1Enr, static_cast<std::uint8_t>(p)}; }

  // USART (RM0090 §30.6): SR, DR, BRR, CR1.
  static constexpr std::uint32_t kSr = 0x00;
  static constexpr std::uint32_t kDr = 0x04;
  static constexpr std::uint32_t kBrr = 0x08;
  static constexpr std::uint32_t kCr1 = 0x0C;
  static constexpr std::uint32_t kSrTxe = 1U << 7;
  static constexpr std::uint32_t kSrRxne = 1U << 5;
  static constexpr std::uint32_t kSrOre = 1U << 3;

  static void uartStart(const UartInstance& u, std::uint32_t brr) {
    constexpr std::uint32_t kUe = 1U << 13;
    constexpr std::uint32_t kTe = 1U << 3;
    constexpr std::uint32_t kRe = 1U << 2;
    reg(u.base, kCr1) = 0;
    reg(u.base, kBrr) = brr;
    reg(u.base, kCr1) = kUe | kTe | kRe;
  }
  [[nodiscard]] static bool uartTxReady(const UartInstance& u) { return (reg(u.base, kSr) & kSrTxe) != 0U; }
  static void uartTxWrite(const UartInstance& u, std::uint8_t byte) { reg(u.base, kDr) = byte; }
  /// A received byte waits in DR (RXNE).
  [[nodiscard]] static bool uartRxReady(const UartInstance& u) { return (reg(u.base, kSr) & kSrRxne) != 0U; }
  /// Takes the received byte; clears RXNE (and ORE, after the SR read of uartRxOverrun()).
  [[nodiscard]] static std::uint8_t uartRxRead(const UartInstance& u) {
    return static_cast<std::uint8_t>(reg(u.base, kDr) & 0xFFU);
  }
  /// The receive interrupt (RXNEIE: a byte waiting or an overrun).
  static void uartRxInterrupt(const UartInstance& u, bool enable) {
    constexpr std::uint32_t kRxneie = 1U << 5;
    const std::uint32_t cr1 = reg(u.base, kCr1);
    reg(u.base, kCr1) = enable ? (cr1 | kRxneie) : (cr1 & ~kRxneie);
  }
  /// A byte arrived while DR was still full and was lost (ORE); the next uartRxRead() clears the flag.
  [[nodiscard]] static bool uartRxOverrun(const UartInstance& u) { return (reg(u.base, kSr) & kSrOre) != 0U; }

  [[nodiscard]] static ClockStatus startClocks(const ClockTree& tree) { return configureClocks(tree); }
};

}  // namespace funnelfc::hal::stm32::f4
