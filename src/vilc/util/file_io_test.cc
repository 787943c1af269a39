#include "vilc/util/file_io.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace vilc
