#pragma once
/// @file
/// The board's UART. UartTx: a ring buffer that write() fills without waiting (dropping and counting what does
/// not fit) and drain() moves to the data register while it is free; the main loop drains, nothing in the
/// control interrupt waits for the wire. writeBlocking() is for lockstep links (PIL), where a frame must not be
/// dropped and the sender may wait. UartRx: the receive side, from the receive interrupt into a ring.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/cortex_m.hpp"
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

  /// Sends @p bytes after what is queued, waiting for the transmitter byte by byte, each wait bounded by
  /// @p max_polls_per_byte polls (a dead UART must not hang). Returns false, and counts the bytes not sent as
  /// dropped, when a wait ran out.
  bool writeBlocking(std::span<const std::uint8_t> bytes, std::uint32_t max_polls_per_byte = 1'000'000U) {
    flush(max_polls_per_byte);
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      std::uint32_t polls = 0;
      while (!Family::uartTxReady(kSpec.uart)) {
        if (++polls >= max_polls_per_byte) {
          dropped_ += static_cast<std::uint32_t>(bytes.size() - i);
          return false;
        }
      }
      Family::uartTxWrite(kSpec.uart, bytes[i]);
    }
    return true;
  }

  [[nodiscard]] std::uint32_t dropped() const { return dropped_; }

 private:
  SpscRing<std::uint8_t, kBufferBytes> ring_{};
  std::uint32_t dropped_ = 0;
};

/// Receive side of the UART that UartTx::start() set up (receiver enabled, RX pin configured), interrupt-driven:
/// the receive interrupt moves each byte into a ring that the main loop empties with read(). The main loop can
/// then sleep (WFI) until a byte arrives instead of spinning on the status register; under QEMU a spinning
/// core also slows down the delivery of every byte. A byte lost (the ring full, or a hardware overrun) is
/// counted.
template <UartSpec kSpec, class Family, std::size_t kBufferBytes>
class UartRx {
 public:
  static constexpr std::uint16_t kIrq = kSpec.uart.irq;

  /// Enables the receive interrupt at NVIC @p priority; its handler must call onInterrupt().
  void start(std::uint8_t priority) {
    Family::uartRxInterrupt(kSpec.uart, true);
    cortex_m::setIrqPriority(kIrq, priority);
    cortex_m::enableIrq(kIrq);
  }

  /// The receive interrupt: moves every waiting byte into the ring.
  void onInterrupt() {
    if (Family::uartRxOverrun(kSpec.uart)) {  // F4: cleared by the data register read below
      lost_ = lost_ + 1U;
    }
    while (Family::uartRxReady(kSpec.uart)) {
      if (!ring_.push(Family::uartRxRead(kSpec.uart))) {
        lost_ = lost_ + 1U;
      }
    }
  }

  /// Takes the oldest received byte into @p byte; false when none is waiting.
  bool read(std::uint8_t& byte) { return ring_.pop(byte); }
  [[nodiscard]] bool empty() const { return ring_.empty(); }

  /// Bytes lost: the ring was full, or a byte arrived before the previous one was read.
  [[nodiscard]] std::uint32_t lost() const { return lost_; }

 private:
  SpscRing<std::uint8_t, kBufferBytes> ring_{};
  volatile std::uint32_t lost_ = 0;
};

}  // namespace funnelfc::hal::stm32
