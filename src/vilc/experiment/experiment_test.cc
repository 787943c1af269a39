#include "vilc/experiment/experiment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <random>

#include <opencv2/imgproc.hpp>

#include "vilc/experiment/run_metrics.h"
#include "vilc/geometry/so3.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A cell without rendering: the camera looks at a textured plane, and an
// image is the plane's texture warped by the homography of the true camera
// pose (exact projective geometry, so map and odometry work as on rendered
// images). The robot reports the commanded joints, but from run 1 on its
// true joints are off by a constant offset the encoders do not see (the
// camera error the loop must learn away, thesis 3.2).
class PlanarCell {
 public:
  static constexpr int kWaypoints = 5;
  static constexpr double kPlaneDistance = 0.6;  // m in front of the first camera
  static constexpr double kTexelSize = 2.5e-3;   // m per texel (about a pixel)
  static constexpr double kJointOffset = 0.004;  // rad, on joints 1-3 from run 1

  PlanarCell()
      : rig_(LoadRig(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml")
                 .value()),
        camera_(CameraModel::Pinhole(320, 240, 280.0, 280.0)) {
    const JointVector q0 = (JointVector(6) << 0.0, 0.2, 0.1, 0.0, 1.2, 0.0).finished();
    for (int i = 0; i < kWaypoints; ++i) {
      JointVector q = q0;
      q[0] += 0.03 * i;
      q[4] -= 0.02 * i;
      task_.push_back(q);
    }
    const Pose first = rig_.WorldFromCamera(q0);
    normal_ = -first.rotation().col(2);
    origin_ = first.translation() + kPlaneDistance * first.rotation().col(2);
    e1_ = first.rotation().col(0);
    e2_ = first.rotation().col(1);
    cv::Mat noise(1024, 1024, CV_8UC1);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(noise, texture_, cv::Size(0, 0), 2.0);
    cv::normalize(texture_, texture_, 0, 255, cv::NORM_MINMAX);
  }

  CellModel Model() const { return CellModel{rig_, camera_, task_, 0.0}; }
  const Rig& rig() const { return rig_; }

  // The true joints when `commanded` is commanded in `run`.
  JointVector TrueJoints(const JointVector& commanded, int run) const {
    JointVector q = commanded;
    if (run >= 1) {
      q.head<3>().array() += kJointOffset;
    }
    return q;
  }

  // The image of the plane from `world_from_camera`: x ~ K [R e1, R e2,
  // R o + t] [u v 1]^T with (u, v) the plane coordinates of a texel.
  cv::Mat Image(const Pose& world_from_camera) const {
    const Pose camera_from_world = world_from_camera.inverse();
    const Eigen::Matrix3d R = camera_from_world.rotation();
    Eigen::Matrix3d M;
    M.col(0) = R * e1_;
    M.col(1) = R * e2_;
    M.col(2) = R * origin_ + camera_from_world.translation();
    Eigen::Matrix3d texel_to_plane;
    texel_to_plane << kTexelSize, 0, -kTexelSize * texture_.cols / 2.0, 0, kTexelSize,
        -kTexelSize * texture_.rows / 2.0, 0, 0, 1;
    const Eigen::Matrix3d H = camera_.CameraMatrix() * M * texel_to_plane;
    cv::Mat h(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        h.at<double>(r, c) = H(r, c);
      }
    }
    cv::Mat image;
    cv::warpPerspective(texture_, image, h, cv::Size(camera_.width, camera_.height),
                        cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    return image;
  }

 private:
  Rig rig_;
  CameraModel camera_;
  std::vector<JointVector> task_;
  Eigen::Vector3d normal_, origin_, e1_, e2_;
  cv::Mat texture_;
};

// The robot of a PlanarCell, with faults on request.
class FakeRobot : public RobotDriver {
 public:
  explicit FakeRobot(const PlanarCell& cell) : cell_(cell) {}
  std::string name() const override { return "fake"; }
  DriverState State() const override { return DriverState::Ready(); }

  StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) override {
    ++executions;
    if (fail_run == plan.run) {
      fail_run = -1;  // once: the retry succeeds
      return IoError("the controller dropped the connection in run {}", plan.run);
    }
    if (wait_run == plan.run) {
      return std::optional<RobotMotion>();
    }
    RobotMotion motion;
    for (size_t i = 0; i < plan.commanded.size(); ++i) {
      if (live) {
        if (Status s = NotifyWaypointReached(static_cast<int>(i)); !s.ok()) {
          return s;
        }
      }
      const double t = 0.5 * static_cast<double>(i + 1);
      motion.measured.joints.push_back(plan.commanded[i]);
      motion.measured.times.push_back(t);
      motion.true_camera_poses.push_back(
          {t, cell_.rig().WorldFromCamera(cell_.TrueJoints(plan.commanded[i], plan.run))});
    }
    last_motion = motion;
    return std::optional<RobotMotion>(motion);
  }

  bool ReportsWaypoints() const override { return live; }

  bool live = false;  // reports each waypoint reached as it goes
  int fail_run = -1;
  int wait_run = -1;
  int executions = 0;
  RobotMotion last_motion;

 private:
  const PlanarCell& cell_;
};

// The camera of a PlanarCell: the image at each true camera pose.
class FakeCamera : public CameraDriver {
 public:
  explicit FakeCamera(const PlanarCell& cell) : cell_(cell) {}
  std::string name() const override { return "fake"; }
  DriverState State() const override { return DriverState::Ready(); }
  Status Arm(const RunPlan& plan) override {
    armed_run = plan.run;
    return Status::Ok();
  }
  Status OnWaypointReached(int waypoint, int64_t reached_ns) override {
    if (fail_waypoint == waypoint) {
      fail_waypoint = -1;
      return IoError("no frame for the trigger");
    }
    reports.push_back({armed_run, waypoint});
    last_reached_ns = reached_ns;
    return Status::Ok();
  }
  StatusOr<std::optional<std::vector<cv::Mat>>> Collect(const RunPlan& plan,
                                                        const RobotMotion& motion) override {
    if (armed_run != plan.run) {
      return InvalidArgument("run {} was not armed", plan.run);
    }
    if (fail_run == plan.run) {
      fail_run = -1;
      return IoError("frame timeout at waypoint 2 of run {}", plan.run);
    }
    std::vector<cv::Mat> images;
    for (const StampedPose& pose : motion.true_camera_poses) {
      images.push_back(cell_.Image(pose.pose));
    }
    if (wrong_size) {
      cv::resize(images[0], images[0], cv::Size(160, 120));
    }
    if (black_run == plan.run) {
      for (cv::Mat& image : images) {
        image.setTo(0);
      }
    }
    return std::optional<std::vector<cv::Mat>>(std::move(images));
  }

  int armed_run = -1;
  int fail_run = -1;
  int fail_waypoint = -1;  // fails the report of this waypoint, once
  bool wrong_size = false;
  int black_run = -1;                        // every image of this run is black
  std::vector<std::pair<int, int>> reports;  // (run, waypoint) reported reached
  int64_t last_reached_ns = 0;

 private:
  const PlanarCell& cell_;
};

ExperimentConfig Config(int runs) {
  ExperimentConfig config;
  config.scenario = "thesis";  // unused: the test gives its own cell and drivers
  config.ilc.law = LearningLawKind::kNormOptimal;
  config.stop.max_runs = runs;
  config.stop.position_ate = 1e-9;  // no early stop
  config.stop.rotation_ate = 1e-9;
  config.sift_double_image = false;
  return config;
}

std::unique_ptr<Experiment> Open(const std::string& dir, const PlanarCell& cell, FakeRobot* robot,
                                 FakeCamera* camera, int runs) {
  StatusOr<Session> session =
      fs::exists(dir + "/session.yaml") ? Session::Open(dir) : Session::Create(dir, Config(runs));
  EXPECT_TRUE(session.ok()) << session.status().ToString();
  StatusOr<std::unique_ptr<Experiment>> experiment =
      Experiment::Open(std::move(session).value(), cell.Model(), robot, camera);
  EXPECT_TRUE(experiment.ok()) << experiment.status().ToString();
  return std::move(experiment).value();
}

// True ATE of a run from its result.json (written from the drivers' truth).
double TruePositionAte(const std::string& dir, int run) {
  const nlohmann::ordered_json result =
      ReadJson(fmt::format("{}/iter_{:04d}/result.json", dir, run)).value();
  return result["ate_true"]["position_m"].get<double>();
}

TEST(Experiment, LearnsAConstantJointOffsetAwayThroughItsDrivers) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 4);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
  EXPECT_EQ(robot.executions, 5);  // the reference run and 4 runs
  // The offset moves the camera by millimetres; the norm-optimal law
  // removes most of it in one update and the error keeps falling.
  const double first = TruePositionAte(dir, 1);
  EXPECT_GT(first, 1e-3);
  EXPECT_LT(TruePositionAte(dir, 2), 0.3 * first);
  EXPECT_LT(TruePositionAte(dir, 4), 0.1 * first);
  // The reference run's recording is what the drivers delivered.
  EXPECT_TRUE(fs::exists(dir + "/reference/images/0004.png"));
  EXPECT_TRUE(fs::exists(dir + "/reference/map/map.vmap"));
  EXPECT_TRUE(fs::exists(dir + "/iter_0004/truth/camera_poses.tum"));
}

// After a robot fault the run is not executed and nothing of it is
// recorded; the same experiment (or a new one) executes it again.
TEST(Experiment, ARobotFaultLeavesTheRunUnrecordedAndResumable) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  robot.fail_run = 1;
  std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 2);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_FALSE(outcome.ok());
  EXPECT_THAT(outcome.status().message(), HasSubstr("dropped the connection in run 1"));
  EXPECT_THAT(outcome.status().message(),
              HasSubstr("run 1 failed, nothing of it recorded: the controller dropped"));
  EXPECT_THAT(outcome.status().message(), HasSubstr("`vilc resume " + dir + "` executes it"));
  // The run's status says why; its completed steps are kept.
  StatusOr<RunStatus> failed = experiment->session().ReadStatus(1);
  ASSERT_TRUE(failed.ok());
  EXPECT_THAT(failed->failure, HasSubstr("dropped the connection in run 1"));
  EXPECT_TRUE(failed->Has(RunStep::kCommanded));
  EXPECT_FALSE(fs::exists(dir + "/iter_0001/images"));
  EXPECT_FALSE(fs::exists(dir + "/iter_0001/joints.csv"));
  EXPECT_TRUE(fs::exists(dir + "/iter_0001/commanded.csv"));
  experiment.reset();
  experiment = Open(dir, cell, &robot, &camera, 2);
  outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
  EXPECT_TRUE(fs::exists(dir + "/iter_0002/result.json"));
  EXPECT_EQ(experiment->session().ReadStatus(1)->failure, "");
}

TEST(Experiment, ACameraFaultLeavesTheRunUnrecordedAndResumable) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  camera.fail_run = 0;
  std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 1);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_FALSE(outcome.ok());
  EXPECT_THAT(outcome.status().message(), HasSubstr("frame timeout at waypoint 2 of run 0"));
  EXPECT_FALSE(fs::exists(dir + "/reference/images"));
  EXPECT_FALSE(fs::exists(dir + "/reference/joints.csv"));
  outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
}

// A robot that reports its waypoints live: the camera hears of each in
// order (its software trigger), and a camera that fails at one stops the run
// before anything of it is recorded.
TEST(Experiment, TheCameraHearsEachWaypointReachedAndItsFaultStopsTheRun) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  robot.live = true;
  FakeCamera camera(cell);
  camera.fail_waypoint = 3;
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  const int64_t before = HostNowNs();
  std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 1);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_FALSE(outcome.ok());
  EXPECT_THAT(outcome.status().message(), HasSubstr("no frame for the trigger"));
  EXPECT_FALSE(fs::exists(dir + "/reference/images"));
  EXPECT_FALSE(fs::exists(dir + "/reference/joints.csv"));
  EXPECT_EQ(camera.reports.size(), 3U);  // waypoints 0-2 of the reference run
  camera.reports.clear();
  outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
  std::vector<std::pair<int, int>> expected;
  for (int run = 0; run <= 1; ++run) {
    for (int w = 0; w < PlanarCell::kWaypoints; ++w) {
      expected.emplace_back(run, w);
    }
  }
  EXPECT_EQ(camera.reports, expected);
  EXPECT_GE(camera.last_reached_ns, before);
  EXPECT_LE(camera.last_reached_ns, HostNowNs());
}

// Black images: no waypoint can be estimated. The step stays incomplete and
// writes nothing, so once the run's images are put right the next step
// estimates them (the session never gets stuck on the first result).
TEST(Experiment, ARunWithNoUsableImageIsEstimatedAgainOnceItsImagesArePutRight) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  camera.black_run = 1;
  std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 1);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_FALSE(outcome.ok());
  EXPECT_THAT(outcome.status().message(),
              HasSubstr("run 1: no waypoint could be estimated from " + dir + "/iter_0001/images"));
  EXPECT_FALSE(fs::exists(dir + "/iter_0001/deviations.csv"));
  EXPECT_FALSE(experiment->session().ReadStatus(1)->Has(RunStep::kEstimated));
  // The right images, from the recorded true poses.
  const RunRecord record = experiment->session().ReadRecord(1, PlanarCell::kWaypoints, 6).value();
  std::vector<cv::Mat> images;
  for (const StampedPose& pose : record.true_camera_poses) {
    images.push_back(cell.Image(pose.pose));
  }
  const std::string images_dir = dir + "/iter_0001/images";
  fs::remove_all(images_dir);
  ASSERT_TRUE(experiment->session().WriteImages(1, images).ok());
  outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
  EXPECT_LT(TruePositionAte(dir, 1), 0.05);
}

TEST(Experiment, AnImageOfTheWrongSizeIsAnErrorNamingTheRun) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  camera.wrong_size = true;
  std::unique_ptr<Experiment> experiment = Open(tmp / "s", cell, &robot, &camera, 1);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_FALSE(outcome.ok());
  EXPECT_THAT(outcome.status().message(), HasSubstr("is 160x120, the camera is 320x240"));
  EXPECT_FALSE(fs::exists(tmp / "s/reference/joints.csv"));
}

// A driver that answers "not yet" makes the loop wait, with nothing written.
TEST(Experiment, ADriverThatIsNotReadyMakesTheLoopWait) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  robot.wait_run = 1;
  std::unique_ptr<Experiment> experiment = Open(tmp / "s", cell, &robot, &camera, 1);
  StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kWaitingData);
  EXPECT_EQ(experiment->next_run(), 1);
  EXPECT_FALSE(fs::exists(tmp / "s/iter_0001/joints.csv"));
  robot.wait_run = -1;
  outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
}

// Interrupted after every step (a new Experiment on the same session each
// time), the session ends with exactly the files of an uninterrupted one.
TEST(Experiment, ResumedAfterEveryStepItEndsWithTheSameFiles) {
  const PlanarCell cell;
  testing::TempDir tmp;
  const std::string whole = tmp / "whole";
  const std::string stepped = tmp / "stepped";
  {
    FakeRobot robot(cell);
    FakeCamera camera(cell);
    ASSERT_TRUE(Open(whole, cell, &robot, &camera, 2)->RunToEnd().ok());
  }
  int steps = 0;
  for (;; ++steps) {
    ASSERT_LT(steps, 50);
    FakeRobot robot(cell);
    FakeCamera camera(cell);
    StatusOr<StepOutcome> outcome = Open(stepped, cell, &robot, &camera, 2)->Step();
    ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
    if (*outcome == StepOutcome::kDone) {
      break;
    }
  }
  EXPECT_EQ(steps, 3 + 2 * 4);  // reference: 3 steps; each run: 4
  for (const std::string file :
       {"reference/camera_poses.tum", "iter_0001/deviations.csv", "iter_0001/update.csv",
        "iter_0002/commanded.csv", "iter_0002/deviations.csv", "iter_0002/update.csv",
        "iter_0002/result.json"}) {
    EXPECT_EQ(ReadTextFile(stepped + "/" + file).value(), ReadTextFile(whole + "/" + file).value())
        << file;
  }
}

// The map's stored camera and the cell's camera must be one: a session
// whose camera file changed after its map was built stops with the value
// that differs, instead of estimating with two cameras.
TEST(Experiment, AMapOfAnotherCameraIsAnErrorNamingTheValueThatDiffers) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  {
    std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 1);
    for (int step = 0; step < 3; ++step) {  // the reference run: commanded, executed, mapped
      ASSERT_TRUE(experiment->Step().ok());
    }
  }
  ASSERT_TRUE(fs::exists(dir + "/reference/map/map.vmap"));
  CellModel model = cell.Model();
  model.camera.cx += 2.0;
  StatusOr<std::unique_ptr<Experiment>> other =
      Experiment::Open(Session::Open(dir).value(), model, &robot, &camera);
  ASSERT_TRUE(other.ok()) << other.status().ToString();
  const StatusOr<StepOutcome> outcome = (*other)->Step();
  ASSERT_FALSE(outcome.ok());
  EXPECT_EQ(outcome.status().message(),
            fmt::format("the camera of scenario 'thesis' has cx = 161.5, the map "
                        "{}/reference/map/map.vmap was built with cx = 159.5: the map is of "
                        "another camera or calibration (rebuild it, or use the camera it was "
                        "built with)",
                        dir));
}

// A map removed from a session (one of an older format, as its error says)
// is built again from the reference images, to the same bytes, and the
// session goes on.
TEST(Experiment, ARemovedMapIsBuiltAgainFromTheReferenceRecording) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  const std::string map = dir + "/reference/map/map.vmap";
  std::string built;
  {
    std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 1);
    for (int step = 0; step < 3; ++step) {
      ASSERT_TRUE(experiment->Step().ok());
    }
    built = ReadTextFile(map).value();
  }
  fs::remove_all(dir + "/reference/map");
  std::unique_ptr<Experiment> experiment = Open(dir, cell, &robot, &camera, 1);
  const StatusOr<StepOutcome> rebuilt = experiment->Step();
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
  EXPECT_EQ(experiment->last_progress().step, ProgressStep::kMapped);
  EXPECT_EQ(ReadTextFile(map).value(), built);
  EXPECT_EQ(robot.executions, 1);  // the reference run was not run again
  const StatusOr<StepOutcome> outcome = experiment->RunToEnd();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, StepOutcome::kDone);
}

// A result that is not a number is an error naming the file and the field,
// never a null in result.json (nlohmann writes NaN as null).
TEST(Experiment, AResultThatIsNotANumberIsNeverWrittenAsNull) {
  testing::TempDir tmp;
  nlohmann::ordered_json result = {
      {"run", 1}, {"ate_estimated", {{"position_m", 1e-3}, {"rotation_rad", 0.0}}}};
  ASSERT_TRUE(WriteJson(tmp / "good.json", result).ok());
  EXPECT_EQ(ReadTextFile(tmp / "good.json").value(),
            "{\n  \"run\": 1,\n  \"ate_estimated\": {\n    \"position_m\": 0.001,\n"
            "    \"rotation_rad\": 0.0\n  }\n}\n");
  // A demo's trial records are indented by one space.
  ASSERT_TRUE(WriteJson(tmp / "record.json", result, 1).ok());
  EXPECT_EQ(ReadTextFile(tmp / "record.json").value(),
            "{\n \"run\": 1,\n \"ate_estimated\": {\n  \"position_m\": 0.001,\n"
            "  \"rotation_rad\": 0.0\n }\n}\n");
  result["ate_estimated"]["rotation_rad"] = std::numeric_limits<double>::quiet_NaN();
  const Status bad = WriteJson(tmp / "bad.json", result);
  EXPECT_EQ(bad.code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(bad.message(), tmp / "bad.json" +
                               ": ate_estimated.rotation_rad is not a finite number: the result is "
                               "not usable");
  EXPECT_FALSE(fs::exists(tmp / "bad.json"));
  EXPECT_EQ(WriteJson(tmp / "bad_record.json", result, 1).message(),
            tmp / "bad_record.json" +
                ": ate_estimated.rotation_rad is not a finite number: the result is not usable");
  EXPECT_FALSE(fs::exists(tmp / "bad_record.json"));
}

TEST(Experiment, OpenRefusesATaskOutsideTheLimitsAndMissingDrivers) {
  const PlanarCell cell;
  FakeRobot robot(cell);
  FakeCamera camera(cell);
  testing::TempDir tmp;
  CellModel model = cell.Model();
  model.task[2][1] = 10.0;
  StatusOr<std::unique_ptr<Experiment>> opened =
      Experiment::Open(Session::Create(tmp / "a", Config(1)).value(), model, &robot, &camera);
  ASSERT_FALSE(opened.ok());
  EXPECT_THAT(opened.status().message(), HasSubstr("task waypoint 2"));
  opened = Experiment::Open(Session::Create(tmp / "b", Config(1)).value(), cell.Model(), &robot,
                            nullptr);
  ASSERT_FALSE(opened.ok());
  EXPECT_THAT(opened.status().message(), HasSubstr("a robot and a camera driver"));
}

}  // namespace
}  // namespace vilc
