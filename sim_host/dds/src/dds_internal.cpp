#include "dds_internal.hpp"

#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "funnelfc/dds/security.hpp"
#include "funnelfc/dds/topics.hpp"
#include "funnelfc/hal/telemetry_schema.hpp"
#include "funnelfc/sim/plant_truth.hpp"

namespace funnelfc::dds::detail {
namespace {

using eprosima::fastrtps::types::ReturnCode_t;

void keepLast(fdds::HistoryQosPolicy& history, fdds::ResourceLimitsQosPolicy& limits, std::int32_t depth) {
  history.kind = fdds::KEEP_LAST_HISTORY_QOS;
  history.depth = depth;
  limits.max_instances = 1;  // the topics have no key: one instance
  limits.max_samples_per_instance = depth;
  limits.max_samples = depth;
  limits.allocated_samples = depth;
}

template <class Qos>
void common(Qos& qos, fdds::ReliabilityQosPolicyKind reliability, fdds::DurabilityQosPolicyKind durability,
            std::int32_t depth) {
  qos.reliability().kind = reliability;
  qos.durability().kind = durability;
  keepLast(qos.history(), qos.resource_limits(), depth);
  // Samples are bounded (fixed arrays, bounded strings): preallocate, never grow on the write/take path.
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_MEMORY_MODE;
}

const char* reliabilityName(fdds::ReliabilityQosPolicyKind k) {
  return k == fdds::RELIABLE_RELIABILITY_QOS ? "RELIABLE" : "BEST_EFFORT";
}
const char* durabilityName(fdds::DurabilityQosPolicyKind k) {
  switch (k) {
    case fdds::VOLATILE_DURABILITY_QOS:
      return "VOLATILE";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS:
      return "TRANSIENT_LOCAL";
    case fdds::TRANSIENT_DURABILITY_QOS:
      return "TRANSIENT";
    case fdds::PERSISTENT_DURABILITY_QOS:
      return "PERSISTENT";
  }
  return "?";
}
template <class Qos>
std::string describeAny(const char* what, const Qos& q) {
  std::string d =
      std::string(what) + " " + reliabilityName(q.reliability().kind) + " " + durabilityName(q.durability().kind) + " ";
  d += q.history().kind == fdds::KEEP_LAST_HISTORY_QOS ? "KEEP_LAST " + std::to_string(q.history().depth) : "KEEP_ALL";
  return d;
}

}  // namespace

std::string describeQos(const char* what, const fdds::DataWriterQos& q) { return describeAny(what, q); }
std::string describeQos(const char* what, const fdds::DataReaderQos& q) { return describeAny(what, q); }

std::string describeTransports(const fdds::DomainParticipantQos& q) {
  std::string d = "participant transports";
  if (q.transport().use_builtin_transports) {
    d += " builtin";
  }
  const char* separator = q.transport().use_builtin_transports ? " +" : "";
  for (const auto& t : q.transport().user_transports) {
    d += separator;
    separator = ",";
    if (const auto* shm = dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(t.get())) {
      d += " SHM " + std::to_string(shm->segment_size()) + " B " + std::to_string(shm->port_queue_capacity()) +
           " messages";
    } else if (dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get()) != nullptr) {
      d += " UDPv4";
    } else {
      d += " other";
    }
  }
  return d;
}

void loadProfiles(const std::filesystem::path& file) {
  if (file.empty()) {
    return;
  }
  // Fast DDS keeps profiles per process and the first definition of a name wins: a second file would be
  // silently half-ignored, so a process uses one profile file.
  static std::mutex mutex;
  static std::filesystem::path loaded;
  const std::lock_guard lock(mutex);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw std::runtime_error("profile: value \"" + file.string() + "\" is not allowed (no such file)");
  }
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(file, ec);
  if (!loaded.empty()) {
    if (canonical == loaded) {
      return;
    }
    throw std::runtime_error("profile: value \"" + file.string() + "\" is not allowed (this process already uses \"" +
                             loaded.string() + "\"; Fast DDS profiles are process-wide)");
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(file.string()) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("profile: \"" + file.string() + "\" is not a valid Fast DDS XML profile file");
  }
  loaded = canonical;
}

fdds::DataWriterQos telemetryWriterQos() {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  common(q, fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, kTelemetryWriterDepth);
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;  // sent on the publisher thread, no extra hop
  return q;
}

fdds::DataReaderQos telemetryReaderQos(std::int32_t depth) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  common(q, fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, depth);
  return q;
}

fdds::DataWriterQos statusWriterQos() {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  common(q, fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1);
  return q;
}

fdds::DataReaderQos statusReaderQos() {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  common(q, fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1);
  return q;
}

fdds::DataWriterQos commandWriterQos() {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  common(q, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, kCommandDepth);
  return q;
}

fdds::DataReaderQos commandReaderQos() {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  common(q, fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, kCommandDepth);
  return q;
}

fdds::DomainParticipantQos participantQos(bool use_profiles, const std::string& name) {
  fdds::DomainParticipantQos q = fdds::PARTICIPANT_QOS_DEFAULT;
  if (use_profiles && fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
                          kProfileParticipant, q) == ReturnCode_t::RETCODE_OK) {
    if (q.name().size() == 0) {
      q.name(name);
    }
    return q;
  }
  q.name(name);
  // Fast DDS's own transports (shared memory on one host, UDPv4 across hosts), with a shared-memory segment and
  // port queue deep enough for half a second of 8 kHz telemetry: the defaults (512 KiB, 512 messages) overflow
  // when a reader process is starved of CPU for ~60 ms.
  auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
  shm->segment_size(kShmSegmentBytes);
  shm->port_queue_capacity(kShmPortQueueMessages);
  q.transport().use_builtin_transports = false;
  q.transport().user_transports.push_back(shm);
  q.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  return q;
}

fdds::DataWriterQos writerQos(Participant& p, const char* profile, const fdds::DataWriterQos& coded) {
  fdds::DataWriterQos q;
  if (!p.use_profiles || p.publisher->get_datawriter_qos_from_profile(profile, q) != ReturnCode_t::RETCODE_OK) {
    q = coded;
  }
  if (!p.enclave.empty()) {
    q.data_sharing().off();
  }
  return q;
}

fdds::DataReaderQos readerQos(Participant& p, const char* profile, const fdds::DataReaderQos& coded) {
  fdds::DataReaderQos q;
  if (!p.use_profiles || p.subscriber->get_datareader_qos_from_profile(profile, q) != ReturnCode_t::RETCODE_OK) {
    q = coded;
  }
  if (!p.enclave.empty()) {
    q.data_sharing().off();
  }
  return q;
}

namespace {

/// Why an endpoint on @p topic could not be created: with DDS Security, the permissions (Fast DDS refuses an
/// endpoint they do not allow); without, the QoS.
[[noreturn]] void refuseEndpoint(const Participant& p, fdds::Topic* topic, bool writer) {
  const std::string& name = topic->get_name();
  if (!p.enclave.empty()) {
    throw SecurityError("--dds-security: " + (p.enclave / "permissions.p7s").string() + ": the grant of \"" +
                        p.subject + "\" does not allow " + (writer ? "publishing " : "subscribing to ") + name);
  }
  throw std::runtime_error("cannot create the DDS " + std::string(writer ? "writer" : "reader") + " of " + name +
                           " (inconsistent QoS in the profile file?)");
}

}  // namespace

fdds::DataWriter* createWriter(Participant& p, fdds::Topic* topic, const char* profile,
                               const fdds::DataWriterQos& coded) {
  fdds::DataWriter* w = p.publisher->create_datawriter(topic, writerQos(p, profile, coded));
  if (w == nullptr) {
    refuseEndpoint(p, topic, true);
  }
  return w;
}

fdds::DataReader* createReader(Participant& p, fdds::Topic* topic, const char* profile,
                               const fdds::DataReaderQos& coded, fdds::DataReaderListener* listener,
                               const fdds::StatusMask& mask) {
  fdds::DataReader* r = p.subscriber->create_datareader(topic, readerQos(p, profile, coded), listener, mask);
  if (r == nullptr) {
    refuseEndpoint(p, topic, false);
  }
  return r;
}

Participant createParticipant(std::uint32_t domain_id, const std::string& ns, const std::filesystem::path& profile_file,
                              const std::string& name, const std::filesystem::path& enclave) {
  if (auto e = domainError(domain_id)) {
    throw std::runtime_error(*e);
  }
  if (auto e = namespaceError(ns)) {
    throw std::runtime_error(*e);
  }
  loadProfiles(profile_file);
  Participant p;
  p.use_profiles = !profile_file.empty();
  fdds::DomainParticipantQos qos = participantQos(p.use_profiles, name);
  if (!enclave.empty()) {
    const SecurityMaterial material = loadSecurityMaterial(enclave);
    p.enclave = material.dir;
    p.subject = material.subject;
    for (const auto& [key, value] : material.properties) {
      qos.properties().properties().emplace_back(key, value);
    }
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  p.participant = factory->create_participant(domain_id, qos);
  if (p.participant == nullptr) {
    if (!p.enclave.empty()) {
      throw SecurityError("--dds-security: " + p.enclave.string() +
                          ": Fast DDS's security plugins refused the enclave (its files passed the checks: is the "
                          "governance for domain " +
                          std::to_string(domain_id) + "?)");
    }
    throw std::runtime_error("cannot create a DDS participant on domain " + std::to_string(domain_id));
  }
  try {
    fdds::TypeSupport telemetry(new TelemetryType());
    fdds::TypeSupport status(new StatusType());
    fdds::TypeSupport command(new CommandType());
    if (telemetry.register_type(p.participant) != ReturnCode_t::RETCODE_OK ||
        status.register_type(p.participant) != ReturnCode_t::RETCODE_OK ||
        command.register_type(p.participant) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register the funnelfc DDS types");
    }
    p.publisher = p.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    p.subscriber = p.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    p.telemetry = p.participant->create_topic(telemetryTopic(ns), telemetry.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    p.status = p.participant->create_topic(statusTopic(ns), status.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    p.command = p.participant->create_topic(commandTopic(ns), command.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (p.publisher == nullptr || p.subscriber == nullptr || p.telemetry == nullptr || p.status == nullptr ||
        p.command == nullptr) {
      throw std::runtime_error("cannot create the DDS publisher, subscriber or topics of namespace " + ns);
    }
  } catch (...) {
    destroyParticipant(p);
    throw;
  }
  return p;
}

void destroyParticipant(Participant& p) {
  if (p.participant == nullptr) {
    return;
  }
  p.participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(p.participant);
  p = Participant{};
}

// Telemetry <-> snapshot and truth, generated from the schema's tables (hal/telemetry_schema.hpp,
// sim/plant_truth.hpp): every field marked dds goes through the generated accessor of its name, so a schema field
// the IDL lacks does not compile, and neither does one whose IDL type differs (the static_assert).
template <class T>
auto toIdl(const T& value) {
  if constexpr (std::is_enum_v<T>) {
    return static_cast<std::underlying_type_t<T>>(value);
  } else {
    return value;
  }
}

/// The generated accessor's type is the member's (an enumeration: its underlying integer).
template <class Member, class Accessor>
constexpr bool kSameShape =
    std::is_same_v<std::remove_cvref_t<Accessor>, decltype(toIdl(std::declval<const Member&>()))>;

// A field on DDS (dds = 1) is converted; one that is not (dds = 0) expands to nothing.
#define FUNNELFC_DDS_TO_0(name, member)
#define FUNNELFC_DDS_TO_1(name, member)                                                      \
  static_assert(kSameShape<decltype(s.member), decltype(out.name())>, "IDL type of " #name); \
  out.name(toIdl(s.member));
#define FUNNELFC_DDS_TO(name, member, unit, wire, dds, log, csv, columns) FUNNELFC_DDS_TO_##dds(name, member)
#define FUNNELFC_DDS_FROM_0(name, member)
#define FUNNELFC_DDS_FROM_1(name, member) s.member = static_cast<decltype(s.member)>(in.name());
#define FUNNELFC_DDS_FROM(name, member, unit, wire, dds, log, csv, columns) FUNNELFC_DDS_FROM_##dds(name, member)

void toMessage(const TelemetryItem& item, std::uint16_t decimation, msg::Telemetry& out) {
  out.sample_sequence(item.sequence);
  out.decimation(decimation);
  out.enqueue_time_ns(item.enqueue_time_ns);
  {
    const hal::TelemetrySnapshot& s = item.snapshot;
    FUNNELFC_TELEMETRY_CONTROL_FIELDS(FUNNELFC_DDS_TO)
    FUNNELFC_TELEMETRY_COUNTER_FIELDS(FUNNELFC_DDS_TO)
  }
  {
    const sim::PlantTruth& s = item.truth;
    FUNNELFC_PLANT_TRUTH_FIELDS(FUNNELFC_DDS_TO)
  }
}

void fromMessage(const msg::Telemetry& in, TelemetrySample& out) {
  out.snapshot = hal::TelemetrySnapshot{};
  out.truth = sim::PlantTruth{};
  out.sample_sequence = in.sample_sequence();
  out.decimation = in.decimation();
  out.enqueue_time_ns = in.enqueue_time_ns();
  {
    hal::TelemetrySnapshot& s = out.snapshot;
    FUNNELFC_TELEMETRY_CONTROL_FIELDS(FUNNELFC_DDS_FROM)
    FUNNELFC_TELEMETRY_COUNTER_FIELDS(FUNNELFC_DDS_FROM)
  }
  {
    sim::PlantTruth& s = out.truth;
    FUNNELFC_PLANT_TRUTH_FIELDS(FUNNELFC_DDS_FROM)
  }
}

void toMessage(const StatusSample& in, msg::Status& out) {
  const StatusReport& r = in.report;
  out.status_sequence(in.status_sequence);
  out.timestamp_us(r.timestamp_us);
  out.mode(static_cast<std::uint8_t>(r.mode));
  out.running(r.running);
  out.failsafe_reason(static_cast<std::uint8_t>(r.failsafe_reason));
  out.fault_flags(r.fault_flags);
  out.funnel_events(r.funnel_events);
  out.saturated_steps(r.saturated_steps);
  msg::LoopStats& loop = out.loop();
  loop.periods(r.loop.periods);
  loop.exec_min_ns(r.loop.exec_min_ns);
  loop.exec_max_ns(r.loop.exec_max_ns);
  loop.exec_total_ns(r.loop.exec_total_ns);
  loop.overruns(r.loop.overruns);
  loop.missed_deadlines(r.loop.missed_deadlines);
  loop.jitter_max_us(r.loop.jitter_max_us);
  loop.jitter_histogram(r.loop.jitter_histogram);
  loop.cpu_load(r.loop.cpu_load);
  out.telemetry_drops(r.telemetry_drops);
  out.telemetry_queue_drops(in.telemetry_queue_drops);
  out.telemetry_published(in.telemetry_published);
  out.telemetry_decimation(in.telemetry_decimation);
  out.commands_accepted(in.commands_accepted);
  out.commands_rejected(in.commands_rejected);
  out.last_accepted_sequence(in.last_accepted_sequence);
  out.last_applied_sequence(r.last_applied_sequence);
  out.last_rejected_sequence(in.last_rejected_sequence);
  out.last_rejection_reason(in.last_rejection_reason.substr(0, kMaxReasonChars));
  out.last_failed_sequence(in.last_failed_sequence);
  out.last_failure_reason(in.last_failure_reason.substr(0, kMaxReasonChars));
}

void fromMessage(const msg::Status& in, StatusSample& out) {
  StatusReport& r = out.report;
  out.status_sequence = in.status_sequence();
  r.timestamp_us = in.timestamp_us();
  r.mode = static_cast<hal::TaskMode>(in.mode());
  r.running = in.running();
  r.failsafe_reason = static_cast<hal::FailsafeReason>(in.failsafe_reason());
  r.fault_flags = in.fault_flags();
  r.funnel_events = in.funnel_events();
  r.saturated_steps = in.saturated_steps();
  const msg::LoopStats& loop = in.loop();
  r.loop.periods = loop.periods();
  r.loop.exec_min_ns = loop.exec_min_ns();
  r.loop.exec_max_ns = loop.exec_max_ns();
  r.loop.exec_total_ns = loop.exec_total_ns();
  r.loop.overruns = loop.overruns();
  r.loop.missed_deadlines = loop.missed_deadlines();
  r.loop.jitter_max_us = loop.jitter_max_us();
  r.loop.jitter_histogram = loop.jitter_histogram();
  r.loop.cpu_load = loop.cpu_load();
  r.telemetry_drops = in.telemetry_drops();
  r.last_applied_sequence = in.last_applied_sequence();
  out.telemetry_queue_drops = in.telemetry_queue_drops();
  out.telemetry_published = in.telemetry_published();
  out.telemetry_decimation = in.telemetry_decimation();
  out.commands_accepted = in.commands_accepted();
  out.commands_rejected = in.commands_rejected();
  out.last_accepted_sequence = in.last_accepted_sequence();
  out.last_rejected_sequence = in.last_rejected_sequence();
  out.last_rejection_reason = in.last_rejection_reason().to_string();
  out.last_failed_sequence = in.last_failed_sequence();
  out.last_failure_reason = in.last_failure_reason().to_string();
}

void toMessage(const CommandRequest& in, msg::Command& out) {
  out.sequence_number(in.sequence);
  out.kind(static_cast<msg::CommandKind>(in.kind));
  out.scenario_path(in.scenario_path);
  out.position_m(in.position_m);
  out.yaw_rad(in.yaw_rad);
}

void fromMessage(const msg::Command& in, CommandRequest& out) {
  out.sequence = in.sequence_number();
  out.kind = static_cast<std::uint32_t>(in.kind());
  out.scenario_path = in.scenario_path().to_string();
  out.position_m = in.position_m();
  out.yaw_rad = in.yaw_rad();
}

}  // namespace funnelfc::dds::detail
