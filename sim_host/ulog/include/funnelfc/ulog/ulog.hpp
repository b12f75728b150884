#pragma once
/// @file
/// PX4's ULog file format (docs.px4.io, "ULog File Format", version 1), the writing side: the 16-byte header, the
/// flag bits, formats, info and parameter messages, subscriptions and data. A topic's layout is one table of fields
/// (Format); the format message is written from it and every data payload is checked against its size, so the two
/// cannot disagree. Little endian, as the host is. Host code: the writer buffers in memory and writes a file.

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace funnelfc::ulog {

/// ULog's binary types.
enum class Type : std::uint8_t { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64, Bool, Char };

/// Size in bytes of one element of @p t.
[[nodiscard]] std::size_t sizeOf(Type t);
/// "int8_t", ..., "float", "double", "bool", "char".
[[nodiscard]] const char* typeName(Type t);

/// One field of a format: a type, a name and an array length (1: not an array).
struct Field {
  Type type;
  std::string name;
  std::uint16_t count = 1;
};

/// A message format: its name and fields. The first field must be `uint64_t timestamp`; no nested types.
struct Format {
  std::string name;
  std::vector<Field> fields;
  [[nodiscard]] std::size_t size() const;  ///< payload bytes of one data message
  /// "name:uint64_t timestamp;float[4] q;..." as the format message carries it.
  [[nodiscard]] std::string text() const;
};

/// Message types (the byte after the size).
inline constexpr std::uint8_t kFormatMsg = 'F';
inline constexpr std::uint8_t kInfoMsg = 'I';
inline constexpr std::uint8_t kParameterMsg = 'P';
inline constexpr std::uint8_t kSubscriptionMsg = 'A';
inline constexpr std::uint8_t kDataMsg = 'D';
inline constexpr std::uint8_t kLoggingMsg = 'L';
inline constexpr std::uint8_t kFlagBitsMsg = 'B';
inline constexpr std::size_t kHeaderBytes = 16;
inline constexpr std::size_t kFlagBitsBytes = 40;  ///< compat[8], incompat[8], appended_offsets[3] (uint64)
/// The file magic "ULog" 0x01 0x12 0x35, then the version byte.
inline constexpr std::array<std::uint8_t, 7> kMagic = {0x55, 0x4C, 0x6F, 0x67, 0x01, 0x12, 0x35};
inline constexpr std::uint8_t kVersion = 1;

/// Builds one data payload field by field in a format's order, in a fixed buffer (no allocation: the recorder's
/// thread writes tens of these per control period).
class Payload {
 public:
  static constexpr std::size_t kCapacity = 512;
  template <class T>
  requires std::is_arithmetic_v<T> Payload& put(T value) {
    if (size_ + sizeof(T) <= kCapacity) {
      std::memcpy(bytes_.data() + size_, &value, sizeof(T));
    }
    size_ += sizeof(T);  // past the capacity: bytes() has the wrong size, and the writer refuses it
    return *this;
  }
  template <class T, std::size_t N>
  Payload& put(const std::array<T, N>& values) {
    for (const T& v : values) {
      put(v);
    }
    return *this;
  }
  void clear() { size_ = 0; }
  [[nodiscard]] std::span<const std::uint8_t> bytes() const {
    return size_ <= kCapacity ? std::span<const std::uint8_t>(bytes_.data(), size_) : std::span<const std::uint8_t>();
  }

 private:
  std::array<std::uint8_t, kCapacity> bytes_{};
  std::size_t size_ = 0;
};

/// Writes one ULog file: header and flag bits first, then the definitions (formats, info, parameters), then
/// subscriptions and data. Every call after a failed write does nothing; ok() and failure() tell.
class Writer {
 public:
  /// Opens @p path for writing (created or truncated); failure() says when it could not be opened.
  explicit Writer(const std::string& path);
  /// Writes into memory: memory() holds the file's bytes once close() has flushed them.
  Writer();
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// The header (with @p timestamp_us, the log's start) and the flag bits, all zero.
  void begin(std::uint64_t timestamp_us);
  /// A format message; returns its index in formats() for subscribe().
  std::size_t format(const Format& f);
  /// An info message `char[n] key` = @p value.
  void info(std::string_view key, std::string_view value);
  /// Parameter messages `float name` and `int32_t name`.
  void parameter(std::string_view name, float value);
  void parameter(std::string_view name, std::int32_t value);
  /// A subscription of format @p format_index (instance @p multi_id); returns the msg_id of its data.
  std::uint16_t subscribe(std::size_t format_index, std::uint8_t multi_id = 0);
  /// A data message of subscription @p msg_id; @p payload must be its format's size and its first 8 bytes (the
  /// timestamp) above the subscription's last, else nothing is written and false is returned (refused() counts).
  bool data(std::uint16_t msg_id, std::span<const std::uint8_t> payload);
  /// A logged string (level '0'..'7', as syslog; '6' info).
  void log(char level, std::uint64_t timestamp_us, std::string_view text);
  /// Writes what is buffered and closes the file; false on any I/O error.
  bool close();

  [[nodiscard]] bool ok() const { return error_.empty(); }
  [[nodiscard]] const std::string& failure() const { return error_; }
  [[nodiscard]] std::uint64_t refused() const { return refused_; }
  /// The bytes written so far of a Writer() in memory (all of them after close()).
  [[nodiscard]] const std::vector<std::uint8_t>& memory() const { return memory_; }

 private:
  void message(std::uint8_t type, std::span<const std::uint8_t> body);
  void keyValue(std::uint8_t type, const std::string& key, std::span<const std::uint8_t> value);
  void flush();

  struct Subscription {
    std::size_t size = 0;
    std::uint64_t last_timestamp = 0;
    bool any = false;
  };
  std::FILE* file_ = nullptr;
  bool in_memory_ = false;
  std::vector<std::uint8_t> memory_;
  std::unique_ptr<std::uint8_t[]> buffer_;  // kBufferBytes: a flush's worth and one whole message more
  std::size_t used_ = 0;
  std::vector<Format> formats_;
  std::vector<Subscription> subscriptions_;
  std::string error_;
  std::uint64_t refused_ = 0;
};

}  // namespace funnelfc::ulog
