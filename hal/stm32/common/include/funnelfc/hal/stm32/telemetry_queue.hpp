#pragma once
/// @file
/// Telemetry sink (hal::TelemetrySink) of an image: keeps every kDecimation-th snapshot in a fixed queue for
/// the main loop to format and send; never blocks the control task. A full queue drops (publish returns false,
/// which the task counts).

#include <cstddef>
#include <cstdint>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/stm32/ring_buffer.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::hal::stm32 {

template <std::size_t kDepth, std::uint32_t kDecimation>
class TelemetryQueue {
 public:
  static_assert(kDecimation >= 1, "TelemetryQueue: decimation is at least 1");

  bool publish(const TelemetrySnapshot& snapshot) {
    if (++count_ < kDecimation) {
      return true;
    }
    count_ = 0;
    return queue_.push(snapshot);
  }

  /// Main-loop side.
  bool pop(TelemetrySnapshot& out) { return queue_.pop(out); }

 private:
  SpscRing<TelemetrySnapshot, kDepth> queue_{};
  std::uint32_t count_ = kDecimation - 1U;  // the first snapshot is kept
};

}  // namespace funnelfc::hal::stm32
