#include "funnelfc/sim/toml_limits.hpp"

#include <cstdint>
#include <cstdio>
#include <vector>

namespace funnelfc::sim {
namespace {

/// One pass over the text. Positions past the end read as '\0', so no step can run off the text.
class Scanner {
 public:
  Scanner(std::string_view text, const TomlLimits& limits) : text_(text), limits_(limits) {}

  std::optional<std::string> run() {
    if (text_.size() > limits_.max_bytes) {
      return "the file holds " + std::to_string(text_.size()) + " bytes (expected at most " +
             std::to_string(limits_.max_bytes) + ")";
    }
    while (!failed() && i_ < text_.size()) {
      lineStart();
    }
    return error_;
  }

 private:
  struct Open {
    char kind;  ///< '[' array, '{' inline table
    std::size_t items;
  };

  [[nodiscard]] char at(std::size_t k) const { return k < text_.size() ? text_[k] : '\0'; }
  [[nodiscard]] bool failed() const { return error_.has_value(); }
  [[nodiscard]] bool done() const { return failed() || i_ >= text_.size(); }

  void fail(const std::string& what, std::size_t limit) {
    if (!error_) {
      error_ = "line " + std::to_string(line_) + ": " + what + " (expected at most " + std::to_string(limit) + ")";
    }
  }

  void advance() {
    if (at(i_) == '\n') {
      ++line_;
    }
    ++i_;
  }

  void skipBlanks() {
    while (at(i_) == ' ' || at(i_) == '\t') {
      ++i_;
    }
  }

  void skipComment() {
    while (!done() && at(i_) != '\n') {
      ++i_;
    }
  }

  static bool bareKeyChar(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  }

  void failCharacter(const char* where, char c) {
    char code[8];
    std::snprintf(code, sizeof code, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(c)));
    const std::string shown = c >= 0x20 && c < 0x7F ? "'" + std::string(1, c) + "' (" + code + ")" : std::string(code);
    if (!error_) {
      error_ = "line " + std::to_string(line_) + ": character " + shown + " is not allowed " + where;
    }
  }

  /// Past a table header's or a value's end: blanks, the header's second ']', a comment. A non-ASCII byte there
  /// would reach a code path of the TOML library that is undefined behaviour (an unreachable branch).
  void restOfLine() {
    while (!done() && at(i_) != '\n') {
      const char c = at(i_);
      if (c == '#') {
        skipComment();
        return;
      }
      if (static_cast<unsigned char>(c) >= 0x80U) {
        failCharacter("after a value or table header (expected blanks or a comment)", c);
        return;
      }
      ++i_;
    }
  }

  /// A string starting at i_ ('"' or '\''), single- or multi-line; returns its length in characters.
  std::size_t string() {
    const std::size_t from = i_;
    const char quote = at(i_);
    const bool multi = at(i_ + 1) == quote && at(i_ + 2) == quote;
    i_ += multi ? 3 : 1;
    while (!done()) {
      const char c = at(i_);
      if (c == '\\' && quote == '"') {
        advance();
        advance();
        continue;
      }
      if (c == '\n' && !multi) {
        break;  // unterminated: the parser says so
      }
      if (c == quote && (!multi || (at(i_ + 1) == quote && at(i_ + 2) == quote))) {
        i_ += multi ? 3 : 1;
        while (multi && at(i_) == quote) {  // up to two quotes may end a multi-line string's content
          ++i_;
        }
        break;
      }
      advance();
    }
    const std::size_t length = i_ - from;
    if (length > limits_.max_string_chars) {
      fail("a string of " + std::to_string(length) + " characters", limits_.max_string_chars);
    }
    return length;
  }

  /// A key (bare, quoted, dotted) up to @p end ('=' or ']'); measures it.
  void key(char end) {
    std::size_t length = 0;
    while (!done() && at(i_) != end && at(i_) != '\n') {
      const char c = at(i_);
      if (c == '"' || c == '\'') {
        length += string();
      } else if (bareKeyChar(c) || c == '.' || c == ' ' || c == '\t' || c == '\r') {
        ++length;
        ++i_;
      } else {
        // The TOML library assumes a key character here (an assumption that is undefined behaviour when false).
        failCharacter("in a key (expected A-Z a-z 0-9 _ - . blanks or a quoted key)", c);
        return;
      }
      if (length > limits_.max_key_chars) {
        fail("a key longer than " + std::to_string(limits_.max_key_chars) + " characters", limits_.max_key_chars);
        return;
      }
    }
  }

  void lineStart() {
    skipBlanks();
    const char c = at(i_);
    if (c == '\n' || c == '\r') {
      advance();
      return;
    }
    if (c == '#') {
      skipComment();
      return;
    }
    if (c == '[') {  // a table header, [a.b] or [[a.b]]
      ++i_;
      if (at(i_) == '[') {
        ++i_;
      }
      key(']');
      restOfLine();  // "]", "]]", blanks, a comment
      return;
    }
    key('=');
    if (at(i_) != '=') {
      skipComment();  // not a key/value line: the parser says so
      return;
    }
    ++i_;
    value();
  }

  /// A value after '=', to the end of its line or, for arrays and inline tables, to their close.
  void value() {
    std::vector<Open> open;
    while (!done()) {
      const char c = at(i_);
      if (c == '"' || c == '\'') {
        string();
        continue;
      }
      if (c == '#') {
        skipComment();
        continue;
      }
      if (c == '\n' && open.empty()) {
        advance();
        return;
      }
      if (c == '[' || c == '{') {
        open.push_back({c, 0});
        if (open.size() > limits_.max_depth) {
          fail("arrays or inline tables nested " + std::to_string(open.size()) + " deep", limits_.max_depth);
          return;
        }
        ++i_;
        if (c == '{') {
          inlineKey();
        }
        continue;
      }
      if ((c == ']' || c == '}') && !open.empty()) {
        open.pop_back();
        ++i_;
        if (open.empty()) {
          restOfLine();  // the value ends here
          return;
        }
        continue;
      }
      if (static_cast<unsigned char>(c) >= 0x80U) {
        failCharacter("outside a string or comment (expected ASCII; non-ASCII text goes in quotes)", c);
        return;
      }
      if (c == ',' && !open.empty()) {
        if (++open.back().items >= limits_.max_array_items) {
          fail("an array or inline table of more than " + std::to_string(limits_.max_array_items) + " items",
               limits_.max_array_items);
          return;
        }
        ++i_;
        if (open.back().kind == '{') {
          inlineKey();
        }
        continue;
      }
      advance();
    }
  }

  /// A key inside an inline table, after '{' or ','.
  void inlineKey() {
    while (at(i_) == ' ' || at(i_) == '\t') {
      ++i_;
    }
    if (at(i_) == '}') {
      return;
    }
    key('=');
    if (at(i_) == '=') {
      ++i_;
    }
  }

  std::string_view text_;
  const TomlLimits& limits_;
  std::size_t i_ = 0;
  std::uint64_t line_ = 1;
  std::optional<std::string> error_;
};

}  // namespace

std::optional<std::string> tomlLimitViolation(std::string_view text, const TomlLimits& limits) {
  return Scanner(text, limits).run();
}

}  // namespace funnelfc::sim
