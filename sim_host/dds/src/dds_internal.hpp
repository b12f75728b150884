#pragma once
/// @file
/// Fast DDS side of the module, private to sim_host/dds: QoS of every entity, profile loading, and the
/// conversions between the plain records (types.hpp) and the types fastddsgen generates from idl/funnelfc.idl.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include <fastcdr/exceptions/Exception.h>
#include <funnelfc_msgs/funnelfcPubSubTypes.h>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "funnelfc/dds/security.hpp"
#include "funnelfc/dds/types.hpp"

namespace funnelfc::dds::detail {

namespace fdds = eprosima::fastdds::dds;
namespace msg = funnelfc_msgs::msg;

/// Generated type support whose deserialize() refuses (returns false for) every sample Fast CDR cannot read. The
/// generated one catches only NotEnoughMemoryException; a sample from the network with a bad encapsulation header
/// makes Fast CDR throw BadParamException, which would escape through take_next_sample() into a listener on Fast
/// DDS's thread and end the process (found by tests/fuzz/fuzz_dds_command). Every type is registered as this.
template <typename Generated>
class CheckedType final : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
  }
};
using TelemetryType = CheckedType<msg::TelemetryPubSubType>;
using StatusType = CheckedType<msg::StatusPubSubType>;
using CommandType = CheckedType<msg::CommandPubSubType>;

/// What the control thread hands to the publisher thread: fixed size, trivially copyable.
struct TelemetryItem {
  hal::TelemetrySnapshot snapshot;
  sim::PlantTruth truth{};
  std::uint64_t sequence = 0;         ///< offered snapshots before this one
  std::uint64_t enqueue_time_ns = 0;  ///< CLOCK_MONOTONIC at publish()
};

/// Loads an XML profile file into the factory (once per file and process); throws std::runtime_error with one
/// line when it cannot. An empty path loads nothing.
void loadProfiles(const std::filesystem::path& file);

/// Coded QoS of each entity (topics.hpp documents them).
fdds::DataWriterQos telemetryWriterQos();
fdds::DataReaderQos telemetryReaderQos(std::int32_t depth);
fdds::DataWriterQos statusWriterQos();
fdds::DataReaderQos statusReaderQos();
fdds::DataWriterQos commandWriterQos();
fdds::DataReaderQos commandReaderQos();

/// @p profile's QoS when profiles were loaded and the file defines it; @p coded otherwise.
fdds::DomainParticipantQos participantQos(bool use_profiles, const std::string& name);

/// A participant with a publisher, a subscriber and the three topics of one namespace.
struct Participant {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::Topic* telemetry = nullptr;
  fdds::Topic* status = nullptr;
  fdds::Topic* command = nullptr;
  bool use_profiles = false;      ///< a profile file was given
  std::filesystem::path enclave;  ///< DDS Security: the enclave the participant authenticates with; empty: none
  std::string subject;            ///< DDS Security: its identity's subject
};
/// Creates a participant on @p domain_id (with DDS Security when @p enclave is not empty: the enclave's material,
/// checked by loadSecurityMaterial(), loaded by the builtin plugins); throws std::runtime_error, SecurityError for
/// refused material.
Participant createParticipant(std::uint32_t domain_id, const std::string& ns, const std::filesystem::path& profile_file,
                              const std::string& name, const std::filesystem::path& enclave = {});

/// A writer (reader) on @p topic with @p profile's QoS when profiles were loaded and the file defines it, @p coded
/// otherwise; with DDS Security never by data sharing (which would bypass the crypto plugin). Throws SecurityError
/// when the participant's permissions do not allow it, std::runtime_error when Fast DDS refuses the QoS.
fdds::DataWriter* createWriter(Participant& p, fdds::Topic* topic, const char* profile,
                               const fdds::DataWriterQos& coded);
fdds::DataReader* createReader(Participant& p, fdds::Topic* topic, const char* profile,
                               const fdds::DataReaderQos& coded, fdds::DataReaderListener* listener = nullptr,
                               const fdds::StatusMask& mask = fdds::StatusMask::none());
/// The QoS createWriter() (createReader()) gives an entity on @p p.
fdds::DataWriterQos writerQos(Participant& p, const char* profile, const fdds::DataWriterQos& coded);
fdds::DataReaderQos readerQos(Participant& p, const char* profile, const fdds::DataReaderQos& coded);
/// Deletes everything the participant holds, then the participant; safe on a default Participant.
void destroyParticipant(Participant& p);

/// "RELIABLE TRANSIENT_LOCAL KEEP_LAST 1" after @p what.
std::string describeQos(const char* what, const fdds::DataWriterQos& q);
std::string describeQos(const char* what, const fdds::DataReaderQos& q);
/// "participant transports SHM 4194304 B 4096 messages, UDPv4" (or "builtin").
std::string describeTransports(const fdds::DomainParticipantQos& q);

void toMessage(const TelemetryItem& item, std::uint16_t decimation, msg::Telemetry& out);
void fromMessage(const msg::Telemetry& in, TelemetrySample& out);
void toMessage(const StatusSample& in, msg::Status& out);
void fromMessage(const msg::Status& in, StatusSample& out);
void toMessage(const CommandRequest& in, msg::Command& out);
void fromMessage(const msg::Command& in, CommandRequest& out);

}  // namespace funnelfc::dds::detail
