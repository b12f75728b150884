#include "funnelfc/app/image.hpp"

#include "funnelfc/hal/stm32/cortex_m.hpp"
#include "funnelfc/hal/stm32/startup.hpp"

namespace funnelfc::app {
namespace {

// Static storage only: the image has no heap.
McuBoard g_board;
Uart g_uart;

}  // namespace

Clock& clock() { return g_board.clock(); }
Uart& uart() { return g_uart; }
McuBoard& mcuBoard() { return g_board; }

hal::stm32::ClockStatus startImage() {
  hal::stm32::paintStack();
  const hal::stm32::ClockStatus status = Family::startClocks(bsp::kClockTree);
  g_board.clock().start();
  g_uart.start();
  CycleCounter::start();
  g_board.motors().start();
  hal::stm32::cortex_m::enableInterrupts();
  return status;
}

void print(std::string_view line) {
  g_uart.write(line);
  g_uart.write("\n");
  g_uart.drain();
}

void printBoot(const char* image, hal::stm32::ClockStatus status) {
  TextLine line;
  line.text("FUNNELFC BOOT image=")
      .text(image)
      .text(" board=")
      .text(bsp::kName)
      .text(" mcu=")
      .text(bsp::kMcu)
      .text(" family=")
      .text(Family::kName)
      .text(" core_hz=")
      .u(bsp::kSysTick.core_hz)
      .text(" clock=")
      .text(hal::stm32::clockStatusName(status))
      .text(" control_hz=")
      .u(bsp::kControlRateHz)
      .text(" psc=")
      .u(ControlTimer::kTimebase.prescaler)
      .text(" arr=")
      .u(ControlTimer::kTimebase.reload)
      .text(" vehicle=")
      .text(vehicle::kName);
  print(line.view());
}

void finish(bool pass) {
  g_uart.flush();
  if constexpr (bsp::kSemihostingExit) {
    hal::stm32::cortex_m::semihostingExit(pass);
  }
  for (;;) {
    hal::stm32::cortex_m::waitForInterrupt();
  }
}

void failEarly(const char* image, const char* what, unsigned code) {
  TextLine line;
  line.text("FUNNELFC RESULT FAIL image=")
      .text(image)
      .text(" board=")
      .text(bsp::kName)
      .text(" reason=")
      .text(what)
      .text(" code=")
      .u(code);
  print(line.view());
  finish(false);
}

void sysTickHandler() { g_board.clock().onWrap(); }

void faultHandler() {
  // Anything unexpected (a fault, an interrupt without a handler) ends the run with a result line that names it,
  // so that a test fails at once instead of timing out. Written directly: the ring may be what broke.
  TextLine line;
  line.text("FUNNELFC RESULT FAIL reason=exception exception=").u(hal::stm32::activeException());
  for (const char c : line.view()) {
    for (std::uint32_t i = 0; i < 1'000'000U && !Family::uartTxReady(bsp::kTelemetryUart.uart); ++i) {
    }
    Family::uartTxWrite(bsp::kTelemetryUart.uart, static_cast<std::uint8_t>(c));
  }
  Family::uartTxWrite(bsp::kTelemetryUart.uart, '\n');
  if constexpr (bsp::kSemihostingExit) {
    hal::stm32::cortex_m::semihostingExit(false);
  }
  for (;;) {
  }
}

}  // namespace funnelfc::app
