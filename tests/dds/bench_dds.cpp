// DDS edge benchmarks:
//  - PublishEnqueue: cost of DdsPublisher::publish() on the control thread, batches of 256 with the publisher
//    thread draining between batches (as at a real rate: the consumer has touched the slots last);
//  - PublishPaced/<rate>: the same call timed one by one at a paced 1 kHz / 8 kHz (p50, p99, max);
//  - EndToEnd/<rate>/<ms>: publish() → DDS → GroundLink::takeTelemetry() latency p50/p99/max, throughput and
//    loss, paced at 1 kHz and 8 kHz. Intraprocess delivery is switched off, so the samples take the path they
//    take between two processes on one host (shared-memory transport);
//  - EndToEndSecure/<rate>/<ms>: the same with DDS Security on both sides (the vehicle's and a ground station's
//    enclave of tools/dds_security_setup.sh, made for this process's namespace and domain when it starts):
//    authentication, access control, telemetry signed.
// Domain and namespace come from the process id, so that parallel runs stay apart.

#include <benchmark/benchmark.h>
#include <time.h>

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_support.hpp"
#include "funnelfc/dds/dds_publisher.hpp"
#include "funnelfc/dds/ground_link.hpp"

namespace {

namespace dds = funnelfc::dds;
using funnelfc::test::dds::syntheticSnapshot;
using funnelfc::test::dds::testDomain;
using funnelfc::test::dds::testNamespace;
using funnelfc::test::dds::waitUntil;

dds::PublisherConfig publisherConfig(const std::string& ns) {
  dds::PublisherConfig c;
  c.domain_id = testDomain();
  c.ns = ns;
  return c;
}

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) {
    return 0.0;
  }
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// Sleeps until the next multiple of @p period_ns after @p next.
void pace(timespec& next, long period_ns) {
  next.tv_nsec += period_ns;
  while (next.tv_nsec >= 1'000'000'000L) {
    next.tv_nsec -= 1'000'000'000L;
    ++next.tv_sec;
  }
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
}

void PublishEnqueue(benchmark::State& state) {
  constexpr int kBatch = 256;
  dds::DdsPublisher pub(publisherConfig(testNamespace()));
  const funnelfc::hal::TelemetrySnapshot snapshot = syntheticSnapshot(7);
  const funnelfc::sim::PlantTruth truth{};
  std::uint64_t offered = 0;
  double timed_s = 0.0;
  for (auto _ : state) {
    const auto begin = std::chrono::steady_clock::now();
    for (int i = 0; i < kBatch; ++i) {
      benchmark::DoNotOptimize(pub.publish(snapshot, truth));
    }
    const auto end = std::chrono::steady_clock::now();
    const double batch_s = std::chrono::duration<double>(end - begin).count();
    state.SetIterationTime(batch_s);
    timed_s += batch_s;
    offered += kBatch;
    waitUntil([&] { return pub.telemetryPublished() + pub.telemetryDrops() >= offered; });
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(offered));
  state.counters["drops"] = static_cast<double>(pub.telemetryDrops());
  state.counters["ns_per_publish"] = offered > 0 ? timed_s * 1e9 / static_cast<double>(offered) : 0.0;
}
BENCHMARK(PublishEnqueue)->UseManualTime()->Unit(benchmark::kMicrosecond);

void PublishPaced(benchmark::State& state) {
  const auto rate_hz = static_cast<double>(state.range(0));
  const long period_ns = static_cast<long>(1e9 / rate_hz);
  const int periods = static_cast<int>(rate_hz * 2.0);  // 2 s
  dds::DdsPublisher pub(publisherConfig(testNamespace()));
  dds::GroundLink link(dds::GroundConfig{.domain_id = testDomain(), .ns = pub.config().ns});  // a real reader
  waitUntil([&] { return pub.telemetryReaders() > 0; });
  std::vector<double> cost_ns;
  cost_ns.reserve(static_cast<std::size_t>(periods));
  for (auto _ : state) {
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (int i = 0; i < periods; ++i) {
      const funnelfc::hal::TelemetrySnapshot snapshot = syntheticSnapshot(static_cast<std::uint32_t>(i));
      const auto begin = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(pub.publish(snapshot));
      const auto end = std::chrono::steady_clock::now();
      cost_ns.push_back(std::chrono::duration<double, std::nano>(end - begin).count());
      dds::TelemetrySample s;
      while (link.takeTelemetry(s)) {
      }
      pace(next, period_ns);
    }
  }
  state.counters["p50_ns"] = percentile(cost_ns, 0.50);
  state.counters["p99_ns"] = percentile(cost_ns, 0.99);
  state.counters["max_ns"] = *std::max_element(cost_ns.begin(), cost_ns.end());
  state.counters["drops"] = static_cast<double>(pub.telemetryDrops());
}
BENCHMARK(PublishPaced)->Arg(1000)->Arg(8000)->Iterations(1)->Unit(benchmark::kMillisecond);

/// Enclaves of tools/dds_security_setup.sh for namespace @p ns and this process's domain, made once; empty when the
/// set-up failed.
std::filesystem::path enclaves(const std::string& ns) {
  static const std::filesystem::path dir = [&] {
    const std::filesystem::path out =
        std::filesystem::temp_directory_path() / ("funnelfc_bench_sec_" + std::to_string(getpid()));
    std::filesystem::remove_all(out);
    const int status =
        funnelfc::test::dds::runSecuritySetup(out, "--namespace " + ns + " --domain " + std::to_string(testDomain()));
    return status == 0 ? out / "enclaves" : std::filesystem::path();
  }();
  return dir;
}

/// Paced telemetry from a publisher to a ground link over loopback; with @p secure, both on DDS Security.
void endToEnd(benchmark::State& state, bool secure) {
  const auto rate_hz = static_cast<double>(state.range(0));
  const double seconds = static_cast<double>(state.range(1)) * 1e-3;
  const long period_ns = static_cast<long>(1e9 / rate_hz);
  const auto samples = static_cast<std::size_t>(rate_hz * seconds);
  const std::string ns = secure ? "bench_sec" + std::to_string(getpid()) : testNamespace();
  dds::PublisherConfig vehicle = publisherConfig(ns);
  dds::GroundConfig ground{.domain_id = testDomain(), .ns = ns, .status = false};
  if (secure) {
    const std::filesystem::path dir = enclaves(ns);
    if (dir.empty()) {
      state.SkipWithError("tools/dds_security_setup.sh failed");
      return;
    }
    vehicle.enclave = dir / "vehicle";
    ground.enclave = dir / "ground";
  }
  dds::DdsPublisher pub(vehicle);
  dds::GroundLink link(ground);
  if (!waitUntil([&] { return pub.telemetryReaders() > 0 && link.telemetryWriters() > 0; })) {
    state.SkipWithError("reader and writer did not match");
    return;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // both sides matched
  std::vector<double> latency_us;
  latency_us.reserve(samples);
  std::uint64_t received = 0;
  std::uint64_t first_ns = 0;
  std::uint64_t last_ns = 0;
  for (auto _ : state) {
    std::atomic<bool> done{false};
    std::thread reader([&] {
      dds::TelemetrySample s;
      auto last_activity = std::chrono::steady_clock::now();
      for (;;) {
        if (link.waitForTelemetry(std::chrono::milliseconds(20))) {
          while (link.takeTelemetry(s)) {
            latency_us.push_back(static_cast<double>(s.receive_time_ns - s.enqueue_time_ns) * 1e-3);
            first_ns = first_ns == 0 ? s.receive_time_ns : first_ns;
            last_ns = s.receive_time_ns;
            ++received;
          }
          last_activity = std::chrono::steady_clock::now();
        } else if (done.load() && std::chrono::steady_clock::now() - last_activity > std::chrono::milliseconds(200)) {
          break;
        }
      }
    });
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (std::size_t i = 0; i < samples; ++i) {
      pub.publish(syntheticSnapshot(static_cast<std::uint32_t>(i)));
      pace(next, period_ns);
    }
    done.store(true);
    reader.join();
  }
  const double lost = static_cast<double>(samples) - static_cast<double>(received);
  state.counters["p50_us"] = percentile(latency_us, 0.50);
  state.counters["p99_us"] = percentile(latency_us, 0.99);
  state.counters["max_us"] = latency_us.empty() ? 0.0 : *std::max_element(latency_us.begin(), latency_us.end());
  state.counters["received"] = static_cast<double>(received);
  state.counters["lost"] = lost;
  state.counters["loss_pct"] = 100.0 * lost / static_cast<double>(samples);
  state.counters["queue_drops"] = static_cast<double>(pub.telemetryDrops());
  state.counters["rx_per_s"] =
      last_ns > first_ns ? static_cast<double>(received - 1) / (static_cast<double>(last_ns - first_ns) * 1e-9) : 0.0;
}
void EndToEnd(benchmark::State& state) { endToEnd(state, false); }
void EndToEndSecure(benchmark::State& state) { endToEnd(state, true); }
BENCHMARK(EndToEnd)->Args({1000, 3000})->Args({8000, 3000})->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(EndToEndSecure)->Args({1000, 3000})->Args({8000, 3000})->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
