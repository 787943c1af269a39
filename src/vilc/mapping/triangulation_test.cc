#include "vilc/mapping/triangulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

CameraModel TestCamera() { return CameraModel::Pinhole(640, 340, 340.9, 340.9); }

// Cameras on a line along world x, all looking along +z (camera = world axes).
std::vector<Pose> LineOfCameras(int n, double spacing) {
  std::vector<Pose> world_from_camera;
  world_from_camera.reserve(n);
  for (int i = 0; i < n; ++i) {
    world_from_camera.push_back(MakePose(Eigen::Matrix3d::Identity(), {spacing * i, 0.0, 0.0}));
  }
  return world_from_camera;
}

std::vector<TrackView> Observe(const CameraModel& camera,
                               const std::vector<Pose>& world_from_camera,
                               const Eigen::Vector3d& point, double noise_px, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::vector<TrackView> views;
  for (const Pose& pose : world_from_camera) {
    TrackView v;
    v.camera_from_world = pose.inverse();
    v.pixel = *camera.Project(v.camera_from_world * point);
    if (noise_px > 0.0) {
      v.pixel += Eigen::Vector2d(noise(rng), noise(rng));
    }
    v.ray = *camera.Unproject(v.pixel);
    views.push_back(v);
  }
  return views;
}

class MethodTest : public ::testing::TestWithParam<TriangulationMethod> {
 protected:
  TriangulationOptions Options() const {
    TriangulationOptions o;
    o.method = GetParam();
    return o;
  }
};

TEST_P(MethodTest, ExactWithoutNoise) {
  const CameraModel camera = TestCamera();
  const Eigen::Vector3d point(0.1, -0.05, 1.2);
  const auto views = Observe(camera, LineOfCameras(5, 0.05), point, 0.0, 1);
  const TriangulationResult r = TriangulateTrack(camera, views, Options(), 1);
  ASSERT_TRUE(r.ok()) << TriangulationStatusName(r.status);
  EXPECT_MATRIX_NEAR(r.point_in_world, point, 1e-9);
  for (size_t j = 0; j < views.size(); ++j) {
    EXPECT_TRUE(r.inlier[j]);
    EXPECT_NEAR(r.depth[j], 1.2, 1e-9);  // cameras share the orientation: depth = z
  }
  EXPECT_LT(r.mean_reprojection_px, 1e-6);
  // Widest ray pair: the outer cameras 0.2 m apart at 1.2 m.
  const double widest = std::acos(Eigen::Vector3d(0.1, -0.05, 1.2)
                                      .normalized()
                                      .dot(Eigen::Vector3d(-0.1, -0.05, 1.2).normalized()));
  EXPECT_NEAR(r.max_angle_deg, widest * 180.0 / M_PI, 1e-6);
}

TEST_P(MethodTest, RejectsAWrongObservation) {
  const CameraModel camera = TestCamera();
  const Eigen::Vector3d point(0.05, 0.02, 1.0);
  std::vector<TrackView> views = Observe(camera, LineOfCameras(6, 0.04), point, 0.3, 2);
  // Observation 3 is of another scene point 8 px below (off the epipolar line).
  views[3].pixel.y() += 8.0;
  views[3].ray = *camera.Unproject(views[3].pixel);
  const TriangulationResult r = TriangulateTrack(camera, views, Options(), 7);
  ASSERT_TRUE(r.ok()) << TriangulationStatusName(r.status);
  EXPECT_FALSE(r.inlier[3]);
  EXPECT_TRUE(std::isnan(r.depth[3]));
  EXPECT_NEAR(r.depth[0], 1.0, 0.01);
  EXPECT_LT((r.point_in_world - point).norm(), 0.01);
}

TEST_P(MethodTest, ParallelRaysHaveNoBaseline) {
  const CameraModel camera = TestCamera();
  const auto views = Observe(camera, LineOfCameras(4, 0.0), Eigen::Vector3d(0, 0, 1), 0.0, 1);
  const TriangulationResult r = TriangulateTrack(camera, views, Options(), 1);
  EXPECT_EQ(r.status, TriangulationStatus::kNoBaseline) << TriangulationStatusName(r.status);
}

TEST_P(MethodTest, OneViewIsTooFew) {
  const CameraModel camera = TestCamera();
  const auto views = Observe(camera, LineOfCameras(1, 0.0), Eigen::Vector3d(0, 0, 1), 0.0, 1);
  EXPECT_EQ(TriangulateTrack(camera, views, Options(), 1).status,
            TriangulationStatus::kTooFewViews);
}

INSTANTIATE_TEST_SUITE_P(Methods, MethodTest,
                         ::testing::Values(TriangulationMethod::kThesis,
                                           TriangulationMethod::kStrong),
                         [](const auto& param_info) {
                           return std::string(TriangulationMethodName(param_info.param));
                         });

// The strong method minimises the reprojection error: with 0.5 px noise over
// many views it is at least as accurate as averaging pairwise depths
// (checked over many points so the comparison is statistical, not luck).
TEST(TriangulationTest, StrongIsMoreAccurateThanThesisUnderNoise) {
  const CameraModel camera = TestCamera();
  const std::vector<Pose> cameras = LineOfCameras(8, 0.03);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> xy(-0.3, 0.3);
  std::uniform_real_distribution<double> z(0.8, 1.5);
  double thesis_error = 0.0;
  double strong_error = 0.0;
  TriangulationOptions thesis;
  thesis.method = TriangulationMethod::kThesis;
  thesis.ransac_iterations = 200;
  const TriangulationOptions strong;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(xy(rng), xy(rng) * 0.5, z(rng));
    const auto views = Observe(camera, cameras, p, 0.5, 100 + i);
    const TriangulationResult a = TriangulateTrack(camera, views, thesis, i);
    const TriangulationResult b = TriangulateTrack(camera, views, strong, i);
    ASSERT_TRUE(a.ok() && b.ok());
    thesis_error += std::abs(a.depth[0] - (cameras[0].inverse() * p).z()) / p.z();
    strong_error += std::abs(b.depth[0] - (cameras[0].inverse() * p).z()) / p.z();
  }
  EXPECT_LT(strong_error, thesis_error);
  EXPECT_LT(strong_error / 200, 0.01);
}

// Two-view DLT against OpenCV's cv::triangulatePoints.
TEST(TriangulationTest, DltMatchesOpenCv) {
  const CameraModel camera = TestCamera();
  const std::vector<Pose> cameras = {
      MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0}),
      MakePose(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix(),
               {0.3, 0.02, 0.05})};
  const auto views = Observe(camera, cameras, Eigen::Vector3d(0.2, 0.1, 1.4), 0.7, 3);
  const std::optional<Eigen::Vector3d> ours = TriangulateDlt(views, {0, 1});
  ASSERT_TRUE(ours.has_value());
  cv::Mat P0(3, 4, CV_64F);
  cv::Mat P1(3, 4, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      P0.at<double>(r, c) = views[0].camera_from_world.matrix()(r, c);
      P1.at<double>(r, c) = views[1].camera_from_world.matrix()(r, c);
    }
  }
  cv::Mat x0 = (cv::Mat_<double>(2, 1) << views[0].ray.x(), views[0].ray.y());
  cv::Mat x1 = (cv::Mat_<double>(2, 1) << views[1].ray.x(), views[1].ray.y());
  cv::Mat X;
  cv::triangulatePoints(P0, P1, x0, x1, X);
  const Eigen::Vector3d reference(X.at<double>(0) / X.at<double>(3),
                                  X.at<double>(1) / X.at<double>(3),
                                  X.at<double>(2) / X.at<double>(3));
  // OpenCV does not normalise the equations; both are the algebraic
  // solution, equal to well below the noise.
  EXPECT_MATRIX_NEAR(*ours, reference, 1e-4);
}

TEST(TriangulationTest, SampsonDistanceOfAPointOffTheEpipolarLine) {
  const CameraModel camera = TestCamera();
  // Pure x translation: epipolar lines are image rows, so a v offset of d
  // pixels in one view gives a Sampson distance of d / sqrt(2).
  auto views = Observe(camera, LineOfCameras(2, 0.1), Eigen::Vector3d(0.02, 0.03, 1.0), 0.0, 1);
  EXPECT_NEAR(SampsonDistancePx(views[0], views[1], camera.fx), 0.0, 1e-9);
  views[1].pixel.y() += 3.0;
  views[1].ray = *camera.Unproject(views[1].pixel);
  EXPECT_NEAR(SampsonDistancePx(views[0], views[1], camera.fx), 3.0 / std::sqrt(2.0), 1e-6);
}

TEST(TriangulationTest, OptionsValidateAndMethodNames) {
  TriangulationOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.min_angle_deg = -1;
  EXPECT_EQ(o.Validate().message(), "min_angle_deg must lie in [0, 90), got -1");
  o = {};
  o.method = static_cast<TriangulationMethod>(3);
  EXPECT_EQ(o.Validate().message(), "method must be kThesis or kStrong, got 3");
  o = {};
  o.max_reprojection_px = 0.0;
  EXPECT_EQ(o.Validate().message(), "max_reprojection_px must be > 0, got 0");
  o = {};
  o.max_refine_iterations = -1;
  EXPECT_EQ(o.Validate().message(), "max_refine_iterations must be >= 0, got -1");
  o = {};
  o.epipolar_tolerance_px = -2.0;
  EXPECT_EQ(o.Validate().message(), "epipolar_tolerance_px must be > 0, got -2");
  o = {};
  o.ransac_iterations = 0;
  EXPECT_EQ(o.Validate().message(), "ransac_iterations must be >= 1, got 0");
  EXPECT_EQ(*ParseTriangulationMethod("thesis"), TriangulationMethod::kThesis);
  EXPECT_EQ(*ParseTriangulationMethod("strong"), TriangulationMethod::kStrong);
  EXPECT_FALSE(ParseTriangulationMethod("best").ok());
}

// TriangulateTrack checks its options first: a status and the message, no point.
TEST(TriangulationTest, InvalidOptionsAreAStatus) {
  const CameraModel camera = TestCamera();
  const std::vector<TrackView> views =
      Observe(camera, LineOfCameras(3, 0.1), {0.05, 0.02, 1.0}, 0.0, 1);
  TriangulationOptions o;
  ASSERT_TRUE(TriangulateTrack(camera, views, o, 1).ok());
  o.epipolar_tolerance_px = 0.0;
  const TriangulationResult r = TriangulateTrack(camera, views, o, 1);
  EXPECT_EQ(r.status, TriangulationStatus::kInvalidOptions);
  EXPECT_STREQ(TriangulationStatusName(r.status), "invalid options");
  EXPECT_EQ(r.message, "epipolar_tolerance_px must be > 0, got 0");
  EXPECT_TRUE(r.inlier.empty());
}

}  // namespace
}  // namespace vilc
