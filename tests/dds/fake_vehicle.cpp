// A stand-in vehicle for the funnel-telemetry tests: a DdsPublisher that publishes synthetic snapshots at a paced
// rate, writes the CSV rows it offered (formatCsvRow, as the runner does), and serves commands: it carries out
// the accepted ones on a toy state, logs each to --applied, and reports status every millisecond.
//
//   fake_vehicle --domain N --namespace NS [--samples N] [--rate-hz R] [--csv FILE] [--applied FILE]
//                [--wait-reader S] [--linger S] [--profile FILE]

#include <time.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include "dds_test_support.hpp"
#include "funnelfc/dds/dds_publisher.hpp"
#include "funnelfc/sim/recorder.hpp"

namespace {

namespace dds = funnelfc::dds;
std::atomic<bool> g_stop{false};
extern "C" void onSignal(int /*signal*/) { g_stop.store(true); }

struct Vehicle {
  funnelfc::hal::TaskMode mode = funnelfc::hal::TaskMode::Disarmed;
  bool running = false;
  std::uint32_t applied = 0;
  std::FILE* log = nullptr;

  void serve(dds::DdsPublisher& pub) {
    dds::Command c;
    while (pub.pollCommand(c)) {
      switch (c.kind) {
        case dds::CommandKind::Arm:
          mode = funnelfc::hal::TaskMode::Armed;
          break;
        case dds::CommandKind::Disarm:
          mode = funnelfc::hal::TaskMode::Disarmed;
          running = false;
          break;
        case dds::CommandKind::Start:
          running = true;
          break;
        case dds::CommandKind::Stop:
          running = false;
          break;
        case dds::CommandKind::SetScenario:
        case dds::CommandKind::SetSetpoint:
          break;
      }
      applied = c.sequence;
      if (log != nullptr) {
        std::fprintf(log, "%u %s %g %g %g %g %s\n", c.sequence, dds::commandKindName(c.kind),
                     static_cast<double>(c.position_m[0]), static_cast<double>(c.position_m[1]),
                     static_cast<double>(c.position_m[2]), static_cast<double>(c.yaw_rad),
                     std::string(c.scenarioPath()).c_str());
        std::fflush(log);
      }
    }
    dds::StatusReport r;
    r.mode = mode;
    r.running = running;
    r.last_applied_sequence = applied;
    pub.publishStatus(r);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fake vehicle for the DDS tests"};
  std::uint32_t domain = 0;
  std::string ns = "quad0";
  std::uint32_t samples = 0;
  double rate_hz = 1000.0;
  double wait_reader_s = 0.0;
  double linger_s = 0.0;
  std::string csv;
  std::string applied;
  std::string profile;
  app.add_option("--domain", domain);
  app.add_option("--profile", profile);
  app.add_option("--namespace", ns);
  app.add_option("--samples", samples);
  app.add_option("--rate-hz", rate_hz);
  app.add_option("--csv", csv);
  app.add_option("--applied", applied);
  app.add_option("--wait-reader", wait_reader_s);
  app.add_option("--linger", linger_s);
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGINT, onSignal);

  dds::DdsPublisher pub(domain, ns, profile);
  Vehicle vehicle;
  if (!applied.empty()) {
    vehicle.log = std::fopen(applied.c_str(), "w");
  }
  using Clock = std::chrono::steady_clock;
  if (wait_reader_s > 0) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(wait_reader_s);
    while (pub.telemetryReaders() == 0 && Clock::now() < deadline && !g_stop) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // The writer has matched the reader; give the reader the same time to match the writer, whose samples it
    // would otherwise discard.
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  std::FILE* expected = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
  if (expected != nullptr) {
    const std::string header = funnelfc::sim::csvHeader();
    std::fwrite(header.data(), 1, header.size(), expected);
  }
  const auto period_ns = static_cast<long>(1e9 / rate_hz);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  char row[funnelfc::sim::kMaxCsvRowChars];
  for (std::uint32_t i = 0; i < samples && !g_stop; ++i) {
    const funnelfc::hal::TelemetrySnapshot s = funnelfc::test::dds::syntheticSnapshot(i);
    const funnelfc::sim::PlantTruth truth = funnelfc::test::dds::syntheticTruth(i);
    pub.publish(s, truth);
    if (expected != nullptr) {
      const std::size_t n = funnelfc::sim::formatCsvRow(funnelfc::sim::RecordRow{s, truth}, row, sizeof row);
      std::fwrite(row, 1, n, expected);
    }
    vehicle.serve(pub);
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1'000'000'000L) {
      next.tv_nsec -= 1'000'000'000L;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  if (expected != nullptr) {
    std::fclose(expected);
  }
  const auto end = Clock::now() + std::chrono::duration<double>(linger_s);
  while (Clock::now() < end && !g_stop) {
    vehicle.serve(pub);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  pub.shutdown();
  std::printf("fake_vehicle: published %llu, dropped %llu\n", static_cast<unsigned long long>(pub.telemetryPublished()),
              static_cast<unsigned long long>(pub.telemetryDrops()));
  if (vehicle.log != nullptr) {
    std::fclose(vehicle.log);
  }
  return 0;
}
