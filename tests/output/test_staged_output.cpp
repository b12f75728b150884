// StagedOutput: a run folder or a file is written beside its target and put into place whole; nothing of an old
// output is lost before the new one is complete, and a second writer is refused.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "funnelfc/output/staged_output.hpp"

namespace funnelfc::output {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

void writeText(const fs::path& file, const std::string& text) { std::ofstream(file, std::ios::binary) << text; }

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class StagedOutputTest : public ::testing::Test {
 protected:
  StagedOutputTest() {
    char pattern[] = "/tmp/funnelfc_output_test_XXXXXX";
    dir_ = ::mkdtemp(pattern);
  }
  ~StagedOutputTest() override { fs::remove_all(dir_); }
  StagedOutputTest(const StagedOutputTest&) = delete;
  StagedOutputTest& operator=(const StagedOutputTest&) = delete;

  [[nodiscard]] fs::path run() const { return dir_ / "run"; }
  /// An earlier finished run in run/.
  void earlierRun() const {
    fs::create_directory(run());
    writeText(run() / "metrics.json", "old metrics");
    writeText(run() / "x_position.png", "old plot");
  }
  /// The message of the OutputError that opening @p target throws ("" when none).
  static std::string refusal(const fs::path& target, OutputKind kind, Replace replace) {
    try {
      StagedOutput out(target, kind, replace, "--out");
    } catch (const OutputError& e) {
      return e.what();
    }
    return {};
  }

  fs::path dir_;
};

TEST_F(StagedOutputTest, ANewFolderAppearsOnlyWhenCommitted) {
  StagedOutput out(run(), OutputKind::Folder, Replace::Refuse, "--out");
  EXPECT_EQ(out.path(), dir_ / "run.partial");
  writeText(out.path() / "metrics.json", "new");
  EXPECT_FALSE(fs::exists(run()));
  out.commit();
  EXPECT_EQ(readText(run() / "metrics.json"), "new");
  EXPECT_FALSE(fs::exists(dir_ / "run.partial"));
}

TEST_F(StagedOutputTest, AFinishedRunIsNotReplacedWithoutAllowAndIsLeftAlone) {
  earlierRun();
  const std::string why = refusal(run(), OutputKind::Folder, Replace::Refuse);
  EXPECT_THAT(
      why, AllOf(HasSubstr("--out: '"), HasSubstr("holds a finished run"), HasSubstr("--force"), Not(HasSubstr("\n"))));
  EXPECT_EQ(readText(run() / "metrics.json"), "old metrics");
  EXPECT_FALSE(fs::exists(dir_ / "run.partial"));
  EXPECT_FALSE(fs::exists(dir_ / "run.lock"));
}

TEST_F(StagedOutputTest, AnEmptyFolderMayBeUsedWithoutAllow) {
  fs::create_directory(run());
  EXPECT_EQ(refusal(run(), OutputKind::Folder, Replace::Refuse), "");
}

TEST_F(StagedOutputTest, AReplacementKeepsTheOldRunUntilCommitAndThenNothingOfIt) {
  earlierRun();
  StagedOutput out(run(), OutputKind::Folder, Replace::Allow, "--out");
  writeText(out.path() / "metrics.json", "new metrics");
  EXPECT_EQ(readText(run() / "metrics.json"), "old metrics");  // still the old run while the new one is written
  out.commit();
  EXPECT_EQ(readText(run() / "metrics.json"), "new metrics");
  EXPECT_FALSE(fs::exists(run() / "x_position.png"));  // no file of the old run beside the new data
  EXPECT_FALSE(fs::exists(dir_ / "run.partial"));
}

TEST_F(StagedOutputTest, AnUncommittedOutputGoesAndTheOldRunStays) {
  earlierRun();
  {
    StagedOutput out(run(), OutputKind::Folder, Replace::Allow, "--out");
    writeText(out.path() / "metrics.json", "half a run");
  }  // an error: never committed
  EXPECT_EQ(readText(run() / "metrics.json"), "old metrics");
  EXPECT_FALSE(fs::exists(dir_ / "run.partial"));
  EXPECT_FALSE(fs::exists(dir_ / "run.lock"));
}

TEST_F(StagedOutputTest, FoldersMadeForARefusedOutputAreRemovedAgain) {
  const fs::path deep = dir_ / "a" / "b" / "run";
  {
    const StagedOutput out(deep, OutputKind::Folder, Replace::Refuse, "--out");
    EXPECT_TRUE(fs::is_directory(dir_ / "a" / "b" / "run.partial"));
  }
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(StagedOutputTest, AnInterruptedOutputIsKeptBesideTheUntouchedTarget) {
  earlierRun();
  {
    StagedOutput out(run(), OutputKind::Folder, Replace::Allow, "--out");
    writeText(out.path() / "metrics.json", "interrupted");
    out.keepPartial();
  }
  EXPECT_EQ(readText(run() / "metrics.json"), "old metrics");
  EXPECT_EQ(readText(dir_ / "run.partial" / "metrics.json"), "interrupted");
  // The next writer takes the stale partial over, under the lock.
  StagedOutput next(run(), OutputKind::Folder, Replace::Allow, "--out");
  EXPECT_TRUE(fs::is_empty(next.path()));
}

TEST_F(StagedOutputTest, ASecondWriterIsRefusedAndLeavesTheFirstOnesWorkAlone) {
  StagedOutput first(run(), OutputKind::Folder, Replace::Refuse, "--out");
  writeText(first.path() / "telemetry.csv", "rows");
  const std::string why = refusal(run(), OutputKind::Folder, Replace::Allow);
  EXPECT_THAT(why, AllOf(HasSubstr("is being written by another process (pid " + std::to_string(::getpid())),
                         HasSubstr("run.lock"), Not(HasSubstr("\n"))));
  EXPECT_EQ(readText(first.path() / "telemetry.csv"), "rows");
  first.commit();
  EXPECT_EQ(readText(run() / "telemetry.csv"), "rows");
  EXPECT_FALSE(fs::exists(dir_ / "run.lock"));
}

TEST_F(StagedOutputTest, AFileIsReplacedWholeAndOnlyWithAllow) {
  const fs::path csv = dir_ / "ground.csv";
  writeText(csv, "old");
  EXPECT_THAT(refusal(csv, OutputKind::File, Replace::Refuse), AllOf(HasSubstr("exists"), HasSubstr("--force")));
  StagedOutput out(csv, OutputKind::File, Replace::Allow, "--out");
  EXPECT_EQ(out.path(), dir_ / "ground.csv.partial");
  writeText(out.path(), "new");
  EXPECT_EQ(readText(csv), "old");
  out.commit();
  EXPECT_EQ(readText(csv), "new");
}

TEST_F(StagedOutputTest, WrongKindsAndEmptyPathsAreRefusedOnOneLine) {
  writeText(dir_ / "a_file", "x");
  fs::create_directory(dir_ / "a_folder");
  EXPECT_THAT(refusal(dir_ / "a_file", OutputKind::Folder, Replace::Allow), HasSubstr("is not a folder"));
  EXPECT_THAT(refusal(dir_ / "a_folder", OutputKind::File, Replace::Allow), HasSubstr("is not a regular file"));
  EXPECT_THAT(refusal(dir_ / "a_file" / "run", OutputKind::Folder, Replace::Allow), HasSubstr("is not a folder"));
  EXPECT_THAT(refusal("", OutputKind::Folder, Replace::Allow), HasSubstr("value \"\" is not allowed"));
  EXPECT_THAT(refusal(".", OutputKind::Folder, Replace::Allow), HasSubstr("not '.', '..' or '/'"));
  EXPECT_THAT(refusal("/", OutputKind::Folder, Replace::Allow), HasSubstr("not '.', '..' or '/'"));
  EXPECT_EQ(readText(dir_ / "a_file"), "x");
}

TEST_F(StagedOutputTest, ATrailingSlashNamesTheSameFolder) {
  StagedOutput out(run().string() + "/", OutputKind::Folder, Replace::Refuse, "--out");
  EXPECT_EQ(out.target(), run());
  out.commit();
  EXPECT_TRUE(fs::is_directory(run()));
}

}  // namespace
}  // namespace funnelfc::output
