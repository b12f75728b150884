#pragma once
/// @file
/// Helpers of the DDS tests: a domain id and namespace of this process (so that parallel test runs stay apart),
/// bounded waits, and snapshots whose every field differs from row to row.

#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/plant_truth.hpp"

namespace funnelfc::test::dds {

/// Every wait of the tests is bounded by this.
inline constexpr std::chrono::seconds kWaitLimit{5};

/// A domain id in [10, 209] from the process id: ctest runs each test in its own process.
inline std::uint32_t testDomain() { return 10U + static_cast<std::uint32_t>(getpid()) % 200U; }

/// "t<pid>_<n>": topics of one test never meet those of another, even on the same domain.
inline std::string testNamespace() {
  static int counter = 0;
  std::string ns = "t";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string
  ns += std::to_string(getpid());
  ns += '_';
  ns += std::to_string(++counter);
  return ns;
}

/// Runs tools/dds_security_setup.sh on folder @p out with @p args (its output to /dev/null); the exit status of
/// std::system, 0 when the set-up succeeded. Needs FUNNELFC_SOURCE_DIR (every test target defines it).
inline int runSecuritySetup(const std::filesystem::path& out, const std::string& args) {
  const std::string cmd = "bash " + std::string(FUNNELFC_SOURCE_DIR) + "/tools/dds_security_setup.sh " + out.string() +
                          " " + args + " > /dev/null";
  return std::system(cmd.c_str());
}

/// Polls @p done every millisecond until it holds or kWaitLimit passes; returns its last value.
template <class Predicate>
bool waitUntil(Predicate done, std::chrono::milliseconds limit = kWaitLimit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return done();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

/// Snapshot @p i: every field set, magnitudes from 1e-7 to 1e3, signs mixed, so that the CSV formatting and the
/// field mapping are both exercised.
inline hal::TelemetrySnapshot syntheticSnapshot(std::uint32_t i) {
  hal::TelemetrySnapshot s;
  const float t = static_cast<float>(i) * 1e-3F;
  // A hash, not std::sin: the compiler may fold sin() of a known argument with a differently rounded result
  // than libm's, and the tests compare snapshots built at different call sites bit for bit.
  auto wave = [&](int k, float scale) {
    std::uint32_t h = i * 2654435761U ^ static_cast<std::uint32_t>(k) * 40503U;
    h ^= h >> 15U;
    h *= 2246822519U;
    h ^= h >> 13U;
    return scale * (static_cast<float>(h >> 8U) * (2.0F / 16777216.0F) - 1.0F);  // [-scale, scale)
  };
  s.timestamp_us = 1'000'000U + 1000U * i;
  s.step = i;
  s.time_s = t;
  s.mode = i % 97 == 50 ? hal::TaskMode::Failsafe : hal::TaskMode::Armed;
  s.failsafe_reason = s.mode == hal::TaskMode::Failsafe ? hal::FailsafeReason::SensorStale : hal::FailsafeReason::None;
  s.saturated = static_cast<std::uint8_t>(i % 3 == 0);
  s.funnel_event_mask = static_cast<std::uint8_t>(i % 64);
  s.tilt_limited = static_cast<std::uint8_t>(i % 5 == 0);
  for (int k = 0; k < 3; ++k) {
    const auto u = static_cast<std::size_t>(k);
    s.position_m[u] = wave(k, 2.0F);
    s.velocity_m_s[u] = wave(k + 3, 0.5F);
    s.attitude_rad[u] = wave(k + 6, 0.1F);
    s.attitude_rate_rad_s[u] = wave(k + 9, 1e-3F);
    s.accel_cmd_m_s2[u] = wave(k + 12, 3.0F);
    s.torque_nm[u] = wave(k + 15, 1e-5F);
  }
  s.sample_timestamp_us = s.timestamp_us - 7U;
  for (int k = 0; k < 6; ++k) {
    const auto u = static_cast<std::size_t>(k);
    s.reference[u] = wave(k + 20, 1.5F);
    s.error[u] = wave(k + 30, 1e-4F);
    s.delta[u] = 0.05F + std::fabs(wave(k + 40, 2.0F));
    s.xi[u] = wave(k + 50, 0.3F);
    s.surface[u] = wave(k + 60, 1e-7F);
  }
  s.thrust_n = 7.848F + wave(70, 0.1F);
  for (int k = 0; k < 4; ++k) {
    const auto u = static_cast<std::size_t>(k);
    s.motors.rotor_speed_rad_s[u] = 700.0F + wave(k + 80, 300.0F);
    s.motors.normalized[u] = 0.5F + wave(k + 90, 0.5F);
  }
  s.funnel_events = i / 10U;
  s.saturated_steps = i / 3U;
  s.telemetry_drops = i / 1000U;
  s.loop.periods = i;  // not on the telemetry topic: arrives as 0
  return s;
}

/// The plant's truth of synthetic period @p i: a rotor fault from period 500 on.
inline sim::PlantTruth syntheticTruth(std::uint32_t i) {
  sim::PlantTruth t;
  if (i >= 500U) {
    t.efficiency = {0.85F, 0.8F, 0.75F, 0.7F};
  }
  return t;
}

}  // namespace funnelfc::test::dds
