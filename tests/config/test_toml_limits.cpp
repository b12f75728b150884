// The TOML limits: a crafted file cannot take the loader down (the TOML library recurses per nesting level and
// per dotted key segment), a huge one is refused before it is parsed, and the real files keep within them.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/sim/toml_limits.hpp"

namespace funnelfc::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

const fs::path kSourceDir = FUNNELFC_SOURCE_DIR;

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string repeated(const std::string& piece, std::size_t n) {
  std::string out;
  out.reserve(piece.size() * n);
  for (std::size_t i = 0; i < n; ++i) {
    out += piece;
  }
  return out;
}

/// What loadScenario() says about a scenario file holding @p text ("" when it loads).
std::string loadError(const std::string& text) {
  char pattern[] = "/tmp/funnelfc_toml_test_XXXXXX";
  const fs::path dir = ::mkdtemp(pattern);
  const fs::path file = dir / "scenario.toml";
  std::ofstream(file, std::ios::binary) << text;
  std::string what;
  try {
    (void)loadScenario(file);
  } catch (const ConfigError& e) {
    what = e.what();
  }
  fs::remove_all(dir);
  return what;
}

TEST(TomlLimits, TheRealFilesKeepWithinThem) {
  for (const char* file : {"sim_host/scenarios/paper.toml", "board_configs/paper_quad/vehicle.toml"}) {
    EXPECT_EQ(tomlLimitViolation(readText(kSourceDir / file)), std::nullopt) << file;
  }
}

TEST(TomlLimits, TensOfThousandsOfDottedHeaderLevelsAreRefusedNotParsed) {
  // This header overflowed the stack inside the TOML library (SIGSEGV) before the scan.
  const std::string text = "[a" + repeated(".a", 30000) + "]\n";
  EXPECT_THAT(tomlLimitViolation(text).value_or(""),
              AllOf(StartsWith("line 1: a key longer than 256"), HasSubstr("expected at most 256")));
  EXPECT_THAT(loadError(text),
              AllOf(HasSubstr("scenario.toml:1:259: not allowed: a key longer than"), Not(HasSubstr("\n"))));
}

TEST(TomlLimits, DottedKeysInKeyValueLinesAndInlineTablesAreMeasuredToo) {
  EXPECT_NE(tomlLimitViolation("a" + repeated(".a", 200) + " = 1\n"), std::nullopt);
  EXPECT_NE(tomlLimitViolation("x = { a" + repeated(".a", 200) + " = 1 }\n"), std::nullopt);
  EXPECT_NE(tomlLimitViolation("[[a" + repeated(".a", 200) + "]]\n"), std::nullopt);
  EXPECT_EQ(tomlLimitViolation("a.b.c = 1\n[d.e]\nf = { g.h = 2 }\n"), std::nullopt);
}

TEST(TomlLimits, DeeplyNestedArraysAndInlineTablesAreRefused) {
  EXPECT_THAT(tomlLimitViolation("x = " + repeated("[", 20000) + repeated("]", 20000) + "\n").value_or(""),
              HasSubstr("nested 17 deep (expected at most 16)"));
  EXPECT_THAT(tomlLimitViolation("x = " + repeated("{a = ", 5000) + "1" + repeated("}", 5000) + "\n").value_or(""),
              HasSubstr("nested 17 deep"));
  EXPECT_EQ(tomlLimitViolation("x = " + repeated("[", 16) + repeated("]", 16) + "\n"), std::nullopt);
  EXPECT_NE(loadError("x = " + repeated("[", 100000) + "\n"), "");  // unclosed as well: still no crash
}

TEST(TomlLimits, LongStringsAndArraysAreRefused) {
  EXPECT_THAT(tomlLimitViolation("name = \"" + std::string(5000, 'n') + "\"\n").value_or(""),
              HasSubstr("a string of 5002 characters (expected at most 4096)"));
  EXPECT_THAT(tomlLimitViolation("name = '''" + std::string(5000, 'n') + "'''\n").value_or(""),
              HasSubstr("a string of"));
  EXPECT_THAT(tomlLimitViolation("x = [" + repeated("1, ", 2000) + "1]\n").value_or(""),
              HasSubstr("an array or inline table of more than 1024 items"));
}

TEST(TomlLimits, BracketsInsideStringsAndCommentsAreNotNesting) {
  const std::string text = "a = \"" + repeated("[", 100) + "\" # " + repeated("[{", 100) + "\n" + "b = '" +
                           repeated("{", 100) + "'\n" + "c = \"\\\"[[[[\"\n" + "d = \"\"\"\n" + repeated("[", 100) +
                           "\n\"\"\"\n";
  EXPECT_EQ(tomlLimitViolation(text), std::nullopt);
}

TEST(TomlLimits, AKeyCharacterTheLibraryWouldAssumeAwayIsRefused) {
  // "[;a]": the TOML library asserts a key character after the bracket (undefined behaviour in a release build).
  EXPECT_THAT(tomlLimitViolation("[;a]\n").value_or(""),
              HasSubstr("line 1: character ';' (0x3B) is not allowed where a key is due"));
  EXPECT_THAT(tomlLimitViolation("x = { ;a = 1 }\n").value_or(""), HasSubstr("is not allowed where a key is due"));
  EXPECT_THAT(tomlLimitViolation("[\n").value_or(""), HasSubstr("where a key is due"));
  EXPECT_THAT(tomlLimitViolation("[\r\r\rscenario]\n").value_or(""), HasSubstr("character 0x0D"));
  EXPECT_THAT(tomlLimitViolation("[a.]\n").value_or(""), HasSubstr("where a key is due"));
  EXPECT_THAT(loadError("[;a]\n"), HasSubstr("scenario.toml:1:2: not valid TOML (character ';'"));
  EXPECT_EQ(tomlLimitViolation("[ \"a;b\" . c ]\n'k;' = 1\n"), std::nullopt);  // quoted: any character
}

TEST(TomlLimits, NonAsciiOutsideStringsAndCommentsIsRefused) {
  // "a = 1 é": the TOML library reaches an unreachable branch on such whitespace candidates.
  EXPECT_THAT(tomlLimitViolation("a = 1 \xC3\xA9\n").value_or(""),
              HasSubstr("character 0xC3 is not allowed after a value"));
  EXPECT_THAT(tomlLimitViolation("a = [1, \xC3\xA9]\n").value_or(""),
              HasSubstr("value '(not printable)' is not allowed"));
  EXPECT_THAT(tomlLimitViolation("[a] \xC3\xA9\n").value_or(""), HasSubstr("after a table header"));
  EXPECT_THAT(loadError("a = 1 \xC3\xA9\n"), HasSubstr("scenario.toml:1:7: not valid TOML (character 0xC3"));
  EXPECT_EQ(tomlLimitViolation("a = \"\xC3\xA9\" # \xC3\xA9\n"), std::nullopt);  // in a string and a comment
}

TEST(TomlLimits, ValuesAreStringsNumbersBooleansArraysOrInlineTables) {
  for (const char* good : {"a = 1\n", "a = -1.5e-3\n", "a = +inf\n", "a = nan\n", "a = 0x1F\n", "a = 1_000\n",
                           "a = true\n", "a = [1, 2, ]\n", "a = [\n  1, # one\n  2,\n]\n", "a = []\n", "a = {}\n",
                           "a = { b = 1, c = [2] }\n", "a = 'lit'\n", "a = \"\"\"\nmulti\n\"\"\"\n", "a = 1\r\n"}) {
    EXPECT_EQ(tomlLimitViolation(good), std::nullopt) << good;
  }
  // Dates and times are not used; the library assumes a digit where a time starts ("1979-05-27T:").
  EXPECT_THAT(tomlLimitViolation("a = 1979-05-27T07:32:00Z\n").value_or(""),
              HasSubstr("value '1979-05-27T07:32:00Z' is not allowed (expected a string, a number"));
  EXPECT_THAT(tomlLimitViolation("a = 1979-05-27T:\n").value_or(""), HasSubstr("dates and times are not used"));
  // A value is due: the library assumes one is there.
  EXPECT_THAT(tomlLimitViolation("a =\n").value_or(""), HasSubstr("where a value is due"));
  EXPECT_THAT(tomlLimitViolation("a = [1,,2]\n").value_or(""), HasSubstr("where a value is due"));
  EXPECT_THAT(tomlLimitViolation("a = [1 2]\n").value_or(""), HasSubstr("in an array (expected ',' or ']')"));
  EXPECT_THAT(tomlLimitViolation("a = 1 2\n").value_or(""), HasSubstr("after a value"));
  EXPECT_THAT(tomlLimitViolation("a = tru\n").value_or(""), HasSubstr("value 'tru' is not allowed"));
}

TEST(TomlLimits, ErrorsNameTheLine) {
  const std::string text = "a = 1\nb = 2\n\nc = " + repeated("[", 40) + "\n";
  EXPECT_THAT(tomlLimitViolation(text).value_or(""), StartsWith("line 4: "));
}

TEST(TomlLimits, AFileLargerThanOneMebibyteIsRefusedBeforeItIsParsed) {
  // A 2 MB wrong-length array: refused by size, with a short line, instead of a long parse and a huge message.
  const std::string text = "[scenario]\nx = [" + repeated("1,", 1'000'000) + "1]\n";
  const std::string what = loadError(text);
  EXPECT_THAT(what, AllOf(HasSubstr("the file holds more than 1048576 bytes"), HasSubstr("expected at most")));
  EXPECT_LT(what.size(), 300U);
}

TEST(TomlLimits, ScanningArbitraryBytesNeverRunsOffTheText) {
  // Unterminated strings, lone quotes, a backslash at the very end, cut-off headers and arrays, a NUL byte: each
  // ends the scan with a verdict on one line, and the loader refuses the file.
  for (const std::string& text :
       {std::string("a = \"abc"), std::string("a = '''abc"), std::string("a = \"\\"), std::string("[a"),
        std::string("a = [1, {b = "), std::string("= = = ["), std::string("\"\"\""), std::string("x\0y = 1", 7)}) {
    const std::optional<std::string> verdict = tomlLimitViolation(text);
    ASSERT_NE(verdict, std::nullopt) << text;
    EXPECT_THAT(*verdict, AllOf(StartsWith("line 1: "), Not(HasSubstr("\n"))));
    EXPECT_NE(loadError(text), "") << text;
  }
  // A NUL inside a string is the parser's to refuse, after the scan.
  EXPECT_EQ(tomlLimitViolation(std::string("a = \"x\0y\"", 9)), std::nullopt);
  EXPECT_NE(loadError(std::string("a = \"x\0y\"", 9)), "");
}

}  // namespace
}  // namespace funnelfc::sim
