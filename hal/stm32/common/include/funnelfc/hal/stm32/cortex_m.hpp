#pragma once
/// @file
/// The Cortex-M core peripherals the backend uses (ARMv7-M, same on the M4 and the M7): SCB, NVIC, SysTick,
/// the FPU's access control, interrupt masking and semihosting.

#include <array>
#include <cstdint>

#include "funnelfc/hal/stm32/mmio.hpp"

namespace funnelfc::hal::stm32::cortex_m {

inline constexpr std::uintptr_t kScbIcsr = 0xE000ED04;   ///< interrupt control and state
inline constexpr std::uintptr_t kScbVtor = 0xE000ED08;   ///< vector table offset
inline constexpr std::uintptr_t kScbShpr3 = 0xE000ED20;  ///< priorities of PendSV (23:16) and SysTick (31:24)
inline constexpr std::uintptr_t kScbCpacr = 0xE000ED88;  ///< coprocessor access control (FPU: CP10, CP11)
inline constexpr std::uintptr_t kNvicIser = 0xE000E100;  ///< interrupt set-enable, one bit per IRQ
inline constexpr std::uintptr_t kNvicIcer = 0xE000E180;  ///< interrupt clear-enable
inline constexpr std::uintptr_t kNvicIpr = 0xE000E400;   ///< interrupt priority, one byte per IRQ
inline constexpr std::uintptr_t kSysTickCsr = 0xE000E010;
inline constexpr std::uintptr_t kSysTickRvr = 0xE000E014;
inline constexpr std::uintptr_t kSysTickCvr = 0xE000E018;

inline constexpr std::uint32_t kIcsrPendStSet = 1U << 26;  ///< SysTick exception pending
inline constexpr std::uint32_t kSysTickEnable = 1U << 0;
inline constexpr std::uint32_t kSysTickInterrupt = 1U << 1;
inline constexpr std::uint32_t kSysTickProcessorClock = 1U << 2;
inline constexpr std::uint32_t kSysTickMaxReload = 0x00FF'FFFF;  ///< SysTick is a 24-bit down-counter
inline constexpr unsigned kPriorityBits = 4;                     ///< STM32F4 and H7 implement 4 priority bits

/// Core exceptions in the vector table (entries 1..15; entry 0 is the initial stack pointer).
inline constexpr unsigned kCoreVectorCount = 16;

inline void enableInterrupts() { asm volatile("cpsie i" ::: "memory"); }
inline void disableInterrupts() { asm volatile("cpsid i" ::: "memory"); }
inline void waitForInterrupt() { asm volatile("wfi" ::: "memory"); }
inline void dataSyncBarrier() { asm volatile("dsb" ::: "memory"); }
inline void instructionSyncBarrier() { asm volatile("isb" ::: "memory"); }

[[nodiscard]] inline std::uint32_t primask() {
  std::uint32_t value = 0;
  asm volatile("mrs %0, primask" : "=r"(value));
  return value;
}
inline void setPrimask(std::uint32_t value) { asm volatile("msr primask, %0" ::"r"(value) : "memory"); }

/// Masks interrupts for its lifetime and restores the previous mask (nests).
class InterruptLock {
 public:
  InterruptLock() : saved_(primask()) { disableInterrupts(); }
  ~InterruptLock() { setPrimask(saved_); }
  InterruptLock(const InterruptLock&) = delete;
  InterruptLock& operator=(const InterruptLock&) = delete;

 private:
  std::uint32_t saved_;
};

/// Sets the priority of device interrupt @p irq (0 = most urgent; 2^kPriorityBits levels).
inline void setIrqPriority(unsigned irq, std::uint8_t priority) {
  auto* ipr = reinterpret_cast<volatile std::uint8_t*>(kNvicIpr);
  ipr[irq] = static_cast<std::uint8_t>(priority << (8U - kPriorityBits));
}

inline void enableIrq(unsigned irq) { reg(kNvicIser + 4U * (irq / 32U)) = 1U << (irq % 32U); }
inline void disableIrq(unsigned irq) { reg(kNvicIcer + 4U * (irq / 32U)) = 1U << (irq % 32U); }

/// Sets the SysTick exception's priority.
inline void setSysTickPriority(std::uint8_t priority) {
  writeField(reg(kScbShpr3), 0xFF00'0000U, static_cast<std::uint32_t>(priority << (8U - kPriorityBits)) << 24U);
}

/// Semihosting call @p op with argument @p arg (ARM semihosting, BKPT 0xAB). Only for images run under a
/// debugger or QEMU with -semihosting-config enable=on; on a bare board it faults.
inline std::uint32_t semihostingCall(std::uint32_t op, std::uint32_t arg) {
  register std::uint32_t r0 asm("r0") = op;
  register std::uint32_t r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/// The semihosting console (":tt"): opened for reading or for writing. Under QEMU with target=native these are
/// QEMU's own stdin and stdout (a debugger: its console). Returns the handle, or −1.
inline std::int32_t semihostingOpenConsole(bool write) {
  constexpr std::uint32_t kSysOpen = 0x01;
  constexpr std::uint32_t kModeRead = 0;   // "r"
  constexpr std::uint32_t kModeWrite = 4;  // "w"
  static constexpr char kConsole[] = ":tt";
  const std::array<std::uint32_t, 3> args = {reinterpret_cast<std::uintptr_t>(kConsole), write ? kModeWrite : kModeRead,
                                             sizeof kConsole - 1};
  return static_cast<std::int32_t>(semihostingCall(kSysOpen, reinterpret_cast<std::uintptr_t>(args.data())));
}

/// Reads up to @p size bytes of @p handle into @p out; returns the bytes read (0 at end of file). On the
/// console the call waits for at least one byte (QEMU blocks in its read(2) of its stdin, the core with it).
inline std::uint32_t semihostingRead(std::int32_t handle, std::uint8_t* out, std::uint32_t size) {
  constexpr std::uint32_t kSysRead = 0x06;
  const std::array<std::uint32_t, 3> args = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uintptr_t>(out),
                                             size};
  const std::uint32_t not_read = semihostingCall(kSysRead, reinterpret_cast<std::uintptr_t>(args.data()));
  return not_read <= size ? size - not_read : 0;
}

/// Writes @p size bytes to @p handle in one call; true when all were written.
inline bool semihostingWrite(std::int32_t handle, const std::uint8_t* bytes, std::uint32_t size) {
  constexpr std::uint32_t kSysWrite = 0x05;
  const std::array<std::uint32_t, 3> args = {static_cast<std::uint32_t>(handle),
                                             reinterpret_cast<std::uintptr_t>(bytes), size};
  return semihostingCall(kSysWrite, reinterpret_cast<std::uintptr_t>(args.data())) == 0;
}

/// The command line the host passes (QEMU: -semihosting-config arg=..., else the kernel's path), NUL-terminated
/// in @p out; false when the call fails or it does not fit.
inline bool semihostingCommandLine(char* out, std::uint32_t size) {
  constexpr std::uint32_t kSysGetCmdline = 0x15;
  std::array<std::uint32_t, 2> args = {reinterpret_cast<std::uintptr_t>(out), size};
  return semihostingCall(kSysGetCmdline, reinterpret_cast<std::uintptr_t>(args.data())) == 0;
}

/// Ends the emulation: exit status 0 when @p success, 1 otherwise (SYS_EXIT with ADP_Stopped_ApplicationExit
/// or ADP_Stopped_RunTimeErrorUnknown).
[[noreturn]] inline void semihostingExit(bool success) {
  constexpr std::uint32_t kSysExit = 0x18;
  constexpr std::uint32_t kApplicationExit = 0x20026;
  constexpr std::uint32_t kRunTimeErrorUnknown = 0x20023;
  semihostingCall(kSysExit, success ? kApplicationExit : kRunTimeErrorUnknown);
  for (;;) {
    waitForInterrupt();
  }
}

}  // namespace funnelfc::hal::stm32::cortex_m
