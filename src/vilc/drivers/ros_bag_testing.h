#pragma once

// Test helpers of the bag tests: a small session made without rendering
// (three runs of four waypoints, 256x136 noise images, the IRB 120 rig; run
// 2's waypoint 1 has a failed estimate), and Debian's Python rosbag reading a
// bag (ros_bag_check.py).

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "vilc/experiment/session_runner.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/rig.h"
#include "vilc/session/session.h"
#include "vilc/sim/sim_testing.h"
#include "vilc/util/file_io.h"

namespace vilc::testing {

class BagTestSession {
 public:
  static constexpr int kRuns = 3;
  static constexpr int kWaypoints = 4;

  // `rig`: the rig file (default the shipped IRB 120 one).
  explicit BagTestSession(const std::string& dir, const std::string& rig = "") {
    const std::filesystem::path files = std::filesystem::path(dir).parent_path() / "inputs_src";
    std::filesystem::create_directories(files);
    const std::string camera = (files / "small.yaml").string();
    VILC_CHECK(WriteFileAtomic(camera, kSmallPhotonfocusCameraInfo).ok(), "camera");
    const std::string task = (files / "task.csv").string();
    VILC_CHECK(WriteJointTable(task, {Command(0), {}}).ok(), "task");
    ExperimentConfig config;
    config.robot.driver = "files";
    config.camera_driver.driver = "files";
    config.camera = camera;
    config.rig = rig.empty() ? kConfigs + "/rigs/irb120_photonfocus.yaml" : rig;
    config.trajectory = task;
    StatusOr<Session> session = CreateSession(dir, config);
    VILC_CHECK(session.ok(), "session: {}", session.status().ToString());
    session_.emplace(std::move(session).value());
    for (int run = 0; run < kRuns; ++run) {
      WriteRun(run);
    }
  }

  const Session& session() const { return *session_; }

  // u_j: the task shifted by 0.01 rad per run.
  static std::vector<JointVector> Command(int run) {
    std::vector<JointVector> command;
    for (int k = 0; k < kWaypoints; ++k) {
      JointVector q(6);
      q << 0.2 * k - 0.3, 0.1 + 0.05 * k, -0.2, 0.3 * k, 0.6, -0.1 * k;
      q.array() += 0.01 * run;
      command.push_back(q);
    }
    return command;
  }
  // The recorded joints: the command plus a tracking error of 1e-4 rad.
  static std::vector<JointVector> Recorded(int run) {
    std::vector<JointVector> joints = Command(run);
    for (size_t k = 0; k < joints.size(); ++k) {
      joints[k][1] += 1e-4 * static_cast<double>(k + 1);
    }
    return joints;
  }
  std::vector<double> RecordedJoint(int run, int k) const {
    const JointVector q = Recorded(run)[static_cast<size_t>(k)];
    return {q.data(), q.data() + q.size()};
  }
  // Waypoint times: 0.75 s apart, each run a little slower.
  static std::vector<double> Times(int run) {
    std::vector<double> times;
    for (int k = 0; k < kWaypoints; ++k) {
      times.push_back(0.25 + (0.75 + 0.125 * run) * k);
    }
    return times;
  }
  static std::vector<std::string> JointNames() {
    StatusOr<Rig> rig = LoadRig(kConfigs + "/rigs/irb120_photonfocus.yaml");
    std::vector<std::string> names;
    for (const Joint& j : rig->robot.joints()) {
      names.push_back(j.name);
    }
    return names;
  }
  static cv::Mat Image(int run, int k) {
    cv::Mat image(136, 256, CV_8UC1);
    cv::RNG rng(static_cast<uint64_t>(1000 * run + k + 1));
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    return image;
  }

 private:
  void WriteRun(int run) const {
    const Session& s = *session_;
    VILC_CHECK(s.WriteCommand(run, Command(run)).ok(), "command");
    VILC_CHECK(s.MarkComplete(run, RunStep::kCommanded).ok(), "status");
    RunRecord record;
    record.joints = {Recorded(run), Times(run)};
    for (int k = 0; k < kWaypoints; ++k) {
      record.images.push_back(Image(run, k));
      const Eigen::Vector3d p(0.3 + 0.01 * k, 0.02 * run, 0.5);
      record.true_camera_poses.push_back(
          {Times(run)[static_cast<size_t>(k)],
           PoseFromPositionRotationVector(p, Eigen::Vector3d(0.1 * k, 0.2, -0.05 * run))});
    }
    VILC_CHECK(s.WriteRecord(run, record).ok(), "record");
    VILC_CHECK(s.MarkComplete(run, RunStep::kExecuted).ok(), "status");
    if (run == 0) {
      return;
    }
    std::vector<CameraDeviation> deviations;
    for (int k = 0; k < kWaypoints; ++k) {
      CameraDeviation d;
      const bool failed = run == 2 && k == 1;
      d.status = failed ? DeviationStatus::kFailed : DeviationStatus::kOk;
      d.odometry_status = failed ? OdometryStatus::kTooFewMatches : OdometryStatus::kOk;
      d.current_from_reference = PoseFromPositionRotationVector(
          Eigen::Vector3d(1e-3 * k, -2e-3 * run, 5e-4), Eigen::Vector3d(0.0, 1e-3 * k, 2e-3));
      d.matches = 100 + k;
      d.inliers = 90 + k;
      deviations.push_back(d);
    }
    VILC_CHECK(s.WriteDeviations(run, deviations).ok(), "deviations");
    VILC_CHECK(s.MarkComplete(run, RunStep::kEstimated).ok(), "status");
    const std::string result =
        fmt::format(R"({{"ate_estimated": {{"position_m": {0}, "rotation_rad": 0.001}}, )"
                    R"("ate_true": {{"position_m": {0}, "rotation_rad": 0.002}}, "other": 1}})",
                    0.01 * run);
    VILC_CHECK(WriteFileAtomic(s.RunDir(run) + "/result.json", result).ok(), "result");
  }

  std::optional<Session> session_;
};

// Reads `bag` with Debian's Python rosbag (ros_bag_check.py, /usr/bin/python3:
// the python3 on PATH may be another build) into `out_dir`: its JSON dump,
// and image.raw, the pixels of image message 5.
inline nlohmann::json RunPython(const std::string& bag, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  const std::string command =
      fmt::format("/usr/bin/python3 {}/src/vilc/drivers/ros_bag_check.py '{}' '{}' 5",
                  VILC_SOURCE_DIR, bag, out_dir);
  const int rc = std::system(command.c_str());
  EXPECT_EQ(rc, 0) << command;
  StatusOr<std::string> text = ReadTextFile(out_dir + "/dump.json");
  if (!text.ok()) {
    ADD_FAILURE() << text.status().ToString();
    return nlohmann::json::object();
  }
  return nlohmann::json::parse(*text);
}

}  // namespace vilc::testing
