// libFuzzer harness: ground commands as they arrive from the network. Each sample's CDR bytes (encapsulation
// header included) are deserialized by the type support the vehicle registers for rt/<ns>/command
// (dds::detail::CommandType: the generated CommandPubSubType, Fast DDS's own deserializer), turned into a
// ground::CommandRequest as the publisher does (dds::detail::fromMessage), and judged by ground::CommandValidator.
//
// Input: a sequence of samples, each `u16 length (little-endian) | length bytes of CDR | u8 vehicle state`;
// the state byte reports a mode, running and a last applied sequence to the validator (syncVehicle) between
// samples, so that the fuzzer reaches every row of the command rules. Deserialization has one documented error
// path, a false return (the sample is dropped); an exception escaping it, a sanitizer report, or a validator
// that breaks its own rules is a finding.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "dds_internal.hpp"
#include "funnelfc/ground/command_validator.hpp"
#include "fuzz_support.hpp"

namespace {

namespace fuzz = funnelfc::fuzz;
namespace ground = funnelfc::ground;
namespace detail = funnelfc::dds::detail;
namespace msg = funnelfc_msgs::msg;

void checkVerdict(const ground::CommandValidator& validator, const ground::CommandValidator::Verdict& verdict,
                  const ground::CommandRequest& request, std::uint32_t last_accepted_before) {
  if (!verdict.accepted) {
    if (verdict.reason.empty() || verdict.reason.find('\n') != std::string::npos) {
      fuzz::finding("a rejection's reason is not one line");
    }
    return;
  }
  const ground::Command& c = verdict.command;
  if (c.sequence != request.sequence || c.sequence <= last_accepted_before ||
      validator.lastAcceptedSequence() != c.sequence) {
    fuzz::finding("an accepted command does not carry a sequence above the last accepted one");
  }
  if (static_cast<std::uint32_t>(c.kind) != request.kind || request.kind >= ground::kCommandKindCount) {
    fuzz::finding("an accepted command's kind is not the request's, or not a command kind");
  }
  if (c.kind == ground::CommandKind::SetSetpoint) {
    const ground::CommandLimits& l = validator.limits();
    const auto& p = c.position_m;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) || !std::isfinite(c.yaw_rad) ||
        std::fabs(p[0]) > l.max_horizontal_m || std::fabs(p[1]) > l.max_horizontal_m || p[2] < l.min_altitude_m ||
        p[2] > l.max_altitude_m || std::fabs(c.yaw_rad) > l.max_yaw_rad) {
      fuzz::finding("an accepted SET_SETPOINT is outside the command limits");
    }
  }
  if (c.kind == ground::CommandKind::SetScenario) {
    if (c.scenario_path.back() != '\0' || c.scenarioPath() != request.scenario_path || c.scenarioPath().empty()) {
      fuzz::finding("an accepted SET_SCENARIO's path is not the request's, NUL-terminated and non-empty");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::ByteReader in(std::span(data, size));
  detail::CommandType type;  // as the vehicle registers it
  ground::CommandValidator validator;
  std::uint32_t judged = 0;
  while (in.left() > 0) {
    const std::span<const std::uint8_t> cdr = in.take(in.u16());
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
    if (!cdr.empty()) {
      std::memcpy(payload.data, cdr.data(), cdr.size());
    }
    payload.length = static_cast<std::uint32_t>(cdr.size());
    msg::Command sample;
    if (type.deserialize(&payload, &sample)) {
      ground::CommandRequest request;
      detail::fromMessage(sample, request);
      const std::uint32_t last_accepted = validator.lastAcceptedSequence();
      const ground::CommandValidator::Verdict verdict = validator.process(request);
      ++judged;
      checkVerdict(validator, verdict, request, last_accepted);
    }
    const std::uint8_t state = in.u8();
    const ground::ControlState reported{static_cast<funnelfc::hal::TaskMode>(state % 3U), (state & 0x4U) != 0};
    validator.syncVehicle(reported, (state & 0x8U) != 0 ? validator.lastAcceptedSequence() : 0U);
  }
  if (validator.acceptedCount() + validator.rejectedCount() != judged) {
    fuzz::finding("the validator's accepted and rejected counts do not add up to the commands judged");
  }
  return 0;
}
