#pragma once
/// @file
/// A path to one value of a scenario's TOML: tables by dot, arrays by [i] ("faults[0].efficiency[2]",
/// "plant.mass_factor", "initial.position_m[0]").

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <toml++/toml.h>

namespace funnelfc::sim::campaign {

/// One step of a path: a key, then any array indices after it ("efficiency[2]" is key "efficiency", index 2).
struct PathStep {
  std::string key;
  std::vector<std::size_t> indices;
};

/// A parsed field path; text is what the user wrote (the runs.csv column name).
struct FieldPath {
  std::string text;
  std::vector<PathStep> steps;
};

/// A value put into a scenario: a number, an integer, a string, an array of numbers (rotor efficiencies), or a
/// flag (a variant's setting).
using FieldValue = std::variant<double, std::int64_t, std::string, std::vector<double>, bool>;

/// Parses @p text; the reason it is not a path otherwise (nullopt and @p why set).
[[nodiscard]] std::optional<FieldPath> parseFieldPath(const std::string& text, std::string& why);

/// Puts @p value at @p path in @p root. Tables and the last key that do not exist are made (a field the base
/// scenario leaves at its default: "plant.mass_factor" without a [plant]); an array index past the end, a step
/// through a value that is not a table (or an array where an index is given), or a target that is a table or an
/// array of tables, is refused: returns the reason (empty when done).
[[nodiscard]] std::string setField(toml::table& root, const FieldPath& path, const FieldValue& value);

/// The value at @p path in @p root, or nullptr when there is none.
[[nodiscard]] const toml::node* findField(const toml::table& root, const FieldPath& path);

}  // namespace funnelfc::sim::campaign
