// The images' powf (firmware/app/include/funnelfc/app/fast_powf.hpp) against double precision: within 3 ulp of
// the exact result on the control chain's domain and far beyond it, exact at x = 1, and every special case
// handed to the library's powf.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "funnelfc/app/fast_powf.hpp"

namespace {

int g_fallbacks = 0;
float countingFallback(float x, float y) {
  ++g_fallbacks;
  return std::pow(x, y);
}

float fast(float x, float y) { return funnelfc::app::fastPowf<&countingFallback>(x, y); }

/// Distance from @p got to the exact x^y in units of the float spacing at the exact value.
double ulpError(float x, float y, float got) {
  const double exact = std::pow(static_cast<double>(x), static_cast<double>(y));
  const float near = static_cast<float>(exact);
  const double ulp = static_cast<double>(std::nextafter(std::fabs(near), std::numeric_limits<float>::infinity())) -
                     static_cast<double>(std::fabs(near));
  return std::fabs(static_cast<double>(got) - exact) / ulp;
}

constexpr double kMaxUlp = 3.0;

TEST(FastPowf, TerminalTermOfTheChainIsWithinThreeUlp) {
  // |ξ|^γ with |ξ| from the blend radius ε = 0.02 to the guard's atanh(0.99) ≈ 2.65, γ = 0.7, and the
  // blend's ε^(γ−1), ε^(γ−2).
  double worst = 0.0;
  for (float x = 0.02F; x < 3.0F; x = std::nextafter(x, 4.0F) + 1e-6F) {
    for (const float y : {0.7F, -0.3F, -1.3F, 0.5F, 0.9F}) {
      worst = std::max(worst, ulpError(x, y, fast(x, y)));
    }
  }
  EXPECT_LE(worst, kMaxUlp);
}

TEST(FastPowf, WideRandomDomainIsWithinThreeUlp) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> exponent(-40.0F, 40.0F);
  std::uniform_real_distribution<float> power(-3.0F, 3.0F);
  double worst = 0.0;
  for (int i = 0; i < 2'000'000; ++i) {
    const float x = std::exp2(exponent(rng));
    const float y = power(rng);
    const double exact = std::pow(static_cast<double>(x), static_cast<double>(y));
    if (exact > 1e37 || exact < 1e-37) {
      continue;  // near overflow/underflow: the fallback's business
    }
    worst = std::max(worst, ulpError(x, y, fast(x, y)));
  }
  EXPECT_LE(worst, kMaxUlp);
}

TEST(FastPowf, OneToAnyPowerIsExactlyOne) {
  for (const float y : {0.7F, -2.5F, 100.0F, 1e-8F}) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(fast(1.0F, y)), std::bit_cast<std::uint32_t>(1.0F));
  }
}

TEST(FastPowf, SpecialCasesGoToTheLibrary) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float subnormal = std::numeric_limits<float>::denorm_min();
  const struct {
    float x, y;
  } cases[] = {{0.0F, 0.7F}, {-2.0F, 3.0F}, {-0.0F, 0.5F},     {inf, 0.7F},    {nan, 0.7F},
               {2.0F, nan},  {2.0F, inf},   {subnormal, 0.5F}, {10.0F, 60.0F}, {1e-30F, 5.0F}};
  for (const auto& c : cases) {
    g_fallbacks = 0;
    const float got = fast(c.x, c.y);
    EXPECT_EQ(g_fallbacks, 1) << c.x << "^" << c.y;
    const float want = std::pow(c.x, c.y);
    if (std::isnan(want)) {
      EXPECT_TRUE(std::isnan(got));
    } else {
      EXPECT_EQ(got, want) << c.x << "^" << c.y;
    }
  }
}

}  // namespace
