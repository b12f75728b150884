#pragma once
/// @file
/// Outputs that never lose data: a run folder or a file is written beside its target and renamed into place
/// only when it is complete, under a lock that refuses a second writer.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace funnelfc::output {

/// An output that cannot be opened or put into place; what() is the one line shown to the user.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class OutputKind : std::uint8_t { Folder, File };

/// Whether an existing, non-empty target may be replaced (the tools' --force).
enum class Replace : std::uint8_t { Refuse, Allow };

/// One output being written beside its target.
///
/// The constructor checks everything before anything on disk changes: the target, when it exists, is of the
/// same kind and, when it holds anything, may be replaced (Replace::Allow); the target's folder exists or can be
/// made. It then takes `<target>.lock` (an advisory lock with the owner's pid inside; a second writer is refused
/// with one line naming it) and makes the staging path `<target>.partial`, removing a stale one that an
/// interrupted earlier writer left. The writer writes into path(); commit() puts it into place: a folder by an
/// atomic exchange with the old one (renameat2 RENAME_EXCHANGE), which is then removed, a file by rename(). At
/// every instant the target is either the old output or the new, complete one.
///
/// Destroyed without commit() (an error): the staging path is removed, and so are the folders the constructor
/// made, unless keepPartial() was called (an interrupted run, left clearly partial for inspection). The lock
/// goes with the object.
class StagedOutput {
 public:
  /// @p option names the command-line option in messages (e.g. "--out").
  StagedOutput(std::filesystem::path target, OutputKind kind, Replace replace, std::string option);
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;
  StagedOutput(StagedOutput&&) = delete;
  StagedOutput& operator=(StagedOutput&&) = delete;

  /// Where the writer writes: `<target>.partial` (a folder that exists, or a file to create).
  [[nodiscard]] const std::filesystem::path& path() const { return staging_; }
  [[nodiscard]] const std::filesystem::path& target() const { return target_; }

  /// Puts the staged output into place and drops the lock; throws OutputError (the staged output is kept then,
  /// and named).
  void commit();
  /// Leaves the staged output where it is when this object goes (an interrupted writer).
  void keepPartial() { keep_partial_ = true; }
  [[nodiscard]] bool committed() const { return committed_; }

 private:
  void lock();
  void prepareStaging();
  /// Removes what an uncommitted output left (unless kept) and drops the lock.
  void release() noexcept;
  void unlock() noexcept;

  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::filesystem::path lock_path_;
  OutputKind kind_;
  std::string option_;
  std::vector<std::filesystem::path> made_folders_;  ///< folders the constructor made, innermost last
  int lock_fd_ = -1;
  bool committed_ = false;
  bool keep_partial_ = false;
};

/// One line for a path in messages: printable, and cut when it is very long.
[[nodiscard]] std::string shown(const std::filesystem::path& path);

}  // namespace funnelfc::output
