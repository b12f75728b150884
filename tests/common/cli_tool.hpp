#pragma once
// Running a funnelfc command-line tool from a test: arguments quoted for /bin/sh, stdout and stderr captured,
// a timeout so that a hang shows as a failure (status 124) instead of a stuck test.

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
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

/// A tool running in the background (posix_spawn), its output going to files of a folder, for tests that act on
/// it while it runs (a second writer, a signal).
class BackgroundTool {
 public:
  BackgroundTool(const std::string& exe, const std::vector<std::string>& args, const std::filesystem::path& dir,
                 const std::string& name)
      : out_(dir / (name + ".stdout.txt")), err_(dir / (name + ".stderr.txt")) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> words = {exe};
    words.insert(words.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& w : words) {
      argv.push_back(w.data());
    }
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), environ) != 0) {
      pid_ = -1;
    }
    posix_spawn_file_actions_destroy(&actions);
  }
  ~BackgroundTool() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  BackgroundTool(const BackgroundTool&) = delete;
  BackgroundTool& operator=(const BackgroundTool&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }
  void signal(int sig) const {
    if (pid_ > 0) {
      kill(pid_, sig);
    }
  }
  /// Waits for the tool to end (at most @p timeout; then it is killed) and returns its status and output.
  CliResult wait(std::chrono::seconds timeout = std::chrono::seconds(60)) {
    CliResult r;
    int raw = 0;
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0 && waitpid(pid_, &raw, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() >= give_up) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &raw, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
    if (WIFEXITED(raw)) {
      r.status = WEXITSTATUS(raw);
    } else if (WIFSIGNALED(raw)) {
      r.status = 128 + WTERMSIG(raw);
    }
    r.out = fileText(out_);
    r.err = fileText(err_);
    return r;
  }

 private:
  std::filesystem::path out_;
  std::filesystem::path err_;
  pid_t pid_ = -1;
};

/// Waits up to @p timeout for @p path to exist.
inline bool waitForPath(const std::filesystem::path& path, std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!std::filesystem::exists(path)) {
    if (std::chrono::steady_clock::now() >= give_up) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

}  // namespace funnelfc::test
