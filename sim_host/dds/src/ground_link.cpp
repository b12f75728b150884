#include "funnelfc/dds/ground_link.hpp"

#include <stdexcept>
#include <thread>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "dds_internal.hpp"

namespace funnelfc::dds {
namespace {

using eprosima::fastrtps::types::ReturnCode_t;
namespace fdds = detail::fdds;
namespace msg = detail::msg;

eprosima::fastrtps::Duration_t duration(std::chrono::nanoseconds t) {
  const auto ns = std::max<std::int64_t>(t.count(), 0);
  return {static_cast<std::int32_t>(ns / 1'000'000'000), static_cast<std::uint32_t>(ns % 1'000'000'000)};
}

}  // namespace

struct GroundLink::Impl {
  detail::Participant dds;
  fdds::DataReader* telemetry_reader = nullptr;
  fdds::DataReader* status_reader = nullptr;
  fdds::DataWriter* command_writer = nullptr;
  msg::Telemetry telemetry;
  msg::Status status;
  msg::Command command;
};

GroundLink::GroundLink(GroundConfig config) : config_(std::move(config)), impl_(std::make_unique<Impl>()) {
  if (config_.telemetry_depth < 1 || config_.telemetry_depth > 1'000'000) {
    throw std::runtime_error("telemetry depth: value " + std::to_string(config_.telemetry_depth) +
                             " is not allowed (expected an integer in [1, 1000000])");
  }
  Impl& m = *impl_;
  m.dds = detail::createParticipant(config_.domain_id, config_.ns, config_.profile_file,
                                    "funnelfc/" + config_.ns + "/ground", config_.enclave);
  try {
    if (config_.telemetry) {
      m.telemetry_reader = detail::createReader(m.dds, m.dds.telemetry, kProfileTelemetryReader,
                                                detail::telemetryReaderQos(config_.telemetry_depth));
    }
    if (config_.status) {
      m.status_reader = detail::createReader(m.dds, m.dds.status, kProfileStatusReader, detail::statusReaderQos());
    }
    if (config_.commands) {
      m.command_writer = detail::createWriter(m.dds, m.dds.command, kProfileCommandWriter, detail::commandWriterQos());
    }
  } catch (...) {
    detail::destroyParticipant(m.dds);
    throw;
  }
}

GroundLink::~GroundLink() { detail::destroyParticipant(impl_->dds); }

bool GroundLink::waitForTelemetry(std::chrono::nanoseconds timeout) {
  return impl_->telemetry_reader != nullptr && (impl_->telemetry_reader->get_unread_count() > 0 ||
                                                impl_->telemetry_reader->wait_for_unread_message(duration(timeout)));
}

bool GroundLink::takeTelemetry(TelemetrySample& out) {
  Impl& m = *impl_;
  if (m.telemetry_reader == nullptr) {
    return false;
  }
  fdds::SampleInfo info;
  while (m.telemetry_reader->take_next_sample(&m.telemetry, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) {
      out.receive_time_ns = monotonicNs();
      detail::fromMessage(m.telemetry, out);
      return true;
    }
  }
  return false;
}

bool GroundLink::takeStatus(StatusSample& out) {
  Impl& m = *impl_;
  if (m.status_reader == nullptr) {
    return false;
  }
  bool got = false;
  fdds::SampleInfo info;
  while (m.status_reader->take_next_sample(&m.status, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) {
      detail::fromMessage(m.status, out);
      got = true;
    }
  }
  return got;
}

bool GroundLink::waitForStatus(StatusSample& out, std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (takeStatus(out)) {
      return true;
    }
    const auto left = deadline - std::chrono::steady_clock::now();
    if (impl_->status_reader == nullptr || left <= std::chrono::nanoseconds(0)) {
      return false;
    }
    impl_->status_reader->wait_for_unread_message(duration(left));
  }
}

bool GroundLink::waitForVehicle(std::chrono::nanoseconds timeout) {
  if (impl_->command_writer == nullptr) {
    return false;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    fdds::PublicationMatchedStatus s;
    if (impl_->command_writer->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK && s.current_count > 0) {
      return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool GroundLink::sendCommand(const CommandRequest& request) {
  Impl& m = *impl_;
  if (m.command_writer == nullptr) {
    return false;
  }
  detail::toMessage(request, m.command);
  return m.command_writer->write(&m.command);
}

bool GroundLink::waitForAcknowledgments(std::chrono::nanoseconds timeout) {
  return impl_->command_writer != nullptr &&
         impl_->command_writer->wait_for_acknowledgments(duration(timeout)) == ReturnCode_t::RETCODE_OK;
}

int GroundLink::telemetryWriters() const {
  fdds::SubscriptionMatchedStatus s;
  return impl_->telemetry_reader != nullptr &&
                 impl_->telemetry_reader->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK
             ? s.current_count
             : 0;
}

int GroundLink::statusWriters() const {
  fdds::SubscriptionMatchedStatus s;
  return impl_->status_reader != nullptr &&
                 impl_->status_reader->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK
             ? s.current_count
             : 0;
}

std::string GroundLink::qosSummary() const {
  const Impl& m = *impl_;
  std::string s = detail::describeTransports(m.dds.participant->get_qos());
  auto add = [&](const std::string& part) { s += "; " + part; };
  if (m.telemetry_reader != nullptr) {
    add(detail::describeQos("telemetry reader", m.telemetry_reader->get_qos()));
  }
  if (m.status_reader != nullptr) {
    add(detail::describeQos("status reader", m.status_reader->get_qos()));
  }
  if (m.command_writer != nullptr) {
    add(detail::describeQos("command writer", m.command_writer->get_qos()));
  }
  return s;
}

}  // namespace funnelfc::dds
