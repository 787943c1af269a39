// Sessions to and from ROS 1 bags: the export read back by Debian's Python
// rosbag (an implementation independent of rosbag_storage), the import of
// an exported bag against the session it came from, and bad bags.

#include "vilc/drivers/ros_bag.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/ros_bag_import.h"
#include "vilc/drivers/ros_bag_testing.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using testing::BagTestSession;
using ::testing::HasSubstr;
using testing::RunPython;

TEST(BagRunBases, RunsFollowEachOtherWithTheGap) {
  const std::vector<int64_t> bases = BagRunBases({2.5, 1.0, 3.0});
  ASSERT_EQ(bases.size(), 3U);
  EXPECT_EQ(bases[0], kBagEpochNs);
  EXPECT_EQ(bases[1], kBagEpochNs + 2'500'000'000 + kBagRunGapNs);
  EXPECT_EQ(bases[2], bases[1] + 1'000'000'000 + kBagRunGapNs);
}

TEST(BagExport, PythonRosbagReadsEveryTopicStampAndPixel) {
  testing::TempDir tmp;
  const BagTestSession session(tmp / "session");
  const std::string bag = tmp / "out.bag";
  StatusOr<BagExportSummary> summary = ExportSessionBag(session.session(), bag);
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->runs, BagTestSession::kRuns);
  const int images = BagTestSession::kRuns * BagTestSession::kWaypoints;
  EXPECT_EQ(summary->images, images);
  // Run 2's waypoint 1 failed.
  EXPECT_EQ(summary->failed_deviations, 1);
  EXPECT_EQ(summary->deviations, 2 * BagTestSession::kWaypoints - 1);

  const nlohmann::json dump = RunPython(bag, tmp / "py");
  const nlohmann::json& topics = dump["topics"];
  const auto count = [&](const char* topic) { return topics[topic]["count"].get<int>(); };
  EXPECT_EQ(topics[kBagImageTopic]["type"], "sensor_msgs/Image");
  EXPECT_EQ(count(kBagImageTopic), images);
  EXPECT_EQ(count(kBagCameraInfoTopic), images);
  EXPECT_EQ(count(kBagJointTopic), images);
  EXPECT_EQ(count(kBagTruePoseTopic), images);
  EXPECT_EQ(count(kBagTfTopic), images + summary->deviations);
  EXPECT_EQ(count(kBagDeviationTopic), summary->deviations);
  EXPECT_EQ(count(kBagCommandedTopic), BagTestSession::kRuns);
  EXPECT_EQ(count(kBagRunAteTopic), BagTestSession::kRuns - 1);
  EXPECT_EQ(count(kBagRigTopic), 1);
  EXPECT_EQ(count(kBagConfigTopic), 1);

  // Stamps: base(r) + the recorded waypoint time, to the nanosecond.
  std::vector<double> last_times;
  for (int run = 0; run < BagTestSession::kRuns; ++run) {
    last_times.push_back(session.Times(run).back());
  }
  const std::vector<int64_t> bases = BagRunBases(last_times);
  std::vector<int64_t> expected;
  for (int run = 0; run < BagTestSession::kRuns; ++run) {
    for (double t : session.Times(run)) {
      expected.push_back(bases[static_cast<size_t>(run)] + std::llround(t * 1e9));
    }
  }
  EXPECT_EQ(dump["image_stamps"].get<std::vector<int64_t>>(), expected);
  EXPECT_EQ(dump["joint_stamps"].get<std::vector<int64_t>>(), expected);
  EXPECT_EQ(dump["trajectory_stamps"].get<std::vector<int64_t>>(),
            std::vector<int64_t>(bases.begin(), bases.end()));

  // Image 1 of run 1 (message 5 + 1), pixel for pixel against its PNG.
  const cv::Mat png =
      cv::imread(session.session().RunDir(1) + "/images/0001.png", cv::IMREAD_UNCHANGED);
  const nlohmann::json& image = dump["image"];
  EXPECT_EQ(image["encoding"], "mono8");
  ASSERT_EQ(image["width"].get<int>(), png.cols);
  ASSERT_EQ(image["height"].get<int>(), png.rows);
  StatusOr<std::string> raw = ReadTextFile(tmp / "py/image.raw");
  ASSERT_TRUE(raw.ok());
  ASSERT_EQ(raw->size(), png.total());
  EXPECT_EQ(std::memcmp(raw->data(), png.data, png.total()), 0);
  // The camera_info of the session's camera.
  const nlohmann::json& info = dump["camera_info"];
  EXPECT_EQ(info["distortion_model"], "plumb_bob");
  EXPECT_NEAR(info["K"][0].get<double>(), 136.36, 1e-12);
  EXPECT_NEAR(info["K"][5].get<double>(), 67.5, 1e-12);
  EXPECT_EQ(info["width"].get<int>(), 256);
  // The joint names are the rig's, the joints the recorded ones.
  EXPECT_EQ(dump["joint_names"].get<std::vector<std::string>>(), session.JointNames());
  EXPECT_EQ(dump["joint_positions"].get<std::vector<double>>(), session.RecordedJoint(1, 1));
  EXPECT_THAT(dump["run_ate"].get<std::string>(), HasSubstr("\"run\":1"));
  EXPECT_EQ(dump["rosbag_info_rc"].get<int>(), 0);
}

TEST(BagExport, AFailedExportLeavesNoBag) {
  testing::TempDir tmp;
  const BagTestSession session(tmp / "session");
  const std::string bag = tmp / "no_such_dir/out.bag";
  StatusOr<BagExportSummary> summary = ExportSessionBag(session.session(), bag);
  ASSERT_FALSE(summary.ok());
  EXPECT_THAT(summary.status().message(), HasSubstr("no_such_dir"));
  EXPECT_FALSE(fs::exists(bag));
}

// The imported session holds what the exported one recorded: joints (bit
// for bit), times (to the nanosecond of the bag's stamps), images (pixel for
// pixel) and the true poses; its camera, rig and task are the session's.
TEST(BagImport, AnExportedBagImportsToTheSessionItCameFrom) {
  testing::TempDir tmp;
  const BagTestSession original(tmp / "session");
  const std::string bag = tmp / "out.bag";
  ASSERT_TRUE(ExportSessionBag(original.session(), bag).ok());
  const std::string out = tmp / "imported";
  StatusOr<BagImportSummary> summary = ImportBagSession(bag, {}, out);
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->runs, BagTestSession::kRuns);
  EXPECT_EQ(summary->waypoints, BagTestSession::kWaypoints);
  EXPECT_TRUE(summary->warnings.empty()) << summary->warnings.front();
  StatusOr<Session> imported = Session::Open(out, SessionAccess::kRead);
  ASSERT_TRUE(imported.ok()) << imported.status().ToString();
  EXPECT_EQ(imported->config().robot.driver, "files");
  EXPECT_EQ(imported->config().camera_driver.driver, "files");
  StatusOr<JointTable> task = ReadJointTable(out + "/inputs/trajectory.csv");
  ASSERT_TRUE(task.ok());
  EXPECT_EQ(task->joints, BagTestSession::Command(0));
  StatusOr<CameraInfo> camera = ReadCameraInfo(out + "/inputs/camera.yaml");
  ASSERT_TRUE(camera.ok());
  EXPECT_EQ(camera->camera.fx, 136.36);
  EXPECT_EQ(camera->camera.cy, 67.5);
  for (int run = 0; run < BagTestSession::kRuns; ++run) {
    StatusOr<RunRecord> a = original.session().ReadRecord(run, BagTestSession::kWaypoints, 6);
    StatusOr<RunRecord> b = imported->ReadRecord(run, BagTestSession::kWaypoints, 6);
    ASSERT_TRUE(a.ok() && b.ok()) << b.status().ToString();
    EXPECT_EQ(b->joints.joints, a->joints.joints) << "run " << run;
    ASSERT_EQ(b->true_camera_poses.size(), a->true_camera_poses.size());
    for (size_t k = 0; k < a->images.size(); ++k) {
      EXPECT_NEAR(b->joints.times[k], a->joints.times[k], 1e-9);
      EXPECT_EQ(cv::norm(a->images[k], b->images[k], cv::NORM_INF), 0.0) << run << " " << k;
      EXPECT_TRUE(b->true_camera_poses[k].pose.isApprox(a->true_camera_poses[k].pose, 1e-12));
    }
  }
  // An existing session directory is refused.
  StatusOr<BagImportSummary> again = ImportBagSession(bag, {}, out);
  ASSERT_FALSE(again.ok());
  EXPECT_THAT(again.status().message(), HasSubstr("exists and is not an empty directory"));
}

}  // namespace
}  // namespace vilc
