// telemetry.csv text: formatFloat's precision and shapes, and the stream formatter that reuses unchanged cells.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

#include "funnelfc/sim/recorder.hpp"

namespace {

using funnelfc::sim::CsvRowFormatter;
using funnelfc::sim::formatCsvRow;
using funnelfc::sim::formatFloat;
using funnelfc::sim::kMaxCsvRowChars;
using funnelfc::sim::RecordRow;

constexpr double kMaxRelativeError = 5e-8;  // 8 significant digits

std::string text(float v) {
  char buffer[32];
  return {buffer, formatFloat(buffer, v)};
}

std::string row(CsvRowFormatter& csv, const RecordRow& r) {
  std::string out(kMaxCsvRowChars, '\0');
  out.resize(csv.format(r, out.data(), out.size()));
  return out;
}

std::string rowAlone(const RecordRow& r) {
  std::string out(kMaxCsvRowChars, '\0');
  out.resize(formatCsvRow(r, out.data(), out.size()));
  return out;
}

TEST(FormatFloat, ReadsBackWithinEightSignificantDigitsAcrossAllExponents) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> bits;
  int checked = 0;
  while (checked < 200000) {
    const float v = std::bit_cast<float>(bits(rng));
    if (!std::isfinite(v) || v == 0.0F || std::fpclassify(v) == FP_SUBNORMAL) {
      continue;
    }
    const std::string s = text(v);
    const double back = std::strtod(s.c_str(), nullptr);
    ASSERT_LE(std::fabs(back - static_cast<double>(v)), kMaxRelativeError * std::fabs(static_cast<double>(v)))
        << s << " for " << v;
    ++checked;
  }
}

TEST(FormatFloat, WritesShortFixedAndScientificShapes) {
  EXPECT_EQ(text(1400.0F), "1400");
  EXPECT_EQ(text(0.5F), "0.5");
  EXPECT_EQ(text(-0.25F), "-0.25");
  EXPECT_EQ(text(0.00125F), "0.00125");
  EXPECT_EQ(text(1.25e-7F), "1.25e-7");
  EXPECT_EQ(text(1099511627776.0F), "1.0995116e12");  // 2^40
  EXPECT_EQ(text(1.0F), "1");
  EXPECT_EQ(text(99999999.0F), "1e8");  // rounding carries into a ninth digit
}

TEST(FormatFloat, WritesZeroNanAndInfinitiesAsSuch) {
  EXPECT_EQ(text(0.0F), "0");
  EXPECT_EQ(text(-0.0F), "-0");
  EXPECT_EQ(text(std::numeric_limits<float>::quiet_NaN()), "nan");
  EXPECT_EQ(text(std::numeric_limits<float>::infinity()), "inf");
  EXPECT_EQ(text(-std::numeric_limits<float>::infinity()), "-inf");
}

TEST(CsvRowFormatter, StreamTextEqualsEachRowFormattedAlone) {
  // GIVEN rows where some cells change from row to row and others hold still, as in a run
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> value(-2.0F, 2.0F);
  std::bernoulli_distribution change(0.5);
  RecordRow r{};
  CsvRowFormatter csv;
  for (int k = 0; k < 2000; ++k) {
    r.snapshot.time_s = 0.001F * static_cast<float>(k);
    for (float& e : r.snapshot.error) {
      if (change(rng)) {
        e = value(rng);
      }
    }
    if (change(rng)) {
      r.snapshot.delta[2] = -r.snapshot.delta[2];  // 0 → −0 → 0: equal values, different bits
    }
    if (change(rng)) {
      r.snapshot.funnel_events += 1;
    }
    r.snapshot.motors.normalized[1] = change(rng) ? std::numeric_limits<float>::quiet_NaN() : 0.5F;
    r.snapshot.mode = change(rng) ? funnelfc::hal::TaskMode::Armed : funnelfc::hal::TaskMode::Failsafe;
    // WHEN formatted by one stream formatter THEN the text is that of the row formatted on its own
    ASSERT_EQ(row(csv, r), rowAlone(r)) << "row " << k;
  }
}

TEST(CsvRowFormatter, RefusesABufferBelowTheMaximumRowLength) {
  CsvRowFormatter csv;
  std::string out(kMaxCsvRowChars - 1, '\0');
  EXPECT_EQ(csv.format(RecordRow{}, out.data(), out.size()), 0U);
  // and the refused row leaves no trace in the next one
  const RecordRow r{};
  EXPECT_EQ(row(csv, r), rowAlone(r));
}

}  // namespace
