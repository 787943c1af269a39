#include "vilc/sim/simulated_cell.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/imgproc.hpp>

#include "vilc/sim/sim_testing.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

using testing::kConfigs;

// One rendered cell for the whole suite (texture generation takes seconds):
// the same robot in every run, so images differ only by the sensor effects
// and the scene change; 20 ms exposure with 4 sub-frames.
class SimulatedCellTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // (testing::TempDir needs a running test; this runs before the first.)
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                     fmt::format("vilc_simulated_cell_{}", ::getpid()));
    std::filesystem::create_directories(*dir_);
    const std::string camera = (*dir_ / "small.yaml").string();
    std::ofstream(camera) << testing::kSmallPhotonfocusCameraInfo;
    StatusOr<Scenario> scenario = ParseScenario(
        "scene: scenes/thesis_cell.yaml\ncamera: " + camera +
            "\nrig: rigs/irb120_photonfocus.yaml\nseed: 4\n"
            "sensor: {noise_sigma: 2.0, gain_sigma: 0.1, exposure_time: 0.02, blur_samples: 4}\n"
            "scene_changes: [{object: parts_box, translation: [0, 0.05, 0]}]\n",
        "cell.yaml", kConfigs);
    VILC_CHECK(scenario.ok(), "{}", scenario.status().ToString());
    StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario);
    VILC_CHECK(cell.ok(), "{}", cell.status().ToString());
    cell_ = std::move(cell).value().release();
  }
  static void TearDownTestSuite() {
    delete cell_;
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::filesystem::path* dir_;
  static SimulatedCell* cell_;
};
std::filesystem::path* SimulatedCellTest::dir_ = nullptr;
SimulatedCell* SimulatedCellTest::cell_ = nullptr;

// Acceptance 2: same seed, same images (bit-identical); other runs, other noise.
TEST_F(SimulatedCellTest, RunsAreDeterministic) {
  const std::vector<JointVector>& q = cell_->nominal_waypoints();
  StatusOr<SimulatedRun> a = cell_->Execute(q, 0);
  StatusOr<SimulatedRun> b = cell_->Execute(q, 0);
  ASSERT_TRUE(a.ok() && b.ok()) << a.status().ToString();
  ASSERT_EQ(a->images.size(), 23U);
  for (size_t i = 0; i < 23; ++i) {
    EXPECT_EQ(cv::norm(a->images[i], b->images[i], cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(a->waypoints[i].time, b->waypoints[i].time);
  }
  EXPECT_EQ(a->gain, 1.0);
  StatusOr<SimulatedRun> c = cell_->Execute(q, 2);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(c->gain, 1.0);
  EXPECT_EQ(c->gain, cell_->GainFor(2));
  EXPECT_NE(cell_->GainFor(2), cell_->GainFor(3));
  EXPECT_GT(cv::norm(a->images[5], c->images[5], cv::NORM_L1), 0.0);
  EXPECT_NE(ImageNoiseSeed(4, 0, 5), ImageNoiseSeed(4, 1, 5));
  EXPECT_NE(ImageNoiseSeed(4, 0, 5), ImageNoiseSeed(4, 0, 6));
}

// The recorded truth is the truth model at the image time, and the measured
// joints are the commanded trajectory there (no encoder noise configured).
TEST_F(SimulatedCellTest, RecordsTruthAndMeasuredJoints) {
  const std::vector<JointVector>& q = cell_->nominal_waypoints();
  StatusOr<SimulatedRun> run = cell_->Execute(q, 1, {.images = false});
  ASSERT_TRUE(run.ok());
  StatusOr<JointTrajectory> trajectory = cell_->Plan(q);
  ASSERT_TRUE(trajectory.ok());
  EXPECT_DOUBLE_EQ(run->duration, trajectory->duration());
  EXPECT_TRUE(run->images.empty());
  for (size_t i = 0; i < q.size(); ++i) {
    const SimulatedWaypoint& w = run->waypoints[i];
    EXPECT_MATRIX_NEAR(w.measured_joints, trajectory->Sample(w.time).position, 1e-15);
    EXPECT_MATRIX_NEAR(w.world_from_camera.matrix(),
                       cell_->truth(1).CameraPoseAt(*trajectory, w.time, 1).matrix(), 1e-15);
  }
  // Without errors configured, the truth is the nominal camera pose.
  const std::vector<Pose> nominal = cell_->NominalCameraPoses();
  EXPECT_MATRIX_NEAR(run->waypoints[0].world_from_camera.matrix(), nominal[0].matrix(), 1e-12);
}

// Motion blur and gain: each image is the sensor model applied to the mean of
// `blur_samples` noise-free renders spread evenly over the exposure.
TEST_F(SimulatedCellTest, ImageIsTheSensorOnTheMeanOverTheExposure) {
  const std::vector<JointVector>& q = cell_->nominal_waypoints();
  StatusOr<SimulatedRun> run = cell_->Execute(q, 3);
  ASSERT_TRUE(run.ok());
  StatusOr<JointTrajectory> trajectory = cell_->Plan(q);
  const int i = 4;  // mid-segment: the camera moves during the exposure
  const double t = run->waypoints[i].time;
  EXPECT_EQ(run->blur_samples[i], 4);
  const ObjectMove move =
      MoveAboutOrigin(*std::find_if(cell_->scene().objects.begin(), cell_->scene().objects.end(),
                                    [](const SceneObject& o) { return o.name == "parts_box"; }),
                      {0, 0.05, 0}, {0, 0, 0});
  cv::Mat sum(cell_->camera().height, cell_->camera().width, CV_32FC1, cv::Scalar(0));
  cv::Mat first;
  for (int k = 0; k < 4; ++k) {
    const double tk = t + 0.02 * ((k + 0.5) / 4 - 0.5);
    const RenderResult r =
        (*cell_->GetRenderer())
            ->Render(cell_->truth(3).CameraPoseAt(*trajectory, tk, 3), {}, {move});
    ASSERT_TRUE(r.status.ok());
    cv::accumulate(r.image, sum);
    if (k == 0) {
      first = r.image;
    }
  }
  sum /= 4.0;
  SensorOptions sensor;
  sensor.gain = cell_->GainFor(3);
  sensor.noise_sigma = 2.0;
  sensor.noise_seed = ImageNoiseSeed(4, 3, i);
  EXPECT_EQ(cv::norm(ApplySensor(sum, sensor), run->images[i], cv::NORM_INF), 0.0);
  // The blur is real: the first sub-frame differs from the mean.
  cv::Mat first_float;
  first.convertTo(first_float, CV_32F);
  EXPECT_GT(cv::norm(first_float, sum, cv::NORM_L1) / static_cast<double>(sum.total()), 1.0);
}

// Scene changes apply to later runs only.
TEST_F(SimulatedCellTest, SceneChangeOnlyAfterTheReferenceRun) {
  const std::vector<JointVector>& q = cell_->nominal_waypoints();
  StatusOr<JointTrajectory> trajectory = cell_->Plan(q);
  StatusOr<SimulatedRun> reference = cell_->Execute(q, 0, {.images = false});
  const Pose pose = reference->waypoints[10].world_from_camera;
  const RenderResult plain = (*cell_->GetRenderer())->Render(pose);
  StatusOr<SimulatedRun> run0 = cell_->Execute(q, 0, {.images = true, .truth_depth = true});
  ASSERT_TRUE(run0.ok());
  ASSERT_EQ(run0->depths.size(), 23U);
  // Depth at the trigger instant is unaffected by blur: it is the plain render's.
  EXPECT_EQ(cv::norm(run0->depths[10], plain.depth, cv::NORM_INF), 0.0);
  StatusOr<Scenario> moved = cell_->scenario().scene_changes.empty()
                                 ? StatusOr<Scenario>(InvalidArgument("no change"))
                                 : StatusOr<Scenario>(cell_->scenario());
  ASSERT_TRUE(moved.ok());
  Scenario bad = cell_->scenario();
  bad.scene_changes[0].object = "forklift";
  StatusOr<std::unique_ptr<SimulatedCell>> none = SimulatedCell::Create(bad, false);
  EXPECT_THAT(none.status().message(), HasSubstr("no object 'forklift'"));
}

TEST_F(SimulatedCellTest, RefusesCommandsARealControllerWouldRefuse) {
  std::vector<JointVector> q = cell_->nominal_waypoints();
  q[7][1] = 3.0;  // axis 2 of the IRB 120 stops at 1.92 rad
  EXPECT_THAT(cell_->Execute(q, 1).status().message(), HasSubstr("commanded waypoint 7"));
  q = cell_->nominal_waypoints();
  q[2].resize(5);
  EXPECT_THAT(cell_->Execute(q, 1).status().message(), HasSubstr("commanded waypoint 2"));
  EXPECT_THAT(cell_->Execute({q[0]}, 1).status().message(), HasSubstr("at least 2"));
  EXPECT_FALSE(cell_->Execute(cell_->nominal_waypoints(), -1).ok());
}

}  // namespace
}  // namespace vilc
