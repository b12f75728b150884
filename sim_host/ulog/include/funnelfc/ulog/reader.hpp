#pragma once
/// @file
/// PX4's ULog format, the reading side: a whole file parsed into its definitions and data, and the checks
/// funnel-log applies (the rules of docs/ulog.md). A file that breaks a rule, is truncated or corrupt is refused
/// with one line naming the byte offset and the rule.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "funnelfc/ulog/ulog.hpp"

namespace funnelfc::ulog {

/// A file that is not a valid ULog (one line).
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One subscription and its data.
struct Topic {
  std::string name;           ///< the format's name
  std::uint8_t multi_id = 0;  ///< the instance
  const Format* format = nullptr;
  std::size_t count = 0;                           ///< data messages in the file
  std::vector<std::vector<std::uint8_t>> samples;  ///< payloads in file order (empty for a topic not kept)
  std::vector<std::size_t> offsets;                ///< the byte offset of each kept sample's message
};

/// A parsed file. Its topics point into its formats: it moves, it does not copy.
struct Log {
  Log() = default;
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;
  Log(Log&&) = default;
  Log& operator=(Log&&) = default;
  ~Log() = default;

  std::uint64_t start_us = 0;  ///< the header's timestamp
  std::map<std::string, Format> formats;
  std::map<std::string, std::string> info;  ///< key name → value (char[] values as text)
  std::map<std::string, std::variant<float, std::int32_t>> parameters;
  std::map<std::uint16_t, Topic> topics;  ///< by msg_id
  std::size_t messages = 0;
  std::size_t logged_strings = 0;

  /// The first and last data timestamps [µs] (nullopt without data).
  [[nodiscard]] std::optional<std::pair<std::uint64_t, std::uint64_t>> span() const;
};

/// Which topics parse() keeps the samples of (by format name); the others' data is checked and counted only.
using KeepTopic = std::function<bool(const std::string& name)>;

/// Parses @p bytes, checking every rule as it goes; throws FormatError with one line at the first break. Every
/// topic's samples are kept, or those @p keep says yes to.
[[nodiscard]] Log parse(std::span<const std::uint8_t> bytes, const KeepTopic& keep = {});
/// Reads and parses @p file; throws FormatError (also when it cannot be read).
[[nodiscard]] Log read(const std::filesystem::path& file);

/// The value of field @p f of @p payload as a double (element @p i of an array), little endian.
[[nodiscard]] double fieldValue(const Format& format, std::size_t field, std::size_t element,
                                const std::vector<std::uint8_t>& payload);
/// Byte offset of field @p field in a payload of @p format.
[[nodiscard]] std::size_t fieldOffset(const Format& format, std::size_t field);

}  // namespace funnelfc::ulog
