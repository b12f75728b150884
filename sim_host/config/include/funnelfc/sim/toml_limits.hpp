#pragma once
/// @file
/// Limits on a TOML text, checked by a scan of its own before the TOML library parses it: the library recurses
/// per nesting level and per dotted key segment, so a crafted file (tens of thousands of `a.a.a…` levels) would
/// overflow the stack, and a huge one costs seconds and a huge error line.

#include <cstddef>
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

/// The first limit @p text exceeds, as "line L: <what> (expected at most N)"; nullopt when it keeps them all.
/// The scan follows TOML's lexical rules (strings, comments, headers, keys, arrays, inline tables) far enough to
/// measure; malformed TOML within the limits is left to the parser's own error.
[[nodiscard]] std::optional<std::string> tomlLimitViolation(std::string_view text,
                                                            const TomlLimits& limits = kTomlLimits);

}  // namespace funnelfc::sim
