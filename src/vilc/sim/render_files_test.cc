#include "vilc/sim/render_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/robot/rig.h"
#include "vilc/sim/sim_testing.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

using testing::kConfigs;

RenderRequest SmallRequest(const testing::TempDir& dir) {
  RenderRequest request;
  request.scene = kConfigs + "/scenes/thesis_cell.yaml";
  request.camera = dir.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  request.rig = kConfigs + "/rigs/irb120_photonfocus.yaml";
  request.out = dir / "view.png";
  return request;
}

TEST(RenderFiles, PoseFromTextOrThesisWaypoint) {
  const testing::TempDir dir;
  RenderRequest request = SmallRequest(dir);
  request.pose = "0.4,0.1,0.5,3.0,0.1,0.2";
  const Pose pose = RenderRequestPose(request).value();
  EXPECT_LT(
      Distance(pose, PoseFromPositionRotationVector({0.4, 0.1, 0.5}, {3.0, 0.1, 0.2})).position,
      1e-15);
  request.waypoint = 8;
  EXPECT_EQ(RenderRequestPose(request).status().message(),
            "give exactly one of --pose and --waypoint");
  request.pose.clear();
  const Rig rig = LoadRig(request.rig).value();
  const Pose expected = rig.WorldFromCamera(MakeThesisPath(rig.robot)->joints[8]);
  EXPECT_LT(Distance(RenderRequestPose(request).value(), expected).position, 1e-15);
  request.waypoint = kThesisWaypoints;
  EXPECT_EQ(RenderRequestPose(request).status().message(), "--waypoint 23 is not in [0, 22]");
  request.waypoint = -1;
  EXPECT_FALSE(RenderRequestPose(request).ok());
  request.pose = "1,2";
  EXPECT_THAT(RenderRequestPose(request).status().message(), HasSubstr("--pose: "));
}

TEST(RenderFiles, DepthInMillimetresAndPngRoundTrip) {
  const testing::TempDir dir;
  cv::Mat depth(2, 2, CV_32FC1);
  depth.at<float>(0, 0) = 0.0F;
  depth.at<float>(0, 1) = 1.25F;
  depth.at<float>(1, 0) = 0.0004F;
  depth.at<float>(1, 1) = 3.0F;
  const cv::Mat mm = DepthMillimetres(depth);
  ASSERT_EQ(mm.type(), CV_16UC1);
  EXPECT_EQ(mm.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(mm.at<uint16_t>(0, 1), 1250);
  EXPECT_EQ(mm.at<uint16_t>(1, 0), 0);
  EXPECT_EQ(mm.at<uint16_t>(1, 1), 3000);
  ASSERT_TRUE(WritePng(dir / "d.png", mm).ok());
  const cv::Mat read = cv::imread(dir / "d.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(read.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(read != mm), 0);
  EXPECT_FALSE(WritePng(dir / "missing/d.png", mm).ok());
}

TEST(RenderFiles, RendersAWaypointToFiles) {
  const testing::TempDir dir;
  RenderRequest request = SmallRequest(dir);
  request.waypoint = 8;
  request.depth = dir / "depth.png";
  StatusOr<RenderedView> view = RenderRequestedView(request);
  ASSERT_TRUE(view.ok()) << view.status().ToString();
  ASSERT_TRUE(view->result.status.ok()) << view->result.status.ToString();
  EXPECT_GT(view->result.hit_fraction, 0.95);
  ASSERT_TRUE(WriteRenderedView(request, *view).ok());
  const cv::Mat image = cv::imread(request.out, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.cols, 256);
  EXPECT_EQ(image.rows, 136);
  EXPECT_EQ(cv::imread(request.depth, cv::IMREAD_UNCHANGED).type(), CV_16UC1);
  const StatusOr<std::string> line = view->ToJson();
  ASSERT_TRUE(line.ok()) << line.status().ToString();
  const nlohmann::json json = nlohmann::json::parse(*line);
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(json["position"][k].get<double>(), view->world_from_camera.translation()[k]);
  }
  EXPECT_DOUBLE_EQ(json["hit_fraction"].get<double>(), view->result.hit_fraction);
  EXPECT_THAT(view->Summary(request.out), HasSubstr("rendered 256x136 to " + request.out + " ("));
}

// JSON has no NaN: a view whose pose is not a number is an error naming the
// field, never null.
TEST(RenderFiles, AViewJsonWithANonFiniteFigureIsAnError) {
  RenderedView view;
  view.result.hit_fraction = 0.5;
  EXPECT_EQ(view.ToJson().value(),
            R"({"position":[0.0,0.0,0.0],"rotation_vector":[0.0,0.0,0.0],"hit_fraction":0.5})");
  view.world_from_camera.translation().y() = std::nan("");
  const StatusOr<std::string> json = view.ToJson();
  EXPECT_EQ(json.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(json.status().message(),
            "the rendered view: position[1] is not a finite number: the result is not usable");
}

TEST(RenderFiles, RequestErrors) {
  const testing::TempDir dir;
  RenderRequest request = SmallRequest(dir);
  request.waypoint = 3;
  request.camera = dir / "none.yaml";
  EXPECT_THAT(RenderRequestedView(request).status().message(), HasSubstr("none.yaml"));
  request.out.clear();
  EXPECT_EQ(RenderRequestedView(request).status().message(), "--out is required");
}

}  // namespace
}  // namespace vilc
