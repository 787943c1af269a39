#include "vilc/camera/hand_eye.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <limits>
#include <random>

#include "vilc/geometry/so3.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

constexpr HandEyeMethod kMethods[] = {HandEyeMethod::kTsai, HandEyeMethod::kPark,
                                      HandEyeMethod::kHoraud, HandEyeMethod::kDaniilidis};

// A simulated eye-in-hand cell: a 9x6 board on the table 0.5 m in front of
// the robot, and a camera 60 mm off the flange axis, turned 90 degrees about it.
struct Cell {
  Pose flange_from_camera =
      PoseFromPositionRotationVector({0.0, -0.06, 0.05}, {0.0, 0.0, M_PI / 2.0});
  Pose base_from_target = PoseFromPositionRotationVector({0.5, -0.1, 0.02}, {M_PI, 0.0, 0.1});
  CameraModel camera = [] {
    CameraModel c = CameraModel::Pinhole(640, 480, 535.9, 535.9);
    c.distortion = {-0.26, -0.04, 1.8e-3, -2.8e-4, 0.24};
    return c;
  }();
  ChessboardOptions board;
};

struct Views {
  std::vector<Pose> base_from_flange;
  std::vector<std::vector<Eigen::Vector2d>> corners;
};

// Camera 0.35-0.5 m above the board centre, tilted up to ~25 degrees about
// random axes (so the relative rotations are about different axes).
Views SimulateViews(const Cell& cell, int count, std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d centre((cell.board.cols - 1) * cell.board.square_size / 2.0,
                               (cell.board.rows - 1) * cell.board.square_size / 2.0, 0.0);
  const std::vector<Eigen::Vector3d> points = ChessboardPoints(cell.board);
  Views views;
  while (static_cast<int>(views.corners.size()) < count) {
    const Pose camera_from_target =
        MakePose(ExpSO3(Eigen::Vector3d(0.45 * unit(*rng), 0.45 * unit(*rng), 0.5 * unit(*rng))),
                 Eigen::Vector3d(0.03 * unit(*rng), 0.03 * unit(*rng), 0.42 + 0.07 * unit(*rng)));
    const Pose offset = MakePose(Eigen::Matrix3d::Identity(), -centre);
    const Pose camera_from_board = camera_from_target * offset;
    std::vector<Eigen::Vector2d> corners;
    for (const Eigen::Vector3d& p : points) {
      const std::optional<Eigen::Vector2d> pixel = cell.camera.Project(camera_from_board * p);
      if (!pixel || !cell.camera.InImage(*pixel, 5.0)) {
        break;
      }
      corners.push_back(*pixel);
    }
    if (corners.size() != points.size()) {
      continue;
    }
    // The target frame of the cell is the board frame (corner 0 at the origin).
    const Pose base_from_camera = cell.base_from_target * camera_from_board.inverse();
    views.base_from_flange.push_back(base_from_camera * cell.flange_from_camera.inverse());
    views.corners.push_back(std::move(corners));
  }
  return views;
}

std::vector<Pose> BoardPoses(const Cell& cell, const Views& views) {
  std::vector<Pose> poses;
  for (const std::vector<Eigen::Vector2d>& corners : views.corners) {
    StatusOr<Pose> pose = EstimateBoardPose(cell.camera, corners, cell.board);
    VILC_CHECK(pose.ok(), "{}", pose.status().ToString());
    poses.push_back(*pose);
  }
  return poses;
}

TEST(HandEye, ExactWithoutNoise) {
  const Cell cell;
  std::mt19937 rng(11);
  const Views views = SimulateViews(cell, 12, &rng);
  const std::vector<Pose> camera_from_target = BoardPoses(cell, views);
  for (HandEyeMethod method : kMethods) {
    StatusOr<HandEyeResult> result =
        SolveHandEye(views.base_from_flange, camera_from_target, method);
    ASSERT_TRUE(result.ok()) << result.status().ToString();
    const PoseDistance error = Distance(result->flange_from_camera, cell.flange_from_camera);
    EXPECT_LT(error.position, 1e-6) << HandEyeMethodName(method);
    EXPECT_LT(error.rotation, 1e-6) << HandEyeMethodName(method);
    EXPECT_LT(Distance(result->base_from_target, cell.base_from_target).position, 1e-6);
    EXPECT_LT(result->target_position_spread, 1e-6);
    EXPECT_LT(result->target_rotation_spread, 1e-6);
  }
}

TEST(HandEye, RefinementRecoversExactCellFromPerturbedStart) {
  const Cell cell;
  std::mt19937 rng(13);
  const Views views = SimulateViews(cell, 10, &rng);
  const std::vector<Pose> camera_from_target = BoardPoses(cell, views);
  // Start 1 cm and ~30 mrad away from the truth in both poses.
  HandEyeResult start;
  start.flange_from_camera =
      cell.flange_from_camera *
      PoseFromPositionRotationVector({0.01, -0.005, 0.004}, {0.02, -0.015, 0.01});
  start.base_from_target =
      cell.base_from_target *
      PoseFromPositionRotationVector({-0.008, 0.006, 0.003}, {-0.01, 0.02, 0.015});
  StatusOr<HandEyeRefinement> refined = RefineHandEye(
      cell.camera, cell.board, views.base_from_flange, views.corners, camera_from_target, start);
  ASSERT_TRUE(refined.ok()) << refined.status().ToString();
  const PoseDistance error = Distance(refined->result.flange_from_camera, cell.flange_from_camera);
  EXPECT_LT(error.position, 1e-6);
  EXPECT_LT(error.rotation, 1e-6);
  const PoseDistance target_error =
      Distance(refined->result.base_from_target, cell.base_from_target);
  EXPECT_LT(target_error.position, 1e-6);
  EXPECT_LT(target_error.rotation, 1e-6);
  EXPECT_GT(refined->initial_rms_px, 10.0);
  EXPECT_LT(refined->rms_px, 1e-6);
  EXPECT_LT(refined->max_px, 1e-5);
  EXPECT_LT(refined->result.target_position_spread, 1e-6);
  EXPECT_LT(refined->result.target_rotation_spread, 1e-6);
}

TEST(HandEye, CalibrateHandEyeExactWithoutNoise) {
  const Cell cell;
  std::mt19937 rng(14);
  const Views views = SimulateViews(cell, 8, &rng);
  StatusOr<HandEyeCalibration> calibration =
      CalibrateHandEye(cell.camera, cell.board, views.base_from_flange, views.corners);
  ASSERT_TRUE(calibration.ok()) << calibration.status().ToString();
  EXPECT_EQ(calibration->method, "refined");
  ASSERT_TRUE(calibration->refinement.has_value());
  EXPECT_EQ(calibration->closed_form.size(), 4u);
  const PoseDistance error =
      Distance(calibration->result.flange_from_camera, cell.flange_from_camera);
  EXPECT_LT(error.position, 1e-6);
  EXPECT_LT(error.rotation, 1e-6);
  EXPECT_LT(calibration->rms_px, 1e-6);

  StatusOr<HandEyeCalibration> park = CalibrateHandEye(
      cell.camera, cell.board, views.base_from_flange, views.corners, HandEyeMethod::kPark);
  ASSERT_TRUE(park.ok()) << park.status().ToString();
  EXPECT_EQ(park->method, "park");
  EXPECT_FALSE(park->refinement.has_value());
  EXPECT_LT(Distance(park->result.flange_from_camera, cell.flange_from_camera).position, 1e-6);
}

TEST(HandEye, WithCornerAndPoseNoise) {
  // Acceptance scenario of issue 3: 0.3 px corner noise, 0.1 mm / 0.1 mrad
  // flange pose noise, 20 views.
  const Cell cell;
  std::mt19937 rng(12);
  Views views = SimulateViews(cell, 20, &rng);
  std::normal_distribution<double> pixel_noise(0.0, 0.3);
  std::normal_distribution<double> pose_noise(0.0, 1e-4);
  for (std::vector<Eigen::Vector2d>& corners : views.corners) {
    for (Eigen::Vector2d& c : corners) {
      c += Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng));
    }
  }
  for (Pose& pose : views.base_from_flange) {
    Vector6d twist;
    for (int k = 0; k < 6; ++k) {
      twist[k] = pose_noise(rng);
    }
    pose = pose * ExpSE3(twist);
  }
  StatusOr<HandEyeCalibration> calibration =
      CalibrateHandEye(cell.camera, cell.board, views.base_from_flange, views.corners);
  ASSERT_TRUE(calibration.ok()) << calibration.status().ToString();
  ASSERT_EQ(calibration->closed_form.size(), 4u);
  ASSERT_TRUE(calibration->refinement.has_value());
  const auto report = [&](const std::string& name, const HandEyeResult& result, double rms_px) {
    const PoseDistance error = Distance(result.flange_from_camera, cell.flange_from_camera);
    std::cout << fmt::format(
        "{:>10}: flange_from_camera error {:.4f} mm, {:.4f} mrad; reprojection RMS {:.4f} px; "
        "target spread {:.3f} mm, {:.3f} mrad\n",
        name, 1e3 * error.position, 1e3 * error.rotation, rms_px,
        1e3 * result.target_position_spread, 1e3 * result.target_rotation_spread);
    RecordProperty(name + "_error_mm", fmt::format("{:.4f}", 1e3 * error.position));
    RecordProperty(name + "_error_mrad", fmt::format("{:.4f}", 1e3 * error.rotation));
    RecordProperty(name + "_rms_px", fmt::format("{:.4f}", rms_px));
    return error;
  };
  // Each closed-form method must be usable, and the refinement no worse than
  // the best of them, in position and in rotation.
  double best_position = std::numeric_limits<double>::infinity();
  double best_rotation = std::numeric_limits<double>::infinity();
  for (const HandEyeMethodResult& m : calibration->closed_form) {
    const PoseDistance error = report(HandEyeMethodName(m.method), m.result, m.rms_px);
    EXPECT_LT(error.position, 3e-3) << HandEyeMethodName(m.method);
    EXPECT_LT(error.rotation, 5e-3) << HandEyeMethodName(m.method);
    best_position = std::min(best_position, error.position);
    best_rotation = std::min(best_rotation, error.rotation);
  }
  const PoseDistance refined = report("refined", calibration->result, calibration->rms_px);
  EXPECT_LE(refined.position, best_position);
  EXPECT_LE(refined.rotation, best_rotation);
  // 0.3 px per axis is 0.3 sqrt(2) = 0.42 px per corner; the pose noise adds a little.
  EXPECT_LT(calibration->rms_px, 0.6);
  for (const HandEyeMethodResult& m : calibration->closed_form) {
    EXPECT_LE(calibration->rms_px, m.rms_px);
  }
}

TEST(HandEye, ClearErrors) {
  const std::vector<Pose> three(3, Pose::Identity());
  EXPECT_THAT(SolveHandEye(three, {Pose::Identity()}, HandEyeMethod::kPark).status().message(),
              HasSubstr("one flange pose per board pose, got 3 and 1"));
  EXPECT_THAT(
      SolveHandEye({Pose::Identity()}, {Pose::Identity()}, HandEyeMethod::kPark).status().message(),
      HasSubstr("at least 3 views, got 1"));
  EXPECT_THAT(ParseHandEyeMethod("andreff").status().message(),
              HasSubstr("unknown hand-eye method 'andreff'"));
  EXPECT_EQ(*ParseHandEyeMethod("daniilidis"), HandEyeMethod::kDaniilidis);
  const Cell cell;
  const std::vector<std::vector<Eigen::Vector2d>> corners(3, std::vector<Eigen::Vector2d>(54));
  EXPECT_THAT(CalibrateHandEye(cell.camera, cell.board, three, {corners[0]}).status().message(),
              HasSubstr("one flange pose per view, got 3 poses and 1 views"));
  EXPECT_THAT(
      CalibrateHandEye(cell.camera, cell.board, three, {corners[0], corners[1], {{1.0, 2.0}}})
          .status()
          .message(),
      HasSubstr("view 2 has 1 corners, the 9x6 board has 54"));
  HandEyeRefinementOptions bad;
  bad.max_iterations = 0;
  EXPECT_THAT(RefineHandEye(cell.camera, cell.board, three, corners, three, HandEyeResult{}, bad)
                  .status()
                  .message(),
              HasSubstr("max_iterations must be >= 1, got 0"));
  EXPECT_EQ(CalibrateHandEye(cell.camera, cell.board, three, corners, HandEyeMethod::kPark, bad)
                .status()
                .message(),
            "max_iterations must be >= 1, got 0");
  bad = {};
  bad.huber_loss_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(bad.Validate().message(),
            "huber_loss_px must be finite (<= 0 for plain least squares), got nan");
  bad.huber_loss_px = 0.0;  // plain least squares
  EXPECT_TRUE(bad.Validate().ok());
  ChessboardOptions square = cell.board;
  square.rows = square.cols;
  EXPECT_EQ(CalibrateHandEye(cell.camera, square, three, corners).status().message(),
            "board.cols and rows must differ: the 9x9 board is square, its corner order ambiguous");
  EXPECT_EQ(EstimateBoardPose(cell.camera, {}, square).status().message(),
            "board.cols and rows must differ: the 9x9 board is square, its corner order ambiguous");
  EXPECT_THAT(EstimateBoardPose(cell.camera, {{1.0, 2.0}}, cell.board).status().message(),
              HasSubstr("1 corners given, the 9x6 board has 54"));
}

}  // namespace
}  // namespace vilc
