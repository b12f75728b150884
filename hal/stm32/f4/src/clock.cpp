#include "funnelfc/hal/stm32/f4/family.hpp"

namespace funnelfc::hal::stm32::f4 {
namespace {

constexpr std::uint32_t kRccCr = 0x00;
constexpr std::uint32_t kRccPllCfgr = 0x04;
constexpr std::uint32_t kRccCfgr = 0x08;
constexpr std::uint32_t kCrHsiOn = 1U << 0;
constexpr std::uint32_t kCrHsiRdy = 1U << 1;
constexpr std::uint32_t kCrHseOn = 1U << 16;
constexpr std::uint32_t kCrHseRdy = 1U << 17;
constexpr std::uint32_t kCrPllOn = 1U << 24;
constexpr std::uint32_t kCrPllRdy = 1U << 25;
constexpr std::uint32_t kPllSrcHse = 1U << 22;
constexpr std::uint32_t kCfgrSwMask = 0x3U;
constexpr std::uint32_t kCfgrSwPll = 0x2U;
constexpr std::uint32_t kCfgrSwsMask = 0xCU;
constexpr std::uint32_t kCfgrSwsPll = 0x8U;
constexpr std::uint32_t kApb1PwrEn = 1U << 28;
constexpr std::uint32_t kPwrCrVos = 1U << 14;  // voltage scale 1, needed above 144 MHz
constexpr std::uint32_t kFlashAcrPrefetch = 1U << 8;
constexpr std::uint32_t kFlashAcrICache = 1U << 9;
constexpr std::uint32_t kFlashAcrDCache = 1U << 10;

/// HPRE/PPRE field codes: 0 for /1, else 0b1000 + log2 (AHB) or 0b100 + log2 − 1 (APB).
constexpr std::uint32_t ahbCode(std::uint32_t div) {
  std::uint32_t log = 0;
  while ((1U << log) < div) {
    ++log;
  }
  return div <= 1 ? 0U : (0x8U | (log - 1U));
}
constexpr std::uint32_t apbCode(std::uint32_t div) {
  std::uint32_t log = 0;
  while ((1U << log) < div) {
    ++log;
  }
  return div <= 1 ? 0U : (0x4U | (log - 1U));
}
static_assert(ahbCode(1) == 0 && ahbCode(2) == 0x8 && ahbCode(16) == 0xB);
static_assert(apbCode(1) == 0 && apbCode(2) == 0x4 && apbCode(4) == 0x5 && apbCode(16) == 0x7);

}  // namespace

ClockStatus configureClocks(const ClockTree& tree) {
  volatile std::uint32_t& cr = reg(kRccBase, kRccCr);
  volatile std::uint32_t& cfgr = reg(kRccBase, kRccCfgr);

  // Flash latency and caches first: correct for the final clock and harmless at 16 MHz.
  reg(kFlashBase) = kFlashAcrPrefetch | kFlashAcrICache | kFlashAcrDCache | (tree.flash_wait_states & 0x7U);
  setBits(reg(kRccBase, kRccApb1Enr), kApb1PwrEn);
  setBits(reg(kPwrBase), kPwrCrVos);

  setBits(cr, kCrHseOn);
  const bool hse = waitFor(cr, kCrHseRdy, kCrHseRdy, kClockReadyPolls);
  std::uint32_t m = tree.pll_m;
  if (!hse) {
    // No crystal: the same VCO input from the 16 MHz HSI (M scaled), so SYSCLK stays as designed.
    clearBits(cr, kCrHseOn);
    setBits(cr, kCrHsiOn);
    (void)waitFor(cr, kCrHsiRdy, kCrHsiRdy, kClockReadyPolls);
    m = tree.pll_m * 16'000'000U / tree.hse_hz;
  }

  // Bus prescalers before the switch, so that no bus is ever over its limit.
  writeField(cfgr, 0xFCF0U,
             (ahbCode(tree.ahb_div) << 4U) | (apbCode(tree.apb1_div) << 10U) | (apbCode(tree.apb2_div) << 13U));
  reg(kRccBase, kRccPllCfgr) = (m & 0x3FU) | ((tree.pll_n & 0x1FFU) << 6U) | (((tree.pll_p / 2U - 1U) & 0x3U) << 16U) |
                               (hse ? kPllSrcHse : 0U) | ((tree.pll_q & 0xFU) << 24U);
  setBits(cr, kCrPllOn);
  if (!waitFor(cr, kCrPllRdy, kCrPllRdy, kClockReadyPolls)) {
    return ClockStatus::HsiNoPll;
  }
  writeField(cfgr, kCfgrSwMask, kCfgrSwPll);
  if (!waitFor(cfgr, kCfgrSwsMask, kCfgrSwsPll, kClockReadyPolls)) {
    return ClockStatus::SwitchFailed;
  }
  return hse ? ClockStatus::PllFromHse : ClockStatus::PllFromHsi;
}

}  // namespace funnelfc::hal::stm32::f4
