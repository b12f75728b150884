#include "funnelfc/hal/stm32/startup.hpp"

#include "funnelfc/hal/stm32/cortex_m.hpp"

extern "C" {
extern std::uint32_t _sidata[];
extern std::uint32_t _sdata[];
extern std::uint32_t _edata[];
extern std::uint32_t _sbss[];
extern std::uint32_t _ebss[];
extern std::uint32_t __isr_vector_start[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

[[noreturn]] void funnelfcStart();

// Naked and in assembly: CP10/CP11 full access (CPACR) must be granted before the compiler may emit any
// floating-point instruction, and C++ code with -mfloat-abi=hard may use FP registers anywhere.
[[gnu::naked, noreturn]] void funnelfcResetHandler() {
  asm volatile(
      "movw r0, #0xED88\n"
      "movt r0, #0xE000\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "b funnelfcStart\n");
}

[[gnu::used, noreturn]] void funnelfcStart() {  // used: only the reset handler's assembly calls it
  using funnelfc::hal::stm32::reg;
  reg(funnelfc::hal::stm32::cortex_m::kScbVtor) = reinterpret_cast<std::uintptr_t>(__isr_vector_start);
  const std::uint32_t* src = _sidata;
  for (std::uint32_t* dst = _sdata; dst < _edata; ++dst, ++src) {
    *dst = *src;
  }
  for (std::uint32_t* dst = _sbss; dst < _ebss; ++dst) {
    *dst = 0;
  }
  for (auto** f = __preinit_array_start; f < __preinit_array_end; ++f) {
    (**f)();
  }
  for (auto** f = __init_array_start; f < __init_array_end; ++f) {
    (**f)();
  }
  funnelfcAppMain();
}
}

namespace funnelfc::hal::stm32 {
namespace {
constexpr std::uint32_t kStackPaint = 0x5AA5'C33CU;

std::uint32_t* currentStackPointer() {
  std::uint32_t* sp = nullptr;
  asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}
}  // namespace

void paintStack(std::uint32_t margin) {
  volatile std::uint32_t* end = currentStackPointer() - margin / 4U;
  for (volatile std::uint32_t* p = __stack_start; p < end; ++p) {
    *p = kStackPaint;
  }
}

std::size_t stackHighWater() {
  const std::uint32_t* p = __stack_start;
  while (p < _estack && *p == kStackPaint) {
    ++p;
  }
  return static_cast<std::size_t>(_estack - p) * sizeof(std::uint32_t);
}

std::size_t stackSize() { return static_cast<std::size_t>(_estack - __stack_start) * sizeof(std::uint32_t); }

}  // namespace funnelfc::hal::stm32
