#include "vilc/sim/renderer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/geometry/so3.h"
#include "vilc/robot/options_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// A checkerboard quad of 12 x 10 squares of 4 cm (9 x 7 inner corners) with
// 32 texels per square (about one texel per pixel in these views), so every
// inner corner sits on a texel boundary.
constexpr int kSquaresX = 12;
constexpr int kSquaresY = 10;
constexpr int kSquareTexels = 32;
constexpr double kSquareSize = 0.04;  // m

SceneObject CheckerboardObject(const Pose& world_from_object) {
  SceneObject board;
  board.name = "board";
  board.type = PrimitiveType::kQuad;
  board.size = {kSquaresX * kSquareSize, kSquaresY * kSquareSize, 0.0};
  board.world_from_object = world_from_object;
  board.texture.procedural.kind = TextureKind::kCheckerboard;
  board.texture.procedural.width = kSquaresX * kSquareTexels;
  board.texture.procedural.height = kSquaresY * kSquareTexels;
  board.texture.procedural.squares_x = kSquaresX;
  board.texture.procedural.squares_y = kSquaresY;
  return board;
}

// The inner corners in the board frame, from the texel coordinates of
// CheckerboardTexture and the quad mapping of scene.h.
std::vector<Eigen::Vector3d> InnerCornersInBoard() {
  std::vector<Eigen::Vector3d> corners;
  const double sx = kSquaresX * kSquareSize;
  const double sy = kSquaresY * kSquareSize;
  for (int j = 2; j <= kSquaresY - 2; ++j) {
    for (int i = 2; i <= kSquaresX - 2; ++i) {
      const double s = static_cast<double>(i) / kSquaresX;
      const double t = static_cast<double>(j) / kSquaresY;
      corners.emplace_back((s - 0.5) * sx, (0.5 - t) * sy, 0.0);
    }
  }
  return corners;
}

// fx != fy and a principal point well off the image centre.
CameraModel TestCamera(bool distorted) {
  CameraModel camera = CameraModel::Pinhole(960, 720, 820.0, 760.0);
  camera.cx = 501.3;
  camera.cy = 338.6;
  if (distorted) {
    camera.distortion = {-0.21, 0.06, 8e-4, -5e-4, 0.0};
  }
  return camera;
}

// The board about 0.75 m in front of a camera at the origin, tilted so the
// squares are foreshortened differently along u and v.
Pose BoardPose() { return PoseFromPositionRotationVector({0.03, -0.02, 0.75}, {0.35, -0.25, 0.1}); }

Pose CameraPose() { return PoseFromPositionRotationVector({0.0, 0.0, 0.0}, {0.02, -0.03, 0.01}); }

struct CornerErrors {
  double rms = 0.0;
  double max = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();  // detected - projected
  int count = 0;
};

// Detects the corners with findChessboardCorners + cornerSubPix and compares
// each with CameraModel::Project of the true corner (nearest detection). The
// error includes the detector's own (about 0.03 px on these rendered edges,
// nearly independent of texture resolution and window size); a convention
// error would show as a mean offset (half a pixel for the pixel-centre
// convention), which stays below 0.01 px.
CornerErrors MeasureCornerErrors(const CameraModel& camera, const cv::Mat& grey,
                                 const Pose& world_from_camera, const Pose& world_from_board) {
  std::vector<cv::Point2f> detected;
  const cv::Size pattern(kSquaresX - 3, kSquaresY - 3);
  const bool found = cv::findChessboardCorners(
      grey, pattern, detected, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  EXPECT_TRUE(found);
  CornerErrors errors;
  if (!found) {
    return errors;
  }
  cv::cornerSubPix(grey, detected, cv::Size(9, 9), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 200, 1e-5));
  const Pose camera_from_board = world_from_camera.inverse() * world_from_board;
  double sum = 0.0;
  for (const Eigen::Vector3d& corner : InnerCornersInBoard()) {
    const Eigen::Vector2d expected = *camera.Project(camera_from_board * corner);
    double best = 1e9;
    Eigen::Vector2d best_error = Eigen::Vector2d::Zero();
    for (const cv::Point2f& d : detected) {
      const Eigen::Vector2d error(d.x - expected.x(), d.y - expected.y());
      if (error.norm() < best) {
        best = error.norm();
        best_error = error;
      }
    }
    errors.mean += best_error;
    sum += best * best;
    errors.max = std::max(errors.max, best);
    ++errors.count;
  }
  errors.rms = std::sqrt(sum / errors.count);
  errors.mean /= errors.count;
  return errors;
}

class CheckerboardRender : public ::testing::TestWithParam<bool> {};

// Acceptance 1: rendered corners land where the camera model projects them.
TEST_P(CheckerboardRender, CornersMatchCameraModelProjection) {
  const bool distorted = GetParam();
  const CameraModel camera = TestCamera(distorted);
  Scene scene;
  scene.name = "checkerboard";
  scene.objects.push_back(CheckerboardObject(BoardPose()));
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(scene, camera);
  ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
  const RenderResult render = (*renderer)->Render(CameraPose());
  ASSERT_TRUE(render.status.ok()) << render.status.ToString();
  ASSERT_EQ(render.image.type(), CV_8UC1);
  ASSERT_EQ(render.image.size(), cv::Size(camera.width, camera.height));
  const CornerErrors errors = MeasureCornerErrors(camera, render.image, CameraPose(), BoardPose());
  ASSERT_EQ(errors.count, (kSquaresX - 3) * (kSquaresY - 3));
  RecordProperty("rms_px", std::to_string(errors.rms));
  std::printf(
      "[ corners ] distortion %s: RMS %.4f px, max %.4f px, mean (%.4f, %.4f) px, %d corners\n",
      distorted ? "on" : "off", errors.rms, errors.max, errors.mean.x(), errors.mean.y(),
      errors.count);
  EXPECT_LT(errors.rms, 0.05);
  EXPECT_LT(errors.max, 0.15);
  EXPECT_LT(errors.mean.norm(), 0.01);
}

// Acceptance 1: the depth image is Z of the ray-plane intersection.
TEST_P(CheckerboardRender, DepthIsMetric) {
  const bool distorted = GetParam();
  const CameraModel camera = TestCamera(distorted);
  Scene scene;
  scene.name = "checkerboard";
  scene.objects.push_back(CheckerboardObject(BoardPose()));
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(scene, camera);
  ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
  const RenderResult render = (*renderer)->Render(CameraPose());
  // Board plane in camera coordinates: normal n, n . p = d.
  const Pose camera_from_board = CameraPose().inverse() * BoardPose();
  const Eigen::Vector3d normal = camera_from_board.linear().col(2);
  const double offset = normal.dot(camera_from_board.translation());
  const Eigen::Vector2d half(0.5 * kSquaresX * kSquareSize - 0.01,
                             0.5 * kSquaresY * kSquareSize - 0.01);
  double max_relative = 0.0;
  double sum_sq = 0.0;
  int count = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray = *camera.Unproject(Eigen::Vector2d(u, v));
      const Eigen::Vector3d p = ray * (offset / normal.dot(ray));
      const Eigen::Vector3d in_board = camera_from_board.inverse() * p;
      if (std::abs(in_board.x()) > half.x() || std::abs(in_board.y()) > half.y()) {
        continue;
      }
      const double z = render.depth.at<float>(v, u);
      ASSERT_GT(z, 0.0) << "pixel " << u << ", " << v;
      const double relative = std::abs(z - p.z()) / p.z();
      max_relative = std::max(max_relative, relative);
      sum_sq += relative * relative;
      ++count;
    }
  }
  ASSERT_GT(count, 50000);
  std::printf("[ depth ] distortion %s: relative error RMS %.2e, max %.2e over %d pixels\n",
              distorted ? "on" : "off", std::sqrt(sum_sq / count), max_relative, count);
  EXPECT_LT(max_relative, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Distortion, CheckerboardRender, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& param_info) {
                           return param_info.param ? "Distorted" : "Pinhole";
                         });

TEST(RendererTest, ProjectionMatrixEqualsCameraModel) {
  CameraModel camera = TestCamera(false);
  camera.skew = 1.7;
  const Eigen::Matrix4d P = GlProjectionMatrix(camera, 0.1, 10.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> lateral(-0.5, 0.5);
  std::uniform_real_distribution<double> depth(0.1, 10.0);
  for (int i = 0; i < 100; ++i) {
    const double z = depth(rng);
    const Eigen::Vector3d p(lateral(rng) * z, lateral(rng) * z, z);
    const Eigen::Vector4d clip = P * p.homogeneous();
    const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
    // GL viewport: window x = (x_ndc + 1) W / 2, pixel centres at i + 1/2.
    const Eigen::Vector2d pixel((ndc.x() + 1.0) * camera.width / 2.0 - 0.5,
                                (ndc.y() + 1.0) * camera.height / 2.0 - 0.5);
    EXPECT_LT((pixel - *camera.Project(p)).norm(), 1e-9);
    EXPECT_NEAR(LinearizeDepth((ndc.z() + 1.0) / 2.0, 0.1, 10.0), z, 1e-9 * z);
  }
}

TextureSpec Procedural(TextureKind kind, uint64_t seed, int size) {
  TextureSpec spec;
  spec.procedural.kind = kind;
  spec.procedural.seed = seed;
  spec.procedural.width = size;
  spec.procedural.height = size;
  return spec;
}

Scene SmallCell() {
  Scene scene;
  scene.name = "small";
  SceneObject wall;
  wall.name = "wall";
  wall.type = PrimitiveType::kQuad;
  wall.size = {3.0, 2.0, 0.0};
  wall.world_from_object = PoseFromPositionRotationVector({0, 0, 1.5}, {0, 0, 0});
  wall.texture = Procedural(TextureKind::kMixed, 21, 512);
  SceneObject crate;
  crate.name = "crate";
  crate.type = PrimitiveType::kBox;
  crate.size = {0.3, 0.3, 0.3};
  crate.world_from_object = PoseFromPositionRotationVector({0.2, 0.1, 0.9}, {0.3, 0.5, 0.1});
  crate.texture = Procedural(TextureKind::kLabels, 22, 256);
  SceneObject drum;
  drum.name = "drum";
  drum.type = PrimitiveType::kCylinder;
  drum.size = {0.12, 0.4, 0.0};
  drum.world_from_object = PoseFromPositionRotationVector({-0.3, 0.0, 1.0}, {1.2, 0, 0});
  drum.texture = Procedural(TextureKind::kNoise, 23, 256);
  scene.objects = {wall, crate, drum};
  return scene;
}

// Acceptance 2: same seed, same image; different seeds, different noise.
TEST(RendererTest, DeterministicImagesAndNoise) {
  const CameraModel camera = TestCamera(true);
  StatusOr<std::unique_ptr<Renderer>> a = Renderer::Create(SmallCell(), camera);
  StatusOr<std::unique_ptr<Renderer>> b = Renderer::Create(SmallCell(), camera);
  ASSERT_TRUE(a.ok() && b.ok());
  SensorOptions sensor;
  sensor.noise_sigma = 2.0;
  sensor.noise_seed = 99;
  sensor.gain = 1.1;
  const RenderResult first = (*a)->Render(CameraPose(), sensor);
  const RenderResult second = (*b)->Render(CameraPose(), sensor);
  const RenderResult again = (*a)->Render(CameraPose(), sensor);
  ASSERT_TRUE(first.status.ok()) << first.status.ToString();
  EXPECT_EQ(cv::norm(first.image, second.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(first.image, again.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(first.depth, second.depth, cv::NORM_INF), 0.0);

  sensor.noise_seed = 100;
  const RenderResult other = (*a)->Render(CameraPose(), sensor);
  cv::Mat difference;
  cv::absdiff(first.image, other.image, difference);
  EXPECT_GT(cv::countNonZero(difference), camera.width * camera.height / 2);
  // The noise has the requested sigma: the difference of two independent
  // draws has sigma * sqrt(2) (away from clipping at 0 and 255).
  cv::Mat d;
  cv::subtract(first.image, other.image, d, cv::noArray(), CV_32F);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(d, mean, stddev);
  EXPECT_NEAR(stddev[0], 2.0 * std::sqrt(2.0), 0.15);
  EXPECT_EQ(cv::norm(first.depth, other.depth, cv::NORM_INF), 0.0);
}

TEST(RendererTest, GainScalesIntensity) {
  const CameraModel camera = TestCamera(false);
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(SmallCell(), camera);
  ASSERT_TRUE(renderer.ok());
  SensorOptions sensor;
  const RenderResult base = (*renderer)->Render(CameraPose(), sensor);
  sensor.gain = 0.5;
  const RenderResult darker = (*renderer)->Render(CameraPose(), sensor);
  cv::Mat expected;
  base.image.convertTo(expected, CV_8U, 0.5);
  EXPECT_LE(cv::norm(expected, darker.image, cv::NORM_INF), 1.0);
  EXPECT_NEAR(cv::mean(darker.image)[0], 0.5 * cv::mean(base.image)[0], 0.5);
}

// Scene change: moving the crate changes exactly the pixels where the crate
// is seen before or after the move, and the moved crate's depth is that of
// a scene with the crate placed at its new pose.
TEST(RendererTest, MovedObjectChangesOnlyItsOwnPixels) {
  const CameraModel camera = TestCamera(false);
  const Scene scene = SmallCell();
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(scene, camera);
  ASSERT_TRUE(renderer.ok());
  const SceneObject& crate = scene.objects[1];
  const ObjectMove move = MoveAboutOrigin(crate, {0.05, -0.03, 0.0}, {0.0, 0.0, 0.2});
  const RenderResult before = (*renderer)->Render(CameraPose());
  const RenderResult after = (*renderer)->Render(CameraPose(), {}, {move});
  ASSERT_TRUE(after.status.ok()) << after.status.ToString();

  // Reference: the crate alone, at its old and at its moved pose.
  Scene moved_scene = scene;
  moved_scene.objects[1].world_from_object = move.moved_from_original * crate.world_from_object;
  StatusOr<std::unique_ptr<Renderer>> reference = Renderer::Create(moved_scene, camera);
  ASSERT_TRUE(reference.ok());
  const RenderResult expected = (*reference)->Render(CameraPose());
  EXPECT_EQ(cv::norm(after.depth, expected.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(after.image, expected.image, cv::NORM_INF), 0.0);

  Scene crate_only;
  crate_only.name = "crate only";
  crate_only.objects = {crate};
  RendererOptions options;
  options.min_hit_fraction = 0.0;
  options.warn_hit_fraction = 0.0;
  StatusOr<std::unique_ptr<Renderer>> mask_renderer = Renderer::Create(crate_only, camera, options);
  ASSERT_TRUE(mask_renderer.ok());
  const cv::Mat old_mask = (*mask_renderer)->Render(CameraPose()).depth > 0;
  const cv::Mat new_mask = (*mask_renderer)->Render(CameraPose(), {}, {move}).depth > 0;
  cv::Mat changed = before.depth != after.depth;
  cv::Mat crate_pixels;
  cv::bitwise_or(old_mask, new_mask, crate_pixels);
  cv::Mat outside;
  cv::bitwise_and(changed, ~crate_pixels, outside);
  EXPECT_GT(cv::countNonZero(changed), 1000);
  EXPECT_EQ(cv::countNonZero(outside), 0);

  const RenderResult unknown =
      (*renderer)->Render(CameraPose(), {}, {ObjectMove{"forklift", Pose::Identity()}});
  EXPECT_THAT(unknown.status.message(), HasSubstr("no such object"));
}

TEST(RendererTest, ApplySensorIsGainPlusNoise) {
  cv::Mat flat(200, 200, CV_32FC1, cv::Scalar(100.25));
  SensorOptions sensor;
  sensor.gain = 1.2;
  const cv::Mat clean = ApplySensor(flat, sensor);
  EXPECT_EQ(cv::norm(clean, cv::Mat(200, 200, CV_8UC1, cv::Scalar(120)), cv::NORM_INF), 0.0);
  sensor.noise_sigma = 3.0;
  sensor.noise_seed = 5;
  const cv::Mat noisy = ApplySensor(flat, sensor);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(noisy, mean, stddev);
  // Rounding adds 1/12 to the variance.
  EXPECT_NEAR(mean[0], 120.3, 0.05);
  // The noise does not depend on the number of threads.
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Mat single_thread = ApplySensor(flat, sensor);
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(single_thread, noisy, cv::NORM_INF), 0.0);
  EXPECT_NEAR(stddev[0], std::sqrt(9.0 + 1.0 / 12.0), 0.05);
  // Saturation, and colour to grey.
  sensor.noise_sigma = 0.0;
  sensor.gain = 4.0;
  EXPECT_EQ(ApplySensor(flat, sensor).at<uint8_t>(0, 0), 255);
  const cv::Mat rgb(4, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  sensor.gain = 1.0;
  const cv::Mat grey = ApplySensor(rgb, sensor);
  ASSERT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(grey.at<uint8_t>(0, 0), 18);  // 0.299 R + 0.587 G + 0.114 B = 18.15
}

TEST(RendererTest, ColourOutputAndAnisotropy) {
  const CameraModel camera = TestCamera(false);
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(SmallCell(), camera);
  ASSERT_TRUE(renderer.ok());
  SensorOptions sensor;
  sensor.monochrome = false;
  const RenderResult render = (*renderer)->Render(CameraPose(), sensor);
  EXPECT_EQ(render.image.type(), CV_8UC3);
  EXPECT_TRUE((*renderer)->anisotropic());  // llvmpipe has the extension
  EXPECT_GT(render.hit_fraction, 0.99);
  EXPECT_TRUE(render.warnings.empty());
}

// Acceptance 7: bad poses give a status, never a silent black image.
TEST(RendererTest, CameraInsideObjectIsReported) {
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(SmallCell(), TestCamera(false));
  ASSERT_TRUE(renderer.ok());
  const RenderResult render =
      (*renderer)->Render(PoseFromPositionRotationVector({0.2, 0.1, 0.9}, {0, 0, 0}));
  EXPECT_EQ(render.status.code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(render.status.message(), HasSubstr("inside object 'crate'"));
}

TEST(RendererTest, FacingNothingIsReported) {
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(SmallCell(), TestCamera(false));
  ASSERT_TRUE(renderer.ok());
  // Turned around (180 deg about y): everything is behind the camera.
  const RenderResult away =
      (*renderer)->Render(PoseFromPositionRotationVector({0, 0, 0}, {0, M_PI, 0}));
  EXPECT_EQ(away.status.code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(away.status.message(), HasSubstr("sees almost nothing"));
  EXPECT_LT(away.hit_fraction, 0.01);
  EXPECT_EQ(cv::countNonZero(away.depth), 0);
  // Turned 60 deg: part of the wall in view, a warning.
  const RenderResult partial =
      (*renderer)->Render(PoseFromPositionRotationVector({0, 0, 0}, {0, 1.05, 0}));
  EXPECT_TRUE(partial.status.ok()) << partial.status.ToString();
  ASSERT_EQ(partial.warnings.size(), 1U);
  EXPECT_THAT(partial.warnings[0], HasSubstr("% of the pixels hit geometry"));
}

TEST(RendererTest, InvalidInputs) {
  RendererOptions options;
  options.near_plane = 0.0;
  EXPECT_THAT(Renderer::Create(SmallCell(), TestCamera(false), options).status().message(),
              HasSubstr("near"));
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(SmallCell(), TestCamera(false));
  ASSERT_TRUE(renderer.ok());
  SensorOptions sensor;
  sensor.noise_sigma = -1.0;
  EXPECT_THAT((*renderer)->Render(CameraPose(), sensor).status.message(), HasSubstr("sigma"));
  TextureSpec missing;
  missing.image_path = "/nonexistent/texture.png";
  Scene scene = SmallCell();
  scene.objects[0].texture = missing;
  EXPECT_THAT(Renderer::Create(scene, TestCamera(false)).status().message(),
              HasSubstr("object 'wall': cannot read texture image '/nonexistent/texture.png'"));
}

TEST(RendererOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<RendererOptions>({
      {[](auto& o) { o.near_plane = 0.0; },
       "near_plane and far_plane must satisfy 0 < near < far < inf, got 0 and 50"},
      {[](auto& o) { o.far_plane = 0.01; },
       "near_plane and far_plane must satisfy 0 < near < far < inf, got 0.05 and 0.01"},
      {[](auto& o) { o.max_anisotropy = 0.5; }, "max_anisotropy must be >= 1, got 0.5"},
      {[](auto& o) { o.max_canvas_scale = std::nan(""); },
       "max_canvas_scale must be >= 1, got nan"},
      {[](auto& o) { o.min_hit_fraction = 0.99; },
       "min_hit_fraction and warn_hit_fraction must satisfy 0 <= min <= warn <= 1, got 0.99 and "
       "0.95"},
  });
}

TEST(SensorOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<SensorOptions>({
      {[](auto& o) { o.gain = 0.0; }, "sensor gain must be positive and finite, got 0"},
      {[](auto& o) { o.noise_sigma = -1.0; }, "sensor noise_sigma must be finite and >= 0, got -1"},
  });
  SensorOptions invalid;
  invalid.gain = -1.0;
  EXPECT_THROW(ApplySensor(cv::Mat(4, 4, CV_8UC1, cv::Scalar(10)), invalid), ContractViolation);
}

}  // namespace
}  // namespace vilc
