#include "vilc/mapping/map_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/mapping/map_testing.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

const std::string kSourceDir = VILC_SOURCE_DIR;

TEST(MapFiles, ReadsImageLists) {
  const testing::TempDir dir;
  const std::string list =
      dir.Write("list.txt", "# images\n  a.png  # first\n\n\tsub/b.png\r\n/abs/c.png\n");
  EXPECT_THAT(ReadImageList(list).value(),
              ElementsAre(dir / "a.png", dir / "sub/b.png", "/abs/c.png"));
  EXPECT_EQ(ReadImageList(dir.Write("none.txt", "# nothing\n")).status().message(),
            "image list '" + dir / "none.txt" + "' names no images");
  EXPECT_FALSE(ReadImageList(dir / "missing.txt").ok());
}

TEST(MapFiles, MapOptionsFromText) {
  MapFilesRequest request;
  request.method = "thesis";
  request.matcher = "brute_force";
  request.ratio = 0.6;
  request.max_features = 300;
  request.no_double_image = true;
  const MapOptions options = MakeMapOptions(request).value();
  EXPECT_EQ(options.triangulation.method, TriangulationMethod::kThesis);
  EXPECT_EQ(options.match.matcher, MatcherType::kBruteForce);
  EXPECT_DOUBLE_EQ(options.match.ratio, 0.6);
  EXPECT_DOUBLE_EQ(options.multi_descriptor_ratio, 0.6);
  EXPECT_EQ(options.sift.max_features, 300);
  EXPECT_FALSE(options.sift.double_image);
  request.matcher = "kd";
  EXPECT_EQ(MakeMapOptions(request).status().message(),
            "unknown --matcher 'kd' (flann | brute_force)");
  request.matcher = "flann";
  request.method = "midpoint";
  EXPECT_FALSE(MakeMapOptions(request).ok());
}

// Four rendered views of the thesis cell at the first waypoints of the path,
// rendered once per test program (the cases of MapFilesTest run in one
// process: GROUPED_TESTS in CMakeLists.txt).
struct RenderedViews {
  CameraModel camera;
  std::vector<cv::Mat> images;
  std::vector<StampedPose> poses;
};

const RenderedViews& Views() {
  static constexpr int kImages = 4;
  static const RenderedViews* views = [] {
    auto* v = new RenderedViews;
    v->camera = testing::SmallPhotonfocusCamera(kSourceDir);
    const Scene scene = LoadScene(kSourceDir + "/configs/scenes/thesis_cell.yaml").value();
    const Rig rig = LoadRig(kSourceDir + "/configs/rigs/irb120_photonfocus.yaml").value();
    const ThesisPath path = MakeThesisPath(rig.robot).value();
    const std::unique_ptr<Renderer> renderer = Renderer::Create(scene, v->camera).value();
    for (int i = 0; i < kImages; ++i) {
      const Pose world_from_camera = rig.WorldFromCamera(path.joints[i]);
      const RenderResult r = renderer->Render(world_from_camera, SensorOptions{});
      EXPECT_TRUE(r.status.ok()) << r.status.ToString();
      v->images.push_back(r.image);
      v->poses.push_back({0.5 * i, world_from_camera});
    }
    return v;
  }();
  return *views;
}

class MapFilesTest : public ::testing::Test {
 protected:
  static constexpr int kImages = 4;

  void SetUp() override {
    const RenderedViews& views = Views();
    ASSERT_EQ(views.images.size(), static_cast<size_t>(kImages));
    ASSERT_TRUE(
        WriteRosCameraInfo(dir_ / "camera.yaml", MakeCameraInfo(views.camera, "small")).ok());
    std::string list;
    for (int i = 0; i < kImages; ++i) {
      const std::string name = "img" + std::to_string(i) + ".png";
      ASSERT_TRUE(cv::imwrite(dir_ / name, views.images[i]));
      list += name + "\n";
    }
    dir_.Write("images.txt", list);
    ASSERT_TRUE(WriteTumTrajectory(dir_ / "poses.tum", views.poses).ok());
    request_.camera = dir_ / "camera.yaml";
    request_.images = dir_ / "images.txt";
    request_.poses = dir_ / "poses.tum";
    request_.out = dir_ / "map";
  }

  testing::TempDir dir_;
  MapFilesRequest request_;
};

TEST_F(MapFilesTest, BuildsAndWritesTheMap) {
  std::vector<std::string> warnings;
  StatusOr<MapFiles> files = BuildMapFiles(request_, &warnings);
  ASSERT_TRUE(files.ok()) << files.status().ToString();
  EXPECT_TRUE(warnings.empty());
  const FeatureMap& map = files->map;
  ASSERT_EQ(map.images.size(), static_cast<size_t>(kImages));
  EXPECT_GT(map.NumTriangulated(), 100);
  const FeatureMap saved = LoadFeatureMap(request_.out + "/map.vmap").value();
  EXPECT_EQ(saved.tracks.size(), map.tracks.size());
  EXPECT_TRUE(std::filesystem::exists(request_.out + "/points.ply"));
  const nlohmann::json summary =
      nlohmann::json::parse(ReadTextFile(request_.out + "/summary.json").value());
  EXPECT_EQ(summary, nlohmann::json::parse(MapSummaryJson(*files, -1)));
  EXPECT_EQ(summary["images"], kImages);
  EXPECT_EQ(summary["triangulated"], map.NumTriangulated());
  EXPECT_EQ(summary["method"], "strong");
  EXPECT_EQ(summary["per_image"][2]["name"], "img2.png");
  EXPECT_EQ(summary["per_image"][2]["with_depth"], map.images[2].NumWithDepth());
  const std::string text = MapSummaryText(*files, request_.out);
  EXPECT_THAT(text, HasSubstr("map of 4 images (4 usable), strong triangulation\n"));
  EXPECT_THAT(text, HasSubstr(fmt::format("triangulated {}\n", map.NumTriangulated())));
  EXPECT_THAT(text, HasSubstr("  written: " + request_.out + "/map.vmap, "));
}

TEST_F(MapFilesTest, InputErrorsAndWarnings) {
  std::vector<std::string> warnings;
  dir_.Write("three.txt", "img0.png\nimg1.png\nimg2.png\n");
  request_.images = dir_ / "three.txt";
  EXPECT_EQ(BuildMapFiles(request_, &warnings).status().message(),
            fmt::format("{} has 4 poses but {} lists 3 images: one pose per image", request_.poses,
                        request_.images));
  // An unreadable image is skipped with a warning.
  dir_.Write("broken.png", "not a png");
  dir_.Write("with_broken.txt", "img0.png\nimg1.png\nbroken.png\nimg3.png\n");
  request_.images = dir_ / "with_broken.txt";
  ASSERT_TRUE(BuildMapFiles(request_, &warnings).ok());
  ASSERT_FALSE(warnings.empty());
  EXPECT_THAT(warnings[0], HasSubstr("broken.png"));
}

}  // namespace
}  // namespace vilc
