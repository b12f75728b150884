// The flight log in flight.ulg: round trip bit for bit through the run's writer and the serializer, every kind of
// corrupt or incomplete file refused with one line, a fuzz of random mutations, and the configuration fingerprint.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/ulog/reader.hpp"
#include "replay_helpers.hpp"

namespace funnelfc::test {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr std::uint32_t kNanPayloadBits = 0x7FC01234U;  // a quiet NaN with a payload
constexpr std::size_t kSyntheticRecords = 6;
constexpr int kFuzzMutations = 2000;
constexpr std::size_t kModeOffset = 16;    // in a record's payload (flight_log.hpp)
constexpr std::size_t kReasonOffset = 17;  // failsafe_reason
constexpr std::size_t kPaddingOffset = 18;

std::uint32_t bits(float v) { return std::bit_cast<std::uint32_t>(v); }

/// A few armed periods with awkward values (−0, a subnormal, the largest float, a NaN payload), then failsafe.
std::vector<hal::TelemetrySnapshot> syntheticSnapshots() {
  std::vector<hal::TelemetrySnapshot> out;
  for (std::size_t k = 0; k < kSyntheticRecords; ++k) {
    hal::TelemetrySnapshot s{};
    s.timestamp_us = 1000 * k + 7;
    s.step = static_cast<std::uint32_t>(k);
    s.time_s = 1e-3F * static_cast<float>(k);
    s.mode = hal::TaskMode::Armed;
    s.sample_timestamp_us = 1000 * k + 3;
    for (std::size_t i = 0; i < 3; ++i) {
      s.position_m[i] = 0.1F * static_cast<float>(k) + static_cast<float>(i);
      s.velocity_m_s[i] = -0.25F * static_cast<float>(i + k);
      s.attitude_rad[i] = 1e-3F * static_cast<float>(i) - 2e-3F;
      s.attitude_rate_rad_s[i] = 3.5F - static_cast<float>(k);
    }
    for (std::size_t m = 0; m < hal::kRotorCount; ++m) {
      s.motors.rotor_speed_rad_s[m] = 700.0F + 13.25F * static_cast<float>(m + k);
      s.motors.normalized[m] = s.motors.rotor_speed_rad_s[m] / 1400.0F;
    }
    s.thrust_n = 7.848F;  // not in the record: ignored on purpose
    out.push_back(s);
  }
  out[1].position_m[2] = -0.0F;
  out[2].velocity_m_s[0] = std::numeric_limits<float>::denorm_min();
  out[3].attitude_rate_rad_s[1] = std::numeric_limits<float>::max();
  out[3].motors.normalized[1] = std::bit_cast<float>(kNanPayloadBits);
  hal::TelemetrySnapshot& failsafe = out.back();
  failsafe.mode = hal::TaskMode::Failsafe;
  failsafe.failsafe_reason = hal::FailsafeReason::SensorNonFinite;
  failsafe.motors = {};
  failsafe.sample_timestamp_us = out[kSyntheticRecords - 2].sample_timestamp_us;  // the task kept the old sample
  return out;
}

sim::FlightLogHeader syntheticHeader() {
  sim::FlightLogHeader h = headerFor("paper", task::TaskConfig{});
  h.arming_sample.timestamp_us = 5;
  h.arming_sample.position_m = {0.5F, -0.5F, 0.0F};
  h.arming_sample.attitude_rad = {0.01F, -0.02F, 0.03F};
  h.arming_fix.yaw_rad = -0.0F;
  h.arming_imu.gyro_rad_s[2] = std::bit_cast<float>(kNanPayloadBits);
  h.arming_time_us = 6;
  return h;
}

sim::FlightUlogInfo syntheticInfo() {
  sim::FlightUlogInfo info = sim::flightUlogInfo(task::TaskConfig{}, "paper", "SITL");
  info.replay = syntheticHeader();
  return info;
}

std::vector<std::uint8_t> bytesOf(const std::filesystem::path& file) {
  const std::string text = readText(file);
  return {text.begin(), text.end()};
}

/// The bytes of @p from [at, at + size) moved to just before @p to.
void moveBytes(std::vector<std::uint8_t>& b, std::size_t at, std::size_t size, std::size_t to) {
  const std::vector<std::uint8_t> part(b.begin() + static_cast<std::ptrdiff_t>(at),
                                       b.begin() + static_cast<std::ptrdiff_t>(at + size));
  b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + size));
  b.insert(b.begin() + static_cast<std::ptrdiff_t>(to > at ? to - size : to), part.begin(), part.end());
}

/// A run's flight.ulg with the synthetic log (written as the run recorder writes it), and the same log serialized.
class FlightLogFile : public ::testing::Test {
 protected:
  FlightLogFile() {
    writeRun(path(), syntheticSnapshots());
    bytes_ = sim::serializeFlightLog(sim::FlightLog{syntheticHeader(), records()});
  }

  static std::vector<sim::FlightLogRecord> records() {
    std::vector<sim::FlightLogRecord> out;
    for (const hal::TelemetrySnapshot& s : syntheticSnapshots()) {
      out.push_back(sim::recordFromSnapshot(s));
    }
    return out;
  }
  static bool writeRun(const std::filesystem::path& file, const std::vector<hal::TelemetrySnapshot>& snaps,
                       bool close = true) {
    sim::FlightUlog ulog(file.string());
    ulog.start(syntheticInfo(), snaps.empty() ? 0 : snaps.front().timestamp_us);
    for (const hal::TelemetrySnapshot& s : snaps) {
      ulog.write(s, sim::PlantTruth{});
    }
    return close && ulog.close();
  }
  void write(const std::filesystem::path& file, const std::vector<std::uint8_t>& bytes) const {
    writeText(file, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  }
  [[nodiscard]] std::filesystem::path path() const { return dir / "flight.ulg"; }
  [[nodiscard]] LogLayout layout() const { return layoutOf(bytes_); }

  /// The message readFlightLog() refuses @p bytes with; fails the test when it accepts them or crashes.
  std::string refusal(const std::vector<std::uint8_t>& bytes) const {
    const std::filesystem::path file = dir / "corrupt.ulg";
    write(file, bytes);
    try {
      (void)sim::readFlightLog(file);
    } catch (const sim::ConfigError& e) {
      const std::string line = e.what();
      EXPECT_THAT(line, AllOf(StartsWith(file.string() + ": "), Not(HasSubstr("\n")), HasSubstr("expected")));
      return line;
    }
    ADD_FAILURE() << "a corrupt log was accepted";
    return {};
  }

  TempDir dir;
  std::vector<std::uint8_t> bytes_;  // serializeFlightLog() of the synthetic log
};

// --- Round trip --------------------------------------------------------------------------------------------------

TEST_F(FlightLogFile, TheRunsWriterAndTheReaderRoundTripEveryFieldBitForBit) {
  const sim::FlightLog log = sim::readFlightLog(path());
  EXPECT_TRUE(sim::sameBits(log.header, syntheticHeader()));
  EXPECT_EQ(log.header.scenario, "paper");
  EXPECT_EQ(log.header.switching, "sat");
  EXPECT_EQ(bits(log.header.arming_imu.gyro_rad_s[2]), kNanPayloadBits);
  EXPECT_EQ(bits(log.header.arming_fix.yaw_rad), bits(-0.0F));
  const std::vector<hal::TelemetrySnapshot> snaps = syntheticSnapshots();
  ASSERT_EQ(log.records.size(), snaps.size());
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    const sim::FlightLogRecord& r = log.records[k];
    const hal::TelemetrySnapshot& s = snaps[k];
    EXPECT_TRUE(sim::sameBits(r, sim::recordFromSnapshot(s))) << "record " << k;
    EXPECT_EQ(r.timestamp_us, s.timestamp_us);
    EXPECT_EQ(r.step, s.step);
    EXPECT_EQ(bits(r.time_s), bits(s.time_s));
    EXPECT_EQ(r.mode, s.mode);
    EXPECT_EQ(r.failsafe_reason, s.failsafe_reason);
    EXPECT_EQ(r.sample.timestamp_us, s.sample_timestamp_us);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(bits(r.sample.position_m[i]), bits(s.position_m[i]));
      EXPECT_EQ(bits(r.sample.velocity_m_s[i]), bits(s.velocity_m_s[i]));
      EXPECT_EQ(bits(r.sample.attitude_rad[i]), bits(s.attitude_rad[i]));
      EXPECT_EQ(bits(r.sample.attitude_rate_rad_s[i]), bits(s.attitude_rate_rad_s[i]));
    }
    for (std::size_t m = 0; m < hal::kRotorCount; ++m) {
      EXPECT_EQ(bits(r.motors.rotor_speed_rad_s[m]), bits(s.motors.rotor_speed_rad_s[m]));
      EXPECT_EQ(bits(r.motors.normalized[m]), bits(s.motors.normalized[m]));
    }
  }
  EXPECT_EQ(bits(log.records[1].sample.position_m[2]), bits(-0.0F));
  EXPECT_EQ(bits(log.records[3].motors.normalized[1]), kNanPayloadBits);
  EXPECT_EQ(log.records.back().mode, hal::TaskMode::Failsafe);
  EXPECT_EQ(log.records.back().failsafe_reason, hal::FailsafeReason::SensorNonFinite);
}

TEST_F(FlightLogFile, TheRunsFileAndTheSerializedLogHoldTheSameLog) {
  const sim::FlightLog from_run = sim::readFlightLog(path());
  const sim::FlightLog serialized = sim::parseFlightLog(bytes_, "memory");
  EXPECT_TRUE(sim::sameBits(from_run.header, serialized.header));
  EXPECT_EQ(sim::hashRecords(from_run.records), sim::hashRecords(serialized.records));
  EXPECT_EQ(sim::serializeFlightLog(from_run), bytes_) << "serializing is a function of the log alone";
  sim::FlightLog changed = from_run;
  changed.records[2].motors.normalized[0] = std::nextafter(changed.records[2].motors.normalized[0], 2.0F);
  EXPECT_NE(sim::hashRecords(changed.records), sim::hashRecords(from_run.records));
}

TEST_F(FlightLogFile, TheReplayTopicsAreULogTopicsOfTheCodecsLayout) {
  const ulog::Log log = ulog::read(path());  // every ULog rule, as funnel-log check applies them
  const ulog::Format& record = log.formats.at("funnelfc_replay");
  EXPECT_EQ(record.size(), sim::kRecordBytes);
  EXPECT_EQ(record.fields.front().name, "timestamp");
  EXPECT_EQ(record.fields.back().name, "crc");
  EXPECT_EQ(record.fields[5].name, "_padding0") << "mode and failsafe_reason are followed by 2 bytes of padding";
  EXPECT_EQ(ulog::fieldOffset(record, 6), 20U) << "sample_timestamp_us, as the codec places it";
  std::size_t replay_samples = 0;
  for (const auto& [id, topic] : log.topics) {
    if (topic.name == "funnelfc_replay") {
      replay_samples = topic.samples.size();
      EXPECT_EQ(ulog::fieldValue(*topic.format, 1, 0, topic.samples[3]), 3.0) << "step";
    }
  }
  EXPECT_EQ(replay_samples, kSyntheticRecords);
  EXPECT_EQ(log.info.at("replay_scenario"), "paper");
}

TEST_F(FlightLogFile, AnEmptyLogRoundTrips) {
  sim::FlightLog empty;
  empty.header = syntheticHeader();
  const std::filesystem::path file = dir / "empty.ulg";
  ASSERT_TRUE(sim::writeFlightLog(file, empty));
  const sim::FlightLog back = sim::readFlightLog(file);
  EXPECT_TRUE(sim::sameBits(back.header, empty.header));
  EXPECT_TRUE(back.records.empty());
  ASSERT_TRUE(writeRun(dir / "no_rows.ulg", {}));
  EXPECT_TRUE(sim::readFlightLog(dir / "no_rows.ulg").records.empty());
}

TEST_F(FlightLogFile, ALogWhoseRunStoppedBeforeClosingIsRefused) {
  std::vector<hal::TelemetrySnapshot> many;
  for (std::size_t k = 0; k < 2000; ++k) {  // more than the writer's buffer: part of it reaches the file
    hal::TelemetrySnapshot s = syntheticSnapshots().front();
    s.timestamp_us = 1000 * k + 7;
    many.push_back(s);
  }
  const std::filesystem::path file = dir / "stopped.ulg";
  EXPECT_FALSE(writeRun(file, many, false));
  ASSERT_GT(std::filesystem::file_size(file), 0U);
  EXPECT_THAT(refusal(bytesOf(file)), HasSubstr("no funnelfc_replay_end message"));
}

TEST_F(FlightLogFile, APeriodWhoseClockDoesNotRiseFailsTheRunsLog) {
  std::vector<hal::TelemetrySnapshot> snaps = syntheticSnapshots();
  snaps[3].timestamp_us = snaps[2].timestamp_us;
  sim::FlightUlog ulog((dir / "stuck.ulg").string());
  ulog.start(syntheticInfo(), snaps.front().timestamp_us);
  for (const hal::TelemetrySnapshot& s : snaps) {
    ulog.write(s, sim::PlantTruth{});
  }
  EXPECT_FALSE(ulog.close());
  EXPECT_THAT(ulog.failure(), HasSubstr("the replay records would miss it"));
}

TEST_F(FlightLogFile, WriterFailuresAreReported) {
  sim::FlightUlog missing((dir / "no_such_folder" / "flight.ulg").string());
  missing.start(syntheticInfo(), 0);
  EXPECT_FALSE(missing.close());
  EXPECT_THAT(missing.failure(), HasSubstr("no_such_folder"));
  if (std::filesystem::exists("/dev/full")) {
    std::vector<hal::TelemetrySnapshot> many(200, syntheticSnapshots().front());
    for (std::size_t k = 0; k < many.size(); ++k) {
      many[k].timestamp_us = k + 1;
    }
    EXPECT_FALSE(writeRun("/dev/full", many));
  }
}

// --- Corrupt and incomplete files --------------------------------------------------------------------------------

TEST_F(FlightLogFile, EmptyFileIsRefused) { EXPECT_THAT(refusal({}), HasSubstr("empty file")); }

TEST_F(FlightLogFile, TextFileIsRefused) {
  const std::string text = "t_s,x_m,y_m,z_m\n0,0,0,0\n0.001,0,0,0\n";
  EXPECT_THAT(refusal({text.begin(), text.end()}), HasSubstr("not a ULog file"));
}

TEST_F(FlightLogFile, ATruncatedFileIsRefusedAtEveryLength) {
  for (std::size_t size = 0; size < bytes_.size(); ++size) {
    const std::vector<std::uint8_t> b(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(size));
    try {
      (void)sim::parseFlightLog(b, "cut.ulg");
      ADD_FAILURE() << "accepted at " << size << " of " << bytes_.size() << " bytes";
    } catch (const sim::ConfigError& e) {
      ASSERT_THAT(std::string(e.what()), AllOf(StartsWith("cut.ulg: "), Not(HasSubstr("\n")), HasSubstr("expected")))
          << size;
    }
  }
}

TEST_F(FlightLogFile, AULogWithoutTheReplayRecordsIsRefusedSayingWhichRunsHaveThem) {
  sim::FlightUlogInfo info = syntheticInfo();
  info.replay.reset();  // as PIL writes it
  {
    sim::FlightUlog ulog((dir / "pil.ulg").string());
    ulog.start(info, 7);
    ulog.write(syntheticSnapshots().front(), sim::PlantTruth{});
    ASSERT_TRUE(ulog.close());
  }
  EXPECT_THAT(refusal(bytesOf(dir / "pil.ulg")), AllOf(HasSubstr("no funnelfc_replay_header topic"), HasSubstr("PIL")));
}

TEST_F(FlightLogFile, AnotherLayoutOfTheRecordsIsRefusedAsAnotherVersion) {
  std::vector<std::uint8_t> b = bytes_;
  const std::string from = "uint32_t step;";
  const auto it = std::search(b.begin(), b.end(), from.begin(), from.end());
  ASSERT_NE(it, b.end());
  *(it + 9) = 'S';  // "Step": the same size, another field
  EXPECT_THAT(refusal(b), AllOf(HasSubstr("topic funnelfc_replay has the format"), HasSubstr("another version")));
}

TEST_F(FlightLogFile, FlippedByteInARecordIsRefusedByItsCrc) {
  std::vector<std::uint8_t> b = bytes_;
  b[layout().record(4) + LogLayout::kPayload + 40] ^= 0x10U;
  EXPECT_THAT(refusal(b), HasSubstr("CRC mismatch in record 4 at byte " + std::to_string(layout().record(4))));
}

TEST_F(FlightLogFile, CorruptHeaderIsRefusedByItsCrc) {
  std::vector<std::uint8_t> b = bytes_;
  b[layout().header.at(0) + LogLayout::kPayload + 30] ^= 0x01U;
  EXPECT_THAT(refusal(b), AllOf(HasSubstr("funnelfc_replay_header at byte"), HasSubstr("CRC mismatch")));
}

TEST_F(FlightLogFile, AnEditedScenarioNameIsRefusedByTheHeadersCrc) {
  std::vector<std::uint8_t> b = bytes_;
  const std::string from = "replay_scenariopaper";
  const auto it = std::search(b.begin(), b.end(), from.begin(), from.end());
  ASSERT_NE(it, b.end());
  *(it + 15) = 'P';
  EXPECT_THAT(refusal(b), AllOf(HasSubstr("funnelfc_replay_header"), HasSubstr("CRC mismatch")));
}

TEST_F(FlightLogFile, EndCountMismatchIsRefused) {
  std::vector<std::uint8_t> b = bytes_;
  const std::size_t end = layout().end.at(0) + LogLayout::kPayload;
  putU64(b, end + 8, kSyntheticRecords + 1);
  putU32(b, end + 24, sim::crc32(std::span(b).subspan(end, 24)));
  EXPECT_THAT(refusal(b), HasSubstr("record count mismatch: the funnelfc_replay_end at byte " +
                                    std::to_string(layout().end.at(0)) + " says 7, the file holds 6"));
}

TEST_F(FlightLogFile, AMissingRecordIsRefusedByTheCount) {
  std::vector<std::uint8_t> b = bytes_;
  const std::size_t at = layout().record(2);
  b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(layout().record(3)));
  EXPECT_THAT(refusal(b), HasSubstr("record count mismatch"));
}

TEST_F(FlightLogFile, SwappedRecordsAreRefused) {
  std::vector<std::uint8_t> b = bytes_;
  const std::size_t size = layout().record(4) - layout().record(3);
  moveBytes(b, layout().record(4), size, layout().record(3));
  EXPECT_THAT(refusal(b), HasSubstr("does not rise"));
}

TEST_F(FlightLogFile, TheEndOfAnotherLogIsRefused) {
  sim::FlightLogHeader other = syntheticHeader();
  other.config_fingerprint ^= 1U;
  const std::vector<std::uint8_t> theirs = sim::serializeFlightLog(sim::FlightLog{other, records()});
  const LogLayout their_layout = layoutOf(theirs);
  std::vector<std::uint8_t> b = bytes_;
  const std::size_t end = layout().end.at(0) + LogLayout::kPayload;
  std::copy_n(theirs.begin() + static_cast<std::ptrdiff_t>(their_layout.end.at(0) + LogLayout::kPayload), 28,
              b.begin() + static_cast<std::ptrdiff_t>(end));
  EXPECT_THAT(refusal(b), HasSubstr("field 'header_crc' value"));
}

TEST_F(FlightLogFile, CorruptEndMessageIsRefusedByItsCrc) {
  std::vector<std::uint8_t> b = bytes_;
  b[layout().end.at(0) + LogLayout::kPayload + 12] ^= 0x40U;
  EXPECT_THAT(refusal(b),
              HasSubstr("funnelfc_replay_end at byte " + std::to_string(layout().end.at(0)) + ": CRC mismatch"));
}

TEST_F(FlightLogFile, RecordsAfterTheEndMessageAreRefused) {
  std::vector<std::uint8_t> b = bytes_;
  const std::size_t end = layout().end.at(0);
  moveBytes(b, end, b.size() - end, layout().record(5));
  EXPECT_THAT(refusal(b), HasSubstr("records follow it"));
}

TEST_F(FlightLogFile, ASecondEndMessageIsRefused) {
  std::vector<std::uint8_t> b = bytes_;
  std::vector<std::uint8_t> second(b.begin() + static_cast<std::ptrdiff_t>(layout().end.at(0)), b.end());
  putU64(second, LogLayout::kPayload, 1'000'000);  // a later timestamp, so that ULog's rule holds
  b.insert(b.end(), second.begin(), second.end());
  EXPECT_THAT(refusal(b), HasSubstr("funnelfc_replay_end has 2 messages"));
}

TEST_F(FlightLogFile, ARecordWithAValidCrcButAnUnknownModeIsRefused) {
  std::vector<std::uint8_t> b = bytes_;
  b[layout().record(1) + LogLayout::kPayload + kModeOffset] = 7;
  resealRecord(b, layout(), 1);
  EXPECT_THAT(refusal(b), HasSubstr("record 1 at byte " + std::to_string(layout().record(1)) +
                                    ": field 'mode' value 7 is not allowed"));
}

TEST_F(FlightLogFile, ARecordWithAValidCrcButAnUnknownFailsafeReasonIsRefused) {
  std::vector<std::uint8_t> b = bytes_;
  b[layout().record(2) + LogLayout::kPayload + kReasonOffset] = 9;
  resealRecord(b, layout(), 2);
  EXPECT_THAT(refusal(b), HasSubstr("field 'failsafe_reason' value 9 is not allowed"));
}

TEST_F(FlightLogFile, ARecordWithAValidCrcButNonZeroPaddingIsRefused) {
  std::vector<std::uint8_t> b = bytes_;
  b[layout().record(0) + LogLayout::kPayload + kPaddingOffset] = 1;
  resealRecord(b, layout(), 0);
  EXPECT_THAT(refusal(b), HasSubstr("padding"));
}

TEST_F(FlightLogFile, ResealingAnUneditedRecordKeepsTheLogValid) {
  std::vector<std::uint8_t> b = bytes_;
  resealRecord(b, layout(), 3);
  EXPECT_EQ(b, bytes_) << "the helper the tests above rely on computes the writer's CRCs";
}

TEST_F(FlightLogFile, ARecordBeforeTheArmingTimeIsRefused) {
  sim::FlightLog log{syntheticHeader(), records()};
  log.records[0].timestamp_us = log.header.arming_time_us - 1;
  EXPECT_THAT(refusal(sim::serializeFlightLog(log)), HasSubstr("record 0 at byte"));
}

TEST_F(FlightLogFile, PathsThatAreNotLogFilesAreRefusedWithOneLine) {
  auto refusedPath = [](const std::filesystem::path& p) {
    try {
      (void)sim::readFlightLog(p);
    } catch (const sim::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(refusedPath(dir / "absent.ulg"),
              AllOf(StartsWith((dir / "absent.ulg").string()), HasSubstr("cannot open"), Not(HasSubstr("\n"))));
  EXPECT_THAT(refusedPath(dir.path()), HasSubstr("is a directory"));
  const std::filesystem::path broken = dir / "line\nbreak.ulg";
  EXPECT_THAT(refusedPath(broken), AllOf(HasSubstr("line\\nbreak.ulg"), Not(HasSubstr("\n"))));
}

// --- Fuzz --------------------------------------------------------------------------------------------------------

TEST_F(FlightLogFile, RandomMutationsAreEitherTheSameLogOrRefusedWithOneLine) {
  std::mt19937 rng(20240611U);
  auto below = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  auto byte = [&] { return static_cast<std::uint8_t>(below(256)); };
  const sim::FlightLog original = sim::parseFlightLog(bytes_, "original");
  int refused = 0;
  int accepted = 0;
  for (int i = 0; i < kFuzzMutations; ++i) {
    std::vector<std::uint8_t> b = bytes_;
    const int mutations = 1 + static_cast<int>(below(3));
    for (int m = 0; m < mutations && !b.empty(); ++m) {
      switch (below(7)) {
        case 0:  // one bit flipped
          b[below(b.size())] ^= static_cast<std::uint8_t>(1U << below(8));
          break;
        case 1:  // one byte replaced
          b[below(b.size())] = byte();
          break;
        case 2:  // truncated
          b.resize(below(b.size()));
          break;
        case 3: {  // a run of random bytes
          const std::size_t at = below(b.size());
          const std::size_t n = std::min(b.size() - at, 1 + below(16));
          for (std::size_t j = 0; j < n; ++j) {
            b[at + j] = byte();
          }
          break;
        }
        case 4: {  // bytes inserted
          const std::size_t at = below(b.size() + 1);
          const std::size_t n = 1 + below(sim::kRecordBytes + 1);
          std::vector<std::uint8_t> junk(n);
          for (std::uint8_t& j : junk) {
            j = byte();
          }
          b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), junk.begin(), junk.end());
          break;
        }
        case 5: {  // a range deleted
          const std::size_t at = below(b.size());
          const std::size_t n = std::min(b.size() - at, 1 + below(2 * sim::kRecordBytes));
          b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
          break;
        }
        default:  // a length or count field set to an extreme value
          if (b.size() >= 24) {
            putU32(b, 4 * below(b.size() / 4 - 1), below(2) == 0 ? 0xFFFFFFFFU : 0U);
          }
          break;
      }
    }
    try {
      const sim::FlightLog log = sim::parseFlightLog(b, "fuzz.ulg");
      // Accepted: the replay records are untouched (a changed byte elsewhere, e.g. in ver_hw, is not theirs).
      ASSERT_TRUE(sim::sameBits(log.header, original.header)) << "mutation " << i;
      ASSERT_EQ(sim::hashRecords(log.records), sim::hashRecords(original.records)) << "mutation " << i;
      ++accepted;
    } catch (const sim::ConfigError& e) {
      const std::string line = e.what();
      ASSERT_THAT(line, AllOf(StartsWith("fuzz.ulg: "), Not(HasSubstr("\n")), HasSubstr("expected")))
          << "mutation " << i;
      ++refused;
    } catch (const std::exception& e) {
      FAIL() << "mutation " << i << " threw something else than ConfigError: " << e.what();
    }
  }
  EXPECT_EQ(refused + accepted, kFuzzMutations);
  EXPECT_GT(refused, kFuzzMutations * 9 / 10);
}

// --- Fingerprint -------------------------------------------------------------------------------------------------

TEST(ConfigFingerprint, IsEqualForEqualConfigurations) {
  const task::TaskConfig a{};
  const task::TaskConfig b{};
  EXPECT_EQ(sim::configFingerprint(a), sim::configFingerprint(b));
  const sim::Scenario sc1 = sim::loadScenario(kPaperScenario);
  const sim::Scenario sc2 = sim::loadScenario(kPaperScenario);
  EXPECT_EQ(sim::configFingerprint(sc1.task), sim::configFingerprint(sc2.task));
  EXPECT_NE(sim::configFingerprint(sc1.task), sim::configFingerprint(a)) << "the board's gains are not the defaults";
}

TEST(ConfigFingerprint, ChangesWhenAnyOneFieldChanges) {
  using Edit = std::function<void(task::TaskConfig&)>;
  const std::vector<std::pair<const char*, Edit>> edits = {
      {"gains.x.alpha", [](task::TaskConfig& c) { c.controller.gains[0].alpha = 1.5F; }},
      {"gains.y.alpha", [](task::TaskConfig& c) { c.controller.gains[1].alpha = 1.5F; }},
      {"gains.z.delta0", [](task::TaskConfig& c) { c.controller.gains[2].funnel.delta0 += 0.25F; }},
      {"gains.roll.delta_inf", [](task::TaskConfig& c) { c.controller.gains[3].funnel.delta_inf *= 2.0F; }},
      {"gains.pitch.rate", [](task::TaskConfig& c) { c.controller.gains[4].funnel.rate = 3.5F; }},
      {"gains.yaw.beta", [](task::TaskConfig& c) { c.controller.gains[5].beta = 0.9F; }},
      {"gains.x.gamma", [](task::TaskConfig& c) { c.controller.gains[0].gamma = 0.6F; }},
      {"gains.y.k_s", [](task::TaskConfig& c) { c.controller.gains[1].k_s = 2.5F; }},
      {"gains.z.k_robust", [](task::TaskConfig& c) { c.controller.gains[2].k_robust = 3.5F; }},
      {"gains.roll.boundary", [](task::TaskConfig& c) { c.controller.gains[3].boundary = 0.2F; }},
      {"gains.x.alpha one ulp",
       [](task::TaskConfig& c) { c.controller.gains[0].alpha = std::nextafter(c.controller.gains[0].alpha, 10.0F); }},
      {"switching", [](task::TaskConfig& c) { c.controller.settings.switching = control::Switching::Sign; }},
      {"epsilon", [](task::TaskConfig& c) { c.controller.settings.epsilon = 0.03F; }},
      {"funnel_guard", [](task::TaskConfig& c) { c.controller.settings.funnel_guard = 0.98F; }},
      {"recovery_ratio", [](task::TaskConfig& c) { c.controller.settings.recovery_ratio = 0.5F; }},
      {"widen_initial_funnel", [](task::TaskConfig& c) { c.controller.settings.widen_initial_funnel = true; }},
      {"measured_heading", [](task::TaskConfig& c) { c.controller.measured_heading = true; }},
      {"bias_rate", [](task::TaskConfig& c) { c.controller.adaptation[2].bias_rate = 1.0F; }},
      {"k_rate", [](task::TaskConfig& c) { c.controller.adaptation[3].k_rate = 1.0F; }},
      {"accel_from_thrust", [](task::TaskConfig& c) { c.controller.limits.accel_from_thrust = true; }},
      {"yaw_rebase_rad", [](task::TaskConfig& c) { c.controller.yaw_rebase_rad = 1.0F; }},
      {"kind nftsmc", [](task::TaskConfig& c) { c.controller.kind = control::ControllerKind::Nftsmc; }},
      {"kind pid_cascade", [](task::TaskConfig& c) { c.controller.kind = control::ControllerKind::PidCascade; }},
      {"vehicle.mass_kg", [](task::TaskConfig& c) { c.controller.vehicle.mass_kg = 0.9F; }},
      {"vehicle.gravity", [](task::TaskConfig& c) { c.controller.vehicle.gravity = 9.8F; }},
      {"vehicle.inertia", [](task::TaskConfig& c) { c.controller.vehicle.inertia[2] = 0.15F; }},
      {"vehicle.linear_drag", [](task::TaskConfig& c) { c.controller.vehicle.linear_drag[1] = 0.02F; }},
      {"vehicle.angular_drag", [](task::TaskConfig& c) { c.controller.vehicle.angular_drag[0] = 0.02F; }},
      {"mixer.arm_m", [](task::TaskConfig& c) { c.controller.mixer.arm_m = 0.4F; }},
      {"mixer.thrust_coeff", [](task::TaskConfig& c) { c.controller.mixer.thrust_coeff = 2.1e-6F; }},
      {"mixer.drag_torque_coeff", [](task::TaskConfig& c) { c.controller.mixer.drag_torque_coeff = 2e-7F; }},
      {"mixer.omega_min", [](task::TaskConfig& c) { c.controller.mixer.omega_min = 10.0F; }},
      {"mixer.omega_max", [](task::TaskConfig& c) { c.controller.mixer.omega_max = 1500.0F; }},
      {"mixer.efficiency", [](task::TaskConfig& c) { c.controller.mixer.efficiency[3] = 0.7F; }},
      {"limits.accel_max", [](task::TaskConfig& c) { c.controller.limits.accel_max[0] = 4.0F; }},
      {"limits.torque_max", [](task::TaskConfig& c) { c.controller.limits.torque_max[2] = 0.6F; }},
      {"limits.tilt_max_rad", [](task::TaskConfig& c) { c.controller.limits.tilt_max_rad = 0.4F; }},
      {"limits.min_vertical_accel", [](task::TaskConfig& c) { c.controller.limits.min_vertical_accel = 2.0F; }},
      {"filter_natural_frequency", [](task::TaskConfig& c) { c.controller.filter_natural_frequency = 50.0F; }},
      {"filter_damping", [](task::TaskConfig& c) { c.controller.filter_damping = 0.8F; }},
      {"trajectory.x.offset", [](task::TaskConfig& c) { c.trajectory.axes[0].offset = 1.0F; }},
      {"trajectory.y.slope", [](task::TaskConfig& c) { c.trajectory.axes[1].slope = 0.1F; }},
      {"trajectory.z.amplitude", [](task::TaskConfig& c) { c.trajectory.axes[2].amplitude = 0.1F; }},
      {"trajectory.yaw.omega", [](task::TaskConfig& c) { c.trajectory.axes[3].omega = 0.3F; }},
      {"trajectory.x.phase", [](task::TaskConfig& c) { c.trajectory.axes[0].phase = 0.1F; }},
      {"rate_hz", [](task::TaskConfig& c) { c.rate_hz = 500; }},
      {"position_divider", [](task::TaskConfig& c) { c.position_divider = 2; }},
      {"sensor_limits.max_position_m", [](task::TaskConfig& c) { c.sensor_limits.max_position_m = 100.0F; }},
      {"sensor_limits.max_speed_m_s", [](task::TaskConfig& c) { c.sensor_limits.max_speed_m_s = 20.0F; }},
      {"sensor_limits.max_tilt_rad", [](task::TaskConfig& c) { c.sensor_limits.max_tilt_rad = 1.0F; }},
      {"sensor_limits.max_rate_rad_s", [](task::TaskConfig& c) { c.sensor_limits.max_rate_rad_s = 20.0F; }},
      {"sensor_limits.stale_timeout_us", [](task::TaskConfig& c) { c.sensor_limits.stale_timeout_us = 3000; }},
  };
  const task::TaskConfig base = sim::loadScenario(kPaperScenario).task;
  const std::uint64_t reference = sim::configFingerprint(base);
  std::set<std::uint64_t> seen = {reference};
  for (const auto& [name, edit] : edits) {
    task::TaskConfig changed = base;
    edit(changed);
    const std::uint64_t f = sim::configFingerprint(changed);
    EXPECT_NE(f, reference) << name;
    EXPECT_TRUE(seen.insert(f).second) << name << " collides with another edit";
  }
}

TEST(ConfigFingerprint, ChangesWithAGainOverrideInTheScenarioFile) {
  TempDir dir;
  TomlText scenario = paperScenario();
  writeText(dir / "vehicle.toml", paperVehicle().str());
  writeText(dir / "same.toml", scenario.str());
  scenario.set("[gains.x]", "alpha", "1.5");
  writeText(dir / "changed.toml", scenario.str());
  const std::uint64_t paper = sim::configFingerprint(sim::loadScenario(kPaperScenario).task);
  EXPECT_EQ(sim::configFingerprint(sim::loadScenario(dir / "same.toml").task), paper);
  EXPECT_NE(sim::configFingerprint(sim::loadScenario(dir / "changed.toml").task), paper);
}

}  // namespace
}  // namespace funnelfc::test
