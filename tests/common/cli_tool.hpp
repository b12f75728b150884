#pragma once
// Running a funnelfc command-line tool from a test: arguments quoted for /bin/sh, stdout and stderr captured,
// a timeout so that a hang shows as a failure (status 124) instead of a stuck test.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace funnelfc::test {

struct CliResult {
  int status = -1;  ///< exit status; 128 + signal when killed
  std::string out;
  std::string err;
};

/// One argument for /bin/sh, single-quoted (a line break inside stays part of the argument).
inline std::string quoted(const std::string& arg) {
  std::string q(1, '\'');
  for (const char c : arg) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

/// @p text split at line breaks (without them).
inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    out.push_back(line);
  }
  return out;
}

inline std::string fileText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs @p exe with @p args and no standard input, under `timeout @p timeout_s`; the output goes through files
/// of @p dir (stdout.txt, stderr.txt).
inline CliResult runTool(const std::string& exe, const std::vector<std::string>& args, const std::filesystem::path& dir,
                         const char* timeout_s = "120") {
  const std::filesystem::path out = dir / "stdout.txt";
  const std::filesystem::path err = dir / "stderr.txt";
  std::string command = "timeout ";
  command.append(timeout_s).append(" ").append(quoted(exe));
  for (const std::string& a : args) {
    command.append(" ").append(quoted(a));
  }
  command.append(" >").append(quoted(out.string())).append(" 2>").append(quoted(err.string()));
  command.append(" </dev/null");
  const int raw = std::system(command.c_str());
  CliResult r;
  if (WIFEXITED(raw)) {
    r.status = WEXITSTATUS(raw);
  } else if (WIFSIGNALED(raw)) {
    r.status = 128 + WTERMSIG(raw);
  }
  r.out = fileText(out);
  r.err = fileText(err);
  return r;
}

}  // namespace funnelfc::test
