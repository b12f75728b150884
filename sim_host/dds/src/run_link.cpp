#include "funnelfc/dds/run_link.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>

namespace funnelfc::dds {
namespace {

DdsPublisher makePublisher(const RunLinkOptions& o) {
  try {
    return DdsPublisher(PublisherConfig{.domain_id = o.domain_id,
                                        .ns = o.ns,
                                        .profile_file = o.profile_file,
                                        .enclave = o.enclave,
                                        .telemetry_decimation = o.decimation});
  } catch (const SecurityError&) {
    throw;  // its line names the flag already: --dds-security
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("--dds: ") + e.what());
  }
}

}  // namespace

RunLink::RunLink(const RunLinkOptions& options) : options_(options), publisher_(makePublisher(options)) {}

void RunLink::waitForReader() {
  if (options_.wait_reader_s <= 0.0) {
    return;
  }
  using Clock = std::chrono::steady_clock;
  const auto until =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.wait_reader_s));
  while (publisher_.telemetryReaders() == 0 && Clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void RunLink::publish(const hal::TelemetrySnapshot& snapshot, const sim::PlantTruth& truth) {
  if (readers_at_start_ < 0) {
    readers_at_start_ = publisher_.telemetryReaders();
  }
  (void)publisher_.publish(snapshot, truth);
}

}  // namespace funnelfc::dds
