#pragma once
/// @file
/// A run's link to ground stations over DDS: the vehicle's DdsPublisher plugged into the run core as its observer
/// (telemetry and status out) and its command source (commands in). funnel-sim --dds makes one and attaches it to
/// the run's options; the run core itself knows only sim::RunObserver and sim::CommandSource.

#include <cstdint>
#include <filesystem>
#include <string>

#include "funnelfc/dds/dds_publisher.hpp"
#include "funnelfc/dds/security.hpp"
#include "funnelfc/sim/run_links.hpp"
#include "funnelfc/sim/runner.hpp"

namespace funnelfc::dds {

/// What funnel-sim's --dds-* flags set.
struct RunLinkOptions {
  std::uint32_t domain_id = 0;
  std::string ns{kDefaultNamespace};
  std::filesystem::path profile_file{};  ///< Fast DDS XML profiles; empty: the coded QoS
  std::uint32_t decimation = 1;          ///< publish every N-th control step
  std::filesystem::path enclave{};       ///< DDS Security: the vehicle's enclave (--dds-security); empty: none
  /// Before the run, wait up to this long for a telemetry reader to match [s] (0: do not wait). Samples written
  /// before a reader matches are lost to it; discovery takes tens to hundreds of milliseconds.
  double wait_reader_s = 0.0;
};

class RunLink final : public sim::RunObserver, public sim::CommandSource {
 public:
  /// Creates the publisher; throws std::runtime_error with one line starting "--dds: ", SecurityError with one
  /// starting "--dds-security: ".
  explicit RunLink(const RunLinkOptions& options);

  /// Makes this link the observer and command source of @p options.
  void attach(sim::RunOptions& options) {
    options.observer = this;
    options.commands = this;
  }
  /// Waits up to wait_reader_s for a telemetry reader to match.
  void waitForReader();
  /// Publishes what is queued and a final status, and closes the DDS entities (DdsPublisher::shutdown()).
  void shutdown() { publisher_.shutdown(); }

  void publish(const hal::TelemetrySnapshot& snapshot, const sim::PlantTruth& truth) override;
  void publishStatus(const ground::StatusReport& report) override { (void)publisher_.publishStatus(report); }
  void waitForRoom() override { publisher_.waitForRoom(); }
  bool poll(ground::Command& out) override { return publisher_.pollCommand(out); }
  void reportFailure(std::string reason) override { publisher_.reportFailure(std::move(reason)); }
  void reportNotApplied(std::uint32_t sequence, std::string reason) override {
    publisher_.reportNotApplied(sequence, std::move(reason));
  }

  [[nodiscard]] DdsPublisher& publisher() { return publisher_; }
  /// Telemetry readers matched when the run published its first period (-1: it has not).
  [[nodiscard]] int readersAtStart() const { return readers_at_start_; }

 private:
  RunLinkOptions options_;
  DdsPublisher publisher_;
  int readers_at_start_ = -1;
};

}  // namespace funnelfc::dds
