#pragma once
/// @file
/// 64-bit FNV-1a over 64-bit words, the hash of configFingerprint() and of the flight log's records
/// (hashRecords()). Here, in funnelfc_config, because funnelfc_recording links it.

#include <cstddef>
#include <cstdint>

namespace funnelfc::sim::detail {

inline constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
inline constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

/// FNV-1a over 64-bit little-endian words (then the remaining bytes one by one): a multiplication per word rather
/// than per byte.
inline std::uint64_t fnvUpdate(std::uint64_t state, const std::uint8_t* bytes, std::size_t size) {
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    std::uint64_t word = 0;
    for (std::size_t b = 0; b < 8; ++b) {
      word |= static_cast<std::uint64_t>(bytes[i + b]) << (8U * b);
    }
    state = (state ^ word) * kFnvPrime;
  }
  for (; i < size; ++i) {
    state = (state ^ bytes[i]) * kFnvPrime;
  }
  return state;
}

}  // namespace funnelfc::sim::detail
