#include "funnelfc/dds/dds_publisher.hpp"

#include <sys/prctl.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "dds_internal.hpp"
#include "funnelfc/hal/host/spsc_queue.hpp"

namespace funnelfc::dds {

namespace {

using eprosima::fastrtps::types::ReturnCode_t;
namespace fdds = detail::fdds;
namespace msg = detail::msg;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kWriteBatch = 64;  // telemetry samples per loop turn, so that status is never starved

bool statusDiffers(const StatusReport& a, const StatusReport& b) {
  return a.mode != b.mode || a.running != b.running || a.failsafe_reason != b.failsafe_reason ||
         a.fault_flags != b.fault_flags || a.last_applied_sequence != b.last_applied_sequence;
}

}  // namespace

struct DdsPublisher::Impl final : public fdds::DataReaderListener {
  explicit Impl(const PublisherConfig& c) : config(c), validator(c.limits) {}

  const PublisherConfig config;
  detail::Participant dds;
  fdds::DataWriter* telemetry_writer = nullptr;
  fdds::DataWriter* status_writer = nullptr;
  fdds::DataReader* command_reader = nullptr;

  hal::host::SpscQueue<detail::TelemetryItem, kTelemetryQueueCapacity> telemetry_queue;
  hal::host::SpscQueue<StatusReport, kStatusQueueCapacity> status_queue;
  hal::host::SpscQueue<Command, kCommandQueueCapacity> command_queue;

  // Control thread only.
  std::uint64_t offered = 0;
  // Written by the control thread only (load + store, no read-modify-write), read by the others.
  std::atomic<std::uint64_t> drops{0};
  std::atomic<bool> open{true};

  std::atomic<std::uint64_t> published{0};
  std::atomic<std::uint32_t> status_count{0};
  std::atomic<bool> command_event{false};

  // Listener thread and publisher thread.
  mutable std::mutex mutex;
  CommandValidator validator;
  std::uint32_t failed_sequence = 0;
  std::string failure_reason;
  msg::Command command_sample;

  std::thread thread;
  std::atomic<bool> stop{false};
  bool started = false;
  bool shut = false;

  void on_data_available(fdds::DataReader* reader) override {
    const std::lock_guard lock(mutex);
    fdds::SampleInfo info;
    while (reader->take_next_sample(&command_sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) {
        continue;
      }
      CommandRequest request;
      detail::fromMessage(command_sample, request);
      const CommandValidator::Verdict verdict = validator.evaluate(request);
      if (!verdict.accepted) {
        validator.reject(request.sequence, verdict.reason);
      } else if (command_queue.tryPush(verdict.command)) {
        validator.accept(verdict.command);
      } else {
        validator.reject(request.sequence, "command " + std::to_string(request.sequence) + " (" +
                                               commandKindName(verdict.command.kind) + "): not queued (" +
                                               std::to_string(kCommandQueueCapacity) +
                                               " accepted commands are waiting for the vehicle)");
      }
      command_event.store(true, std::memory_order_release);
    }
  }

  void writeStatus(const StatusReport& report, msg::Status& out) {
    StatusSample s;
    s.status_sequence = status_count.load(std::memory_order_relaxed) + 1U;
    s.report = report;
    s.telemetry_queue_drops = drops.load(std::memory_order_relaxed);
    s.telemetry_published = published.load(std::memory_order_relaxed);
    s.telemetry_decimation = static_cast<std::uint16_t>(config.telemetry_decimation);
    {
      const std::lock_guard lock(mutex);
      s.commands_accepted = validator.acceptedCount();
      s.commands_rejected = validator.rejectedCount();
      s.last_accepted_sequence = validator.lastAcceptedSequence();
      s.last_rejected_sequence = validator.lastRejectedSequence();
      s.last_rejection_reason = validator.lastRejectionReason();
      s.last_failed_sequence = failed_sequence;
      s.last_failure_reason = failure_reason;
    }
    detail::toMessage(s, out);
    if (status_writer->write(&out)) {
      status_count.store(s.status_sequence, std::memory_order_relaxed);
    }
  }

  void run() {
    // Linux rounds a sleep up by the thread's timer slack (50 µs by default), half the idle sleep: ask for 1 µs.
    prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);
    msg::Telemetry telemetry;
    msg::Status status;
    detail::TelemetryItem item{};
    StatusReport report{};
    StatusReport sent{};
    bool sent_any = false;
    const auto heartbeat = std::chrono::milliseconds(config.status_period_ms);
    auto next_heartbeat = Clock::now();
    const auto decimation = static_cast<std::uint16_t>(config.telemetry_decimation);
    for (;;) {
      const bool stopping = stop.load(std::memory_order_acquire);
      std::size_t written = 0;
      while (written < kWriteBatch && telemetry_queue.tryPop(item)) {
        detail::toMessage(item, decimation, telemetry);
        if (telemetry_writer->write(&telemetry)) {
          published.fetch_add(1, std::memory_order_relaxed);
        }
        ++written;
      }
      bool reported = false;
      StatusReport r;
      while (status_queue.tryPop(r)) {
        report = r;
        reported = true;
      }
      if (reported) {
        const std::lock_guard lock(mutex);
        validator.syncVehicle(ControlState{report.mode, report.running}, report.last_applied_sequence);
      }
      const auto now = Clock::now();
      const bool answered = command_event.exchange(false, std::memory_order_acq_rel);
      if (!sent_any || answered || statusDiffers(report, sent) || now >= next_heartbeat) {
        writeStatus(report, status);
        sent = report;
        sent_any = true;
        next_heartbeat = now + heartbeat;
      }
      if (stopping && written == 0 && telemetry_queue.size() == 0) {
        break;
      }
      if (written == 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(config.idle_sleep_us));
      }
    }
    writeStatus(report, status);  // the last word, kept for late joiners while the participant lives
  }
};

DdsPublisher::DdsPublisher(std::uint32_t domain_id, std::string ns, std::filesystem::path profile_file,
                           std::uint32_t telemetry_decimation)
    : DdsPublisher(PublisherConfig{.domain_id = domain_id,
                                   .ns = std::move(ns),
                                   .profile_file = std::move(profile_file),
                                   .telemetry_decimation = telemetry_decimation}) {}

DdsPublisher::DdsPublisher(PublisherConfig config) : config_(std::move(config)) {
  if (config_.telemetry_decimation < 1 || config_.telemetry_decimation > 1000) {
    throw std::runtime_error("telemetry decimation: value " + std::to_string(config_.telemetry_decimation) +
                             " is not allowed (expected an integer in [1, 1000])");
  }
  if (config_.status_period_ms < 1 || config_.status_period_ms > 60'000) {
    throw std::runtime_error("status period: value " + std::to_string(config_.status_period_ms) +
                             " ms is not allowed (expected [1, 60000] ms)");
  }
  impl_ = std::make_unique<Impl>(config_);
  Impl& m = *impl_;
  m.dds = detail::createParticipant(config_.domain_id, config_.ns, config_.profile_file,
                                    "funnelfc/" + config_.ns + "/vehicle", config_.enclave);
  try {
    m.telemetry_writer =
        detail::createWriter(m.dds, m.dds.telemetry, kProfileTelemetryWriter, detail::telemetryWriterQos());
    m.status_writer = detail::createWriter(m.dds, m.dds.status, kProfileStatusWriter, detail::statusWriterQos());
    m.command_reader = detail::createReader(m.dds, m.dds.command, kProfileCommandReader, detail::commandReaderQos(), &m,
                                            fdds::StatusMask::data_available());
  } catch (...) {
    detail::destroyParticipant(m.dds);
    throw;
  }
  if (config_.start_thread) {
    start();
  }
}

DdsPublisher::~DdsPublisher() { shutdown(); }

bool DdsPublisher::publish(const hal::TelemetrySnapshot& snapshot, const sim::PlantTruth& truth) {
  Impl& m = *impl_;
  const std::uint64_t sequence = m.offered++;
  if (sequence % config_.telemetry_decimation != 0U) {
    return true;
  }
  if (!m.open.load(std::memory_order_relaxed) ||
      !m.telemetry_queue.tryPush(detail::TelemetryItem{snapshot, truth, sequence, monotonicNs()})) {
    m.drops.store(m.drops.load(std::memory_order_relaxed) + 1U, std::memory_order_relaxed);
    return false;
  }
  return true;
}

void DdsPublisher::waitForRoom() {
  Impl& m = *impl_;
  while (m.started && m.open.load(std::memory_order_relaxed) && !m.telemetry_queue.hasRoom()) {
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

bool DdsPublisher::publishStatus(const StatusReport& report) { return impl_->status_queue.tryPush(report); }

bool DdsPublisher::pollCommand(Command& out) { return impl_->command_queue.tryPop(out); }

void DdsPublisher::reportNotApplied(std::uint32_t sequence, std::string reason) {
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->validator.reject(sequence, std::move(reason));
  }
  impl_->command_event.store(true, std::memory_order_release);
}

void DdsPublisher::reportFailure(std::string reason) {
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->failed_sequence = std::max(impl_->validator.lastAcceptedSequence(), impl_->failed_sequence);
    impl_->failure_reason = std::move(reason);
  }
  impl_->command_event.store(true, std::memory_order_release);
}

void DdsPublisher::start() {
  Impl& m = *impl_;
  if (m.started || m.shut) {
    return;
  }
  m.thread = std::thread([&m] { m.run(); });
  m.started = true;
}

void DdsPublisher::shutdown() {
  if (!impl_ || impl_->shut) {
    return;
  }
  Impl& m = *impl_;
  m.open.store(false, std::memory_order_relaxed);
  if (!m.started) {
    start();  // publish what was queued and the final status
  }
  m.stop.store(true, std::memory_order_release);
  m.thread.join();
  m.shut = true;
  // The final status is the ground's answer to the last commands (applied, rejected, failed): give the readers
  // a moment to acknowledge it before the participant goes.
  if (m.status_writer != nullptr) {
    m.status_writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 300'000'000));
  }
  detail::destroyParticipant(m.dds);
  m.telemetry_writer = nullptr;
  m.status_writer = nullptr;
  m.command_reader = nullptr;
}

std::uint64_t DdsPublisher::telemetryDrops() const { return impl_->drops.load(std::memory_order_relaxed); }
std::uint64_t DdsPublisher::telemetryPublished() const { return impl_->published.load(std::memory_order_relaxed); }
std::uint32_t DdsPublisher::statusPublished() const { return impl_->status_count.load(std::memory_order_relaxed); }

std::uint32_t DdsPublisher::commandsAccepted() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->validator.acceptedCount();
}
std::uint32_t DdsPublisher::commandsRejected() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->validator.rejectedCount();
}
std::string DdsPublisher::lastRejectionReason() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->validator.lastRejectionReason();
}

int DdsPublisher::telemetryReaders() const {
  fdds::PublicationMatchedStatus s;
  return impl_->telemetry_writer != nullptr &&
                 impl_->telemetry_writer->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK
             ? s.current_count
             : 0;
}
int DdsPublisher::statusReaders() const {
  fdds::PublicationMatchedStatus s;
  return impl_->status_writer != nullptr &&
                 impl_->status_writer->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK
             ? s.current_count
             : 0;
}
int DdsPublisher::commandWriters() const {
  fdds::SubscriptionMatchedStatus s;
  return impl_->command_reader != nullptr &&
                 impl_->command_reader->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK
             ? s.current_count
             : 0;
}

std::string DdsPublisher::qosSummary() const {
  const Impl& m = *impl_;
  if (m.telemetry_writer == nullptr) {
    return "shut down";
  }
  return detail::describeTransports(m.dds.participant->get_qos()) + "; " +
         detail::describeQos("telemetry writer", m.telemetry_writer->get_qos()) + "; " +
         detail::describeQos("status writer", m.status_writer->get_qos()) + "; " +
         detail::describeQos("command reader", m.command_reader->get_qos());
}

}  // namespace funnelfc::dds
