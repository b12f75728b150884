#pragma once
/// @file
/// Strict reader of TOML tables: typed fields with ranges, unknown keys refused, one clear line per error.

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "funnelfc/task/config_validation.hpp"
#include "funnelfc/text/printable.hpp"

namespace funnelfc::sim {

/// A configuration that cannot be used; what() is the one line shown to the user.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Allowed interval of a number; always finite.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool lo_open = false;
  bool hi_open = false;
  const char* text = "";    ///< how the interval is shown to the user
  bool any_number = false;  ///< every number passes (also inf, nan): the rule is checked elsewhere
  [[nodiscard]] bool contains(double v) const;
};

/// A field of the task configuration: the loader checks only its type (any number, also inf and nan, passes);
/// task::validateConfig() holds its @p rule, whose text the "missing" and "wrong type" messages show.
[[nodiscard]] constexpr Range validatedBy(task::ConfigRule rule) {
  return {0.0, 0.0, false, false, task::ruleText(rule), true};
}

inline constexpr Range kFinite{-1e300, 1e300, false, false, "a finite number"};
inline constexpr Range kPositive{0.0, 1e300, true, false, "a finite number > 0"};
inline constexpr Range kNonNegative{0.0, 1e300, false, false, "a finite number >= 0"};
inline constexpr Range kOpenUnit{0.0, 1.0, true, true, "a number in (0, 1)"};
inline constexpr Range kHalfOpenUnit{0.0, 1.0, true, false, "a number in (0, 1]"};
inline constexpr Range kClosedUnit{0.0, 1.0, false, false, "a number in [0, 1]"};

/// Reads one table; every key asked for becomes known, finish() refuses the others.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string path, std::string file);

  /// A number in @p range; absent → @p fallback, or an error when there is none.
  double number(std::string_view key, const Range& range, std::optional<double> fallback = std::nullopt);
  /// An array of exactly N numbers, each in @p range.
  template <std::size_t N>
  std::array<double, N> numbers(std::string_view key, const Range& range,
                                std::optional<std::array<double, N>> fallback = std::nullopt) {
    std::optional<std::vector<double>> list;
    if (fallback) {
      list.emplace(fallback->begin(), fallback->end());
    }
    const std::vector<double> v = numberList(key, range, N, std::move(list));
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      out[i] = v[i];
    }
    return out;
  }
  std::int64_t integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                       std::optional<std::int64_t> fallback = std::nullopt);
  /// An integer that fits a std::uint32_t, for a field task::validateConfig() holds the rule of: @p rule's text
  /// is what every message of this field says is expected.
  std::uint32_t integerFor(std::string_view key, task::ConfigRule rule,
                           std::optional<std::uint32_t> fallback = std::nullopt);
  bool flag(std::string_view key, std::optional<bool> fallback = std::nullopt);
  std::string text(std::string_view key, std::optional<std::string> fallback = std::nullopt);
  /// A string that must be one of @p allowed.
  std::string choice(std::string_view key, std::initializer_list<std::string_view> allowed,
                     std::optional<std::string> fallback = std::nullopt);
  /// A sub-table, if present.
  std::optional<TableReader> table(std::string_view key);
  /// An array of tables ([[key]]); empty when absent.
  std::vector<TableReader> tables(std::string_view key);
  /// An array of strings, each one of @p allowed.
  std::vector<std::string> choices(std::string_view key, const std::vector<std::string_view>& allowed);

  /// Refuses any key that was never asked for.
  void finish() const;

  /// Throws the one-line error for @p key with @p what.
  [[noreturn]] void fail(std::string_view key, const std::string& what) const;
  [[nodiscard]] std::string field(std::string_view key) const;
  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  std::vector<double> numberList(std::string_view key, const Range& range, std::size_t count,
                                 std::optional<std::vector<double>> fallback);
  const toml::node* lookup(std::string_view key);

  const toml::table& table_;
  std::string path_;
  std::string file_;
  std::set<std::string, std::less<>> known_;
};

/// @p text with control characters escaped (\n, \t, \xHH), so that it fits in a one-line message.
[[nodiscard]] std::string printable(std::string_view text);
/// @p v as written: the shortest decimal that reads back as the same double (-0.8, 2e-07, 1400).
[[nodiscard]] std::string showNumber(double v);
/// The same for a float: 0.05F shows as 0.05.
[[nodiscard]] std::string showNumber(float v);

/// The TOML key of @p key: "gains.roll.delta0".
[[nodiscard]] std::string configKeyText(const task::ConfigKey& key);
/// What @p check says is wrong, after "field '<key>': ": "value 3 is not allowed (expected <= delta0 = 2)". The
/// value is shown as written in @p written (the file's value at the key, when it is there), else as the float.
[[nodiscard]] std::string configCheckText(const task::ConfigCheck& check, const toml::table* written = nullptr);
/// The one line of a refused configuration read from @p file (@p root: its contents):
/// "<file>: field '<key>': <configCheckText>".
[[nodiscard]] std::string configCheckLine(const std::string& file, const task::ConfigCheck& check,
                                          const toml::table* root = nullptr);

/// Parses @p file; syntax errors become one ConfigError line with the position.
toml::table parseTomlFile(const std::string& file);

}  // namespace funnelfc::sim
