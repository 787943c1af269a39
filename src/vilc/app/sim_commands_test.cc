#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/app/cli_testing.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/sim_testing.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using testing::CommandRun;
using ::testing::HasSubstr;
using testing::TempDir;
using testing::Vilc;

TEST(SimCommands, RendersAThesisWaypointWithDepth) {
  const TempDir dir;
  const std::string camera = dir.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  const CommandRun run = Vilc({"sim", "render", "--camera", camera, "--waypoint", "8", "--out",
                               dir / "wp8.png", "--depth", dir / "wp8_depth.png", "--json"});
  ASSERT_EQ(run.code, kExitOk) << run.err;
  // The pose printed is the rig camera at the thesis path's waypoint 8 (corner B).
  StatusOr<Rig> rig =
      LoadRig(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml");
  ASSERT_TRUE(rig.ok());
  const Pose expected = rig->WorldFromCamera(MakeThesisPath(rig->robot)->joints[8]);
  const nlohmann::json json = nlohmann::json::parse(run.out);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(json["position"][k].get<double>(), expected.translation()[k], 1e-12);
  }
  EXPECT_GT(json["hit_fraction"].get<double>(), 0.95);
  // A textured grey image, not a blank one, and a 16-bit depth in mm.
  const cv::Mat image = cv::imread(dir / "wp8.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_8UC1);
  EXPECT_EQ(image.cols, 256);
  EXPECT_EQ(image.rows, 136);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0], 10.0);
  const cv::Mat depth = cv::imread(dir / "wp8_depth.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  double min_mm = 0.0;
  double max_mm = 0.0;
  cv::minMaxLoc(depth, &min_mm, &max_mm, nullptr, nullptr, depth > 0);
  EXPECT_GT(min_mm, 100.0);   // nothing closer than 10 cm to the camera
  EXPECT_LT(max_mm, 5000.0);  // the cell is a few metres across
}

TEST(SimCommands, ClearErrorsAndNoImageForBadViews) {
  const TempDir dir;
  const std::string camera = dir.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  CommandRun run = Vilc({"sim", "render", "--camera", camera, "--waypoint", "3", "--pose",
                         "0,0,1,0,0,0", "--out", dir / "x.png"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("exactly one of --pose and --waypoint"));
  run = Vilc({"sim", "render", "--camera", camera, "--waypoint", "23", "--out", dir / "x.png"});
  EXPECT_THAT(run.err, HasSubstr("--waypoint 23 is not in [0, 22]"));
  // 100 m away, looking further away: the camera sees nothing.
  run = Vilc({"sim", "render", "--camera", camera, "--pose", "100,0,1,0,1.5707963,0", "--out",
              dir / "nothing.png"});
  EXPECT_EQ(run.code, kExitNotSolved);
  EXPECT_THAT(run.err, HasSubstr("error:"));
  EXPECT_FALSE(std::filesystem::exists(dir / "nothing.png"));
  run = Vilc({"sim", "render", "--scene", dir / "none.yaml", "--camera", camera, "--pose",
              "0,0,1,0,0,0", "--out", dir / "x.png"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("none.yaml"));
  // An output never replaces an input, and two outputs never share a file.
  const std::string before = testing::kSmallPhotonfocusCameraInfo;
  run = Vilc({"sim", "render", "--camera", camera, "--waypoint", "1", "--out", camera});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("--out " + camera +
                                 " is the input --camera: an output never overwrites an input"));
  EXPECT_EQ(ReadTextFile(camera).value(), before);
  run = Vilc({"sim", "render", "--camera", camera, "--waypoint", "1", "--out", dir / "v.png",
              "--depth", dir / "./v.png"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("--out and --depth are the same file"));
  EXPECT_FALSE(std::filesystem::exists(dir / "v.png"));
}

// `vilc sim run` writes what a real run records plus the truth; the files
// parse back and agree with each other.
TEST(SimCommands, RunRecordsImagesJointsAndTruth) {
  const TempDir dir;
  const std::string camera = dir.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  const std::string commanded = dir / "commanded.csv";
  CommandRun path = Vilc({"sim", "path", "--out", commanded});
  ASSERT_EQ(path.code, kExitOk) << path.err;
  const std::string out = dir / "run_0";
  CommandRun run = Vilc({"sim", "run", "--scenario", "thesis", "--camera", camera, "--commanded",
                         commanded, "--run", "0", "--out", out, "--truth-depth", "--json"});
  ASSERT_EQ(run.code, kExitOk) << run.err;
  const nlohmann::json json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["waypoints"].get<int>(), 23);
  EXPECT_EQ(json["gain"].get<double>(), 1.0);
  StatusOr<JointTable> joints = ReadJointTable(out + "/joints.csv", 6);
  StatusOr<JointTable> sent = ReadJointTable(out + "/commanded.csv", 6);
  StatusOr<JointTable> planned = ReadJointTable(commanded, 6);
  StatusOr<std::vector<StampedPose>> truth = ReadTumTrajectory(out + "/truth/camera_poses.tum");
  ASSERT_TRUE(joints.ok() && sent.ok() && planned.ok() && truth.ok());
  ASSERT_EQ(joints->joints.size(), 23U);
  ASSERT_TRUE(joints->has_times());
  ASSERT_EQ(truth->size(), 23U);
  for (size_t i = 0; i < 23; ++i) {
    EXPECT_EQ(sent->joints[i], planned->joints[i]);
    EXPECT_DOUBLE_EQ((*truth)[i].time, joints->times[i]);
    // Encoder noise of the preset is 2e-5 rad; the trigger moves the arm by less than 0.02 rad.
    EXPECT_LT((joints->joints[i] - planned->joints[i]).cwiseAbs().maxCoeff(), 0.02);
    const cv::Mat image =
        cv::imread(fmt::format("{}/images/{:04d}.png", out, i), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(image.type(), CV_8UC1) << i;
    EXPECT_EQ(image.cols, 256);
    const cv::Mat depth =
        cv::imread(fmt::format("{}/truth/depth/{:04d}.png", out, i), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16UC1) << i;
  }
  for (int i = 1; i < 23; ++i) {
    EXPECT_GT(joints->times[i], joints->times[i - 1]);
  }
  // An existing run is never overwritten, and a refused command writes nothing.
  run = Vilc({"sim", "run", "--camera", camera, "--run", "1", "--out", out});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("not overwriting"));
  const std::string bad = dir.Write("bad.csv",
                                    "waypoint,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n"
                                    "1,0,3.5,0,0,0,0\n");
  run = Vilc({"sim", "run", "--camera", camera, "--commanded", bad, "--out", dir / "run_bad"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("commanded waypoint 1"));
  EXPECT_FALSE(std::filesystem::exists(dir / "run_bad"));
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr("partial")));
  }
  run = Vilc({"sim", "run", "--scenario", "warehouse", "--out", dir / "x"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("no scenario preset 'warehouse'"));
}

TEST(SimCommands, ReportPrintsTheScenarioErrors) {
  const CommandRun run = Vilc({"sim", "report", "--scenario", "cobot", "--runs", "5", "--json"});
  ASSERT_EQ(run.code, kExitOk) << run.err;
  const nlohmann::json json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["drift"].size(), 5U);
  EXPECT_GT(json["initial_ate"]["position_m"].get<double>(), 0.0);
  EXPECT_NEAR(json["drift"][0]["ate"]["position_m"].get<double>(), 0.0, 1e-12);  // run 1 vs itself
}

}  // namespace
}  // namespace vilc
