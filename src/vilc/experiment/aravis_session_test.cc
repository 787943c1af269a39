// A session whose camera is a GigE Vision camera (the aravis driver) and
// whose robot is the simulated one: reference, map and two runs through
// GVCP/GVSP on loopback, software-triggered at each waypoint the robot
// reports reached. The camera is aravis' GigE Vision simulator serving the
// simulated cell's view of each waypoint (drivers/gv_camera_testing.h).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "vilc/drivers/aravis_camera.h"
#include "vilc/drivers/gv_camera_testing.h"
#include "vilc/drivers/sim_driver.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

TEST(AravisSession, SimRobotAndGigECameraGoThroughReferenceMapAndTwoRuns) {
  testing::SimulatedGvCamera gv("VILCSIM");
  ASSERT_TRUE(gv.running());
  testing::TempDir tmp;
  const std::string camera =
      std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_binned4.yaml";
  const std::string config_text = fmt::format(
      R"(scenario: thesis
robot: {{driver: sim}}
camera: {{driver: aravis, device: {}, trigger: software, file: {}, width: 512, height: 272,
          timeout_s: 2.0}}
stop: {{max_runs: 2, position_ate: 1.0e-9, rotation_ate: 1.0e-9}}
)",
      testing::kGvAddress, camera);
  StatusOr<ExperimentConfig> config =
      ParseExperimentConfig(config_text, "experiment.yaml", tmp.path().string());
  ASSERT_TRUE(config.ok()) << config.status().message();
  StatusOr<Session> session = CreateSession(tmp / "s", *config);
  ASSERT_TRUE(session.ok()) << session.status().message();
  StatusOr<OpenedExperiment> opened = OpenExperiment(*session);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  auto* robot = dynamic_cast<SimRobotDriver*>(opened->cell.robot.get());
  auto* gige = dynamic_cast<AravisCameraDriver*>(opened->cell.camera.get());
  ASSERT_NE(robot, nullptr);
  ASSERT_NE(gige, nullptr);
  // What the simulated camera sees at each waypoint goes to the GigE camera
  // before the robot reports the waypoint reached (and the driver triggers).
  std::vector<std::vector<cv::Mat>> shown;
  robot->SetViewSink([&](int waypoint, const cv::Mat& view) {
    if (waypoint == 0) {
      shown.emplace_back();
    }
    shown.back().push_back(view.clone());
    gv.Show(view);
  });

  StatusOr<StepOutcome> outcome = opened->experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().message();
  EXPECT_EQ(*outcome, StepOutcome::kDone);

  const int waypoints = static_cast<int>(opened->cell.model.task.size());
  ASSERT_EQ(shown.size(), 3U);  // reference, runs 1 and 2
  for (int run = 0; run <= 2; ++run) {
    StatusOr<std::vector<cv::Mat>> recorded = ReadRunImages(session->RunDir(run), waypoints);
    ASSERT_TRUE(recorded.ok()) << recorded.status().message();
    ASSERT_EQ(shown[run].size(), recorded->size());
    for (int w = 0; w < waypoints; ++w) {
      // Mono8 over GVSP is lossless: the recorded image is the view, bit for bit.
      EXPECT_EQ(cv::norm((*recorded)[w], shown[run][w], cv::NORM_INF), 0.0)
          << "run " << run << " waypoint " << w;
    }
  }
  EXPECT_GE(gv.frames_filled(), 3 * waypoints);
  for (int run = 1; run <= 2; ++run) {
    StatusOr<std::vector<CameraDeviation>> deviations = session->ReadDeviations(run, waypoints);
    ASSERT_TRUE(deviations.ok()) << deviations.status().message();
    int usable = 0;
    for (const CameraDeviation& d : *deviations) {
      usable += d.usable() ? 1 : 0;
    }
    EXPECT_GE(usable, waypoints - 2) << "run " << run;
  }
  // The triggers of the last run: one per waypoint, each frame stamped after
  // the robot's report and in order.
  const std::vector<TriggerTiming>& timings = gige->trigger_timings();
  ASSERT_EQ(static_cast<int>(timings.size()), waypoints);
  for (size_t w = 0; w < timings.size(); ++w) {
    EXPECT_EQ(timings[w].waypoint, static_cast<int>(w));
    EXPECT_LE(timings[w].reached_ns, timings[w].triggered_ns);
    // The simulator stamps frames with the host's clock (in us): the frame is
    // taken after the report (its acknowledgement of the trigger may come
    // back after it has taken it).
    EXPECT_GE(timings[w].device_ns + 1000, timings[w].reached_ns);
    EXPECT_LE(timings[w].device_ns, timings[w].received_ns);
    EXPECT_LT(timings[w].received_ns - timings[w].reached_ns, 500'000'000);
    if (w > 0) {
      EXPECT_GT(timings[w].device_ns, timings[w - 1].received_ns);
    }
  }
}

}  // namespace
}  // namespace vilc
