#include "vilc/camera/calibration.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/so3.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr char kSampleDir[] = "/usr/share/doc/opencv-doc/examples/data";

// The 13 images OpenCV's sample calibrated to produce left_intrinsics.yml
// (its calibration.yml lists them; left10.jpg does not exist, and left.jpg is
// a 612x459 picture of something else).
std::vector<std::string> SampleImages() {
  std::vector<std::string> paths;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    paths.push_back(fmt::format("{}/left{:02d}.jpg", kSampleDir, i));
  }
  return paths;
}

bool SampleImagesInstalled() {
  for (const std::string& path : SampleImages()) {
    if (!fs::exists(path)) {
      return false;
    }
  }
  return fs::exists(std::string(kSampleDir) + "/left_intrinsics.yml");
}

CameraModel TrueCamera() {
  CameraModel camera = CameraModel::Pinhole(640, 480, 520.0, 522.0);
  camera.cx = 321.7;
  camera.cy = 238.2;
  camera.distortion = {-0.21, 0.06, 8e-4, -4e-4, -0.01};
  return camera;
}

// Views of a 9x6, 25 mm board 0.35-0.55 m in front of the camera, tilted up
// to about 35 degrees about random axes, fully inside the image.
std::vector<ChessboardView> SyntheticViews(const CameraModel& camera,
                                           const ChessboardOptions& board, int count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const std::vector<Eigen::Vector3d> points = ChessboardPoints(board);
  const Eigen::Vector3d centre((board.cols - 1) * board.square_size / 2.0,
                               (board.rows - 1) * board.square_size / 2.0, 0.0);
  std::vector<ChessboardView> views;
  while (static_cast<int>(views.size()) < count) {
    const Eigen::Matrix3d R = ExpSO3(0.6 * Eigen::Vector3d(unit(rng), unit(rng), 0.3 * unit(rng)));
    const Eigen::Vector3d t(0.05 * unit(rng), 0.04 * unit(rng), 0.45 + 0.1 * unit(rng));
    ChessboardView view;
    view.image_path = fmt::format("view{}", views.size());
    bool inside = true;
    for (const Eigen::Vector3d& p : points) {
      const std::optional<Eigen::Vector2d> pixel = camera.Project(R * (p - centre) + t);
      inside = inside && pixel && camera.InImage(*pixel, 5.0);
      if (pixel) {
        view.corners.push_back(*pixel);
      }
    }
    if (inside) {
      views.push_back(std::move(view));
    }
  }
  return views;
}

TEST(Calibration, RecoversSyntheticCamera) {
  const CameraModel truth = TrueCamera();
  CalibrationOptions options;
  const std::vector<ChessboardView> views = SyntheticViews(truth, options.board, 12);
  StatusOr<CalibrationResult> result = CalibrateFromViews(views, 640, 480, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  // The only error is the float rounding of the corners (~1e-5 px).
  EXPECT_LT(result->rms_px, 1e-4);
  EXPECT_MATRIX_NEAR(result->camera.Intrinsics().head<4>(), truth.Intrinsics().head<4>(), 1e-3);
  EXPECT_MATRIX_NEAR(result->camera.distortion.AsVector(), truth.distortion.AsVector(), 1e-4);
  ASSERT_EQ(result->views.size(), 12U);
  EXPECT_EQ(result->views[3].image_path, "view3");
}

TEST(Calibration, ClearErrors) {
  CalibrationOptions options;
  const std::vector<ChessboardView> views = SyntheticViews(TrueCamera(), options.board, 3);
  EXPECT_THAT(CalibrateFromViews({views[0], views[1]}, 640, 480, options).status().message(),
              HasSubstr("found in 2 views; calibration needs at least 3"));
  std::vector<ChessboardView> short_view = views;
  short_view[1].corners.pop_back();
  EXPECT_THAT(CalibrateFromViews(short_view, 640, 480, options).status().message(),
              HasSubstr("view 'view1' has 53 corners, the 9x6 board has 54"));
  options.board.square_size = 0.0;
  EXPECT_EQ(CalibrateFromViews(views, 640, 480, options).status().message(),
            "board.square_size must be > 0 (m), got 0");
  options.board = {6, 6};
  EXPECT_EQ(options.Validate().message(),
            "board.cols and rows must differ: the 6x6 board is square, its corner order ambiguous");

  const std::string missing = (fs::temp_directory_path() / "vilc_no_such_image.png").string();
  StatusOr<CalibrationResult> result = CalibrateFromImages({missing}, CalibrationOptions{});
  EXPECT_EQ(result.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(result.status().message(), HasSubstr("vilc_no_such_image.png' does not exist"));
  const std::string not_image = (fs::temp_directory_path() / "vilc_not_an_image.png").string();
  std::ofstream(not_image) << "text";
  EXPECT_THAT(CalibrateFromImages({not_image}, CalibrationOptions{}).status().message(),
              HasSubstr("vilc_not_an_image.png' cannot be read as an image"));
  fs::remove(not_image);
  EXPECT_THAT(CalibrateFromImages({}, CalibrationOptions{}).status().message(),
              HasSubstr("no calibration images"));
}

TEST(Calibration, OptionsNameTheInvalidField) {
  CalibrationOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.board.cols = 1;
  EXPECT_EQ(options.Validate().message(), "board.cols must be >= 2 (inner corners), got 1");
  options = {};
  options.board.rows = 0;
  EXPECT_EQ(options.Validate().message(), "board.rows must be >= 2 (inner corners), got 0");
  options = {};
  options.board.square_size = std::numeric_limits<double>::infinity();
  EXPECT_EQ(options.Validate().message(), "board.square_size must be finite, got inf");
  options = {};
  options.board.subpixel_half_window = 0;
  EXPECT_EQ(options.Validate().message(), "board.subpixel_half_window must be >= 1, got 0");
  options = {};
  options.min_views = 2;
  EXPECT_EQ(options.Validate().message(), "min_views must be >= 3 (Zhang's method), got 2");
  EXPECT_EQ(CalibrateFromImages({"a.png"}, options).status().message(),
            "min_views must be >= 3 (Zhang's method), got 2");
  // The helpers without a status take a valid board as a contract.
  const ChessboardOptions square{6, 6};
  EXPECT_THROW(ChessboardPoints(square), ContractViolation);
  EXPECT_THROW(DetectChessboard(cv::Mat(8, 8, CV_8UC1), square), ContractViolation);
}

TEST(Calibration, OpenCvSampleImagesMatchTheReference) {
  if (!SampleImagesInstalled()) {
    GTEST_SKIP() << "OpenCV sample images not installed in " << kSampleDir << " (opencv-doc)";
  }
  StatusOr<CameraModel> reference =
      ReadCameraModel(std::string(kSampleDir) + "/left_intrinsics.yml");
  ASSERT_TRUE(reference.ok()) << reference.status().ToString();

  CalibrationOptions options;       // 9x6, 25 mm: the defaults
  options.fix_aspect_ratio = true;  // as the reference (flags: 2)
  int progress_calls = 0;
  StatusOr<CalibrationResult> result =
      CalibrateFromImages(SampleImages(), options, [&](int done, int total, const std::string&) {
        ++progress_calls;
        EXPECT_EQ(total, 13);
        EXPECT_EQ(done, progress_calls);
      });
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  std::cout << result->Summary();
  EXPECT_EQ(progress_calls, 13);
  EXPECT_TRUE(result->skipped.empty());
  ASSERT_EQ(result->views.size(), 13U);
  const CameraModel& camera = result->camera;
  // Same detector settings and solver as the sample: within 1 px of the reference
  // (fx = fy = 535.92, cx = 342.28, cy = 235.57), RMS within 0.05 px of its 0.3926.
  EXPECT_NEAR(camera.fx, reference->fx, 1.0);
  EXPECT_NEAR(camera.fy, reference->fy, 1.0);
  EXPECT_DOUBLE_EQ(camera.fx, camera.fy);
  EXPECT_NEAR(camera.cx, reference->cx, 1.0);
  EXPECT_NEAR(camera.cy, reference->cy, 1.0);
  EXPECT_NEAR(result->rms_px, 0.3926, 0.05);
  EXPECT_LT(result->rms_px, 1.0);
  // The reference's worst view is left02.jpg (1.18 px); every other is below 0.4 px.
  for (const CalibratedView& view : result->views) {
    EXPECT_LT(view.rms_px, view.image_path.ends_with("left02.jpg") ? 1.5 : 0.5) << view.image_path;
  }
  RecordProperty("fx", fmt::format("{:.4f}", camera.fx));
  RecordProperty("cx", fmt::format("{:.4f}", camera.cx));
  RecordProperty("cy", fmt::format("{:.4f}", camera.cy));
  RecordProperty("rms_px", fmt::format("{:.4f}", result->rms_px));
}

TEST(Calibration, ImagesWithoutTheBoardAreSkippedAndListed) {
  if (!SampleImagesInstalled()) {
    GTEST_SKIP() << "OpenCV sample images not installed in " << kSampleDir << " (opencv-doc)";
  }
  // A 10x6 board is not in these images: every image is skipped, and too few
  // views remain.
  CalibrationOptions options;
  options.board.cols = 10;
  std::vector<std::string> images = SampleImages();
  images.resize(4);
  StatusOr<CalibrationResult> result = CalibrateFromImages(images, options);
  EXPECT_THAT(result.status().message(), HasSubstr("found in 0 views"));
  EXPECT_THAT(result.status().message(), HasSubstr("4 of 4 images skipped"));

  // A 612x459 image among 640x480 ones is named.
  images.push_back(std::string(kSampleDir) + "/left.jpg");
  if (fs::exists(images.back())) {
    EXPECT_THAT(CalibrateFromImages(images, CalibrationOptions{}).status().message(),
                HasSubstr("left.jpg' is 612x459, but"));
  }
}

}  // namespace
}  // namespace vilc
