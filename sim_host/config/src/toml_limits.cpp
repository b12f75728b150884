#include "funnelfc/sim/toml_limits.hpp"

#include <cstdint>
#include <cstdio>
#include <vector>

namespace funnelfc::sim {
namespace {

/// One pass over the text, without recursion. Positions past the end read as '\0', so no step can run off it.
///
/// The scan accepts the TOML that funnelfc's files are written in: comments, table headers ([a.b], [[a.b]]),
/// `key = value` lines, values that are strings (all four kinds), numbers (decimal, with sign, fraction,
/// exponent and underscores; 0x/0o/0b integers; inf and nan), booleans, arrays and inline tables. Dates and
/// times are not part of it. Within that grammar it checks the limits; outside it, it refuses with one line
/// instead of handing the text to the TOML library, whose parser assumes (as undefined behaviour in a release
/// build) several things about its input that a crafted file breaks: a key character after '[', a digit where a
/// time starts, a value where one is due.
class Scanner {
 public:
  Scanner(std::string_view text, const TomlLimits& limits) : text_(text), limits_(limits) {}

  std::optional<TomlScanIssue> run() {
    if (text_.size() > limits_.max_bytes) {
      return TomlScanIssue{1, 1, true,
                           "the file holds " + std::to_string(text_.size()) + " bytes (expected at most " +
                               std::to_string(limits_.max_bytes) + ")"};
    }
    while (!done()) {
      line();
    }
    return error_;
  }

 private:
  struct Open {
    char kind;  ///< '[' array, '{' inline table
    std::size_t items;
  };
  enum class Want : std::uint8_t { Value, After, Key };

  [[nodiscard]] char at(std::size_t k) const { return k < text_.size() ? text_[k] : '\0'; }
  [[nodiscard]] bool failed() const { return error_.has_value(); }
  [[nodiscard]] bool done() const { return failed() || i_ >= text_.size(); }

  static bool bareKeyChar(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  }
  static bool blank(char c) { return c == ' ' || c == '\t'; }

  void fail(const std::string& what, bool limit = false) {
    if (!error_) {
      error_ = TomlScanIssue{line_, i_ - line_start_ + 1, limit, what};
    }
  }
  void failLimit(const std::string& what, std::size_t limit) {
    fail(what + " (expected at most " + std::to_string(limit) + ")", true);
  }
  /// "character ';' (0x3B) is not allowed <where>".
  void failCharacter(char c, const char* where) {
    char code[8];
    std::snprintf(code, sizeof code, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(c)));
    const std::string shown = c > 0x20 && c < 0x7F ? "'" + std::string(1, c) + "' (" + code + ")" : std::string(code);
    fail("character " + shown + " is not allowed " + where);
  }

  void advance() {
    if (at(i_) == '\n') {
      ++line_;
      line_start_ = i_ + 1;
    }
    ++i_;
  }
  void skipBlanks() {
    while (blank(at(i_))) {
      ++i_;
    }
  }
  /// Blanks, line ends and comments (inside an array).
  void skipSpace() {
    for (;;) {
      skipBlanks();
      const char c = at(i_);
      if (c == '#') {
        skipComment();
      } else if (c == '\n' || (c == '\r' && at(i_ + 1) == '\n')) {
        advance();
      } else {
        return;
      }
    }
  }
  void skipComment() {
    while (!done() && at(i_) != '\n') {
      ++i_;
    }
  }
  /// The end of a line: blanks, a comment, then the line break (or the end of the text).
  void endOfLine(const char* after) {
    skipBlanks();
    if (at(i_) == '#') {
      skipComment();
    }
    if (at(i_) == '\r' && at(i_ + 1) == '\n') {
      ++i_;
    }
    if (at(i_) == '\n') {
      advance();
    } else if (i_ < text_.size()) {
      failCharacter(at(i_), after);
    }
  }

  /// A string starting at i_ ('"' or '\''), single- or multi-line; returns its length in characters.
  std::size_t string() {
    const std::size_t from = i_;
    const char quote = at(i_);
    const bool multi = at(i_ + 1) == quote && at(i_ + 2) == quote;
    i_ += multi ? 3 : 1;
    bool closed = false;
    while (!done()) {
      const char c = at(i_);
      if (c == '\\' && quote == '"') {
        advance();
        advance();
        continue;
      }
      if (c == '\n' && !multi) {
        fail("a string is not closed on its line");
        break;
      }
      if (c == quote && (!multi || (at(i_ + 1) == quote && at(i_ + 2) == quote))) {
        i_ += multi ? 3 : 1;
        while (multi && at(i_) == quote) {  // up to two quotes may end a multi-line string's content
          ++i_;
        }
        closed = true;
        break;
      }
      advance();
    }
    if (!closed) {
      fail("a string is not closed");
    }
    const std::size_t length = i_ - from;
    if (length > limits_.max_string_chars) {
      failLimit("a string of " + std::to_string(length) + " characters", limits_.max_string_chars);
    }
    return length;
  }

  /// A key: dotted segments, each bare (A-Z a-z 0-9 _ -) or a single-line quoted string, blanks around the
  /// dots. Stops at the first character after it.
  void key() {
    const std::size_t from = i_;
    for (;;) {
      skipBlanks();
      const char c = at(i_);
      if ((c == '"' || c == '\'') && !(at(i_ + 1) == c && at(i_ + 2) == c)) {
        string();
      } else if (bareKeyChar(c)) {
        while (bareKeyChar(at(i_))) {
          ++i_;
        }
      } else {
        failCharacter(c, "where a key is due (expected A-Z a-z 0-9 _ - or a quoted key)");
        return;
      }
      if (failed()) {
        return;
      }
      if (i_ - from > limits_.max_key_chars) {
        failLimit("a key longer than " + std::to_string(limits_.max_key_chars) + " characters", limits_.max_key_chars);
        return;
      }
      skipBlanks();
      if (at(i_) != '.') {
        return;
      }
      ++i_;
    }
  }

  void line() {
    skipBlanks();
    const char c = at(i_);
    if (c == '\n' || c == '\r' || c == '#') {
      endOfLine("at the end of a line");
      return;
    }
    if (c == '[') {  // a table header, [a.b] or [[a.b]]
      const bool array = at(i_ + 1) == '[';
      i_ += array ? 2 : 1;
      key();
      if (failed()) {
        return;
      }
      if (at(i_) != ']' || (array && at(i_ + 1) != ']')) {
        failCharacter(at(i_), array ? "after a table name (expected ']]')" : "after a table name (expected ']')");
        return;
      }
      i_ += array ? 2 : 1;
      endOfLine("after a table header (expected blanks or a comment)");
      return;
    }
    key();
    if (failed()) {
      return;
    }
    if (at(i_) != '=') {
      failCharacter(at(i_), "after a key (expected '=')");
      return;
    }
    ++i_;
    value();
  }

  /// A bare value: a number, a boolean, inf or nan (no date or time). Checked to the character.
  void token() {
    const std::size_t from = i_;
    auto terminator = [](char c) {
      return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ',' || c == ']' || c == '}' || c == '#' ||
             c == '\0';
    };
    while (!terminator(at(i_))) {
      ++i_;
    }
    const std::string_view t = text_.substr(from, i_ - from);
    if (t.empty()) {
      failCharacter(at(i_), "where a value is due");
      return;
    }
    if (!isNumberOrBoolean(t)) {
      const std::string shown(t.substr(0, 40));
      bool printable = true;
      for (const char c : shown) {
        printable = printable && c >= 0x20 && c < 0x7F;
      }
      fail("value '" + (printable ? shown : std::string("(not printable)")) +
           "' is not allowed (expected a string, a number, true or false, an array or an inline table; dates and "
           "times are not used)");
    }
  }

  static bool isNumberOrBoolean(std::string_view t) {
    if (t == "true" || t == "false") {
      return true;
    }
    std::size_t k = 0;
    if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'o' || t[1] == 'b')) {
      for (k = 2; k < t.size(); ++k) {
        const char c = t[k];
        const bool hex = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
        if (!hex && c != '_') {
          return false;
        }
      }
      return true;
    }
    if (t[0] == '+' || t[0] == '-') {
      k = 1;
    }
    const std::string_view rest = t.substr(k);
    if (rest == "inf" || rest == "nan") {
      return true;
    }
    auto digits = [&] {
      const std::size_t start = k;
      while (k < t.size() && ((t[k] >= '0' && t[k] <= '9') || (t[k] == '_' && k > start))) {
        ++k;
      }
      return k > start;
    };
    if (!digits()) {
      return false;
    }
    if (k < t.size() && t[k] == '.') {
      ++k;
      if (!digits()) {
        return false;
      }
    }
    if (k < t.size() && (t[k] == 'e' || t[k] == 'E')) {
      ++k;
      if (k < t.size() && (t[k] == '+' || t[k] == '-')) {
        ++k;
      }
      if (!digits()) {
        return false;
      }
    }
    return k == t.size();
  }

  /// A value after '=': to the end of its line or, for arrays and inline tables, to their close.
  void value() {
    std::vector<Open> open;
    Want want = Want::Value;
    while (!failed()) {
      const bool in_array = !open.empty() && open.back().kind == '[';
      if (in_array) {
        skipSpace();
      } else {
        skipBlanks();
      }
      const char c = at(i_);
      if (want == Want::After && open.empty()) {
        endOfLine("after a value (expected blanks or a comment)");
        return;
      }
      if (want == Want::Value) {
        if (in_array && c == ']') {  // an empty array, or a trailing comma
          open.pop_back();
          ++i_;
          want = Want::After;
        } else if (c == '"' || c == '\'') {
          string();
          want = Want::After;
        } else if (c == '[' || c == '{') {
          open.push_back({c, 0});
          if (open.size() > limits_.max_depth) {
            failLimit("arrays or inline tables nested " + std::to_string(open.size()) + " deep", limits_.max_depth);
            return;
          }
          ++i_;
          want = c == '{' ? Want::Key : Want::Value;
        } else {
          token();
          want = Want::After;
        }
        continue;
      }
      if (want == Want::Key) {
        if (c == '}' && open.back().items == 0) {  // {}
          open.pop_back();
          ++i_;
          want = Want::After;
          continue;
        }
        key();
        if (!failed() && at(i_) != '=') {
          failCharacter(at(i_), "after a key (expected '=')");
        }
        ++i_;
        want = Want::Value;
        continue;
      }
      // After a value inside an array or an inline table.
      const char close = open.back().kind == '[' ? ']' : '}';
      if (c == ',') {
        if (++open.back().items >= limits_.max_array_items) {
          failLimit("an array or inline table of more than " + std::to_string(limits_.max_array_items) + " items",
                    limits_.max_array_items);
          return;
        }
        ++i_;
        want = open.back().kind == '{' ? Want::Key : Want::Value;
      } else if (c == close) {
        open.pop_back();
        ++i_;
      } else {
        failCharacter(c,
                      close == ']' ? "in an array (expected ',' or ']')" : "in an inline table (expected ',' or '}')");
      }
    }
  }

  std::string_view text_;
  const TomlLimits& limits_;
  std::size_t i_ = 0;
  std::uint64_t line_ = 1;
  std::size_t line_start_ = 0;
  std::optional<TomlScanIssue> error_;
};

}  // namespace

std::optional<TomlScanIssue> scanToml(std::string_view text, const TomlLimits& limits) {
  return Scanner(text, limits).run();
}

std::optional<std::string> tomlLimitViolation(std::string_view text, const TomlLimits& limits) {
  const std::optional<TomlScanIssue> issue = scanToml(text, limits);
  if (!issue) {
    return std::nullopt;
  }
  return "line " + std::to_string(issue->line) + ": " + issue->what;
}

}  // namespace funnelfc::sim
