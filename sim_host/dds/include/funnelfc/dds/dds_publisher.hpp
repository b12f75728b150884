#pragma once
/// @file
/// The vehicle side of DDS: telemetry and status out, commands in (STYLE habit 12: DDS stays at the edge).
///
/// Threads:
///  - the control thread calls publish(), publishStatus() and pollCommand(). Each is a copy into or out of a
///    lock-free single-producer single-consumer ring: it never blocks, never allocates, never enters Fast DDS;
///  - the publisher thread (started by the constructor) drains the telemetry ring, converts each snapshot to the
///    generated Telemetry type and writes it, and publishes status at 10 Hz and on every change;
///  - a Fast DDS thread runs the command listener: it validates each Command sample (CommandValidator), queues
///    the accepted ones for pollCommand() and answers every one on status (accepted sequence, or the rejection
///    count, sequence and reason).
///
/// Topics and QoS: see topics.hpp (rt/<ns>/telemetry best effort, rt/<ns>/status reliable transient local,
/// rt/<ns>/command reliable). A profile file (profiles/default_qos.xml is the reference) replaces the QoS of
/// any entity whose profile it defines.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "funnelfc/dds/topics.hpp"
#include "funnelfc/dds/types.hpp"
#include "funnelfc/ground/command_validator.hpp"
#include "funnelfc/hal/concepts.hpp"

namespace funnelfc::dds {

using ground::CommandLimits;
using ground::CommandValidator;

struct PublisherConfig {
  std::uint32_t domain_id = 0;             ///< 0..kMaxDomainId
  std::string ns{kDefaultNamespace};       ///< vehicle namespace: topics rt/<ns>/...
  std::filesystem::path profile_file{};    ///< Fast DDS XML profiles; empty: the coded QoS
  std::filesystem::path enclave{};         ///< DDS Security: the vehicle's enclave (security.hpp); empty: none
  std::uint32_t telemetry_decimation = 1;  ///< publish every N-th snapshot, 1..1000
  CommandLimits limits{};                  ///< bounds of SET_SETPOINT
  std::uint32_t status_period_ms = 100;    ///< status heartbeat [ms] (10 Hz), besides every change
  std::uint32_t idle_sleep_us = 100;       ///< publisher thread's sleep when it has nothing to do [µs]
  bool start_thread = true;                ///< false: no draining until start() (tests, benchmarks)
};

class DdsPublisher {
 public:
  /// Telemetry ring: 2048 snapshots, 2 s at 1 kHz and 256 ms at 8 kHz of publisher stall before a drop.
  static constexpr std::size_t kTelemetryQueueCapacity = 2048;
  static constexpr std::size_t kCommandQueueCapacity = 64;
  static constexpr std::size_t kStatusQueueCapacity = 16;

  /// Creates the participant, the writers of telemetry and status and the reader of commands, and starts the
  /// publisher thread. Throws std::runtime_error with one line (bad domain, namespace or decimation, profile file
  /// not loadable, participant not created), SecurityError when the enclave or its permissions refuse.
  DdsPublisher(std::uint32_t domain_id, std::string ns = std::string(kDefaultNamespace),
               std::filesystem::path profile_file = {}, std::uint32_t telemetry_decimation = 1);
  explicit DdsPublisher(PublisherConfig config);
  ~DdsPublisher();  ///< shutdown()
  DdsPublisher(const DdsPublisher&) = delete;
  DdsPublisher& operator=(const DdsPublisher&) = delete;

  // Control thread: these never block and never allocate.

  /// Offers one run row: the task's @p snapshot and the plant's @p truth of the same period. Every N-th offered
  /// snapshot (decimation N) is queued; the others return true. False when the queue is full: the snapshot is
  /// dropped and counted (telemetryDrops(), and on status as telemetry_queue_drops).
  bool publish(const hal::TelemetrySnapshot& snapshot, const sim::PlantTruth& truth);
  /// HAL TelemetrySink for a vehicle without a simulated plant: the truth of a plant without faults or
  /// disturbances (PlantTruth{}).
  bool publish(const hal::TelemetrySnapshot& snapshot) { return publish(snapshot, sim::PlantTruth{}); }
  /// Lockstep runs (faster than real time): waits until the telemetry queue has room, so that the queue drops
  /// nothing. Never call it from a real-time control task.
  void waitForRoom();

  /// Hands the control side's state to the publisher, which publishes status when something changed (mode,
  /// running, failsafe reason, fault flags, applied command) and at the heartbeat rate otherwise. Cheap enough
  /// for every period; false when the small status ring is full (the next call carries the state anyway).
  bool publishStatus(const StatusReport& report);

  /// Takes the oldest accepted command; false when there is none. After carrying it out, report its sequence
  /// in StatusReport::last_applied_sequence.
  bool pollCommand(Command& out);

  // Any thread (not the real-time path: it takes the validator's lock).

  /// A command taken from pollCommand() that the vehicle could not carry out (a SET_SCENARIO file that does not
  /// parse, a command that no longer applies): counted as rejected with @p reason (one line) and answered on
  /// status, as a rejection by the rules is.
  void reportNotApplied(std::uint32_t sequence, std::string reason);
  /// The vehicle's run failed with @p reason (one line): every accepted command not carried out never will be.
  /// Answered on status as failed for the commands up to the last accepted one.
  void reportFailure(std::string reason);

  /// Starts the publisher thread when the config said start_thread = false; no effect otherwise.
  void start();
  /// Publishes what is queued and a final status, stops the publisher thread, deletes every DDS entity and the
  /// participant. Idempotent; publish() after it returns false.
  void shutdown();

  [[nodiscard]] std::uint64_t telemetryDrops() const;      ///< snapshots refused by the full queue
  [[nodiscard]] std::uint64_t telemetryPublished() const;  ///< samples written to DDS
  [[nodiscard]] std::uint32_t commandsAccepted() const;
  [[nodiscard]] std::uint32_t commandsRejected() const;
  [[nodiscard]] std::string lastRejectionReason() const;
  [[nodiscard]] std::uint32_t statusPublished() const;  ///< status samples written
  /// Readers matched on telemetry / status, writers matched on command.
  [[nodiscard]] int telemetryReaders() const;
  [[nodiscard]] int statusReaders() const;
  [[nodiscard]] int commandWriters() const;
  /// "participant transports SHM 4194304 B 4096 messages, UDPv4; telemetry writer BEST_EFFORT VOLATILE
  /// KEEP_LAST 32; status writer ...; command reader ..." as in effect.
  [[nodiscard]] std::string qosSummary() const;
  [[nodiscard]] const PublisherConfig& config() const { return config_; }

 private:
  struct Impl;
  PublisherConfig config_;
  std::unique_ptr<Impl> impl_;
};

static_assert(hal::TelemetrySink<DdsPublisher>);

}  // namespace funnelfc::dds
