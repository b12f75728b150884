#pragma once
/// @file
/// The ground side of DDS: reads telemetry and status of one vehicle namespace and sends it commands. Used by
/// funnel-telemetry, the tests and the benchmarks; any DDS participant with the IDL can do the same.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "funnelfc/dds/topics.hpp"
#include "funnelfc/dds/types.hpp"

namespace funnelfc::dds {

struct GroundConfig {
  std::uint32_t domain_id = 0;
  std::string ns{kDefaultNamespace};
  std::filesystem::path profile_file{};                  ///< Fast DDS XML profiles; empty: the coded QoS
  std::filesystem::path enclave{};                       ///< DDS Security: this station's enclave; empty: none
  bool telemetry = true;                                 ///< subscribe to rt/<ns>/telemetry
  bool status = true;                                    ///< subscribe to rt/<ns>/status
  bool commands = false;                                 ///< create a writer on rt/<ns>/command
  std::int32_t telemetry_depth = kTelemetryReaderDepth;  ///< reader history (coded QoS only)
};

class GroundLink {
 public:
  /// Throws std::runtime_error with one line (bad domain or namespace, profile file, participant), SecurityError
  /// when the enclave is refused or its permissions do not allow an entity asked for (an observer's command
  /// writer).
  explicit GroundLink(GroundConfig config);
  ~GroundLink();
  GroundLink(const GroundLink&) = delete;
  GroundLink& operator=(const GroundLink&) = delete;

  /// Waits until a telemetry sample is unread or @p timeout passes; true when one is.
  bool waitForTelemetry(std::chrono::nanoseconds timeout);
  /// Takes the oldest unread telemetry sample; false when there is none. Stamps receive_time_ns.
  bool takeTelemetry(TelemetrySample& out);

  /// Takes the newest unread status sample; false when there is none.
  bool takeStatus(StatusSample& out);
  /// Waits up to @p timeout for an unread status sample and takes it.
  bool waitForStatus(StatusSample& out, std::chrono::nanoseconds timeout);

  /// Waits until the command writer has matched a vehicle's command reader.
  bool waitForVehicle(std::chrono::nanoseconds timeout);
  /// Writes @p request as it is (no validation: the vehicle validates). False when DDS refuses the write.
  bool sendCommand(const CommandRequest& request);
  /// Waits until every matched vehicle has acknowledged the commands written so far.
  bool waitForAcknowledgments(std::chrono::nanoseconds timeout);

  [[nodiscard]] int telemetryWriters() const;  ///< vehicles matched on telemetry
  [[nodiscard]] int statusWriters() const;
  /// "participant transports ...; telemetry reader BEST_EFFORT VOLATILE KEEP_LAST 4096; status reader ...;
  /// command writer ..." as in effect, naming only the entities this link has.
  [[nodiscard]] std::string qosSummary() const;
  [[nodiscard]] const GroundConfig& config() const { return config_; }

 private:
  struct Impl;
  GroundConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace funnelfc::dds
