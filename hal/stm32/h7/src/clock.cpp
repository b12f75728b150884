#include "funnelfc/hal/stm32/h7/family.hpp"

namespace funnelfc::hal::stm32::h7 {
namespace {

constexpr std::uint32_t kRccCr = 0x00;
constexpr std::uint32_t kRccCfgr = 0x10;
constexpr std::uint32_t kRccD1Cfgr = 0x18;
constexpr std::uint32_t kRccD2Cfgr = 0x1C;
constexpr std::uint32_t kRccD3Cfgr = 0x20;
constexpr std::uint32_t kRccPllCkSelr = 0x28;
constexpr std::uint32_t kRccPllCfgr = 0x2C;
constexpr std::uint32_t kRccPll1Divr = 0x30;
constexpr std::uint32_t kCrHseOn = 1U << 16;
constexpr std::uint32_t kCrHseRdy = 1U << 17;
constexpr std::uint32_t kCrPll1On = 1U << 24;
constexpr std::uint32_t kCrPll1Rdy = 1U << 25;

constexpr std::uint32_t kPwrCsr1 = 0x04;
constexpr std::uint32_t kPwrCr3 = 0x0C;
constexpr std::uint32_t kPwrD3Cr = 0x18;
constexpr std::uint32_t kPwrCr3LdoEn = 1U << 1;
constexpr std::uint32_t kPwrCsr1ActVosRdy = 1U << 13;
constexpr std::uint32_t kPwrD3CrVosMask = 0x3U << 14;
constexpr std::uint32_t kPwrD3CrVosScale1 = 0x3U << 14;
constexpr std::uint32_t kPwrD3CrVosRdy = 1U << 13;
constexpr std::uint32_t kSyscfgPwrCr = 0x2C;  // from the SYSCFG base; ODEN (bit 0) selects scale 0
constexpr std::uint32_t kApb4SyscfgEn = 1U << 1;

constexpr std::uint32_t log2Of(std::uint32_t v) {
  std::uint32_t log = 0;
  while ((1U << log) < v) {
    ++log;
  }
  return log;
}
/// HPRE: 0 for /1, 0b1000 + log2 − 1 above; D1PPRE/D2PPRE/D3PPRE: 0 for /1, 0b100 + log2 − 1 above.
constexpr std::uint32_t hpreCode(std::uint32_t div) { return div <= 1 ? 0U : (0x8U | (log2Of(div) - 1U)); }
constexpr std::uint32_t ppreCode(std::uint32_t div) { return div <= 1 ? 0U : (0x4U | (log2Of(div) - 1U)); }
static_assert(hpreCode(2) == 0x8 && ppreCode(2) == 0x4 && ppreCode(16) == 0x7);

/// PLL1RGE: reference input range 1–2, 2–4, 4–8, 8–16 MHz.
constexpr std::uint32_t rangeCode(std::uint32_t ref_hz) {
  return ref_hz < 2'000'000 ? 0U : ref_hz < 4'000'000 ? 1U : ref_hz < 8'000'000 ? 2U : 3U;
}

}  // namespace

ClockStatus configureClocks(const ClockTree& tree) {
  // Supply from the LDO, then voltage scale 1 and scale 0 (overdrive) for 480 MHz.
  writeField(reg(kPwrBase, kPwrCr3), 0x7U, kPwrCr3LdoEn);
  (void)waitFor(reg(kPwrBase, kPwrCsr1), kPwrCsr1ActVosRdy, kPwrCsr1ActVosRdy, kClockReadyPolls);
  writeField(reg(kPwrBase, kPwrD3Cr), kPwrD3CrVosMask, kPwrD3CrVosScale1);
  (void)waitFor(reg(kPwrBase, kPwrD3Cr), kPwrD3CrVosRdy, kPwrD3CrVosRdy, kClockReadyPolls);
  setBits(reg(kRccBase, kRccApb4Enr), kApb4SyscfgEn);
  setBits(reg(kSyscfgBase, kSyscfgPwrCr), 1U);
  (void)waitFor(reg(kPwrBase, kPwrD3Cr), kPwrD3CrVosRdy, kPwrD3CrVosRdy, kClockReadyPolls);

  // Flash latency for the final AXI clock before anything speeds up.
  reg(kFlashBase) = (tree.flash_wait_states & 0xFU) | ((tree.flash_programming_delay & 0x3U) << 4U);

  volatile std::uint32_t& cr = reg(kRccBase, kRccCr);
  setBits(cr, kCrHseOn);
  const bool hse = waitFor(cr, kCrHseRdy, kCrHseRdy, kClockReadyPolls);
  // Without a crystal the PLL runs from HSI (64 MHz) with M scaled to keep the reference frequency.
  const std::uint32_t m = hse ? tree.pll_m : tree.pll_m * 64'000'000U / tree.hse_hz;
  const std::uint32_t ref_hz = tree.hse_hz / tree.pll_m;
  reg(kRccBase, kRccPllCkSelr) = (hse ? 2U : 0U) | ((m & 0x3FU) << 4U);
  // PLL1: integer mode, wide VCO, P, Q and R outputs enabled.
  reg(kRccBase, kRccPllCfgr) = (rangeCode(ref_hz) << 2U) | (1U << 16U) | (1U << 17U) | (1U << 18U);
  reg(kRccBase, kRccPll1Divr) = ((tree.pll_n - 1U) & 0x1FFU) | (((tree.pll_p - 1U) & 0x7FU) << 9U) |
                                (((tree.pll_q - 1U) & 0x7FU) << 16U) | (((tree.pll_r - 1U) & 0x7FU) << 24U);
  setBits(cr, kCrPll1On);
  if (!waitFor(cr, kCrPll1Rdy, kCrPll1Rdy, kClockReadyPolls)) {
    return ClockStatus::HsiNoPll;
  }

  // D1: core /1, AXI/AHB /hpre, APB3 /apb; D2: APB1, APB2 /apb; D3: APB4 /apb.
  const std::uint32_t ppre = ppreCode(tree.apb_div);
  reg(kRccBase, kRccD1Cfgr) = hpreCode(tree.hpre_div) | (ppre << 4U);
  reg(kRccBase, kRccD2Cfgr) = (ppre << 4U) | (ppre << 8U);
  reg(kRccBase, kRccD3Cfgr) = ppre << 4U;

  volatile std::uint32_t& cfgr = reg(kRccBase, kRccCfgr);
  writeField(cfgr, 0x7U, 0x3U);  // SW = PLL1
  if (!waitFor(cfgr, 0x7U << 3U, 0x3U << 3U, kClockReadyPolls)) {
    return ClockStatus::SwitchFailed;
  }
  return hse ? ClockStatus::PllFromHse : ClockStatus::PllFromHsi;
}

}  // namespace funnelfc::hal::stm32::h7
