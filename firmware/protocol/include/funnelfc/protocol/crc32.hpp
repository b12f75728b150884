#pragma once
/// @file
/// CRC-32 (IEEE 802.3: reflected polynomial 0xEDB88320, initial value and final xor 0xFFFFFFFF), the CRC of
/// zlib, Ethernet and PNG. Slice-by-8: eight 1 KiB tables built at compile time (8 KiB of flash on target), eight
/// bytes per step, no heap. Used by the PIL wire protocol on both sides and by the host's flight log.

#include <array>
#include <cstddef>
#include <cstdint>

namespace funnelfc::protocol {

namespace detail {

using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;

consteval CrcTables makeCrcTables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256U; ++i) {
    std::uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) {
      c = (c & 1U) != 0U ? (c >> 1U) ^ 0xEDB88320U : c >> 1U;
    }
    t[0][i] = c;
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (std::size_t i = 0; i < 256U; ++i) {
      const std::uint32_t prev = t[k - 1][i];
      t[k][i] = (prev >> 8U) ^ t[0][prev & 0xFFU];
    }
  }
  return t;
}

inline constexpr CrcTables kCrcTables = makeCrcTables();

}  // namespace detail

/// Running CRC-32: start from kCrc32Init, feed bytes with crc32Update(), finish with crc32Final().
inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFU;

/// Feeds @p size bytes at @p bytes into the running state @p state. Byte order of the input words is
/// explicit (little-endian assembly), so the result is the same on every host and target.
constexpr std::uint32_t crc32Update(std::uint32_t state, const std::uint8_t* bytes, std::size_t size) {
  const auto& t = detail::kCrcTables;
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    const std::uint32_t lo =
        state ^ (static_cast<std::uint32_t>(bytes[i]) | static_cast<std::uint32_t>(bytes[i + 1]) << 8U |
                 static_cast<std::uint32_t>(bytes[i + 2]) << 16U | static_cast<std::uint32_t>(bytes[i + 3]) << 24U);
    state = t[7][lo & 0xFFU] ^ t[6][(lo >> 8U) & 0xFFU] ^ t[5][(lo >> 16U) & 0xFFU] ^ t[4][lo >> 24U] ^
            t[3][bytes[i + 4]] ^ t[2][bytes[i + 5]] ^ t[1][bytes[i + 6]] ^ t[0][bytes[i + 7]];
  }
  for (; i < size; ++i) {
    state = (state >> 8U) ^ t[0][(state ^ bytes[i]) & 0xFFU];
  }
  return state;
}

constexpr std::uint32_t crc32Final(std::uint32_t state) { return state ^ 0xFFFFFFFFU; }

/// CRC-32 of @p size bytes at @p bytes.
constexpr std::uint32_t crc32(const std::uint8_t* bytes, std::size_t size) {
  return crc32Final(crc32Update(kCrc32Init, bytes, size));
}

}  // namespace funnelfc::protocol
