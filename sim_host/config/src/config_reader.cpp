#include "funnelfc/sim/config_reader.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "funnelfc/sim/toml_limits.hpp"

namespace funnelfc::sim {
namespace {

std::string show(double v) { return showNumber(v); }

std::string describe(const toml::node& node) {
  if (const auto* str = node.as_string()) {
    return '"' + printable(str->get()) + '"';
  }
  if (node.is_table()) {
    return "a table";
  }
  if (const auto* array = node.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < array->size(); ++i) {
      out += (i == 0 ? "" : ", ") + describe(*array->get(i));
    }
    return out + "]";
  }
  if (const auto* i = node.as_integer()) {
    return std::to_string(i->get());
  }
  if (const auto* f = node.as_floating_point()) {
    std::string text = showNumber(f->get());
    if (text.find_first_of(".eni") == std::string::npos) {
      text += ".0";  // a float that looks whole is still a float: show it as written
    }
    return text;
  }
  if (const auto* b = node.as_boolean()) {
    return b->get() ? "true" : "false";
  }
  return "a date or time";
}

template <class List>
std::string joined(const List& allowed) {
  std::string out;
  for (std::string_view a : allowed) {
    out += out.empty() ? "" : ", ";
    out += '"';
    out += a;
    out += '"';
  }
  return out;
}

}  // namespace

std::string printable(std::string_view text) { return text::printable(text); }

std::string showNumber(double v) { return text::number(v); }

std::string showNumber(float v) {
  char buf[32];
  auto* const end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general).ptr;
  return std::string(buf, end);
}

bool Range::contains(double v) const {
  if (any_number) {
    return true;
  }
  if (!std::isfinite(v)) {
    return false;
  }
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

TableReader::TableReader(const toml::table& table, std::string path, std::string file)
    : table_(table), path_(std::move(path)), file_(std::move(file)) {}

std::string TableReader::field(std::string_view key) const {
  return path_.empty() ? printable(key) : path_ + "." + printable(key);
}

void TableReader::fail(std::string_view key, const std::string& what) const {
  throw ConfigError(file_ + ": field '" + field(key) + "': " + what);
}

const toml::node* TableReader::lookup(std::string_view key) {
  known_.emplace(key);
  return table_.get(key);
}

double TableReader::number(std::string_view key, const Range& range, std::optional<double> fallback) {
  const toml::node* node = lookup(key);
  if (node == nullptr) {
    if (!fallback) {
      fail(key, std::string("missing (expected ") + range.text + ")");
    }
    return *fallback;
  }
  double v = 0.0;
  if (const auto* f = node->as_floating_point()) {
    v = f->get();
  } else if (const auto* i = node->as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    fail(key, "value " + describe(*node) + " has the wrong type (expected " + range.text + ")");
  }
  if (!range.contains(v)) {
    fail(key, "value " + show(v) + " is not allowed (expected " + range.text + ")");
  }
  return v;
}

std::vector<double> TableReader::numberList(std::string_view key, const Range& range, std::size_t count,
                                            std::optional<std::vector<double>> fallback) {
  const toml::node* node = lookup(key);
  const std::string expected = "an array of " + std::to_string(count) + " numbers, each " + range.text;
  if (node == nullptr) {
    if (!fallback) {
      fail(key, "missing (expected " + expected + ")");
    }
    return *fallback;
  }
  const toml::array* array = node->as_array();
  if (array == nullptr || array->size() != count) {
    fail(key, "value " + describe(*node) + " is not allowed (expected " + expected + ")");
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < count; ++i) {
    const toml::node& item = *array->get(i);
    double v = 0.0;
    if (const auto* f = item.as_floating_point()) {
      v = f->get();
    } else if (const auto* n = item.as_integer()) {
      v = static_cast<double>(n->get());
    } else {
      fail(key,
           "element " + std::to_string(i) + " " + describe(item) + " has the wrong type (expected " + range.text + ")");
    }
    if (!range.contains(v)) {
      fail(key, "element " + std::to_string(i) + " value " + show(v) + " is not allowed (expected " + range.text + ")");
    }
    out.push_back(v);
  }
  return out;
}

std::int64_t TableReader::integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                                  std::optional<std::int64_t> fallback) {
  const toml::node* node = lookup(key);
  const std::string expected = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (node == nullptr) {
    if (!fallback) {
      fail(key, "missing (expected " + expected + ")");
    }
    return *fallback;
  }
  const auto* i = node->as_integer();
  if (i == nullptr) {
    fail(key, "value " + describe(*node) + " has the wrong type (expected " + expected + ")");
  }
  if (i->get() < lo || i->get() > hi) {
    fail(key, "value " + std::to_string(i->get()) + " is not allowed (expected " + expected + ")");
  }
  return i->get();
}

std::uint32_t TableReader::integerFor(std::string_view key, task::ConfigRule rule,
                                      std::optional<std::uint32_t> fallback) {
  const toml::node* node = lookup(key);
  const std::string expected = task::ruleText(rule);
  if (node == nullptr) {
    if (!fallback) {
      fail(key, "missing (expected " + expected + ")");
    }
    return *fallback;
  }
  const auto* i = node->as_integer();
  if (i == nullptr) {
    fail(key, "value " + describe(*node) + " has the wrong type (expected " + expected + ")");
  }
  if (i->get() < 0 || i->get() > static_cast<std::int64_t>(std::numeric_limits<std::uint32_t>::max())) {
    fail(key, "value " + std::to_string(i->get()) + " is not allowed (expected " + expected + ")");
  }
  return static_cast<std::uint32_t>(i->get());
}

bool TableReader::flag(std::string_view key, std::optional<bool> fallback) {
  const toml::node* node = lookup(key);
  if (node == nullptr) {
    if (!fallback) {
      fail(key, "missing (expected true or false)");
    }
    return *fallback;
  }
  const auto* b = node->as_boolean();
  if (b == nullptr) {
    fail(key, "value " + describe(*node) + " has the wrong type (expected true or false)");
  }
  return b->get();
}

std::string TableReader::text(std::string_view key, std::optional<std::string> fallback) {
  const toml::node* node = lookup(key);
  if (node == nullptr) {
    if (!fallback) {
      fail(key, "missing (expected a string)");
    }
    return *fallback;
  }
  const auto* s = node->as_string();
  if (s == nullptr) {
    fail(key, "value " + describe(*node) + " has the wrong type (expected a string)");
  }
  return s->get();
}

std::string TableReader::choice(std::string_view key, std::initializer_list<std::string_view> allowed,
                                std::optional<std::string> fallback) {
  const std::string expected = "one of " + joined(allowed);
  const toml::node* node = table_.get(key);
  if (node != nullptr && !node->is_string()) {
    known_.emplace(key);
    fail(key, "value " + describe(*node) + " has the wrong type (expected " + expected + ")");
  }
  std::string v = text(key, std::move(fallback));
  for (std::string_view a : allowed) {
    if (v == a) {
      return v;
    }
  }
  fail(key, "value \"" + printable(v) + "\" is not allowed (expected " + expected + ")");
}

std::vector<std::string> TableReader::choices(std::string_view key, const std::vector<std::string_view>& allowed) {
  const toml::node* node = lookup(key);
  const std::string expected = "an array of strings, each one of " + joined(allowed);
  if (node == nullptr) {
    fail(key, "missing (expected " + expected + ")");
  }
  const toml::array* array = node->as_array();
  if (array == nullptr || array->empty()) {
    fail(key, "value " + describe(*node) + " is not allowed (expected " + expected + ")");
  }
  std::vector<std::string> out;
  for (const toml::node& item : *array) {
    const auto* s = item.as_string();
    bool ok = false;
    if (s != nullptr) {
      for (std::string_view a : allowed) {
        ok = ok || s->get() == a;
      }
    }
    if (!ok) {
      fail(key, "element " + describe(item) + " is not allowed (expected " + expected + ")");
    }
    out.push_back(s->get());
  }
  return out;
}

std::optional<TableReader> TableReader::table(std::string_view key) {
  const toml::node* node = lookup(key);
  if (node == nullptr) {
    return std::nullopt;
  }
  const toml::table* t = node->as_table();
  if (t == nullptr) {
    fail(key, "value " + describe(*node) + " has the wrong type (expected a table)");
  }
  return TableReader(*t, field(key), file_);
}

std::vector<TableReader> TableReader::tables(std::string_view key) {
  std::vector<TableReader> out;
  const toml::node* node = lookup(key);
  if (node == nullptr) {
    return out;
  }
  const toml::array* array = node->as_array();
  if (array == nullptr || !array->is_array_of_tables()) {
    fail(key, "value " + describe(*node) + " has the wrong type (expected an array of tables, [[" + std::string(key) +
                  "]])");
  }
  for (std::size_t i = 0; i < array->size(); ++i) {
    out.emplace_back(*array->get(i)->as_table(), field(key) + "[" + std::to_string(i) + "]", file_);
  }
  return out;
}

void TableReader::finish() const {
  for (const auto& [key, node] : table_) {
    if (known_.find(key.str()) == known_.end()) {
      std::string allowed;
      for (const std::string& k : known_) {
        allowed += allowed.empty() ? printable(k) : ", " + printable(k);
      }
      throw ConfigError(file_ + ": field '" + field(key.str()) + "': unknown key (allowed here: " + allowed + ")");
    }
  }
}

std::string configKeyText(const task::ConfigKey& key) {
  std::string out = key.section != nullptr ? key.section : "?";
  if (key.sub != nullptr) {
    out += std::string(".") + key.sub;
  }
  return out + "." + (key.name != nullptr ? key.name : "?");
}

std::string configCheckText(const task::ConfigCheck& check, const toml::table* written) {
  using R = task::ConfigRule;
  const std::string expected = task::ruleText(check.rule);
  switch (check.rule) {
    case R::RateRange:
    case R::RatePeriod:
    case R::DividerRange:
    case R::StaleTimeout:
    case R::SwitchingKnown:
    case R::ControllerKindKnown:
      return "value " + std::to_string(check.integer) + " is not allowed (expected " + expected + ")";
    case R::None:
      return "valid";
    default:
      break;
  }
  // The value as the file wrote it when it is there (a float would show 0.3 as 0.3, but 1e300 as inf).
  std::string value = showNumber(check.value);
  if (written != nullptr) {
    toml::node_view<const toml::node> node = written->at_path(configKeyText(check.key));
    if (check.element >= 0) {
      node = node[static_cast<std::size_t>(check.element)];
    }
    if (const std::optional<double> v = node.value<double>()) {
      value = showNumber(*v);
      const bool became_inf = std::isfinite(*v) && !std::isfinite(check.value);
      const bool became_zero = std::fpclassify(*v) != FP_ZERO && std::fpclassify(check.value) == FP_ZERO;
      if (became_inf || became_zero) {
        value += " (" + showNumber(check.value) + " as a float)";
      }
    }
  }
  const std::string element = check.element >= 0 ? "element " + std::to_string(check.element) + " " : "";
  switch (check.rule) {
    case R::AboveOther:
    case R::AtMostOther:
    case R::BelowOther:
      return element + "value " + value + " is not allowed (expected " + expected + " " + check.other + " = " +
             showNumber(check.bound) + ")";
    case R::Lift:
      return "value " + value + " cannot lift the vehicle (4·b·Ω_max² = " + showNumber(check.aux) +
             " N, need more than m·g = " + showNumber(check.bound) + " N)";
    case R::ThrustMargin:
      return "value " + value + " leaves too little thrust ((1 − reserve)·Σρ̂·b·Ω_max² = " + showNumber(check.aux) +
             " N, need more than m·(g + 0.1) = " + showNumber(check.bound) + " N)";
    default:
      return element + "value " + value + " is not allowed (expected " + expected + ")";
  }
}

std::string configCheckLine(const std::string& file, const task::ConfigCheck& check, const toml::table* root) {
  return file + ": field '" + configKeyText(check.key) + "': " + configCheckText(check, root);
}

toml::table parseTomlFile(const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    const bool exists = std::filesystem::exists(file, ec);
    throw ConfigError(printable(file) + ": cannot read the file (" + (exists ? "not a regular file" : "no such file") +
                      ")");
  }
  // Read here with a cap (a file may grow while it is read, or be endless), checked against the limits the
  // parser cannot take beyond, then parsed from memory.
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw ConfigError(printable(file) + ": cannot read the file (" + std::strerror(errno) + ")");
  }
  std::string text;
  text.resize(kTomlLimits.max_bytes + 1);
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) {
    throw ConfigError(printable(file) + ": cannot read the file (a read error)");
  }
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kTomlLimits.max_bytes) {
    throw ConfigError(printable(file) + ": not allowed: the file holds more than " +
                      std::to_string(kTomlLimits.max_bytes) + " bytes (expected at most " +
                      std::to_string(kTomlLimits.max_bytes) + ")");
  }
  if (const std::optional<TomlScanIssue> issue = scanToml(text)) {
    const std::string where = printable(file) + ":" + std::to_string(issue->line) + ":" + std::to_string(issue->column);
    throw ConfigError(issue->limit ? where + ": not allowed: " + issue->what
                                   : where + ": not valid TOML (" + issue->what + ")");
  }
  try {
    return toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    if (where.line == 0) {
      throw ConfigError(file + ": cannot read the file (" + std::string(e.description()) + ")");
    }
    throw ConfigError(file + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) +
                      ": not valid TOML (" + std::string(e.description()) + ")");
  }
}

}  // namespace funnelfc::sim
