#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/app/cli_testing.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/mapping/map_testing.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::Vilc;

const std::string kSource = VILC_SOURCE_DIR;
constexpr int kImages = 4;

// A small reference run: a 640x340 camera, rendered views of the first
// waypoints of the thesis path with 1 grey level of noise. Rendered once per
// test program (the cases of MapCommandTest run in one process:
// GROUPED_TESTS in CMakeLists.txt).
struct RenderedViews {
  CameraModel camera;
  std::vector<cv::Mat> images;
  std::vector<StampedPose> poses;
};

const RenderedViews& Views() {
  static const RenderedViews* views = [] {
    auto* v = new RenderedViews;
    v->camera = testing::SmallPhotonfocusCamera(kSource);
    const Scene scene = LoadScene(kSource + "/configs/scenes/thesis_cell.yaml").value();
    const Rig rig = LoadRig(kSource + "/configs/rigs/irb120_photonfocus.yaml").value();
    const ThesisPath path = MakeThesisPath(rig.robot).value();
    const std::unique_ptr<Renderer> renderer = Renderer::Create(scene, v->camera).value();
    for (int i = 0; i < kImages; ++i) {
      SensorOptions sensor;
      sensor.noise_sigma = 1.0;
      sensor.noise_seed = i;
      const Pose world_from_camera = rig.WorldFromCamera(path.joints[i]);
      const RenderResult r = renderer->Render(world_from_camera, sensor);
      EXPECT_TRUE(r.status.ok()) << r.status.ToString();
      v->images.push_back(r.image);
      v->poses.push_back({0.5 * i, world_from_camera});
    }
    return v;
  }();
  return *views;
}

// The run on disk: the camera file, the PNGs, their list and a TUM file.
class MapCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const RenderedViews& views = Views();
    ASSERT_EQ(views.images.size(), static_cast<size_t>(kImages));
    ASSERT_TRUE(
        WriteRosCameraInfo(dir_ / "camera.yaml", MakeCameraInfo(views.camera, "small")).ok());
    std::string list = "# reference images\n";
    for (int i = 0; i < kImages; ++i) {
      const std::string name = "img" + std::to_string(i) + ".png";
      ASSERT_TRUE(cv::imwrite(dir_ / name, views.images[i]));
      list += name + "\n";
    }
    poses_ = views.poses;
    dir_.Write("images.txt", list);
    ASSERT_TRUE(WriteTumTrajectory(dir_ / "poses.tum", poses_).ok());
  }

  std::vector<std::string> Args(const std::string& poses = "poses.tum") const {
    return {
        "map",        "--camera", dir_ / "camera.yaml", "--images", dir_ / "images.txt", "--poses",
        dir_ / poses, "--out",    dir_ / "map"};
  }

  testing::TempDir dir_;
  std::vector<StampedPose> poses_;
};

TEST_F(MapCommandTest, BuildsTheMapAndPrintsASummary) {
  const testing::CommandRun run = Vilc(Args());
  ASSERT_EQ(run.code, kExitOk) << run.err;
  EXPECT_THAT(run.out, HasSubstr("map of 4 images (4 usable), strong triangulation"));
  EXPECT_THAT(run.out, HasSubstr("median reprojection error"));
  EXPECT_THAT(run.out, HasSubstr("img3.png"));
  const FeatureMap map = LoadFeatureMap(dir_ / "map/map.vmap").value();
  EXPECT_EQ(map.images.size(), 4u);
  EXPECT_EQ(map.camera.width, 640);
  EXPECT_GT(map.NumTriangulated(), 300);
  // The poses are the given ones, refined by the bundle adjustment: these
  // are exact, so it moves them by the noise of the features only.
  const Pose& refined = map.images[2].world_from_camera;
  EXPECT_LT((refined.translation() - poses_[2].pose.translation()).norm(), 2e-4);
  EXPECT_LT(Eigen::AngleAxisd(refined.linear().transpose() * poses_[2].pose.linear()).angle(),
            5e-4);
  EXPECT_THAT(run.out, HasSubstr("bundle adjustment: 4 cameras"));
  const nlohmann::json summary =
      nlohmann::json::parse(ReadTextFile(dir_ / "map/summary.json").value());
  EXPECT_EQ(summary["triangulated"].get<int>(), map.NumTriangulated());
  EXPECT_EQ(summary["per_image"][1]["with_depth"].get<int>(), map.images[1].NumWithDepth());
  EXPECT_LT(summary["median_reprojection_px"].get<double>(), 1.0);
  const std::string ply = ReadTextFile(dir_ / "map/points.ply").value();
  EXPECT_THAT(ply, HasSubstr("element vertex " + std::to_string(map.NumTriangulated()) + "\n"));
}

// --no-double-image starts SIFT at the image's own resolution: no keypoint
// of the doubled octave (sizes 1.6-3.2 px) is left, and fewer features.
TEST_F(MapCommandTest, NoDoubleImageLeavesOutTheFinestOctave) {
  ASSERT_EQ(Vilc(Args()).code, kExitOk);
  std::vector<std::string> args = Args();
  args.back() = dir_ / "map_native";
  args.emplace_back("--no-double-image");
  const testing::CommandRun run = Vilc(args);
  ASSERT_EQ(run.code, kExitOk) << run.err;
  const FeatureMap doubled = LoadFeatureMap(dir_ / "map/map.vmap").value();
  const FeatureMap native = LoadFeatureMap(dir_ / "map_native/map.vmap").value();
  for (int i = 0; i < kImages; ++i) {
    const ImageFeatures& f = native.images[i].features;
    EXPECT_LT(f.size(), doubled.images[i].features.size() * 3 / 4);
    for (const Keypoint& k : f.keypoints) {
      // An octave-0 keypoint is at least sigma * 2^(-0.5 / 3) * 2 px wide.
      ASSERT_GT(k.size, 2.8) << "image " << i;
    }
  }
  EXPECT_GT(native.NumTriangulated(), 150);
}

TEST_F(MapCommandTest, UnreadableAndBlankImagesAreSkippedWithWarnings) {
  dir_.Write("img1.png", "not a png");
  ASSERT_TRUE(cv::imwrite(dir_ / "img2.png", cv::Mat(340, 640, CV_8UC1, cv::Scalar(128))));
  const testing::CommandRun run = Vilc(Args());
  ASSERT_EQ(run.code, kExitOk) << run.err;
  EXPECT_THAT(run.err, HasSubstr("warning: image 1 (img1.png): could not be read"));
  EXPECT_THAT(run.err, HasSubstr("warning: image 2 (img2.png): no SIFT features"));
  EXPECT_THAT(run.out, HasSubstr("map of 4 images (2 usable)"));
  EXPECT_THAT(run.out, HasSubstr("(skipped)"));
}

// Bad inputs give clear errors and write no map (one test: the fixture
// renders the run once per test).
TEST_F(MapCommandTest, RejectsBadInputsWithClearMessages) {
  std::vector<StampedPose> three(poses_.begin(), poses_.begin() + 3);
  ASSERT_TRUE(WriteTumTrajectory(dir_ / "three.tum", three).ok());
  testing::CommandRun run = Vilc(Args("three.tum"));
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("has 3 poses but"));
  EXPECT_THAT(run.err, HasSubstr("lists 4 images"));

  std::vector<StampedPose> same = poses_;
  for (StampedPose& p : same) {
    p.pose = poses_[0].pose;
  }
  ASSERT_TRUE(WriteTumTrajectory(dir_ / "same.tum", same).ok());
  run = Vilc(Args("same.tum"));
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("no baseline"));
  EXPECT_THAT(run.err, HasSubstr("identical"));

  std::vector<std::string> args = Args();
  args.insert(args.end(), {"--method", "best"});
  run = Vilc(args);
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("unknown triangulation method 'best'"));

  dir_.Write("images.txt", "# nothing\n\n");
  run = Vilc(Args());
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("names no images"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "map/map.vmap"));
}

}  // namespace
}  // namespace vilc
