// The ULog writer and reader (sim_host/ulog) and the flight log's frame conversions (flight_ulog.hpp): a file
// written and read back keeps every rule; the writer refuses payloads of the wrong size and timestamps that do not
// rise; the reader refuses truncated and corrupt files, nested types, a first message that is not the flag bits
// and missing info, with one line naming the byte; NED/FRD conversions on known attitudes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "../sim/scenario_files.hpp"
#include "funnelfc/sim/flight_ulog.hpp"
#include "funnelfc/ulog/reader.hpp"
#include "funnelfc/ulog/ulog.hpp"

namespace funnelfc::test {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

ulog::Format sample() {
  return {"sample", {{ulog::Type::U64, "timestamp"}, {ulog::Type::F32, "v", 3}, {ulog::Type::U8, "flag"}}};
}

std::vector<std::uint8_t> bytesOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A small valid file: two instances of one format, three samples each, info and parameters.
std::vector<std::uint8_t> validFile(const fs::path& path) {
  ulog::Writer w(path.string());
  w.begin(1000);
  const std::size_t f = w.format(sample());
  w.info("sys_name", "funnelfc");
  w.info("ver_sw", "1");
  w.info("ver_hw", "SITL");
  w.parameter("FFC_X_KS", 2.5F);
  w.parameter("FFC_RATE_HZ", std::int32_t{1000});
  const std::uint16_t a = w.subscribe(f, 0);
  const std::uint16_t b = w.subscribe(f, 1);
  for (std::uint64_t t = 1; t <= 3; ++t) {
    ulog::Payload p;
    p.put(t * 1000).put(std::array<float, 3>{1.0F, 2.0F, static_cast<float>(t)}).put(std::uint8_t{1});
    EXPECT_TRUE(w.data(a, p.bytes()));
    EXPECT_TRUE(w.data(b, p.bytes()));
  }
  w.log('6', 3000, "done");
  EXPECT_TRUE(w.close()) << w.failure();
  return bytesOf(path);
}

std::string refusal(const std::vector<std::uint8_t>& bytes) {
  try {
    (void)ulog::parse(bytes);
  } catch (const ulog::FormatError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  }
  ADD_FAILURE() << "accepted";
  return {};
}

TEST(Ulog, AWrittenFileReadsBackWithItsDefinitionsAndData) {
  TempDir dir;
  const std::vector<std::uint8_t> bytes = validFile(dir.path() / "a.ulg");
  ASSERT_GE(bytes.size(), 16U + 43U);
  EXPECT_EQ(std::memcmp(bytes.data(), "ULog\x01\x12\x35\x01", 8), 0);
  // the flag bits right after the header: 40 bytes, type 'B'
  EXPECT_EQ(bytes[16] | (bytes[17] << 8), 40);
  EXPECT_EQ(bytes[18], 'B');
  const ulog::Log log = ulog::parse(bytes);
  EXPECT_EQ(log.start_us, 1000U);
  EXPECT_EQ(log.info.at("sys_name"), "funnelfc");
  EXPECT_EQ(std::get<float>(log.parameters.at("FFC_X_KS")), 2.5F);
  EXPECT_EQ(std::get<std::int32_t>(log.parameters.at("FFC_RATE_HZ")), 1000);
  ASSERT_EQ(log.topics.size(), 2U);
  const ulog::Topic& second = log.topics.at(1);
  EXPECT_EQ(second.multi_id, 1);
  ASSERT_EQ(second.samples.size(), 3U);
  EXPECT_EQ(second.format->text(), "sample:uint64_t timestamp;float[3] v;uint8_t flag;");
  EXPECT_EQ(second.samples[2].size(), 21U);
  EXPECT_DOUBLE_EQ(ulog::fieldValue(*second.format, 1, 2, second.samples[2]), 3.0);
  EXPECT_EQ(log.logged_strings, 1U);
  EXPECT_EQ(log.span(), (std::pair<std::uint64_t, std::uint64_t>{1000, 3000}));
}

TEST(Ulog, TheWriterRefusesAPayloadOfAnotherSizeAndATimestampThatDoesNotRise) {
  TempDir dir;
  ulog::Writer w((dir.path() / "b.ulg").string());
  w.begin(0);
  const std::uint16_t id = w.subscribe(w.format(sample()));
  ulog::Payload p;
  p.put(std::uint64_t{5}).put(std::array<float, 3>{}).put(std::uint8_t{0});
  EXPECT_TRUE(w.data(id, p.bytes()));
  EXPECT_FALSE(w.data(id, p.bytes()));  // the same timestamp
  ulog::Payload longer;
  longer.put(std::uint64_t{6}).put(std::array<float, 3>{}).put(std::uint16_t{0});
  EXPECT_FALSE(w.data(id, longer.bytes()));
  EXPECT_FALSE(w.data(static_cast<std::uint16_t>(id + 1), p.bytes()));  // not subscribed
  EXPECT_EQ(w.refused(), 3U);
}

TEST(Ulog, AFileThatCannotBeOpenedIsAFailureNotACrash) {
  ulog::Writer w("/nonexistent/dir/x.ulg");
  w.begin(0);
  (void)w.format(sample());
  EXPECT_FALSE(w.close());
  EXPECT_THAT(w.failure(), HasSubstr("/nonexistent/dir/x.ulg"));
}

TEST(Ulog, TruncatedFilesAreRefusedAtEveryLength) {
  TempDir dir;
  const std::vector<std::uint8_t> bytes = validFile(dir.path() / "c.ulg");
  // every cut that does not fall between two messages is refused; cuts between messages leave a shorter valid
  // file only once the definitions and a subscription are in
  std::size_t refused = 0;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    try {
      (void)ulog::parse(cut);
    } catch (const ulog::FormatError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, bytes.size() * 9 / 10);
  EXPECT_THAT(refusal({bytes.begin(), bytes.begin() + 10}), HasSubstr("truncated"));
  EXPECT_THAT(refusal({bytes.begin(), bytes.end() - 1}), HasSubstr("truncated"));
}

TEST(Ulog, CorruptFilesAreRefusedNamingTheRule) {
  TempDir dir;
  const std::vector<std::uint8_t> good = validFile(dir.path() / "d.ulg");
  std::vector<std::uint8_t> b = good;
  b[0] = 'X';
  EXPECT_THAT(refusal(b), HasSubstr("magic"));
  b = good;
  b[18] = 'F';  // the first message is not the flag bits
  EXPECT_THAT(refusal(b), HasSubstr("flag bits"));
  b = good;
  b[16] = 39;  // flag bits of 39 bytes: the next message is misread
  EXPECT_THAT(refusal(b), HasSubstr("byte 16"));
  b = good;
  b[16 + 3 + 8] = 1;  // an incompatible flag
  EXPECT_THAT(refusal(b), HasSubstr("incompatible"));
  // a data message whose msg_id is not subscribed
  std::size_t pos = 16;
  while (pos < good.size() && good[pos + 2] != 'D') {
    pos += 3U + (good[pos] | (good[pos + 1] << 8U));
  }
  ASSERT_LT(pos, good.size());
  b = good;
  b[pos + 3] = 9;
  EXPECT_THAT(refusal(b), HasSubstr("not subscribed"));
  b = good;
  b[pos + 2] = 'Z';
  EXPECT_THAT(refusal(b), HasSubstr("unknown message type"));
}

/// A file whose definitions are written by hand, to break one rule each.
std::vector<std::uint8_t> handMade(const std::string& format_text, bool with_info) {
  std::vector<std::uint8_t> b = {0x55, 0x4C, 0x6F, 0x67, 0x01, 0x12, 0x35, 0x01, 0, 0, 0, 0, 0, 0, 0, 0};
  b.insert(b.end(), {40, 0, 'B'});
  b.insert(b.end(), 40, 0);
  b.push_back(static_cast<std::uint8_t>(format_text.size()));
  b.push_back(0);
  b.push_back('F');
  b.insert(b.end(), format_text.begin(), format_text.end());
  if (with_info) {
    for (const std::string key : {"char[1] sys_name", "char[1] ver_sw", "char[1] ver_hw"}) {
      b.push_back(static_cast<std::uint8_t>(key.size() + 2));
      b.push_back(0);
      b.push_back('I');
      b.push_back(static_cast<std::uint8_t>(key.size()));
      b.insert(b.end(), key.begin(), key.end());
      b.push_back('x');
    }
  }
  return b;
}

TEST(Ulog, FormatsMustStartWithTheTimestampAndHoldBasicTypesOnly) {
  EXPECT_THAT(refusal(handMade("a:float x;", true)), HasSubstr("uint64_t timestamp"));
  EXPECT_THAT(refusal(handMade("a:uint64_t timestamp;other_topic nested;", true)), HasSubstr("basic type"));
  EXPECT_THAT(refusal(handMade("a:uint64_t timestamp;float[0] x;", true)), HasSubstr("basic type"));
  EXPECT_THAT(refusal(handMade("a:uint64_t timestamp;float x", true)), HasSubstr("';'"));
  EXPECT_THAT(refusal(handMade("a:uint64_t timestamp;", false)), HasSubstr("sys_name"));
  EXPECT_THAT(refusal(handMade("a:uint64_t timestamp;", true)), HasSubstr("no subscription"));
}

TEST(FlightUlogFrames, PositionsAndRatesGoToNedAndTheQuaternionIsFrdInNed) {
  EXPECT_EQ(sim::toNed({1.0F, 2.0F, 3.0F}), (std::array<float, 3>{1.0F, -2.0F, -3.0F}));
  // level, heading along funnelfc's x: identity in NED
  const std::array<float, 4> level = sim::nedQuaternion({0.0F, 0.0F, 0.0F});
  EXPECT_FLOAT_EQ(level[0], 1.0F);
  EXPECT_FLOAT_EQ(level[3], 0.0F);
  // yaw +90° in funnelfc (z up, towards +y) is −90° in NED (z down): q = (cos 45°, 0, 0, −sin 45°)
  const std::array<float, 4> yaw = sim::nedQuaternion({0.0F, 0.0F, static_cast<float>(M_PI / 2.0)});
  EXPECT_NEAR(yaw[0], std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(yaw[3], -std::sqrt(0.5), 1e-6);
  // roll, pitch, yaw together: the quaternion gives back (φ, −θ, −ψ) as PX4's ZYX Euler angles
  const std::array<float, 3> e = {0.3F, -0.2F, 2.5F};
  const std::array<float, 4> q = sim::nedQuaternion(e);
  const double roll = std::atan2(2.0 * (q[0] * q[1] + q[2] * q[3]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
  const double pitch = std::asin(2.0 * (q[0] * q[2] - q[3] * q[1]));
  const double heading = std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
  EXPECT_NEAR(roll, 0.3, 1e-6);
  EXPECT_NEAR(pitch, 0.2, 1e-6);
  EXPECT_NEAR(heading, -2.5, 1e-6);
  EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-6);
  // body rates: a pure yaw rate of a level vehicle is r; with roll it splits into q and r
  EXPECT_EQ(sim::bodyRates({0.0F, 0.0F, 0.0F}, {0.0F, 0.0F, 1.0F}), (std::array<float, 3>{0.0F, 0.0F, 1.0F}));
  const std::array<float, 3> w = sim::bodyRates({0.5F, 0.0F, 0.0F}, {0.0F, 0.0F, 1.0F});
  EXPECT_NEAR(w[1], std::sin(0.5), 1e-6);
  EXPECT_NEAR(w[2], std::cos(0.5), 1e-6);
  // NaN in, NaN out: no conversion hides a bad estimate
  EXPECT_TRUE(std::isnan(sim::nedQuaternion({std::numeric_limits<float>::quiet_NaN(), 0.0F, 0.0F})[0]));
}

TEST(FlightUlogFrames, ParametersArePx4StyleNamesOfAtMost16Characters) {
  const sim::FlightUlogInfo info = sim::flightUlogInfo(task::TaskConfig{}, "paper", "SITL");
  EXPECT_GT(info.float_parameters.size(), 80U);
  std::set<std::string> names;
  for (const auto& [name, value] : info.float_parameters) {
    EXPECT_LE(name.size(), 16U) << name;
    EXPECT_TRUE(names.insert(name).second) << name;
    EXPECT_TRUE(std::isfinite(value)) << name;
  }
  for (const auto& [name, value] : info.int_parameters) {
    EXPECT_LE(name.size(), 16U) << name;
    EXPECT_TRUE(names.insert(name).second) << name;
  }
  EXPECT_TRUE(names.count("FFC_PITCH_ALPHA") == 1 && names.count("FFC_RATE_HZ") == 1 && names.count("MC_ROLL_P") == 1);
}

}  // namespace
}  // namespace funnelfc::test
