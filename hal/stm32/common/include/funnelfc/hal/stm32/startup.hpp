#pragma once
/// @file
/// Reset path and vector table. The reset handler enables the FPU before any C++ runs, copies .data, zeroes
/// .bss, runs the static constructors and calls funnelfcAppMain(), which the image defines. The vector table is
/// built at compile time from the handlers the image names: there are no weak symbols to override.

#include <array>
#include <cstddef>
#include <cstdint>

extern "C" {
/// Top of the main stack (linker script).
extern std::uint32_t _estack[];
/// Bottom of the main stack (linker script): the stack sits below .data and .bss, so an overflow faults
/// instead of silently overwriting static data.
extern std::uint32_t __stack_start[];
/// The image's entry point after start-up.
[[noreturn]] void funnelfcAppMain();
/// Reset handler: FPU on, then funnelfcStart.
[[noreturn]] void funnelfcResetHandler();
}

namespace funnelfc::hal::stm32 {

using Handler = void (*)();

/// ARMv7-M vector table: initial stack pointer, 15 core exceptions, kIrqCount device interrupts.
template <std::size_t kIrqCount>
struct VectorTable {
  const void* initial_sp;
  std::array<Handler, 15> core;  ///< vector 1 (Reset) .. 15 (SysTick)
  std::array<Handler, kIrqCount> irq;
};

/// One device interrupt and its handler.
struct IrqHandler {
  std::uint16_t irq;
  Handler handler;
};

/// Not constexpr on purpose: makeVectorTable calls it on a bad entry, which stops the compile-time evaluation.
void irqOutOfRangeOrUsedTwice();

/// Builds the table: @p fault for every fault and unused interrupt, @p systick for SysTick, @p irqs for the
/// device interrupts the image uses. A repeated or out-of-range IRQ number fails to compile.
template <std::size_t kIrqCount, std::size_t N>
consteval VectorTable<kIrqCount> makeVectorTable(Handler fault, Handler systick,
                                                 const std::array<IrqHandler, N>& irqs) {
  VectorTable<kIrqCount> table{_estack, {}, {}};
  table.core[0] = &funnelfcResetHandler;
  for (std::size_t i = 1; i < table.core.size(); ++i) {
    table.core[i] = fault;
  }
  // Reserved entries stay null; SVCall, DebugMonitor and PendSV are not used and count as faults.
  constexpr std::array<std::size_t, 5> kReserved = {6, 7, 8, 9, 12};
  for (const std::size_t reserved : kReserved) {
    table.core[reserved] = nullptr;
  }
  table.core[14] = systick;
  for (Handler& h : table.irq) {
    h = fault;
  }
  for (const IrqHandler& entry : irqs) {
    if (entry.irq >= kIrqCount || table.irq[entry.irq] != fault) {
      irqOutOfRangeOrUsedTwice();  // not constexpr: reaching it fails the build
    }
    table.irq[entry.irq] = entry.handler;
  }
  return table;
}

/// Active exception number (IPSR): 0 in thread mode, 3 for HardFault, 16 + n for IRQ n.
[[nodiscard]] inline std::uint32_t activeException() {
  std::uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  return ipsr;
}

/// Fills the unused part of the main stack with a pattern, from its bottom to @p margin bytes below the current
/// stack pointer, for stackHighWater().
void paintStack(std::uint32_t margin = 64);

/// Bytes of the main stack ever used since paintStack() (the lowest overwritten pattern word).
[[nodiscard]] std::size_t stackHighWater();

/// Bytes of the main stack.
[[nodiscard]] std::size_t stackSize();

}  // namespace funnelfc::hal::stm32
