#pragma once
/// @file
/// Fixed-size text line for UART output, without printf (newlib's printf family pulls in stdio and malloc).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace funnelfc::app {

/// A line of at most kCapacity characters; what does not fit is cut and marked truncated().
template <std::size_t kCapacity>
class Line {
 public:
  Line& text(std::string_view s) {
    for (const char c : s) {
      put(c);
    }
    return *this;
  }

  Line& u(std::uint64_t v) {
    std::array<char, 20> digits{};
    std::size_t n = 0;
    do {
      digits[n++] = static_cast<char>('0' + v % 10U);
      v /= 10U;
    } while (v != 0U);
    while (n > 0) {
      put(digits[--n]);
    }
    return *this;
  }

  Line& i(std::int64_t v) {
    if (v < 0) {
      put('-');
      return u(static_cast<std::uint64_t>(-(v + 1)) + 1U);
    }
    return u(static_cast<std::uint64_t>(v));
  }

  /// 0x and eight hex digits.
  Line& hex(std::uint32_t v) {
    text("0x");
    for (int shift = 28; shift >= 0; shift -= 4) {
      const auto nibble = (v >> static_cast<unsigned>(shift)) & 0xFU;
      put(static_cast<char>(nibble < 10U ? '0' + nibble : 'a' + nibble - 10U));
    }
    return *this;
  }

  /// @p v with @p decimals digits after the point (at most 6); "nan", "inf", "-inf" as such.
  Line& fixed(float v, unsigned decimals) {
    if (std::isnan(v)) {
      return text("nan");
    }
    if (std::isinf(v)) {
      return text(v > 0.0F ? "inf" : "-inf");
    }
    if (decimals > 6U) {
      decimals = 6U;
    }
    std::uint32_t scale = 1;
    for (unsigned k = 0; k < decimals; ++k) {
      scale *= 10U;
    }
    const bool negative = v < 0.0F;
    const float a = std::fabs(v);
    if (a >= 4e9F) {  // whole part in 32 bits: a float → 64-bit conversion would pull in soft double code
      return text(negative ? "-big" : "big");
    }
    auto whole = static_cast<std::uint32_t>(a);
    auto frac = static_cast<std::uint32_t>((a - static_cast<float>(whole)) * static_cast<float>(scale) + 0.5F);
    if (frac >= scale) {
      ++whole;
      frac -= scale;
    }
    if (negative && (whole != 0U || frac != 0U)) {
      put('-');
    }
    u(whole);
    if (decimals > 0U) {
      put('.');
      for (std::uint32_t div = scale / 10U; div > 0U; div /= 10U) {
        put(static_cast<char>('0' + frac / div % 10U));
      }
    }
    return *this;
  }

  [[nodiscard]] std::string_view view() const { return {buffer_.data(), length_}; }
  [[nodiscard]] bool truncated() const { return truncated_; }

 private:
  void put(char c) {
    if (length_ < kCapacity) {
      buffer_[length_++] = c;
    } else {
      truncated_ = true;
    }
  }

  std::array<char, kCapacity> buffer_{};
  std::size_t length_ = 0;
  bool truncated_ = false;
};

}  // namespace funnelfc::app
