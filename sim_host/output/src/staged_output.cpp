#include "funnelfc/output/staged_output.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "funnelfc/text/printable.hpp"

namespace funnelfc::output {
namespace {

namespace fs = std::filesystem;

constexpr int kLockAttempts = 8;  ///< a lock file unlinked under us by its last owner is opened again

fs::path withSuffix(const fs::path& p, const char* suffix) {
  fs::path out = p;
  out += suffix;
  return out;
}

std::string why(int err) { return std::strerror(err); }

/// The pid written in the lock file @p fd, or "unknown".
std::string ownerOf(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) {
    pid.pop_back();
  }
  return pid.empty() ? std::string("unknown") : pid;
}

}  // namespace

std::string shown(const fs::path& path) { return "'" + text::oneLine(path.string(), 200) + "'"; }

StagedOutput::StagedOutput(fs::path target, OutputKind kind, Replace replace, std::string option)
    : kind_(kind), option_(std::move(option)) {
  const char* noun = kind == OutputKind::Folder ? "a run folder" : "a file";
  if (target.empty()) {
    throw OutputError(option_ + ": value \"\" is not allowed (expected a path to " + std::string(noun) + ")");
  }
  target = target.lexically_normal();
  if (!target.has_filename()) {  // "runs/r/" names runs/r
    target = target.parent_path();
  }
  const std::string name = target.filename().string();
  if (name.empty() || name == "." || name == "..") {
    throw OutputError(option_ + ": value " + shown(target) + " is not allowed (expected a path that names " + noun +
                      ", not '.', '..' or '/')");
  }
  target_ = target;
  staging_ = withSuffix(target_, ".partial");
  lock_path_ = withSuffix(target_, ".lock");

  // Everything is checked before anything on disk changes.
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target_, ec);
  if (fs::exists(st)) {
    const bool is_folder = fs::is_directory(st);
    if (kind_ == OutputKind::Folder && !is_folder) {
      throw OutputError(option_ + ": " + shown(target_) +
                        " exists and is not a folder (expected a run folder, or a path that does not exist)");
    }
    if (kind_ == OutputKind::File && !fs::is_regular_file(st)) {
      throw OutputError(option_ + ": " + shown(target_) +
                        " exists and is not a regular file (expected a file, or a path that does not exist)");
    }
    const bool holds_something = is_folder ? !fs::is_empty(target_, ec) : true;
    if (holds_something && replace == Replace::Refuse) {
      throw OutputError(option_ + ": " + shown(target_) + (is_folder ? " holds a finished run" : " exists") +
                        " (pass --force to replace it; it is kept until the new one is complete)");
    }
  }
  fs::path existing = target_.parent_path();
  std::vector<fs::path> missing;
  while (!existing.empty() && !fs::exists(existing, ec)) {
    missing.push_back(existing);
    existing = existing.parent_path();
  }
  const fs::path where = existing.empty() ? fs::path(".") : existing;
  if (!fs::is_directory(where, ec)) {
    throw OutputError(option_ + ": " + shown(target_) + " cannot be made (" + shown(where) + " is not a folder)");
  }
  if (::access(where.c_str(), W_OK | X_OK) != 0) {
    throw OutputError(option_ + ": " + shown(target_) + " cannot be made (" + shown(where) + ": " + why(errno) + ")");
  }

  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (!fs::create_directory(*it, ec) && ec) {
      throw OutputError(option_ + ": cannot make the folder " + shown(*it) + " (" + ec.message() + ")");
    }
    made_folders_.push_back(*it);
  }
  try {
    lock();
    prepareStaging();
  } catch (...) {
    release();  // nothing of a refused output stays behind
    throw;
  }
}

StagedOutput::~StagedOutput() { release(); }

void StagedOutput::release() noexcept {
  std::error_code ec;
  if (!committed_ && !keep_partial_ && lock_fd_ >= 0) {  // the staging path is ours only under the lock
    fs::remove_all(staging_, ec);
  }
  unlock();
  if (!committed_ && !keep_partial_) {
    for (auto it = made_folders_.rbegin(); it != made_folders_.rend(); ++it) {
      fs::remove(*it, ec);  // only when empty: another writer may have put something there meanwhile
    }
  }
  made_folders_.clear();
}

void StagedOutput::unlock() noexcept {
  if (lock_fd_ >= 0) {
    ::unlink(lock_path_.c_str());  // unlinked while held: a writer that opened it before sees it and opens again
    ::close(lock_fd_);
    lock_fd_ = -1;
  }
}

void StagedOutput::lock() {
  for (int attempt = 0; attempt < kLockAttempts; ++attempt) {
    const int fd = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw OutputError(option_ + ": cannot make the lock " + shown(lock_path_) + " (" + why(errno) + ")");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string owner = ownerOf(fd);
      ::close(fd);
      if (err == EWOULDBLOCK) {
        throw OutputError(option_ + ": " + shown(target_) + " is being written by another process (pid " + owner +
                          ", lock " + shown(lock_path_) + "): wait for it or choose another path");
      }
      throw OutputError(option_ + ": cannot lock " + shown(lock_path_) + " (" + why(err) + ")");
    }
    struct stat held {};
    struct stat named {};
    if (::fstat(fd, &held) == 0 && ::stat(lock_path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev) {
      lock_fd_ = fd;
      const std::string pid = std::to_string(::getpid()) + "\n";
      if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
        throw OutputError(option_ + ": cannot write the lock " + shown(lock_path_) + " (" + why(errno) + ")");
      }
      return;
    }
    ::close(fd);  // its last owner unlinked it after we opened it: take the new one
  }
  throw OutputError(option_ + ": cannot lock " + shown(lock_path_) + " (it keeps being replaced)");
}

void StagedOutput::prepareStaging() {
  std::error_code ec;
  fs::remove_all(staging_, ec);  // a stale partial output of an interrupted writer: ours now, under the lock
  if (ec) {
    throw OutputError(option_ + ": cannot remove the stale " + shown(staging_) + " (" + ec.message() + ")");
  }
  if (kind_ == OutputKind::Folder && !fs::create_directory(staging_, ec)) {
    throw OutputError(option_ + ": cannot make the folder " + shown(staging_) + " (" +
                      (ec ? ec.message() : std::string("it exists")) + ")");
  }
}

void StagedOutput::commit() {
  std::error_code ec;
  const bool replacing = fs::exists(fs::symlink_status(target_, ec));
  if (kind_ == OutputKind::Folder && replacing) {
    // One step: the target becomes the new folder and the staging path the old one, which then goes.
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      keep_partial_ = true;
      throw OutputError(option_ + ": cannot put " + shown(staging_) + " into place (" + why(errno) + "); " +
                        shown(target_) + " is unchanged and the new output is kept beside it");
    }
    committed_ = true;
    fs::remove_all(staging_, ec);
    unlock();
    return;
  }
  if (::rename(staging_.c_str(), target_.c_str()) != 0) {
    keep_partial_ = true;
    throw OutputError(option_ + ": cannot put " + shown(staging_) + " into place (" + why(errno) + "); " +
                      shown(target_) + " is unchanged and the new output is kept beside it");
  }
  committed_ = true;
  unlock();
}

}  // namespace funnelfc::output
