// fuzz_make_seeds <folder>: writes the seed inputs of the harnesses whose inputs our own encoders make, into
// <folder>/fuzz_pil_frames, <folder>/fuzz_dds_command and <folder>/fuzz_flight_log (tests/fuzz/corpus was made
// with it). Valid inputs and a few broken ones: a corrupt CRC, a cut frame, garbage before a frame; a bad
// encapsulation, a cut sample; a flight log with a corrupt record, one without its end message.

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "dds_internal.hpp"
#include "funnelfc/protocol/wire.hpp"
#include "funnelfc/sim/flight_log.hpp"

namespace {

namespace protocol = funnelfc::protocol;
namespace msg = funnelfc_msgs::msg;
using Bytes = std::vector<std::uint8_t>;

void write(const std::filesystem::path& file, const Bytes& bytes) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

template <typename Frame>
void append(Bytes& out, const Frame& frame, std::uint32_t sequence) {
  std::array<std::uint8_t, protocol::kMaxFrameBytes> buffer{};
  const std::size_t n = protocol::encode(frame, sequence, buffer);
  out.insert(out.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
}

funnelfc::hal::SensorSnapshot sample(std::uint64_t t_us) {
  funnelfc::hal::SensorSnapshot s{};
  s.timestamp_us = t_us;
  s.position_m = {0.1F, -0.2F, 1.0F};
  s.velocity_m_s = {0.01F, 0.0F, -0.3F};
  s.attitude_rad = {0.02F, -0.01F, 0.5F};
  s.attitude_rate_rad_s = {0.1F, 0.2F, -0.05F};
  return s;
}

void pilSeeds(const std::filesystem::path& dir) {
  // The first byte of an input picks the decoders' feeding (fuzz_pil_frames.cpp): 0x0F every type, spans.
  Bytes sensors{0x0F};
  for (std::uint32_t seq = 1; seq <= 3; ++seq) {
    append(sensors, protocol::SensorFrame{protocol::SensorCommand::Step, sample(1000U * seq)}, seq);
  }
  write(dir / "sensor_frames", sensors);

  // An estimator image's frames: the first without a fix, then the IMU sample of each period and the latest fix.
  Bytes raw{0x0F};
  for (std::uint32_t seq = 1; seq <= 3; ++seq) {
    protocol::RawSensorFrame f;
    f.command = seq == 1 ? protocol::SensorCommand::Arm : protocol::SensorCommand::Step;
    f.timestamp_us = 1000U * seq;
    f.imu.timestamp_us = f.timestamp_us;
    f.imu.gyro_rad_s = {0.01F, -0.02F, 0.005F};
    f.imu.accel_m_s2 = {0.1F, -0.05F, 9.81F};
    f.fix_present = seq == 1 ? 0U : 1U;
    f.fix.timestamp_us = f.timestamp_us - 1000U;
    f.fix.sequence = seq - 1U;
    f.fix.position_m = {0.1F, -0.2F, 1.0F};
    f.fix.yaw_rad = 0.5F;
    append(raw, f, seq);
  }
  write(dir / "raw_sensor_frames", raw);

  funnelfc::hal::TelemetrySnapshot snap{};
  snap.timestamp_us = 2000;
  snap.step = 2;
  snap.time_s = 0.002F;
  snap.mode = funnelfc::hal::TaskMode::Armed;
  snap.position_m = {0.1F, -0.2F, 1.0F};
  snap.motors.rotor_speed_rad_s = {700.0F, 710.0F, 690.0F, 705.0F};
  snap.motors.normalized = {0.5F, 0.51F, 0.49F, 0.5F};
  Bytes answers{0x8F};  // byte by byte
  protocol::HelloFrame hello{};
  hello.rate_hz = 1000;
  hello.whole = 0x12345678U;
  hello.state_source = 1;
  hello.estimator = 0x9ABCDEF0U;
  append(answers, hello, 0);
  append(answers, protocol::toMotorFrame(snap, {}), 1);
  append(answers, protocol::toTelemetryFrame(snap, 4200), 1);
  append(answers, protocol::toMotorFrame(snap, {}), 2);
  append(answers, protocol::toTelemetryFrame(snap, 4100), 2);
  write(dir / "hello_motor_telemetry", answers);

  Bytes broken{0x1F};
  broken.insert(broken.end(), {0xA5, 0x5A, protocol::kProtocolVersion, 0x02, 0x00, 0xA5});  // garbage, sync patterns
  Bytes motor;
  append(motor, protocol::toMotorFrame(snap, {}), 1);
  motor[20] ^= 0x40U;  // a flipped bit: CRC error
  broken.insert(broken.end(), motor.begin(), motor.end());
  Bytes telemetry;
  append(telemetry, protocol::toTelemetryFrame(snap, 1), 2);
  broken.insert(broken.end(), telemetry.begin(), telemetry.begin() + 100);  // cut short
  append(broken, protocol::toMotorFrame(snap, {}), 3);
  write(dir / "corrupt_cut_and_garbage", broken);
}

Bytes cdr(const msg::Command& command) {
  msg::CommandPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  msg::Command copy = command;
  if (!type.serialize(&copy, &payload)) {
    std::fprintf(stderr, "fuzz_make_seeds: a command does not serialize\n");
    std::exit(1);
  }
  return {payload.data, payload.data + payload.length};
}

/// One sample of a fuzz_dds_command input: u16 length, the CDR bytes, the vehicle state byte.
void appendSample(Bytes& out, const Bytes& sample, std::uint8_t state) {
  out.push_back(static_cast<std::uint8_t>(sample.size() & 0xFFU));
  out.push_back(static_cast<std::uint8_t>(sample.size() >> 8U));
  out.insert(out.end(), sample.begin(), sample.end());
  out.push_back(state);
}

msg::Command command(std::uint32_t sequence, msg::CommandKind kind) {
  msg::Command c;
  c.sequence_number(sequence);
  c.kind(kind);
  return c;
}

void ddsSeeds(const std::filesystem::path& dir) {
  // State byte: bits 0-1 mode (0 disarmed, 1 armed), bit 2 running, bit 3 caught up.
  Bytes flight;
  appendSample(flight, cdr(command(1, msg::CommandKind::ARM)), 0x09);
  appendSample(flight, cdr(command(2, msg::CommandKind::START)), 0x09);
  msg::Command setpoint = command(3, msg::CommandKind::SET_SETPOINT);
  setpoint.position_m({1.0F, -2.0F, 3.0F});
  setpoint.yaw_rad(0.5F);
  appendSample(flight, cdr(setpoint), 0x0D);
  appendSample(flight, cdr(command(4, msg::CommandKind::STOP)), 0x0D);
  appendSample(flight, cdr(command(5, msg::CommandKind::DISARM)), 0x08);
  write(dir / "arm_start_setpoint_stop_disarm", flight);

  Bytes scenario;
  msg::Command set = command(1, msg::CommandKind::SET_SCENARIO);
  set.scenario_path("sim_host/scenarios/paper.toml");
  appendSample(scenario, cdr(set), 0x08);
  msg::Command missing = command(2, msg::CommandKind::SET_SCENARIO);
  missing.scenario_path("/nonexistent/x.toml");
  appendSample(scenario, cdr(missing), 0x08);
  write(dir / "set_scenario", scenario);

  Bytes bad;
  msg::Command far = command(7, msg::CommandKind::SET_SETPOINT);
  far.position_m({1e9F, 0.0F, -1.0F});
  appendSample(bad, cdr(far), 0x01);
  appendSample(bad, cdr(command(7, msg::CommandKind::ARM)), 0x00);  // a replayed sequence
  Bytes cut = cdr(command(8, msg::CommandKind::DISARM));
  cut.resize(cut.size() - 3);
  appendSample(bad, cut, 0x00);
  Bytes big_endian = cdr(command(9, msg::CommandKind::STOP));
  big_endian[1] = 0x00;  // encapsulation CDR_BE: the same bytes read the other way round
  appendSample(bad, big_endian, 0x04);
  write(dir / "out_of_limits_replayed_cut_big_endian", bad);
}

void flightLogSeeds(const std::filesystem::path& dir) {
  // 50 periods of the paper run's start at 1 kHz: at rest at the origin, the rotors at about hover.
  funnelfc::sim::FlightLog log;
  log.header.scenario = "paper";
  log.header.rate_hz = 1000;
  log.header.position_divider = 1;
  log.header.switching = "sat";
  log.header.arming_time_us = 1000;
  log.header.arming_sample.timestamp_us = 1000;
  for (std::uint32_t k = 0; k < 50; ++k) {
    funnelfc::sim::FlightLogRecord r;
    r.timestamp_us = 2000 + 1000U * k;
    r.step = k + 1;
    r.time_s = 1e-3F * static_cast<float>(k + 1);
    r.mode = funnelfc::hal::TaskMode::Armed;
    r.sample = sample(r.timestamp_us);
    r.motors.rotor_speed_rad_s = {620.0F, 621.0F, 619.5F, 620.5F};
    r.motors.normalized = {0.44F, 0.45F, 0.44F, 0.45F};
    log.records.push_back(r);
  }
  const Bytes bytes = funnelfc::sim::serializeFlightLog(log);
  write(dir / "paper_50_steps", bytes);
  Bytes corrupt = bytes;
  corrupt[corrupt.size() / 2] ^= 0x10U;  // inside a record: its CRC no longer matches
  write(dir / "record_crc_mismatch", corrupt);
  write(dir / "no_end_message", Bytes(bytes.begin(), bytes.end() - 33));  // the end message: 3 + 2 + 28 bytes
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds <folder>\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  pilSeeds(dir / "fuzz_pil_frames");
  ddsSeeds(dir / "fuzz_dds_command");
  flightLogSeeds(dir / "fuzz_flight_log");
  return 0;
}
