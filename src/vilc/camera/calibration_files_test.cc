#include "vilc/camera/calibration_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/board_testing.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_yaml.h"
#include "vilc/geometry/so3.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/rig.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::TempDir;

std::string Message(const Status& status) { return status.message(); }

TEST(CalibrationFiles, ParsesTheChessboard) {
  StatusOr<ChessboardOptions> board = ParseChessboard("11x8", 0.03);
  ASSERT_TRUE(board.ok()) << board.status().ToString();
  EXPECT_EQ(board->cols, 11);
  EXPECT_EQ(board->rows, 8);
  EXPECT_DOUBLE_EQ(board->square_size, 0.03);
  EXPECT_EQ(Message(ParseChessboard("9by6", 0.025).status()),
            "--board must be COLSxROWS inner corners (e.g. 9x6), not '9by6'");
  EXPECT_THAT(Message(ParseChessboard("x6", 0.025).status()), HasSubstr("COLSxROWS"));
  EXPECT_THAT(Message(ParseChessboard("12345x6", 0.025).status()), HasSubstr("COLSxROWS"));
  EXPECT_THAT(Message(ParseChessboard("6x6", 0.025).status()), HasSubstr("is square"));
  EXPECT_THAT(Message(ParseChessboard("9x6", 0.0).status()),
              HasSubstr("square_size must be > 0 (m), got 0"));
}

TEST(CalibrationFiles, ExpandsGlobsAndListFiles) {
  const TempDir dir;
  dir.Write("b.png", "");
  dir.Write("a.png", "");
  dir.Write("c.jpg", "");
  EXPECT_THAT(ExpandImageList(dir / "*.png").value(), ElementsAre(dir / "a.png", dir / "b.png"));
  std::filesystem::create_directories(dir / "sub");
  const std::string list =
      dir.Write("sub/list.txt", "# views\n  a.png  \n\n../c.jpg\n/abs/d.png\n#x.png\n");
  EXPECT_THAT(ExpandImageList(list).value(),
              ElementsAre(dir / "sub/a.png", dir / "c.jpg", "/abs/d.png"));
  EXPECT_EQ(Message(ExpandImageList(dir / "*.tif").status()),
            "no images match '" + dir / "*.tif" + "'");
  EXPECT_THAT(Message(ExpandImageList(dir / "none.txt").status()),
              HasSubstr("image list '" + dir / "none.txt" + "' does not exist"));
  EXPECT_EQ(Message(ExpandImageList(dir.Write("empty.txt", "# none\n")).status()),
            "image list '" + dir / "empty.txt" + "' names no images");
  EXPECT_THAT(Message(ExpandImageList(dir.Write("bin.txt", std::string("a\0b", 3))).status()),
              HasSubstr("is not a text file"));
}

TEST(CalibrationFiles, ReadsFlangePosesAsVectorsTumOrJoints) {
  const TempDir dir;
  const Pose a = PoseFromPositionRotationVector({0.4, -0.1, 0.5}, {0.1, 0.2, -0.3});
  const std::string csv =
      dir.Write("poses.csv", "tx,ty,tz,rx,ry,rz\n# comment\n0.4, -0.1, 0.5, 0.1, 0.2, -0.3\n");
  const std::vector<Pose> from_csv = ReadFlangePoses(csv, nullptr).value();
  ASSERT_EQ(from_csv.size(), 1u);
  EXPECT_LT(Distance(from_csv[0], a).position, 1e-15);
  EXPECT_LT(Distance(from_csv[0], a).rotation, 1e-15);
  // TUM: quaternion (x, y, z, w) of a 90 degree turn about z.
  const double h = std::sqrt(0.5);
  const std::string tum = dir.Write("poses.tum", fmt::format("0 1 2 3 0 0 {} {}\n", h, h));
  const Pose b = ReadFlangePoses(tum, nullptr).value().at(0);
  EXPECT_LT((b.linear() - ExpSO3(Eigen::Vector3d(0, 0, M_PI / 2))).norm(), 1e-12);
  EXPECT_EQ(b.translation(), Eigen::Vector3d(1, 2, 3));
  // Joint values through the robot's FK.
  const KinematicModel robot = Irb120Model();
  const std::string joints = dir.Write("q.csv", "q1,q2,q3,q4,q5,q6\n0.1,0.2,0.3,0.4,0.5,0.6\n");
  JointVector q(6);
  q << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  EXPECT_LT(Distance(ReadFlangePoses(joints, &robot).value().at(0), robot.FlangePose(q)).position,
            1e-15);
}

TEST(CalibrationFiles, FlangePoseErrorsNameTheLine) {
  const TempDir dir;
  const KinematicModel robot = Irb120Model();
  const auto error = [&](const std::string& text, const KinematicModel* model = nullptr) {
    return Message(ReadFlangePoses(dir.Write("p.csv", text), model).status());
  };
  EXPECT_EQ(error("header\n0,0,0,0,0,0\nx,y\n"), dir / "p.csv" + " line 3: not a list of numbers");
  EXPECT_EQ(error("header\nsecond header\n"), dir / "p.csv" + " line 2: not a list of numbers");
  EXPECT_THAT(error("# c\n1,2,3\n"), HasSubstr("p.csv line 2: expected 6 values"));
  EXPECT_THAT(error("0 1 2 3 0 0 0 2\n"), HasSubstr("line 1: TUM quaternion has norm 2, not 1"));
  EXPECT_THAT(error("0,0,0,0,0\n", &robot), HasSubstr("line 1: expected 6 joint values for"));
  EXPECT_EQ(error("# none\n"), dir / "p.csv" + ": no flange poses");
  EXPECT_FALSE(ReadFlangePoses(dir / "missing.csv", nullptr).ok());
  // Values no flange takes: FK of 1e308 rad is not finite.
  EXPECT_EQ(error("0,0,1e308,0,0,0\n", &robot),
            dir / "p.csv" + " line 1: q3 = 1e+308 is outside [-100, 100] (rad or m)");
  EXPECT_EQ(error("0,3e3,4e3,0,0,0\n"),
            dir / "p.csv" + " line 1: the flange is 5000 m from the base, outside [0, 1000] m");
  EXPECT_EQ(error("0,0,0,0,0,1e300\n"),
            dir / "p.csv" + " line 1: the rotation vector has norm 1e+300 rad, outside [0, 2 pi]");
  EXPECT_THAT(error("0 1e300 0 0 0 0 0 1\n"), HasSubstr("line 1: the flange is 1e+300 m"));
}

// Views of a 9x6 board from 0.4-0.5 m, tilted up to ~20 degrees, and the
// flange poses that put a camera with `flange_from_camera` there.
class BoardViews : public ::testing::Test {
 protected:
  void Write(int count) {
    const testing::BoardRenderer renderer(camera_, board_);
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::string csv;
    std::string list;
    const Eigen::Vector3d centre(0.1, 0.0625, 0.0);
    for (int i = 0; i < count; ++i) {
      const Eigen::Matrix3d r =
          ExpSO3(Eigen::Vector3d(0.35 * unit(rng), 0.35 * unit(rng), 0.25 * unit(rng)));
      const Eigen::Vector3d t = -(r * centre) + Eigen::Vector3d(0.02 * unit(rng), 0.02 * unit(rng),
                                                                0.45 + 0.05 * unit(rng));
      const Pose camera_from_board = MakePose(r, t);
      const std::string name = fmt::format("view{:02d}.png", i);
      ASSERT_TRUE(cv::imwrite(dir_ / name, renderer.Render(camera_from_board)));
      list += name + "\n";
      const Vector6d v = PoseToVector(base_from_target_ * camera_from_board.inverse() *
                                      flange_from_camera_.inverse());
      csv += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", v[0], v[1], v[2],
                         v[3], v[4], v[5]);
    }
    dir_.Write("images.txt", list);
    dir_.Write("flange.csv", csv);
    ASSERT_TRUE(WriteRosCameraInfo(dir_ / "cam.yaml", MakeCameraInfo(camera_, "sim")).ok());
  }

  TempDir dir_;
  CameraModel camera_ = CameraModel::Pinhole(640, 480, 600.0, 600.0);
  ChessboardOptions board_;
  Pose flange_from_camera_ =
      PoseFromPositionRotationVector({0.01, -0.06, 0.05}, {0.0, 0.0, M_PI / 2.0});
  Pose base_from_target_ = PoseFromPositionRotationVector({0.5, -0.1, 0.02}, {M_PI, 0.0, 0.1});
};

TEST_F(BoardViews, CalibratesTheCameraAndWritesItsFile) {
  Write(kProgressMinImages);
  CameraCalibrationRequest request;
  request.images = dir_ / "images.txt";
  request.fix_aspect = true;
  request.out = dir_ / "calibrated.yaml";
  int calls = 0;
  StatusOr<CameraCalibrationFiles> result =
      CalibrateCameraFiles(request, [&](int done, int total, const std::string&) {
        EXPECT_EQ(done, ++calls);
        EXPECT_EQ(total, kProgressMinImages);
      });
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_EQ(calls, kProgressMinImages);
  StatusOr<CameraInfo> info = ReadCameraInfo(request.out);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->camera_name, "calibrated");
  EXPECT_NEAR(info->camera.fx, camera_.fx, 0.5);
  EXPECT_NEAR(info->camera.cx, camera_.cx, 0.5);
  EXPECT_NEAR(info->camera.cy, camera_.cy, 0.5);
  EXPECT_THAT(result->Summary(),
              HasSubstr("10 of 10 images used; camera written to " + request.out + "\n"));
}

TEST_F(BoardViews, HandEyeFileGivesTheRigItsCamera) {
  Write(6);
  cv::imwrite(dir_ / "blank.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)));
  dir_.Write("images.txt",
             "view00.png\nview01.png\nview02.png\nview03.png\nview04.png\nblank.png\n");
  HandEyeRequest request;
  request.camera = dir_ / "cam.yaml";
  request.images = dir_ / "images.txt";
  request.flange_poses = dir_ / "flange.csv";
  int calls = 0;
  StatusOr<HandEyeViews> views =
      LoadHandEyeViews(request, [&](int, int, const std::string&) { ++calls; });
  ASSERT_TRUE(views.ok()) << views.status().ToString();
  EXPECT_EQ(calls, 0);  // fewer than kProgressMinImages
  EXPECT_EQ(views->num_images, 6u);
  EXPECT_EQ(views->corners.size(), 5u);
  ASSERT_EQ(views->skipped.size(), 1u);
  EXPECT_EQ(views->skipped[0].image_path, dir_ / "blank.png");
  EXPECT_FALSE(views->method.has_value());
  StatusOr<HandEyeCalibration> calibration = CalibrateHandEye(
      views->camera, views->board, views->base_from_flange, views->corners, views->method);
  ASSERT_TRUE(calibration.ok()) << calibration.status().ToString();
  ASSERT_TRUE(WriteHandEyeFile(dir_ / "hand_eye.yaml", *calibration, *views).ok());
  const Rig rig =
      LoadRig(dir_.Write("rig.yaml", "robot: irb120\nhand_eye: hand_eye.yaml\n")).value();
  EXPECT_LT(Distance(rig.flange_from_camera, flange_from_camera_).position, 1e-3);
  EXPECT_LT(Distance(rig.flange_from_camera, flange_from_camera_).rotation, 2e-3);
  const YAML::Node file = YAML::LoadFile(dir_ / "hand_eye.yaml");
  EXPECT_EQ(file["method"].as<std::string>(), "refined");
  EXPECT_EQ(file["views"].as<int>(), 5);
  EXPECT_EQ(file["skipped_images"][0].as<std::string>(), dir_ / "blank.png");
  EXPECT_TRUE(file["closed_form"]["tsai"]["reprojection_rms_px"]);
  EXPECT_THAT(HandEyeSummary(*calibration, *views),
              HasSubstr("hand-eye (refined) from 5 of 6 views\n"));
  EXPECT_THAT(HandEyeSummary(*calibration, *views),
              HasSubstr("  skipped " + dir_ / "blank.png" + ": 9x6 chessboard not found\n"));
}

TEST_F(BoardViews, HandEyeInputErrors) {
  Write(4);
  HandEyeRequest request;
  request.camera = dir_ / "cam.yaml";
  request.images = dir_.Write("three.txt", "view00.png\nview01.png\nview02.png\n");
  request.flange_poses = dir_ / "flange.csv";
  EXPECT_EQ(Message(LoadHandEyeViews(request).status()),
            fmt::format("3 images in '{}' but 4 flange poses in '{}': give one pose per image, "
                        "in the same order",
                        request.images, request.flange_poses));
  request.method = "andreff";
  EXPECT_THAT(Message(LoadHandEyeViews(request).status()),
              HasSubstr("--method: unknown hand-eye method 'andreff'"));
  request.method = "park";
  request.images = dir_.Write("four.txt", "view00.png\nview01.png\nview02.png\nnope.png\n");
  EXPECT_EQ(Message(LoadHandEyeViews(request).status()),
            "image '" + dir_ / "nope.png" + "' does not exist");
  cv::imwrite(dir_ / "small.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(200)));
  request.images = dir_.Write("small.txt", "view00.png\nview01.png\nview02.png\nsmall.png\n");
  EXPECT_THAT(Message(LoadHandEyeViews(request).status()),
              HasSubstr("small.png' is 64x48, the camera is 640x480"));
}

TEST(CalibrationFiles, HandEyeSummaryInMillimetresAndDegrees) {
  HandEyeCalibration calibration;
  calibration.method = "park";
  calibration.result.flange_from_camera =
      PoseFromPositionRotationVector({0.01, -0.06, 0.05}, {0.0, 0.0, 0.25});
  calibration.result.target_position_spread = 0.0012;
  calibration.result.target_rotation_spread = M_PI / 180.0;
  calibration.rms_px = 0.125;
  HandEyeViews views;
  views.num_images = 4;
  views.corners.resize(3);
  EXPECT_EQ(HandEyeSummary(calibration, views),
            "hand-eye (park) from 3 of 4 views\n"
            "flange_from_camera translation [m]: 0.010000 -0.060000 0.050000\n"
            "flange_from_camera rotation vector [rad]: 0.000000 0.000000 0.250000\n"
            "reprojection RMS 0.1250 px; base_from_target spread 1.200 mm, 1.0000 deg\n");
  const YAML::Node file = YAML::Load(HandEyeFileText(calibration, views));
  EXPECT_EQ(file["views"].as<int>(), 3);
  EXPECT_DOUBLE_EQ(file["residuals"]["target_position_spread_m"].as<double>(), 0.0012);
  const Pose read = PoseFromYaml(file["flange_from_camera"], "test").value();
  EXPECT_LT(Distance(read, calibration.result.flange_from_camera).position, 1e-15);
}

TEST(CalibrationFiles, ANonFiniteHandEyeResultIsNotWritten) {
  const testing::TempDir dir;
  HandEyeCalibration calibration;
  HandEyeViews views;
  calibration.rms_px = 0.1;
  calibration.result.flange_from_camera.translation().x() = std::nan("");
  EXPECT_EQ(
      WriteHandEyeFile(dir / "he.yaml", calibration, views).message(),
      dir / "he.yaml" + ": the hand-eye result is not finite (degenerate views); not written");
  EXPECT_FALSE(std::filesystem::exists(dir / "he.yaml"));
}

}  // namespace
}  // namespace vilc
