#pragma once
/// @file
/// Transmit-only UART with a ring buffer: write() queues bytes without waiting (dropping and counting what does
/// not fit), drain() moves queued bytes to the data register while it is free. The main loop drains; nothing
/// in the control interrupt waits for the wire.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/peripherals.hpp"
#include "funnelfc/hal/stm32/ring_buffer.hpp"

namespace funnelfc::hal::stm32 {

template <UartSpec kSpec, class Family, std::size_t kBufferBytes>
class UartTx {
 public:
  static_assert(kSpec.baudFeasible(), "UART: baud rate not reachable (see FUNNELFC_CHECK_BOARD)");

  void start() {
    enableClock<Family>(kSpec.uart.rcc);
    configureAlternate<Family>(kSpec.tx, kSpec.alternate);
    configureAlternate<Family>(kSpec.rx, kSpec.alternate);
    Family::uartStart(kSpec.uart, kSpec.brr());
  }

  /// Queues @p text; returns false (and counts the bytes) when some did not fit.
  bool write(std::string_view text) {
    bool all = true;
    for (const char c : text) {
      if (!ring_.push(static_cast<std::uint8_t>(c))) {
        ++dropped_;
        all = false;
      }
    }
    return all;
  }

  /// Sends queued bytes while the transmitter takes them; returns the bytes still queued.
  std::size_t drain() {
    std::uint8_t byte = 0;
    while (!ring_.empty() && Family::uartTxReady(kSpec.uart)) {
      (void)ring_.pop(byte);
      Family::uartTxWrite(kSpec.uart, byte);
    }
    return ring_.size();
  }

  /// Drains everything, giving up after @p max_polls polls of a busy transmitter (a dead UART must not hang).
  void flush(std::uint32_t max_polls = 10'000'000U) {
    std::uint32_t polls = 0;
    while (drain() != 0U && polls < max_polls) {
      ++polls;
    }
    for (std::uint32_t i = 0; i < max_polls && !Family::uartTxReady(kSpec.uart); ++i) {
    }
  }

  [[nodiscard]] std::uint32_t dropped() const { return dropped_; }

 private:
  SpscRing<std::uint8_t, kBufferBytes> ring_{};
  std::uint32_t dropped_ = 0;
};

}  // namespace funnelfc::hal::stm32
