#pragma once
/// @file
/// Plain records of the DDS edge: what the control side hands to the publisher and gets back from it, and what a
/// ground tool reads. None of them is a generated DDS type: Fast DDS stays inside sim_host/dds/src.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>

#include "funnelfc/ground/commands.hpp"
#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/plant_truth.hpp"

namespace funnelfc::dds {

// The ground interface's records, under the names the DDS edge has always used.
using ground::Command;
using ground::CommandKind;
using ground::commandKindName;
using ground::CommandRequest;
using ground::ControlState;
using ground::kCommandKindCount;
using ground::kFaultDisturbance;
using ground::kFaultFailsafe;
using ground::kFaultRotorEfficiency;
using ground::kMaxReasonChars;
using ground::kMaxScenarioPathChars;
using ground::makeStatusReport;
using ground::StatusReport;

/// One rt/<ns>/status sample as a ground tool reads it.
struct StatusSample {
  std::uint32_t status_sequence = 0;  ///< count of status samples of this publisher
  StatusReport report{};
  std::uint64_t telemetry_queue_drops = 0;  ///< refused by the publisher's queue
  std::uint64_t telemetry_published = 0;    ///< telemetry samples written
  std::uint16_t telemetry_decimation = 1;
  std::uint32_t commands_accepted = 0;
  std::uint32_t commands_rejected = 0;
  std::uint32_t last_accepted_sequence = 0;
  std::uint32_t last_rejected_sequence = 0;
  std::string last_rejection_reason;
  /// The vehicle failed (its run ended with an error) after accepting the commands up to this one; 0: none.
  std::uint32_t last_failed_sequence = 0;
  std::string last_failure_reason;  ///< one line: the run's error
};

/// One rt/<ns>/telemetry sample as a ground tool reads it.
struct TelemetrySample {
  hal::TelemetrySnapshot snapshot{};  ///< loop statistics are not on this topic (they are on status): zero
  sim::PlantTruth truth{};            ///< the plant's truth of the period, as far as the topic carries it
  std::uint64_t sample_sequence = 0;  ///< publisher's count of offered snapshots; gaps are losses
  std::uint16_t decimation = 1;       ///< sample_sequence advances by this much between published samples
  std::uint64_t enqueue_time_ns = 0;  ///< CLOCK_MONOTONIC of the publishing host at publish() [ns]
  std::uint64_t receive_time_ns = 0;  ///< CLOCK_MONOTONIC of the reading host when taken [ns]
};

/// CLOCK_MONOTONIC [ns]; what the publisher stamps into each telemetry sample.
[[nodiscard]] std::uint64_t monotonicNs();

}  // namespace funnelfc::dds
