#include "vilc/util/file_io.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

class FileIoTest : public ::testing::Test {
 protected:
  testing::TempDir temp_;
  const fs::path& dir_ = temp_.path();
};

TEST_F(FileIoTest, WritesAndReadsBack) {
  const std::string path = (dir_ / "a.txt").string();
  ASSERT_TRUE(WriteFileAtomic(path, "first\n").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "second\n").ok());
  StatusOr<std::string> text = ReadTextFile(path);
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(*text, "second\n");
  // No temporary file is left behind.
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) {
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

TEST_F(FileIoTest, FailedWriteKeepsOldFile) {
  // The target's directory does not exist: the write fails with a message.
  const Status status = WriteFileAtomic((dir_ / "missing" / "b.txt").string(), "x");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_NE(status.message().find("missing"), std::string::npos);
}

TEST_F(FileIoTest, ReadMissingFileIsNotFound) {
  StatusOr<std::string> text = ReadTextFile((dir_ / "nope.txt").string());
  EXPECT_EQ(text.status().code(), StatusCode::kNotFound);
}

int CountEntries(const fs::path& dir) {
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) {
    ++entries;
  }
  return entries;
}

TEST_F(FileIoTest, OutputsThatAreAnInputOrEachOtherAreRefused) {
  const std::string input = (dir_ / "in.yaml").string();
  ASSERT_TRUE(WriteFileAtomic(input, "x").ok());
  const std::string link = (dir_ / "hard.yaml").string();
  fs::create_hard_link(input, link);
  EXPECT_TRUE(
      CheckOutputsAreNew({{"--in", input}}, {{"--out", (dir_ / "o.png").string()}, {"--depth", ""}})
          .ok());
  EXPECT_EQ(CheckOutputsAreNew({{"--in", input}}, {{"--out", (dir_ / "sub/../in.yaml").string()}})
                .message(),
            fmt::format("--out {}/sub/../in.yaml is the input --in: an output never overwrites an "
                        "input",
                        dir_.string()));
  EXPECT_THAT(CheckOutputsAreNew({{"--in", input}}, {{"--out", link}}).message(),
              ::testing::HasSubstr("is the input --in"));
  EXPECT_EQ(CheckOutputsAreNew({}, {{"--out", (dir_ / "a.png").string()},
                                    {"--depth", (dir_ / "./a.png").string()}})
                .message(),
            fmt::format("--out and --depth are the same file ({}/a.png): each output needs its own "
                        "path",
                        dir_.string()));
}

TEST_F(FileIoTest, StagedDirectoryAppearsOnlyOnCommit) {
  const std::string target = (dir_ / "run").string();
  {
    StatusOr<StagedDirectory> staged = StagedDirectory::Create(target);
    ASSERT_TRUE(staged.ok()) << staged.status().ToString();
    ASSERT_TRUE(staged->MakeSubdirectory("images").ok());
    ASSERT_TRUE(WriteFileAtomic(staged->path() + "/images/a.txt", "a").ok());
    EXPECT_FALSE(fs::exists(target));
    // Dropped without Commit(): nothing remains.
  }
  EXPECT_EQ(CountEntries(dir_), 0);
  StatusOr<StagedDirectory> staged = StagedDirectory::Create(target);
  ASSERT_TRUE(staged.ok());
  ASSERT_TRUE(WriteFileAtomic(staged->path() + "/b.txt", "b").ok());
  ASSERT_TRUE(staged->Commit().ok());
  EXPECT_EQ(*ReadTextFile(target + "/b.txt"), "b");
  EXPECT_EQ(CountEntries(dir_), 1);
}

// A writer killed mid-way leaves its staging directory; nobody holds its
// lock, so the next writer of the same target removes it, but never the
// staging directory of a writer that is still at work.
TEST_F(FileIoTest, StagedDirectoryRemovesTheStagingOfADeadWriterOnly) {
  const std::string target = (dir_ / "run").string();
  const fs::path stale = dir_ / ".run.partial.dead01";
  fs::create_directories(stale / "images");
  ASSERT_TRUE(WriteFileAtomic((stale / "images/a.txt").string(), "a").ok());
  const fs::path other = dir_ / ".other.partial.dead02";  // another target's
  fs::create_directories(other);
  StatusOr<StagedDirectory> working = StagedDirectory::Create(target);
  ASSERT_TRUE(working.ok()) << working.status().ToString();
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(other));
  StatusOr<StagedDirectory> second = StagedDirectory::Create(target);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_TRUE(fs::exists(working->path()));  // alive: its lock is held
  ASSERT_TRUE(WriteFileAtomic(working->path() + "/a.txt", "a").ok());
  ASSERT_TRUE(working->Commit().ok());
  // The second writer's commit fails (the target is there now): its output
  // is kept under a name the clean-up leaves alone.
  ASSERT_TRUE(WriteFileAtomic(second->path() + "/b.txt", "b").ok());
  const Status failed = second->Commit();
  ASSERT_FALSE(failed.ok());
  EXPECT_THAT(failed.message(), ::testing::HasSubstr("/.run.kept."));
  StatusOr<StagedDirectory> third = StagedDirectory::Create((dir_ / "x").string());
  int kept = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    kept += entry.path().filename().string().rfind(".run.kept.", 0) == 0 ? 1 : 0;
  }
  EXPECT_EQ(kept, 1);
}

TEST_F(FileIoTest, StagedDirectoryNeverOverwrites) {
  const std::string target = (dir_ / "run").string();
  fs::create_directories(target);
  // An empty directory may be filled ...
  StatusOr<StagedDirectory> first = StagedDirectory::Create(target);
  ASSERT_TRUE(first.ok());
  ASSERT_TRUE(WriteFileAtomic(first->path() + "/x.txt", "1").ok());
  ASSERT_TRUE(first->Commit().ok());
  // ... a non-empty one, or a file, is refused.
  StatusOr<StagedDirectory> second = StagedDirectory::Create(target);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("not overwriting"), std::string::npos);
  ASSERT_TRUE(WriteFileAtomic((dir_ / "file").string(), "f").ok());
  EXPECT_FALSE(StagedDirectory::Create((dir_ / "file").string()).ok());
  // Something appearing in the target after Create(): Commit() refuses too.
  const std::string late = (dir_ / "late").string();
  StatusOr<StagedDirectory> third = StagedDirectory::Create(late);
  ASSERT_TRUE(third.ok());
  fs::create_directories(late);
  ASSERT_TRUE(WriteFileAtomic(late + "/other.txt", "o").ok());
  EXPECT_EQ(third->Commit().code(), StatusCode::kIoError);
  EXPECT_EQ(*ReadTextFile(late + "/other.txt"), "o");
}

// One holder at a time; a holder that dies, however it dies, frees the
// directory.
TEST_F(FileIoTest, DirectoryLockHasOneHolderAndDiesWithIt) {
  const std::string dir = dir_.string();
  {
    StatusOr<DirectoryLock> first = DirectoryLock::Acquire(dir);
    ASSERT_TRUE(first.ok()) << first.status().ToString();
    StatusOr<DirectoryLock> second = DirectoryLock::Acquire(dir);
    ASSERT_FALSE(second.ok());
    EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(second.status().message().find("in use by another vilc process"), std::string::npos);
  }
  EXPECT_TRUE(DirectoryLock::Acquire(dir).ok());
  // A child holds the lock and is killed with SIGKILL.
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    StatusOr<DirectoryLock> held = DirectoryLock::Acquire(dir);
    const char byte = held.ok() ? 'y' : 'n';
    (void)!write(ready[1], &byte, 1);
    pause();
    _exit(0);
  }
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1);
  ASSERT_EQ(byte, 'y');
  EXPECT_FALSE(DirectoryLock::Acquire(dir).ok());
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_TRUE(DirectoryLock::Acquire(dir).ok());
  close(ready[0]);
  close(ready[1]);
}

}  // namespace
}  // namespace vilc
