#pragma once
/// @file
/// Test helpers: variants of the reference scenario and vehicle written into a fresh folder per test, and the
/// matcher for SPEC §6's "one clear line naming the field, the value and what is allowed".

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace funnelfc::test {

inline const std::filesystem::path kSourceDir{FUNNELFC_SOURCE_DIR};
inline const std::filesystem::path kPaperScenario = kSourceDir / "sim_host/scenarios/paper.toml";
inline const std::filesystem::path kPaperVehicle = kSourceDir / "board_configs/paper_quad/vehicle.toml";

inline std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void writeText(const std::filesystem::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) {
    ADD_FAILURE() << "cannot write " << file;
  }
}

/// A folder of its own for one test, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "funnelfc_sim_test_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      ADD_FAILURE() << "mkdtemp failed for " << pattern;
    }
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(std::string_view name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// A TOML document edited line by line. The reference files are plain `key = value` lines under table headers,
/// which is all these edits need.
class TomlText {
 public:
  explicit TomlText(const std::string& text) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      lines_.push_back(line);
    }
  }

  /// Sets `key = value` in the table whose header is @p header ("[gains.x]", "[[faults]]" for the first fault,
  /// "" for the top level): replaces the key's line, or adds it after the header; adds the table when absent.
  TomlText& set(std::string_view header, std::string_view key, std::string_view value) {
    const std::string line = std::string(key) + " = " + std::string(value);
    const Section s = section(header);
    if (!s.found) {
      lines_.emplace_back("");
      lines_.emplace_back(header);
      lines_.push_back(line);
      return *this;
    }
    for (std::size_t i = s.first; i < s.end; ++i) {
      if (isKeyLine(lines_[i], key)) {
        lines_[i] = line;
        return *this;
      }
    }
    lines_.insert(lines_.begin() + static_cast<std::ptrdiff_t>(s.first), line);
    return *this;
  }

  /// Removes the key's line from the table @p header.
  TomlText& remove(std::string_view header, std::string_view key) {
    const Section s = section(header);
    for (std::size_t i = s.first; s.found && i < s.end; ++i) {
      if (isKeyLine(lines_[i], key)) {
        lines_.erase(lines_.begin() + static_cast<std::ptrdiff_t>(i));
        return *this;
      }
    }
    ADD_FAILURE() << "no key " << key << " under " << header;
    return *this;
  }

  /// Appends raw lines at the end of the document.
  TomlText& append(std::string_view text) {
    lines_.emplace_back(text);
    return *this;
  }

  [[nodiscard]] std::string str() const {
    std::string out;
    for (const std::string& l : lines_) {
      out += l;
      out += '\n';
    }
    return out;
  }

 private:
  struct Section {
    bool found;
    std::size_t first;  ///< first line after the header
    std::size_t end;    ///< the next header, or the end
  };

  static std::string trimmed(std::string_view line) {
    line = line.substr(0, line.find('#'));
    const auto b = line.find_first_not_of(" \t");
    if (b == std::string_view::npos) {
      return {};
    }
    const auto e = line.find_last_not_of(" \t");
    return std::string(line.substr(b, e - b + 1));
  }
  static bool isHeader(std::string_view line) { return trimmed(line).starts_with("["); }
  static bool isKeyLine(std::string_view line, std::string_view key) {
    const std::string t = trimmed(line);
    if (!t.starts_with(key)) {
      return false;
    }
    const auto rest = t.find_first_not_of(" \t", key.size());
    return rest != std::string::npos && t[rest] == '=';
  }

  [[nodiscard]] Section section(std::string_view header) const {
    std::size_t first = 0;
    if (!header.empty()) {
      std::size_t h = 0;
      while (h < lines_.size() && trimmed(lines_[h]) != header) {
        ++h;
      }
      if (h == lines_.size()) {
        return {false, 0, 0};
      }
      first = h + 1;
    }
    std::size_t end = first;
    while (end < lines_.size() && !isHeader(lines_[end])) {
      ++end;
    }
    return {true, first, end};
  }

  std::vector<std::string> lines_;
};

/// The reference scenario, pointing at a vehicle file next to it.
inline TomlText paperScenario() {
  TomlText t(readText(kPaperScenario));
  t.set("[scenario]", "vehicle", "\"vehicle.toml\"");
  return t;
}

inline TomlText paperVehicle() { return TomlText(readText(kPaperVehicle)); }

/// Fixture: a fresh folder with editable copies of the reference scenario and vehicle.
class ScenarioFiles : public ::testing::Test {
 protected:
  /// Writes vehicle.toml and scenario.toml into the folder; returns the scenario's path.
  std::filesystem::path writeFiles() {
    writeText(vehiclePath(), vehicle.str());
    writeText(scenarioPath(), scenario.str());
    return scenarioPath();
  }
  [[nodiscard]] std::filesystem::path scenarioPath() const { return dir / "scenario.toml"; }
  [[nodiscard]] std::filesystem::path vehiclePath() const { return dir / "vehicle.toml"; }

  TempDir dir;
  TomlText scenario = paperScenario();
  TomlText vehicle = paperVehicle();
};

/// SPEC §6: one line that names the file, the field (quoted, full dotted path), the offending value and what is
/// allowed.
inline ::testing::Matcher<const std::string&> isOneLineNaming(const std::filesystem::path& file,
                                                              const std::string& field, const std::string& value,
                                                              const std::string& allowed) {
  using ::testing::AllOf;
  using ::testing::HasSubstr;
  using ::testing::Not;
  using ::testing::StartsWith;
  return AllOf(Not(HasSubstr("\n")), StartsWith(file.string() + ":"), HasSubstr("'" + field + "'"), HasSubstr(value),
               HasSubstr(allowed));
}

}  // namespace funnelfc::test
