#pragma once
/// @file
/// Host backend in real time: CLOCK_MONOTONIC, absolute-deadline sleeps, and the same sensor and motor ports
/// as the lockstep board.

#include <cerrno>
#include <cstdint>
#include <ctime>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/host/lockstep_board.hpp"

namespace funnelfc::hal::host {

/// CLOCK_MONOTONIC in nanoseconds.
class MonotonicClock {
 public:
  [[nodiscard]] std::uint64_t nowNs() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000U + static_cast<std::uint64_t>(ts.tv_nsec);
  }
  /// Sleeps until the absolute time @p deadline_ns (clock_nanosleep with TIMER_ABSTIME, restarted on signals).
  static void sleepUntilNs(std::uint64_t deadline_ns) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000U);
    ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000U);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

/// The real-time host board, generic over the telemetry sink.
template <TelemetrySink Sink>
class RealtimeBoard {
 public:
  explicit RealtimeBoard(Sink& sink) : sink_(sink) {}
  MonotonicClock& clock() { return clock_; }
  SampleSensors& sensors() { return sensors_; }
  LatchedMotors& motors() { return motors_; }
  Sink& telemetry() { return sink_; }

 private:
  MonotonicClock clock_{};
  SampleSensors sensors_{};
  LatchedMotors motors_{};
  Sink& sink_;
};

static_assert(Board<RealtimeBoard<NullTelemetry>>);

}  // namespace funnelfc::hal::host
