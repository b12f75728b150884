#pragma once
/// @file
/// Limits on a TOML text, checked by a scan of its own before the TOML library parses it: the library recurses
/// per nesting level and per dotted key segment, so a crafted file (tens of thousands of `a.a.a…` levels) would
/// overflow the stack, and a huge one costs seconds and a huge error line.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace funnelfc::sim {

struct TomlLimits {
  std::size_t max_bytes = std::size_t{1} << 20U;  ///< the whole file (a vehicle or scenario file is a few kB)
  std::size_t max_depth = 16;                     ///< arrays and inline tables nested in one value
  std::size_t max_key_chars = 256;                ///< one key or table header, dotted segments and quotes included
  std::size_t max_string_chars = 4096;            ///< one string value (quotes and escapes included)
  std::size_t max_array_items = 1024;             ///< one array's elements
};

inline constexpr TomlLimits kTomlLimits{};

/// What the scan found first: where, whether a limit was exceeded (else the text is outside the grammar), what.
struct TomlScanIssue {
  std::uint64_t line = 0;
  std::uint64_t column = 0;
  bool limit = false;
  std::string what;  ///< one line: "a key longer than 256 characters (expected at most 256)"
};

/// The scan behind tomlLimitViolation(): the issue with its position (nullopt: none).
[[nodiscard]] std::optional<TomlScanIssue> scanToml(std::string_view text, const TomlLimits& limits = kTomlLimits);

/// The first limit @p text exceeds ("line L: <what> (expected at most N)"), or the first construct outside the
/// TOML that funnelfc's files are written in ("line L: character ';' (0x3B) is not allowed where a key is due");
/// nullopt when the text keeps within both. That TOML: comments, table headers, `key = value` lines; strings,
/// numbers, booleans, arrays, inline tables; no dates or times. What the scan passes may still be refused by the
/// parser (a duplicate key, a bad escape), with its own error.
[[nodiscard]] std::optional<std::string> tomlLimitViolation(std::string_view text,
                                                            const TomlLimits& limits = kTomlLimits);

}  // namespace funnelfc::sim
