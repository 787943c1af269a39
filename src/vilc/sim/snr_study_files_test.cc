#include "vilc/sim/snr_study_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

const std::string kCamera = std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus.yaml";

TEST(SnrStudyFiles, RejectsBadRequestsBeforeAnyWork) {
  const testing::TempDir dir;
  SnrStudyRequest request{.preset = "huge", .out = dir / "study", .camera = kCamera, .seed = 1};
  EXPECT_THAT(RunSnrStudyFiles(request).status().message(), HasSubstr("unknown preset 'huge'"));
  request.preset = "quick";
  request.camera = dir / "none.yaml";
  EXPECT_THAT(RunSnrStudyFiles(request).status().message(), HasSubstr("none.yaml"));
  EXPECT_FALSE(std::filesystem::exists(dir / "study"));
  request.camera = kCamera;
  request.out = dir.Write("file", "") + "/study";
  EXPECT_THAT(RunSnrStudyFiles(request).status().message(), HasSubstr("cannot create"));
}

TEST(SnrStudyFiles, PlottingAnEmptyDirectoryFails) {
  const testing::TempDir dir;
  EXPECT_FALSE(PlotSnrStudy(dir.path().string()));
}

// The directory is an argument of gnuplot, never part of a shell command: a
// path that would close a quote and run `touch` runs nothing.
TEST(SnrStudyFiles, APathIsNeverRunAsAShellCommand) {
  const testing::TempDir dir;
  // A shell would run `touch INJECTED` in the working directory: the temp dir.
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  const std::string name = "x'; touch INJECTED; echo '";
  ASSERT_TRUE(std::filesystem::create_directory(dir.path() / name));
  dir.Write(name + "/plots.gp", "set terminal dumb\nset output 'plot.txt'\nplot x\n");
  const bool plotted = PlotSnrStudy((dir.path() / name).string());
  std::filesystem::current_path(cwd);
  EXPECT_TRUE(plotted);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / name / "plot.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "INJECTED"));
}

}  // namespace
}  // namespace vilc
