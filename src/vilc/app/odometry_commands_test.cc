#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/app/cli_testing.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/geometry/so3.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/mapping/map_testing.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using testing::Vilc;

// A textured plane 2 m in front of the reference camera, seen again after (R, t):
// the current image is the reference warped by H = K (R + t n^T / d) K^-1.
class EstimatePairCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    camera_ = CameraModel::Pinhole(640, 480, 500.0, 500.0);
    camera_file_ = dir_ / "camera.yaml";
    ASSERT_TRUE(WriteRosCameraInfo(camera_file_, MakeCameraInfo(camera_, "test")).ok());
    cv::Mat noise(camera_.height, camera_.width, CV_8UC1);
    cv::RNG rng(3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(noise, reference_, cv::Size(0, 0), 2.0);
    cv::normalize(reference_, reference_, 0, 255, cv::NORM_MINMAX);
    ASSERT_TRUE(cv::imwrite(dir_ / "reference.png", reference_));
    const cv::Mat depth(camera_.height, camera_.width, CV_16UC1, cv::Scalar(2000));  // mm
    ASSERT_TRUE(cv::imwrite(dir_ / "depth.png", depth));
  }

  std::string WriteCurrent(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& t) {
    const Eigen::Matrix3d k = camera_.CameraMatrix();
    const Eigen::Matrix3d h =
        k * (rotation + t * Eigen::Vector3d(0, 0, 1).transpose() / 2.0) * k.inverse();
    cv::Mat h_cv(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        h_cv.at<double>(i, j) = h(i, j);
      }
    }
    cv::Mat current;
    cv::warpPerspective(reference_, current, h_cv, reference_.size(), cv::INTER_LINEAR,
                        cv::BORDER_REFLECT);
    std::string path = dir_ / "current.png";
    EXPECT_TRUE(cv::imwrite(path, current));
    return path;
  }

  testing::TempDir dir_;
  CameraModel camera_;
  std::string camera_file_;
  cv::Mat reference_;
};

TEST_F(EstimatePairCommand, PrintsTheMotionOfAWarpedPlane) {
  const Eigen::Vector3d theta(0.004, -0.006, 0.003);
  const Eigen::Vector3d t(0.02, -0.01, 0.03);
  const std::string current = WriteCurrent(ExpSO3(theta), t);
  for (const char* residuals : {"ml", "demo"}) {
    const testing::CommandRun run =
        Vilc({"estimate-pair", "--camera", camera_file_, "--reference", dir_ / "reference.png",
              "--reference-depth", dir_ / "depth.png", "--depth-scale", "0.001", "--current",
              current, "--residuals", residuals, "--json"});
    ASSERT_EQ(run.code, 0) << run.err << run.out;
    const nlohmann::json json = nlohmann::json::parse(run.out);
    EXPECT_EQ(json["status"], "ok");
    const Eigen::Vector3d r_hat(json["rotation_vector"][0], json["rotation_vector"][1],
                                json["rotation_vector"][2]);
    const Eigen::Vector3d t_hat(json["translation"][0], json["translation"][1],
                                json["translation"][2]);
    EXPECT_LT((t_hat - t).norm(), 2e-3) << residuals << "\n" << run.out;
    EXPECT_LT((r_hat - theta).norm(), 1e-3) << residuals;
    EXPECT_GT(json["inliers"].get<int>(), 50);
    EXPECT_EQ(json["covariance"].size(), 6u);
    EXPECT_GT(json["covariance"][0][0].get<double>(), 0.0);
  }
}

TEST_F(EstimatePairCommand, BadInputExitsWithAMessage) {
  // Mismatched sizes.
  cv::Mat small;
  cv::resize(reference_, small, cv::Size(320, 240));
  ASSERT_TRUE(cv::imwrite(dir_ / "small.png", small));
  testing::CommandRun run =
      Vilc({"estimate-pair", "--camera", camera_file_, "--reference", dir_ / "reference.png",
            "--reference-depth", dir_ / "depth.png", "--current", dir_ / "small.png"});
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("320x240"), std::string::npos) << run.err;
  // An empty (unreadable) image file.
  const std::string empty = dir_.Write("empty.png", "");
  run = Vilc({"estimate-pair", "--camera", camera_file_, "--reference", dir_ / "reference.png",
              "--current", empty});
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("cannot read"), std::string::npos) << run.err;
  // A textureless current image: no matches, status in the JSON and exit code 3.
  ASSERT_TRUE(cv::imwrite(dir_ / "blank.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(90))));
  run = Vilc({"estimate-pair", "--camera", camera_file_, "--reference", dir_ / "reference.png",
              "--reference-depth", dir_ / "depth.png", "--current", dir_ / "blank.png", "--json"});
  EXPECT_EQ(run.code, 3);
  EXPECT_EQ(nlohmann::json::parse(run.out)["status"], "too_few_matches");
  // Unknown residual form.
  run = Vilc({"estimate-pair", "--camera", camera_file_, "--reference", dir_ / "reference.png",
              "--current", dir_ / "reference.png", "--residuals", "pixels"});
  EXPECT_EQ(run.code, 2);
}

TEST(SnrStudyCommand, RejectsAnUnknownPreset) {
  testing::TempDir dir;
  const testing::CommandRun run = Vilc({"snr-study", "--preset", "huge", "--out", dir / "study"});
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("huge"), std::string::npos);
}

const std::string kCamera =
    std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_binned4.yaml";

// The reference side from a map: the reference run of the simulated thesis
// cell at 512x272 (configs/cameras/photonfocus_binned4.yaml), its map from the
// recorded camera poses, and the first learning run, whose camera is 0.25 m /
// 0.3 rad off at every waypoint. Estimates are checked against the
// simulator's true deviation T_Cj_Cgt = T_W_Cj^-1 T_W_Cgt.
class EstimatePairFromMap : public ::testing::Test {
 protected:
  void SetUp() override {
#ifdef VILC_SANITIZED
    GTEST_SKIP() << "renders and maps a whole run: tested in the release build";
#endif
    for (int run = 0; run <= 1; ++run) {
      ASSERT_EQ(Vilc({"sim", "run", "--scenario", "thesis", "--camera", kCamera, "--run",
                      std::to_string(run), "--out", dir_ / ("run" + std::to_string(run))})
                    .code,
                0);
    }
    std::string list;
    for (int i = 0; i < 23; ++i) {
      list += fmt::format("run0/images/{:04d}.png\n", i);
    }
    dir_.Write("images.txt", list);
    ASSERT_EQ(Vilc({"map", "--camera", kCamera, "--images", dir_ / "images.txt", "--poses",
                    dir_ / "run0/truth/camera_poses.tum", "--out", dir_ / "map"})
                  .code,
              0);
  }

  // The true camera pose at `waypoint` of run `run`.
  Pose CameraPose(int run, int waypoint) const {
    return ReadTumTrajectory(dir_ / fmt::format("run{}/truth/camera_poses.tum", run))
        .value()[static_cast<size_t>(waypoint)]
        .pose;
  }

  // Renders the cell from `world_from_camera` with noise; the image's path.
  std::string Render(const Pose& world_from_camera, const std::string& name) const {
    const Eigen::Vector3d p = world_from_camera.translation();
    const Eigen::Vector3d r = LogSO3(world_from_camera.linear());
    const std::string pose = fmt::format("{:.12f},{:.12f},{:.12f},{:.12f},{:.12f},{:.12f}", p.x(),
                                         p.y(), p.z(), r.x(), r.y(), r.z());
    EXPECT_EQ(Vilc({"sim", "render", "--camera", kCamera, "--pose", pose, "--noise", "2", "--seed",
                    "7", "--out", dir_ / name})
                  .code,
              0);
    return dir_ / name;
  }

  // Position and rotation error of `vilc estimate-pair` of `image` against
  // map image `waypoint`, with respect to `truth`; NaN if it fails.
  PoseDistance EstimateError(int waypoint, const std::string& image, const Pose& truth) const {
    const testing::CommandRun run =
        Vilc({"estimate-pair", "--reference-map", dir_ / "map", "--waypoint",
              std::to_string(waypoint), "--current", image, "--json"});
    EXPECT_EQ(run.code, 0) << run.err;
    if (run.code != 0) {
      return {std::nan(""), std::nan("")};
    }
    const nlohmann::json json = nlohmann::json::parse(run.out);
    Eigen::Vector3d t;
    Eigen::Vector3d r;
    for (int k = 0; k < 3; ++k) {
      t[k] = json["translation"][k].get<double>();
      r[k] = json["rotation_vector"][k].get<double>();
    }
    return {(t - truth.translation()).norm(),
            RotationAngle(ExpSO3(r) * truth.linear().transpose())};
  }

  testing::TempDir dir_;
};

TEST_F(EstimatePairFromMap, RecoversTheTrueDeviationOfASimulatedRun) {
  for (int waypoint : {3, 12}) {
    const Pose truth = CameraPose(1, waypoint).inverse() * CameraPose(0, waypoint);
    EXPECT_GT(truth.translation().norm(), 0.05);
    const PoseDistance error =
        EstimateError(waypoint, dir_ / fmt::format("run1/images/{:04d}.png", waypoint), truth);
    EXPECT_LT(error.position, 3e-3) << "waypoint " << waypoint;
    EXPECT_LT(error.rotation, 3e-3) << "waypoint " << waypoint;
  }
  // A small deviation, where the ILC works near convergence: the camera 2 mm
  // beside the reference pose. Matches without depth would tilt the
  // translation here (SolverOptions::bearing_only_below_depth_matches): at
  // waypoint 12 they gave an error of 0.49 mm / 0.60 mrad.
  for (int waypoint : {3, 12}) {
    const Pose world_from_reference = CameraPose(0, waypoint);
    Pose world_from_current = world_from_reference;
    world_from_current.translation() += Eigen::Vector3d(0.002, 0.0, 0.0);
    const PoseDistance error =
        EstimateError(waypoint, Render(world_from_current, fmt::format("offset_{}.png", waypoint)),
                      world_from_current.inverse() * world_from_reference);
    std::cout << "2 mm deviation at waypoint " << waypoint << ": error " << 1e3 * error.position
              << " mm / " << 1e3 * error.rotation << " mrad\n";
    EXPECT_LT(error.position, 2.5e-4) << "waypoint " << waypoint;
    EXPECT_LT(error.rotation, 3.5e-4) << "waypoint " << waypoint;
  }
}

// A map needs the reference image's index (checked before the map is read).
TEST(EstimatePairFromMapInput, NeedsTheWaypoint) {
  testing::TempDir dir;
  const testing::CommandRun missing =
      Vilc({"estimate-pair", "--reference-map", dir / "map", "--current", dir / "current.png"});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("--waypoint"), std::string::npos);
}

// The case: a map.vmap whose intrinsics were overwritten (cx = 5,
// k2 = 1e6) gave status ok, 7 cm / 0.27 rad off. Its checksum refuses it
// now; a sound map of another camera than --camera is refused naming the
// value.
TEST(EstimatePairFromMapInput, ACorruptMapOrOneOfAnotherCameraIsAnError) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir / "map");
  const FeatureMap map = testing::SmallMap();
  ASSERT_TRUE(SaveFeatureMap(map, dir / "map/map.vmap").ok());
  ASSERT_TRUE(cv::imwrite(dir / "current.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(128))));
  std::string bytes = ReadTextFile(dir / "map/map.vmap").value();
  // Header 24 bytes, then width and height (int32), then fx fy cx cy skew k1 k2 ...
  const double cx = 5.0;
  const double k2 = 1e6;
  std::memcpy(bytes.data() + 24 + 8 + 2 * 8, &cx, sizeof(cx));
  std::memcpy(bytes.data() + 24 + 8 + 6 * 8, &k2, sizeof(k2));
  ASSERT_TRUE(WriteFileAtomic(dir / "map/map.vmap", bytes).ok());
  const std::vector<std::string> args = {
      "estimate-pair", "--reference-map",  dir / "map", "--waypoint", "0",
      "--current",     dir / "current.png"};
  const testing::CommandRun corrupt = Vilc(args);
  EXPECT_EQ(corrupt.code, 2);
  EXPECT_EQ(corrupt.out, "");
  EXPECT_NE(corrupt.err.find("map/map.vmap' is corrupt: the CRC-32 of its contents is"),
            std::string::npos)
      << corrupt.err;
  // Sound, but built with cx = 5: --camera with the right camera names the difference.
  FeatureMap other = map;
  other.camera.cx = 5.0;
  ASSERT_TRUE(SaveFeatureMap(other, dir / "map/map.vmap").ok());
  ASSERT_TRUE(WriteRosCameraInfo(dir / "cam.yaml", MakeCameraInfo(map.camera, "small")).ok());
  std::vector<std::string> with_camera = args;
  with_camera.insert(with_camera.end(), {"--camera", dir / "cam.yaml"});
  const testing::CommandRun mismatch = Vilc(with_camera);
  EXPECT_EQ(mismatch.code, 2);
  EXPECT_EQ(mismatch.out, "");
  EXPECT_NE(mismatch.err.find("cam.yaml has cx = 31.5, the map " + dir / "map/map.vmap" +
                              " was built with cx = 5"),
            std::string::npos)
      << mismatch.err;
}

}  // namespace
}  // namespace vilc
