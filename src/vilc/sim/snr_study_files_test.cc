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

}  // namespace
}  // namespace vilc
