#include "vilc/camera/camera_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <Eigen/LU>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// A 640x480 camera with the strong barrel distortion of OpenCV's sample
// images (left_intrinsics.yml) plus some tangential distortion.
CameraModel SampleCamera() {
  CameraModel camera = CameraModel::Pinhole(640, 480, 535.9, 536.4);
  camera.cx = 342.3;
  camera.cy = 235.6;
  camera.distortion = {-0.266, -0.0386, 1.78e-3, -2.81e-4, 0.238};
  return camera;
}

// Random cameras with distortion of either sign, and random points in front
// of them whose normalised coordinates stay within a 90-degree field of view.
class RandomCameras : public ::testing::Test {
 protected:
  CameraModel RandomCamera() {
    std::uniform_real_distribution<double> focal(300.0, 1500.0);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    CameraModel camera = CameraModel::Pinhole(1280, 960, focal(rng_), focal(rng_));
    camera.cx += 20.0 * unit(rng_);
    camera.cy += 20.0 * unit(rng_);
    camera.distortion = {0.2 * unit(rng_), 0.05 * unit(rng_), 2e-3 * unit(rng_), 2e-3 * unit(rng_),
                         0.02 * unit(rng_)};
    return camera;
  }
  Eigen::Vector3d RandomPoint() {
    std::uniform_real_distribution<double> lateral(-0.5, 0.5);
    std::uniform_real_distribution<double> depth(0.3, 10.0);
    const double z = depth(rng_);
    return {lateral(rng_) * z, lateral(rng_) * z, z};
  }
  std::mt19937 rng_{20240611};
};

TEST_F(RandomCameras, ProjectionEqualsOpenCv) {
  double max_error = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const CameraModel camera = RandomCamera();
    std::vector<cv::Point3d> points;
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p = RandomPoint();
      points.emplace_back(p.x(), p.y(), p.z());
    }
    cv::Mat K;
    cv::eigen2cv(camera.CameraMatrix(), K);
    const Eigen::Matrix<double, 5, 1> d = camera.distortion.AsVector();
    const std::vector<double> D(d.data(), d.data() + 5);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, expected);
    for (size_t i = 0; i < points.size(); ++i) {
      const std::optional<Eigen::Vector2d> pixel =
          camera.Project(Eigen::Vector3d(points[i].x, points[i].y, points[i].z));
      ASSERT_TRUE(pixel.has_value());
      EXPECT_MATRIX_NEAR(*pixel, Eigen::Vector2d(expected[i].x, expected[i].y), 1e-9);
      max_error =
          std::max(max_error,
                   (*pixel - Eigen::Vector2d(expected[i].x, expected[i].y)).cwiseAbs().maxCoeff());
    }
  }
  RecordProperty("max_error_px", std::to_string(max_error));
}

TEST_F(RandomCameras, UnprojectInvertsProject) {
  for (int trial = 0; trial < 20; ++trial) {
    CameraModel camera = RandomCamera();
    camera.skew = trial % 2 == 0 ? 0.0 : 0.7;
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p = RandomPoint();
      const std::optional<Eigen::Vector2d> pixel = camera.Project(p);
      ASSERT_TRUE(pixel.has_value());
      StatusOr<Eigen::Vector3d> ray = camera.Unproject(*pixel);
      ASSERT_TRUE(ray.ok()) << ray.status().ToString();
      EXPECT_MATRIX_NEAR(*ray, p / p.z(), 1e-10);
    }
  }
}

TEST_F(RandomCameras, JacobiansMatchCentralDifferences) {
  for (int trial = 0; trial < 10; ++trial) {
    CameraModel camera = RandomCamera();
    camera.skew = 0.3;
    const Eigen::Vector3d p = RandomPoint();
    Matrix23d J_point;
    Matrix2xIntrinsics J_intrinsics;
    ASSERT_TRUE(camera.Project(p, &J_point, &J_intrinsics).has_value());

    // Central differences: truncation error O(h^2 f'''), round-off O(eps f / h).
    Matrix23d numeric_point;
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6 * p.z();
      Eigen::Vector3d plus = p;
      Eigen::Vector3d minus = p;
      plus[k] += h;
      minus[k] -= h;
      numeric_point.col(k) = (*camera.Project(plus) - *camera.Project(minus)) / (2.0 * h);
    }
    EXPECT_MATRIX_NEAR(J_point, numeric_point, 1e-6 * J_point.cwiseAbs().maxCoeff());

    Matrix2xIntrinsics numeric_intrinsics;
    const IntrinsicsVector v = camera.Intrinsics();
    for (int k = 0; k < kNumIntrinsics; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(v[k]));
      CameraModel plus = camera;
      CameraModel minus = camera;
      IntrinsicsVector v_plus = v;
      IntrinsicsVector v_minus = v;
      v_plus[k] += h;
      v_minus[k] -= h;
      plus.SetIntrinsics(v_plus);
      minus.SetIntrinsics(v_minus);
      numeric_intrinsics.col(k) = (*plus.Project(p) - *minus.Project(p)) / (2.0 * h);
    }
    EXPECT_MATRIX_NEAR(J_intrinsics, numeric_intrinsics, 1e-5);
  }
}

TEST(CameraModel, PointsBehindOrOnTheCameraPlaneDoNotProject) {
  const CameraModel camera = SampleCamera();
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, -1.0)).has_value());
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, 0.0)).has_value());
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, std::nan(""))).has_value());
  EXPECT_TRUE(camera.Project(Eigen::Vector3d(0.0, 0.0, 1e-6)).has_value());
}

TEST(CameraModel, PrincipalPointProjectsToItself) {
  const CameraModel camera = SampleCamera();
  EXPECT_MATRIX_NEAR(*camera.Project(Eigen::Vector3d(0, 0, 2)), Eigen::Vector2d(342.3, 235.6), 0.0);
}

TEST(CameraModel, BeyondTheFoldUndistortionFails) {
  // xd = x (1 - r^2) peaks at x = 1/sqrt(3), xd = 0.385: no lens maps to xd = 0.5.
  CameraModel camera = CameraModel::Pinhole(640, 480, 500.0, 500.0);
  camera.distortion.k1 = -1.0;
  StatusOr<Eigen::Vector2d> x = camera.Undistort(Eigen::Vector2d(0.5, 0.0));
  ASSERT_FALSE(x.ok());
  EXPECT_EQ(x.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(x.status().message(), HasSubstr("undistortion of (0.5, 0)"));
  EXPECT_TRUE(camera.Undistort(Eigen::Vector2d(0.3, 0.0)).ok());
}

TEST(CameraModel, InImageUsesPixelCentres) {
  const CameraModel camera = CameraModel::Pinhole(640, 480, 500.0, 500.0);
  EXPECT_TRUE(camera.InImage({-0.5, -0.5}));
  EXPECT_TRUE(camera.InImage({639.49, 479.49}));
  EXPECT_FALSE(camera.InImage({639.5, 100.0}));
  EXPECT_FALSE(camera.InImage({100.0, -0.51}));
  EXPECT_FALSE(camera.InImage({5.0, 100.0}, 10.0));
  EXPECT_TRUE(camera.InImage({10.0, 100.0}, 10.0));
}

TEST(CameraModel, ValidateNamesTheBadParameter) {
  CameraModel camera = SampleCamera();
  EXPECT_TRUE(camera.Validate().ok());
  camera.fx = -1.0;
  EXPECT_THAT(camera.Validate().message(), HasSubstr("fx must be a positive finite number"));
  camera = SampleCamera();
  camera.fy = 0.0;
  EXPECT_THAT(camera.Validate().message(), HasSubstr("fy must be a positive"));
  camera = SampleCamera();
  camera.width = 0;
  EXPECT_THAT(camera.Validate().message(), HasSubstr("image size must be positive, got 0x480"));
  camera = SampleCamera();
  camera.distortion.p2 = std::numeric_limits<double>::infinity();
  EXPECT_THAT(camera.Validate().message(), HasSubstr("p2 must be finite"));
  EXPECT_EQ(camera.Validate().code(), StatusCode::kInvalidArgument);
}

TEST(CameraModel, UndistortionMapsSampleTheDistortedImage) {
  const CameraModel camera = SampleCamera();
  StatusOr<UndistortionMaps> maps = ComputeUndistortionMaps(camera);
  ASSERT_TRUE(maps.ok()) << maps.status().ToString();
  ASSERT_EQ(maps->map_x.rows, 480);
  ASSERT_EQ(maps->map_x.cols, 640);
  // Pixel (u, v) of the undistorted image looks along K^-1 (u, v, 1); the map
  // must point at where the real lens images that ray. Maps are float32.
  const Eigen::Matrix3d K_inv = camera.CameraMatrix().inverse();
  for (int v = 0; v < 480; v += 53) {
    for (int u = 0; u < 640; u += 71) {
      const Eigen::Vector2d expected = *camera.Project(K_inv * Eigen::Vector3d(u, v, 1.0));
      EXPECT_NEAR(maps->map_x.at<float>(v, u), expected.x(), 1e-3);
      EXPECT_NEAR(maps->map_y.at<float>(v, u), expected.y(), 1e-3);
    }
  }
  CameraModel skewed = camera;
  skewed.skew = 1.0;
  EXPECT_THAT(ComputeUndistortionMaps(skewed).status().message(), HasSubstr("skew = 0"));
}

}  // namespace
}  // namespace vilc
