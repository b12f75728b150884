#pragma once
/// @file
/// Topic names, domain and namespace rules, and the QoS of every topic.
///
/// Topics follow ROS 2 naming ("rt/" + fully qualified name), under a vehicle namespace (default "quad0"), so
/// that ROS 2 tools list them as /quad0/telemetry and so on; the types are registered with ROS 2 names
/// (funnelfc_msgs::msg::dds_::Telemetry_, ...).
///
/// QoS chosen per topic (the coded defaults; an XML profile file replaces any of them, see README.md):
///
/// | topic              | writer (vehicle)                         | reader (ground)                          |
/// |--------------------|------------------------------------------|------------------------------------------|
/// | rt/<ns>/telemetry  | BEST_EFFORT, VOLATILE, KEEP_LAST 32,     | BEST_EFFORT, VOLATILE, KEEP_LAST 4096    |
/// |                    | synchronous publish mode                 | (4 s at 1 kHz, 0.5 s at 8 kHz of slack)  |
/// | rt/<ns>/status     | RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1   | RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1   |
/// | rt/<ns>/command    | RELIABLE, VOLATILE, KEEP_LAST 16         | RELIABLE, VOLATILE, KEEP_LAST 16         |
///
/// Why: telemetry is a stream whose newest sample matters more than a retransmitted old one, so it is best
/// effort (no heartbeats, no resends, a slow reader never slows the writer); the reader's deep history absorbs a
/// recorder's disk stalls; the participants' shared-memory transport is sized to match (kShmSegmentBytes,
/// kShmPortQueueMessages). Status is state, not a stream: reliable and transient local with depth 1, so a tool
/// that joins late gets the current status at once. Commands must not be lost, nor replayed to a vehicle that
/// starts later: reliable and volatile; depth 16 covers a burst, the vehicle takes them as they arrive.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace funnelfc::dds {

inline constexpr std::string_view kDefaultNamespace = "quad0";
/// Largest domain id: Fast DDS's default port mapping (7400 + 250·domain + offsets) must stay below 65536.
inline constexpr std::uint32_t kMaxDomainId = 232;

/// Profile names looked up in an XML profile file; a profile absent from the file leaves the coded QoS.
inline constexpr const char* kProfileParticipant = "funnelfc_participant";
inline constexpr const char* kProfileTelemetryWriter = "funnelfc_telemetry_writer";
inline constexpr const char* kProfileTelemetryReader = "funnelfc_telemetry_reader";
inline constexpr const char* kProfileStatusWriter = "funnelfc_status_writer";
inline constexpr const char* kProfileStatusReader = "funnelfc_status_reader";
inline constexpr const char* kProfileCommandWriter = "funnelfc_command_writer";
inline constexpr const char* kProfileCommandReader = "funnelfc_command_reader";

/// Depths of the coded QoS (see the table above).
inline constexpr std::int32_t kTelemetryWriterDepth = 32;
inline constexpr std::int32_t kTelemetryReaderDepth = 4096;
inline constexpr std::int32_t kCommandDepth = 16;
/// Participant transports: shared memory (one host) with these sizes, and UDPv4 (across hosts).
inline constexpr std::uint32_t kShmSegmentBytes = 4U << 20U;  ///< 4 MiB: ~0.8 s of 8 kHz telemetry buffers
inline constexpr std::uint32_t kShmPortQueueMessages = 4096;  ///< 0.5 s of 8 kHz telemetry

/// "rt/<ns>/telemetry" and so on.
[[nodiscard]] std::string telemetryTopic(std::string_view ns);
[[nodiscard]] std::string statusTopic(std::string_view ns);
[[nodiscard]] std::string commandTopic(std::string_view ns);

/// Why @p ns is not a usable namespace, or nothing. Allowed: ROS 2 name tokens ([A-Za-z_][A-Za-z0-9_]*, no
/// "__") joined by '/', at most 64 characters, no leading or trailing '/'.
[[nodiscard]] std::optional<std::string> namespaceError(std::string_view ns);
/// Why @p domain_id is not usable, or nothing.
[[nodiscard]] std::optional<std::string> domainError(std::int64_t domain_id);

}  // namespace funnelfc::dds
