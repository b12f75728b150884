// CRC-32 of the wire protocol: the IEEE check value, agreement with zlib on random buffers fed whole and in pieces,
// and evaluation at compile time.

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <string_view>
#include <vector>

#include "funnelfc/protocol/crc32.hpp"
#include "protocol_test_support.hpp"

namespace funnelfc::test {
namespace {

constexpr std::uint32_t kCheckValue = 0xCBF43926U;  // CRC-32/ISO-HDLC of "123456789"
constexpr std::uint64_t kSeed = 0x5EED'C3C3'0001ULL;
constexpr std::size_t kRandomBuffers = 2000;
constexpr std::size_t kLongestBuffer = 1500;

constexpr std::array<std::uint8_t, 9> kCheckInput = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};

TEST(Crc32, MatchesTheCheckValueOfTheDigitsOneToNine) {
  EXPECT_EQ(protocol::crc32(kCheckInput.data(), kCheckInput.size()), kCheckValue);
}

TEST(Crc32, IsEvaluatedAtCompileTime) {
  static_assert(protocol::crc32(kCheckInput.data(), kCheckInput.size()) == kCheckValue);
  SUCCEED();
}

TEST(Crc32, OfNothingIsZero) { EXPECT_EQ(protocol::crc32(nullptr, 0), 0U); }

TEST(Crc32, MatchesZlibOnRandomBuffersOfEveryLength) {
  std::mt19937_64 rng(kSeed);
  for (std::size_t k = 0; k < kRandomBuffers; ++k) {
    const std::size_t size = k < kLongestBuffer ? k : rng() % kLongestBuffer;
    std::vector<std::uint8_t> buffer(size);
    for (std::uint8_t& b : buffer) {
      b = randomByte(rng);
    }
    ASSERT_EQ(protocol::crc32(buffer.data(), size), zlibCrc(buffer.data(), size)) << "size " << size;
  }
}

TEST(Crc32, FedInPiecesEqualsFedWhole) {
  // Pieces of odd lengths put the eight-byte steps at every alignment.
  std::mt19937_64 rng(kSeed + 1);
  for (std::size_t k = 0; k < kRandomBuffers / 4; ++k) {
    std::vector<std::uint8_t> buffer(rng() % kLongestBuffer);
    for (std::uint8_t& b : buffer) {
      b = randomByte(rng);
    }
    std::uint32_t state = protocol::kCrc32Init;
    std::size_t done = 0;
    while (done < buffer.size()) {
      const std::size_t piece = std::min<std::size_t>(rng() % 20, buffer.size() - done);
      state = protocol::crc32Update(state, buffer.data() + done, piece);
      done += piece;
    }
    ASSERT_EQ(protocol::crc32Final(state), zlibCrc(buffer.data(), buffer.size()));
  }
}

}  // namespace
}  // namespace funnelfc::test
