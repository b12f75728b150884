#pragma once
/// @file
/// What the libFuzzer harnesses share: a scratch folder in memory for the parsers that read a path, a reader of
/// little-endian values from the fuzz input, and the one way a harness reports a broken invariant.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

namespace funnelfc::fuzz {

/// A finding that no sanitizer sees: a broken invariant. Prints one line and aborts, so libFuzzer saves the input.
[[noreturn]] inline void finding(const char* what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

/// A fresh folder under /dev/shm (tmpfs: no disk I/O per input), removed when the process ends normally.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = "/dev/shm/funnelfc-fuzz-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) {
      finding("cannot create a scratch folder under /dev/shm");
    }
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Writes @p bytes to @p file, replacing it.
inline void writeFile(const std::filesystem::path& file, std::span<const std::uint8_t> bytes) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    finding("cannot write a scratch file");
  }
}

/// Copies a file of the source tree (FUNNELFC_SOURCE_DIR) to @p to.
inline void copySourceFile(std::string_view relative, const std::filesystem::path& to) {
  std::filesystem::create_directories(to.parent_path());
  std::filesystem::copy_file(std::filesystem::path(FUNNELFC_SOURCE_DIR) / relative, to,
                             std::filesystem::copy_options::overwrite_existing);
}

/// Little-endian values taken from the front of the fuzz input; zeros once it is used up.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  std::uint64_t uint(std::size_t size) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < size; ++i) {
      v |= static_cast<std::uint64_t>(byte()) << (8U * i);
    }
    return v;
  }
  std::uint8_t u8() { return byte(); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  /// Any float bit pattern: NaN payloads, infinities, subnormals, −0.
  float f32() {
    const std::uint32_t bits = u32();
    float v = 0.0F;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  /// Up to @p size bytes, fewer when the input ends.
  std::span<const std::uint8_t> take(std::size_t size) {
    const std::size_t n = size < left() ? size : left();
    const std::span<const std::uint8_t> out = bytes_.subspan(pos_, n);
    pos_ += n;
    return out;
  }
  [[nodiscard]] std::size_t left() const { return bytes_.size() - pos_; }

 private:
  std::uint8_t byte() { return pos_ < bytes_.size() ? bytes_[pos_++] : std::uint8_t{0}; }

  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

}  // namespace funnelfc::fuzz
