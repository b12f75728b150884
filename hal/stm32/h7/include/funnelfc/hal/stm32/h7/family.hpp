#pragma once
/// @file
/// STM32H743/H753: the peripherals the backend uses, the clock tree as data with its limits (RM0433), and the
/// family's register-level operations. Only an H7 image compiles h7/src; a board includes this header to say it
/// is an H7 board.

#include <cstddef>
#include <cstdint>

#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/clock_status.hpp"
#include "funnelfc/hal/stm32/mmio.hpp"

namespace funnelfc::hal::stm32::h7 {

inline constexpr std::uintptr_t kRccBase = 0x5802'4400;
inline constexpr std::uintptr_t kPwrBase = 0x5802'4800;
inline constexpr std::uintptr_t kFlashBase = 0x5200'2000;
inline constexpr std::uintptr_t kSyscfgBase = 0x5800'0400;
inline constexpr std::uintptr_t kGpioBase = 0x5802'0000;  ///< GPIOA; ports are 0x400 apart

inline constexpr std::uint16_t kRccAhb4Enr = 0xE0;
inline constexpr std::uint16_t kRccApb1lEnr = 0xE8;
inline constexpr std::uint16_t kRccApb2Enr = 0xF0;
inline constexpr std::uint16_t kRccApb4Enr = 0xF4;

inline constexpr TimerInstance kTim1{0x4001'0000, 25, 1, 16, true, {kRccApb2Enr, 0}};
inline constexpr TimerInstance kTim2{0x4000'0000, 28, 2, 32, false, {kRccApb1lEnr, 0}};
inline constexpr TimerInstance kTim3{0x4000'0400, 29, 3, 16, false, {kRccApb1lEnr, 1}};
inline constexpr TimerInstance kTim4{0x4000'0800, 30, 4, 16, false, {kRccApb1lEnr, 2}};
inline constexpr TimerInstance kTim5{0x4000'0C00, 50, 5, 32, false, {kRccApb1lEnr, 3}};
inline constexpr TimerInstance kTim6{0x4000'1000, 54, 6, 16, false, {kRccApb1lEnr, 4}};
inline constexpr TimerInstance kTim7{0x4000'1400, 55, 7, 16, false, {kRccApb1lEnr, 5}};
inline constexpr TimerInstance kTim8{0x4001'0400, 44, 8, 16, true, {kRccApb2Enr, 1}};

inline constexpr UartInstance kUsart1{0x4001'1000, 37, 1, {kRccApb2Enr, 4}};
inline constexpr UartInstance kUsart2{0x4000'4400, 38, 2, {kRccApb1lEnr, 17}};
inline constexpr UartInstance kUsart3{0x4000'4800, 39, 3, {kRccApb1lEnr, 18}};

/// The clock tree: HSE → PLL1 (M, N, P, Q, R) → SYS_CK → D1 (HPRE) → APB prescalers; voltage scale 0 for 480 MHz.
struct ClockTree {
  std::uint32_t hse_hz = 8'000'000;
  std::uint32_t pll_m = 1;     ///< 1..63; reference = HSE/M, 2..16 MHz for the wide VCO
  std::uint32_t pll_n = 120;   ///< 4..512; VCO = reference·N, 192..960 MHz
  std::uint32_t pll_p = 2;     ///< even, 2..128; SYS_CK = VCO/P
  std::uint32_t pll_q = 20;    ///< 1..128 (peripheral kernel clocks)
  std::uint32_t pll_r = 2;     ///< 1..128
  std::uint32_t hpre_div = 2;  ///< HCLK (AXI, AHB) = SYS_CK/hpre ≤ 240 MHz
  std::uint32_t apb_div = 2;   ///< every APB = HCLK/apb ≤ 120 MHz
  std::uint32_t flash_wait_states = 4;
  std::uint32_t flash_programming_delay = 2;  ///< WRHIGHFREQ for 185..240 MHz AXI clock
};

[[nodiscard]] constexpr std::uint64_t vcoHz(const ClockTree& t) {
  return t.pll_m == 0 ? 0 : std::uint64_t{t.hse_hz} / t.pll_m * t.pll_n;
}
[[nodiscard]] constexpr std::uint32_t coreClockHz(const ClockTree& t) {
  return t.pll_p == 0 ? 0 : static_cast<std::uint32_t>(vcoHz(t) / t.pll_p);
}
[[nodiscard]] constexpr std::uint32_t hclkHz(const ClockTree& t) {
  return t.hpre_div == 0 ? 0 : coreClockHz(t) / t.hpre_div;
}
[[nodiscard]] constexpr std::uint32_t pclkHz(const ClockTree& t) { return t.apb_div == 0 ? 0 : hclkHz(t) / t.apb_div; }
/// Timers run at twice a divided APB clock (TIMPRE = 0, RM0433 §8.5.7).
[[nodiscard]] constexpr std::uint32_t timerHz(const ClockTree& t) {
  return t.apb_div == 1 ? pclkHz(t) : 2U * pclkHz(t);
}

[[nodiscard]] constexpr bool clockTreeValid(const ClockTree& t) {
  auto pow2 = [](std::uint32_t d, std::uint32_t max) { return d >= 1 && d <= max && (d & (d - 1)) == 0; };
  if (t.pll_m < 1 || t.pll_m > 63 || t.pll_n < 4 || t.pll_n > 512 || t.pll_p < 2 || t.pll_p > 128 || t.pll_p % 2 != 0 ||
      t.pll_q < 1 || t.pll_q > 128 || t.pll_r < 1 || t.pll_r > 128 || !pow2(t.hpre_div, 512) || !pow2(t.apb_div, 16) ||
      t.hse_hz < 4'000'000 || t.hse_hz > 50'000'000 || t.hse_hz % t.pll_m != 0) {
    return false;
  }
  const std::uint64_t ref = t.hse_hz / t.pll_m;
  return ref >= 2'000'000 && ref <= 16'000'000 && vcoHz(t) >= 192'000'000 && vcoHz(t) <= 960'000'000 &&
         coreClockHz(t) <= 480'000'000 && hclkHz(t) <= 240'000'000 && pclkHz(t) <= 120'000'000 &&
         t.flash_wait_states >= (hclkHz(t) > 210'000'000 ? 4U : 3U) && t.flash_wait_states <= 15;
}

/// Power (LDO, voltage scale 0), HSE, PLL1 and the switch, each wait bounded (clock_status.hpp).
[[nodiscard]] ClockStatus configureClocks(const ClockTree& tree);

/// The family's operations, used by the family-independent drivers.
struct Family {
  static constexpr const char* kName = "stm32h7";
  static constexpr std::size_t kIrqCount = 150;  ///< device interrupts of the H743 (up to WAKEUP_PIN = 149)
  static constexpr std::uintptr_t kRccBase = h7::kRccBase;

  [[nodiscard]] static constexpr std::uintptr_t gpioBase(Port p) {
    return kGpioBase + 0x400U * static_cast<std::uintptr_t>(p);
  }
  [[nodiscard]] static constexpr RccBit gpioClock(Port p) { return {kRccAhb4Enr, static_cast<std::uint8_t>(p)}; }

  // USART (RM0433 §48.7): CR1, BRR, ISR, ICR, RDR, TDR.
  static constexpr std::uint32_t kCr1 = 0x00;
  static constexpr std::uint32_t kBrr = 0x0C;
  static constexpr std::uint32_t kIsr = 0x1C;
  static constexpr std::uint32_t kIcr = 0x20;
  static constexpr std::uint32_t kRdr = 0x24;
  static constexpr std::uint32_t kTdr = 0x28;
  static constexpr std::uint32_t kIsrTxe = 1U << 7;   ///< TXE / TXFNF
  static constexpr std::uint32_t kIsrRxne = 1U << 5;  ///< RXNE / RXFNE
  static constexpr std::uint32_t kIsrOre = 1U << 3;
  static constexpr std::uint32_t kIcrOrecf = 1U << 3;

  static void uartStart(const UartInstance& u, std::uint32_t brr) {
    constexpr std::uint32_t kUe = 1U << 0;
    constexpr std::uint32_t kRe = 1U << 2;
    constexpr std::uint32_t kTe = 1U << 3;
    reg(u.base, kCr1) = 0;
    reg(u.base, kBrr) = brr;
    reg(u.base, kCr1) = kUe | kTe | kRe;
  }
  [[nodiscard]] static bool uartTxReady(const UartInstance& u) { return (reg(u.base, kIsr) & kIsrTxe) != 0U; }
  static void uartTxWrite(const UartInstance& u, std::uint8_t byte) { reg(u.base, kTdr) = byte; }
  /// A received byte waits in RDR (RXNE / RXFNE).
  [[nodiscard]] static bool uartRxReady(const UartInstance& u) { return (reg(u.base, kIsr) & kIsrRxne) != 0U; }
  /// Takes the received byte; clears RXNE.
  [[nodiscard]] static std::uint8_t uartRxRead(const UartInstance& u) {
    return static_cast<std::uint8_t>(reg(u.base, kRdr) & 0xFFU);
  }
  /// The receive interrupt (RXNEIE / RXFNEIE: a byte waiting or an overrun).
  static void uartRxInterrupt(const UartInstance& u, bool enable) {
    constexpr std::uint32_t kRxneie = 1U << 5;
    const std::uint32_t cr1 = reg(u.base, kCr1);
    reg(u.base, kCr1) = enable ? (cr1 | kRxneie) : (cr1 & ~kRxneie);
  }
  /// A byte arrived while RDR was still full and was lost (ORE); clears the flag.
  [[nodiscard]] static bool uartRxOverrun(const UartInstance& u) {
    if ((reg(u.base, kIsr) & kIsrOre) == 0U) {
      return false;
    }
    reg(u.base, kIcr) = kIcrOrecf;
    return true;
  }

  [[nodiscard]] static ClockStatus startClocks(const ClockTree& tree) { return configureClocks(tree); }
};

}  // namespace funnelfc::hal::stm32::h7
