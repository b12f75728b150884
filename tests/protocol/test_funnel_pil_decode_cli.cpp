// funnel-pil-decode from the command line: a capture built from known snapshots (with a corrupt frame, a cut
// frame, garbage and a frame of the wrong direction) decodes into exactly the SITL runner's CSV rows of the intact
// TELEMETRY frames, and the summary reports each rejection. No TELEMETRY frame: exit 1. Bad input: one line on
// stderr, exit 2, no CSV.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../common/cli_tool.hpp"
#include "../sim/scenario_files.hpp"
#include "funnelfc/sim/recorder.hpp"
#include "protocol_test_support.hpp"

namespace funnelfc::test {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr int kDecodedStatus = 0;
constexpr int kNoTelemetryStatus = 1;
constexpr int kBadInputStatus = 2;
constexpr std::uint32_t kPeriods = 50;
constexpr std::uint32_t kFlippedPeriod = 10;  // its TELEMETRY frame has one payload bit flipped
constexpr std::uint32_t kCutPeriod = 20;      // its TELEMETRY frame ends after kCutBytes
constexpr std::size_t kCutBytes = 100;
constexpr std::uint32_t kGarbagePeriod = 30;  // sync-free garbage after its frames
constexpr std::size_t kGarbageBytes = 57;

std::size_t lineCount(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// One period of a short armed flight, with −0 and a NaN payload in places (the CSV prints them as such).
hal::TelemetrySnapshot snapshotOf(std::uint32_t period) {
  const auto k = static_cast<float>(period);
  hal::TelemetrySnapshot s{};
  s.timestamp_us = 1000ULL * period;
  s.step = period;
  s.time_s = 1e-3F * k;
  s.mode = hal::TaskMode::Armed;
  s.sample_timestamp_us = 1000ULL * period;
  s.position_m = {0.01F * k, -0.02F * k, 1.0F + 0.001F * k};
  s.attitude_rad = {1e-4F * k, -2e-4F * k, 0.0F};
  s.reference = {0.0F, 0.0F, 1.0F, 0.0F, 0.0F, 0.0F};
  for (std::size_t c = 0; c < hal::kChannelCount; ++c) {
    s.error[c] = 0.001F * k - 0.0001F * static_cast<float>(c);
    s.delta[c] = 2.0F - 0.01F * k;
    s.xi[c] = 0.5F * s.error[c];
    s.surface[c] = 0.25F * s.error[c];
  }
  s.accel_cmd_m_s2 = {0.1F, -0.1F, 9.81F};
  s.thrust_n = 7.848F + 0.001F * k;
  s.torque_nm = {0.001F, -0.002F, 0.0F};
  s.motors.rotor_speed_rad_s = {700.0F + k, 701.0F + k, 702.0F + k, 703.0F + k};
  s.motors.normalized = {0.5F, 0.5F, 0.5F, 0.5F};
  s.funnel_events = period / 7;
  s.funnel_event_mask = static_cast<std::uint8_t>(period % 3 == 0 ? 1 : 0);
  s.saturated = static_cast<std::uint8_t>(period % 5 == 0 ? 1 : 0);
  if (period == 3) {
    s.position_m[1] = fromBits(kNegativeZero);
    s.xi[4] = fromBits(kQuietNanWithPayload);
  }
  return s;
}

/// What the decoder writes for the plant's truth: a capture holds none.
sim::PlantTruth noTruth() {
  sim::PlantTruth t;
  t.efficiency.fill(std::numeric_limits<float>::quiet_NaN());
  t.disturbance.fill(std::numeric_limits<float>::quiet_NaN());
  return t;
}

std::string csvRow(std::uint32_t period) {
  std::array<char, sim::kMaxCsvRowChars> text{};
  const std::size_t n = sim::formatCsvRow(sim::RecordRow{snapshotOf(period), noTruth()}, text.data(), text.size());
  return {text.data(), n};
}

class FunnelPilDecodeCli : public ::testing::Test {
 protected:
  CliResult run(const std::vector<std::string>& args) const { return runTool(FUNNEL_PIL_DECODE_EXE, args, dir.path()); }
  CliResult decode(const Bytes& capture) {
    writeText(capturePath(), std::string_view(reinterpret_cast<const char*>(capture.data()), capture.size()));
    return run({"--in", capturePath().string(), "--out", csvPath().string()});
  }
  [[nodiscard]] std::filesystem::path capturePath() const { return dir / "uart_capture.bin"; }
  [[nodiscard]] std::filesystem::path csvPath() const { return dir / "telemetry.csv"; }
  [[nodiscard]] bool noCsv() const {
    return !std::filesystem::exists(csvPath()) && !std::filesystem::exists(dir / "telemetry.csv.partial");
  }

  /// SPEC §6 for the command line: status 2, one line on stderr naming the tool, no CSV.
  void expectRefusedOnOneLine(const CliResult& r) const {
    EXPECT_EQ(r.status, kBadInputStatus) << r.err;
    EXPECT_EQ(lineCount(r.err), 1U) << "stderr: [" << r.err << "]";
    EXPECT_THAT(r.err, StartsWith("funnel-pil-decode: "));
    EXPECT_TRUE(noCsv());
  }

  TempDir dir;
};

/// MOTOR and TELEMETRY frames of every period, interleaved as the firmware sends them, with the corruption
/// described at the top; also returns what the decoder should discard.
Bytes firmwareCapture(std::size_t* discarded) {
  std::mt19937_64 rng(0x5EED'C11'0001ULL);
  Bytes capture;
  *discarded = 0;
  for (std::uint32_t p = 1; p <= kPeriods; ++p) {
    const hal::TelemetrySnapshot s = snapshotOf(p);
    append(capture, encoded(protocol::toMotorFrame(s, {p, 0, 0}), p));
    Bytes t = encoded(protocol::toTelemetryFrame(s, 1234), p);
    if (p == kFlippedPeriod) {
      t[protocol::kHeaderBytes + 40] ^= 0x10U;
      *discarded += t.size();
    } else if (p == kCutPeriod) {
      t.resize(kCutBytes);
      *discarded += t.size();
    }
    append(capture, t);
    if (p == kGarbagePeriod) {
      for (std::size_t i = 0; i < kGarbageBytes; ++i) {
        capture.push_back(static_cast<std::uint8_t>(rng() % 0xA0));  // no 0xA5: no sync pattern
      }
      *discarded += kGarbageBytes;
      // A SENSOR frame: the wrong direction for this capture.
      const Bytes sensor = encoded(protocol::SensorFrame{}, p);
      append(capture, sensor);
      *discarded += sensor.size();
    }
  }
  return capture;
}

TEST_F(FunnelPilDecodeCli, CsvHoldsTheRunnersRowsOfEveryIntactTelemetryFrameAndTheSummaryTheRejections) {
  std::size_t discarded = 0;
  const Bytes capture = firmwareCapture(&discarded);
  const CliResult r = decode(capture);
  ASSERT_EQ(r.status, kDecodedStatus) << r.err;
  EXPECT_EQ(r.err, "");

  std::string expected = sim::csvHeader();
  for (std::uint32_t p = 1; p <= kPeriods; ++p) {
    if (p != kFlippedPeriod && p != kCutPeriod) {
      expected += csvRow(p);
    }
  }
  EXPECT_EQ(readText(csvPath()), expected);
  EXPECT_FALSE(std::filesystem::exists(dir / "telemetry.csv.partial"));

  EXPECT_EQ(lineCount(r.out), 1U) << r.out;
  EXPECT_THAT(r.out,
              AllOf(StartsWith("funnel-pil-decode: 48 telemetry rows (0 answers without a step skipped), 50 motor "
                               "frames;"),
                    HasSubstr("frames ok 98,"),
                    HasSubstr("rejected 3 (crc 1, version 0, type 1, length 0, "
                              "truncated 1)"),
                    HasSubstr("out of order 2 (duplicate 0, reordered 0, gap 2, missing 2)"),
                    HasSubstr("bytes discarded " + std::to_string(discarded) + "\n")));
}

TEST_F(FunnelPilDecodeCli, TheWireCarriesNoPlantTruthSoTheTruthColumnsAreNan) {
  // GIVEN one step's MOTOR and TELEMETRY frames
  Bytes capture;
  append(capture, encoded(protocol::toMotorFrame(snapshotOf(1), {}), 1));
  append(capture, encoded(protocol::toTelemetryFrame(snapshotOf(1), 0), 1));
  // WHEN decoded
  const CliResult r = decode(capture);
  ASSERT_EQ(r.status, kDecodedStatus) << r.err;
  // THEN rho1..rho4 are nan (the host's own telemetry.csv of the run has them)
  const std::string text = readText(csvPath());
  const std::size_t eol = text.find('\n');
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) {
      out.push_back(cell);
    }
    return out;
  };
  const std::vector<std::string> header = cells(text.substr(0, eol));
  const std::vector<std::string> row = cells(text.substr(eol + 1, text.find('\n', eol + 1) - eol - 1));
  ASSERT_EQ(header.size(), row.size());
  std::size_t truth_columns = 0;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i].rfind("rho", 0) == 0) {
      EXPECT_EQ(row[i], "nan") << header[i];
      ++truth_columns;
    }
  }
  EXPECT_EQ(truth_columns, 4U);
}

/// The plant's truth the host had in period @p period: a rotor fault from period 26 on.
sim::PlantTruth hostTruth(std::uint32_t period) {
  sim::PlantTruth t;
  t.efficiency = {1.0F, period > 25 ? 0.7F : 1.0F, 1.0F, 1.0F};
  return t;
}

TEST_F(FunnelPilDecodeCli, WithTheRunsOwnCsvTheDecodedRowsTakeTheHostsTruthOfTheSameStep) {
  // GIVEN the host's telemetry.csv of the run (with its truth) and the firmware's capture
  std::string host_csv = sim::csvHeader();
  for (std::uint32_t p = 1; p <= kPeriods; ++p) {
    std::array<char, sim::kMaxCsvRowChars> text{};
    host_csv += std::string(text.data(),
                            sim::formatCsvRow(sim::RecordRow{snapshotOf(p), hostTruth(p)}, text.data(), text.size()));
  }
  writeText(dir / "host.csv", host_csv);
  std::size_t discarded = 0;
  writeText(capturePath(), [&] {
    const Bytes capture = firmwareCapture(&discarded);
    return std::string(reinterpret_cast<const char*>(capture.data()), capture.size());
  }());
  // WHEN decoded with --truth
  const CliResult r =
      run({"--in", capturePath().string(), "--out", csvPath().string(), "--truth", (dir / "host.csv").string()});
  ASSERT_EQ(r.status, kDecodedStatus) << r.err;
  // THEN every intact frame's row is the host's row, truth included, and the summary says so
  std::string expected = sim::csvHeader();
  for (std::uint32_t p = 1; p <= kPeriods; ++p) {
    if (p != kFlippedPeriod && p != kCutPeriod) {
      std::array<char, sim::kMaxCsvRowChars> text{};
      expected += std::string(text.data(),
                              sim::formatCsvRow(sim::RecordRow{snapshotOf(p), hostTruth(p)}, text.data(), text.size()));
    }
  }
  EXPECT_EQ(readText(csvPath()), expected);
  EXPECT_THAT(r.out, HasSubstr("plant truth of 48 of 48 rows from "));
}

TEST_F(FunnelPilDecodeCli, ATruthFileThatIsNoTelemetryCsvIsRefusedWithOneLine) {
  writeText(dir / "not_a_run.csv", "a,b,c\n1,2,3\n");
  writeText(capturePath(), "");
  const CliResult r =
      run({"--in", capturePath().string(), "--out", csvPath().string(), "--truth", (dir / "not_a_run.csv").string()});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--truth"));
}

TEST_F(FunnelPilDecodeCli, CaptureWithoutTelemetryFramesExitsOneAndWritesNothing) {
  Bytes capture;
  for (std::uint32_t p = 1; p <= 5; ++p) {
    append(capture, encoded(protocol::toMotorFrame(snapshotOf(p), {}), p));
  }
  capture.push_back(0x00);
  const CliResult r = decode(capture);
  EXPECT_EQ(r.status, kNoTelemetryStatus) << r.err;
  EXPECT_FALSE(std::filesystem::exists(csvPath()));
  EXPECT_THAT(r.err, HasSubstr("not written"));
  EXPECT_THAT(r.out, AllOf(StartsWith("funnel-pil-decode: 0 telemetry rows (0 answers without a step skipped), 5 "
                                      "motor frames;"),
                           HasSubstr("bytes discarded 1\n")));
}

TEST_F(FunnelPilDecodeCli, TheBootHelloAndTheArmAnswerGiveNoRowsAsInSitl) {
  // GIVEN the image's hello (sequence 0), its answer to ARM (sequence 1), then two steps
  Bytes capture;
  const auto telemetry = [](std::uint32_t p, protocol::AnswerKind kind) {
    protocol::TelemetryFrame t = protocol::toTelemetryFrame(snapshotOf(p), 0);
    t.answer = kind;
    return t;
  };
  append(capture, encoded(protocol::toMotorFrame(snapshotOf(0), {}), 0));
  append(capture, encoded(telemetry(0, protocol::AnswerKind::Hello), 0));
  append(capture, encoded(protocol::toMotorFrame(snapshotOf(1), {}), 1));
  append(capture, encoded(telemetry(1, protocol::AnswerKind::Armed), 1));
  for (std::uint32_t p = 2; p <= 3; ++p) {
    append(capture, encoded(protocol::toMotorFrame(snapshotOf(p), {}), p));
    append(capture, encoded(telemetry(p, protocol::AnswerKind::Step), p));
  }
  // WHEN decoded THEN only the steps are rows, and the others are counted
  const CliResult r = decode(capture);
  ASSERT_EQ(r.status, kDecodedStatus) << r.err;
  EXPECT_EQ(readText(csvPath()), sim::csvHeader() + csvRow(2) + csvRow(3));
  EXPECT_THAT(r.out, StartsWith("funnel-pil-decode: 2 telemetry rows (2 answers without a step skipped), 4 motor "
                                "frames;"));
}

TEST_F(FunnelPilDecodeCli, AFrameWhoseModeIsOutsideItsEnumerationIsSkippedAndCounted) {
  // GIVEN two well-framed TELEMETRY frames, the first with mode 7 (there are three modes) and the second sound
  Bytes capture;
  protocol::TelemetryFrame bad = protocol::toTelemetryFrame(snapshotOf(2), 0);
  bad.snapshot.mode = static_cast<hal::TaskMode>(7);
  append(capture, encoded(bad, 2));
  append(capture, encoded(protocol::toTelemetryFrame(snapshotOf(3), 0), 3));
  // WHEN decoded THEN only the sound one is a row, and the other is reported
  const CliResult r = decode(capture);
  ASSERT_EQ(r.status, kDecodedStatus) << r.err;
  EXPECT_EQ(readText(csvPath()), sim::csvHeader() + csvRow(3));
  EXPECT_THAT(r.out, HasSubstr("1 frames skipped: a mode, failsafe reason or answer kind outside its enumeration"));
}

TEST_F(FunnelPilDecodeCli, EmptyCaptureExitsOne) {
  const CliResult r = decode({});
  EXPECT_EQ(r.status, kNoTelemetryStatus) << r.err;
  EXPECT_FALSE(std::filesystem::exists(csvPath()));
}

TEST_F(FunnelPilDecodeCli, ACaptureWithoutTelemetryLeavesAnEarlierCsvAsItWas) {
  // GIVEN an earlier decoded CSV at --out
  writeText(csvPath(), "an earlier decoding\n");
  Bytes capture;
  append(capture, encoded(protocol::toMotorFrame(snapshotOf(1), {}), 1));
  writeText(capturePath(), std::string_view(reinterpret_cast<const char*>(capture.data()), capture.size()));
  // WHEN a capture without TELEMETRY frames is decoded over it, even with --force
  const CliResult r = run({"--in", capturePath().string(), "--out", csvPath().string(), "--force"});
  // THEN it exits 1 and the earlier file is untouched (no header-only CSV in its place)
  EXPECT_EQ(r.status, kNoTelemetryStatus) << r.err;
  EXPECT_EQ(readText(csvPath()), "an earlier decoding\n");
  EXPECT_FALSE(std::filesystem::exists(csvPath().string() + ".partial"));
}

TEST_F(FunnelPilDecodeCli, AnExistingOutputNeedsForce) {
  writeText(csvPath(), "an earlier decoding\n");
  writeText(capturePath(), "");
  const CliResult r = run({"--in", capturePath().string(), "--out", csvPath().string()});
  EXPECT_EQ(r.status, kBadInputStatus);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("--out"), HasSubstr("--force")));
  EXPECT_EQ(readText(csvPath()), "an earlier decoding\n");
}

TEST_F(FunnelPilDecodeCli, AnEndlessInputIsRefusedAtOnce) {
  // /dev/zero never ends: it is no capture file, and the decoder must not read it for ever
  const CliResult r = run({"--in", "/dev/zero", "--out", csvPath().string()});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--in '/dev/zero'"), HasSubstr("not a regular file")));
  EXPECT_FALSE(std::filesystem::exists(csvPath()));
}

TEST_F(FunnelPilDecodeCli, MissingCaptureIsRefusedWithStatusTwoAndOneLine) {
  const std::string missing = (dir / "no_such_capture.bin").string();
  const CliResult r = run({"--in", missing, "--out", csvPath().string()});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--in '" + missing + "'"), HasSubstr("cannot open for reading"),
                           HasSubstr("expected a readable capture file")));
}

TEST_F(FunnelPilDecodeCli, DirectoryAsCaptureIsRefusedWithStatusTwoAndOneLine) {
  const CliResult r = run({"--in", dir.path().string(), "--out", csvPath().string()});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--in '"), HasSubstr("is a directory")));
}

TEST_F(FunnelPilDecodeCli, UnwritableOutputIsRefusedWithStatusTwoAndOneLine) {
  writeText(capturePath(), "");
  writeText(dir / "a_file", "not a folder\n");
  const std::string out = (dir / "a_file" / "telemetry.csv").string();
  const CliResult r = run({"--in", capturePath().string(), "--out", out});
  EXPECT_EQ(r.status, kBadInputStatus);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(
      r.err, AllOf(StartsWith("funnel-pil-decode: --out: '" + out + "' cannot be made"), HasSubstr("is not a folder")));
}

TEST_F(FunnelPilDecodeCli, OutputOverTheCaptureIsRefusedAndTheCaptureKept) {
  const std::string capture = "not a capture";
  writeText(capturePath(), capture);
  const CliResult r = run({"--in", capturePath().string(), "--out", capturePath().string()});
  EXPECT_EQ(r.status, kBadInputStatus);
  EXPECT_EQ(lineCount(r.err), 1U) << r.err;
  EXPECT_THAT(r.err, AllOf(StartsWith("funnel-pil-decode: --out '"), HasSubstr("is the capture itself")));
  EXPECT_EQ(readText(capturePath()), capture);
}

TEST_F(FunnelPilDecodeCli, UnknownFlagIsRefusedWithStatusTwoAndOneLine) {
  writeText(capturePath(), "");
  const CliResult r = run({"--in", capturePath().string(), "--out", csvPath().string(), "--baud", "115200"});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--baud"), HasSubstr("(see --help)")));
}

TEST_F(FunnelPilDecodeCli, MissingOutputFlagIsRefusedWithStatusTwoAndOneLine) {
  writeText(capturePath(), "");
  const CliResult r = run({"--in", capturePath().string()});
  expectRefusedOnOneLine(r);
  EXPECT_THAT(r.err, HasSubstr("--out"));
}

TEST_F(FunnelPilDecodeCli, HelpStatesTheExitStatus) {
  const CliResult r = run({"--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, AllOf(HasSubstr("--in"), HasSubstr("--out"), HasSubstr("Exit status: 0"),
                           HasSubstr("1 no valid TELEMETRY frame"), HasSubstr("2 bad input")));
}

}  // namespace
}  // namespace funnelfc::test
