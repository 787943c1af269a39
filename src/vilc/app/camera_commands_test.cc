#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/app/cli.h"
#include "vilc/app/cli_testing.h"
#include "vilc/camera/calibration.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/geometry/so3.h"
#include "vilc/robot/rig.h"
#include "vilc/util/deep_text_testing.h"
#include "vilc/util/parse.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using testing::CommandRun;
using testing::Vilc;

const std::string kSpec = std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_dr1.yaml";
const std::string kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";

using testing::TempDir;

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(CameraCommands, CalibrateCameraOnOpenCvSamples) {
  if (!fs::exists(kOpenCvData + "/left01.jpg")) {
    GTEST_SKIP() << "opencv-doc sample images not installed";
  }
  const TempDir dir;
  // A list file (left0*.jpg and left1*.jpg, as OpenCV's sample uses them).
  std::string list;
  for (const char* pattern : {"left0", "left1"}) {
    for (int i = 0; i < 10; ++i) {
      const std::string p = fmt::format("{}/{}{}.jpg", kOpenCvData, pattern, i);
      if (fs::exists(p)) {
        list += p + "\n";
      }
    }
  }
  WriteText(dir / "images.txt", list);
  const std::string out = dir / "cam.yaml";
  const CommandRun run = Vilc({"calibrate", "camera", "--images", dir / "images.txt", "--board",
                               "9x6", "--square", "0.025", "--fix-aspect", "--out", out});
  ASSERT_EQ(run.code, kExitOk) << run.err;
  EXPECT_THAT(run.out, HasSubstr("reprojection RMS"));
  EXPECT_THAT(run.out, HasSubstr("13 of 13 images used"));
  EXPECT_THAT(run.err, HasSubstr("[13/13]"));  // progress for many images
  StatusOr<CameraInfo> info = ReadCameraInfo(out);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->camera_name, "cam");
  // Reference left_intrinsics.yml: fx = fy = 535.92, cx = 342.28, cy = 235.57.
  EXPECT_NEAR(info->camera.fx, 535.92, 1.0);
  EXPECT_NEAR(info->camera.fy, 535.92, 1.0);
  EXPECT_NEAR(info->camera.cx, 342.28, 1.0);
  EXPECT_NEAR(info->camera.cy, 235.57, 1.0);

  // The same with a glob.
  const CommandRun glob = Vilc({"calibrate", "camera", "--images", kOpenCvData + "/left0*.jpg",
                                "--fix-aspect", "--out", dir / "cam0.yaml"});
  ASSERT_EQ(glob.code, kExitOk) << glob.err;
  EXPECT_TRUE(fs::exists(dir / "cam0.yaml"));
}

TEST(CameraCommands, CalibrateCameraErrorsNameTheFile) {
  const TempDir dir;
  const CommandRun none =
      Vilc({"calibrate", "camera", "--images", dir / "*.jpg", "--out", dir / "cam.yaml"});
  EXPECT_EQ(none.code, kExitInvalidInput);
  EXPECT_THAT(none.err, HasSubstr("error: no images match"));

  WriteText(dir / "list.txt", "missing.png\n");
  const CommandRun missing =
      Vilc({"calibrate", "camera", "--images", dir / "list.txt", "--out", dir / "cam.yaml"});
  EXPECT_EQ(missing.code, kExitInvalidInput);
  EXPECT_THAT(missing.err, HasSubstr(dir / "missing.png"));
  EXPECT_THAT(missing.err, HasSubstr("does not exist"));

  // Two blank images: no board anywhere, so fewer than 3 views.
  const cv::Mat blank(120, 160, CV_8UC1, cv::Scalar(200));
  cv::imwrite(dir / "a.png", blank);
  cv::imwrite(dir / "b.png", blank);
  WriteText(dir / "not_an_image.png", "hello");
  const CommandRun few =
      Vilc({"calibrate", "camera", "--images", dir / "[ab].png", "--out", dir / "cam.yaml"});
  EXPECT_EQ(few.code, kExitInvalidInput);
  EXPECT_THAT(few.err, HasSubstr("found in 0 views; calibration needs at least 3"));
  EXPECT_FALSE(fs::exists(dir / "cam.yaml"));
  const CommandRun unreadable =
      Vilc({"calibrate", "camera", "--images", dir / "n*.png", "--out", dir / "cam.yaml"});
  EXPECT_THAT(unreadable.err, HasSubstr("not_an_image.png' cannot be read as an image"));

  const CommandRun board = Vilc({"calibrate", "camera", "--images", dir / "*.png", "--board",
                                 "9by6", "--out", dir / "cam.yaml"});
  EXPECT_EQ(board.code, kExitInvalidInput);
  EXPECT_THAT(board.err, HasSubstr("--board must be COLSxROWS"));
}

TEST(CameraCommands, LimitsOfShippedSpec) {
  const CommandRun text = Vilc({"camera", "limits", "--spec", kSpec});
  ASSERT_EQ(text.code, kExitOk) << text.err;
  EXPECT_THAT(text.out, HasSubstr("0.4583 mm (x)"));
  EXPECT_THAT(text.out, HasSubstr("86.356 x 52.977 deg"));
  EXPECT_THAT(text.out, HasSubstr("0.04217 deg (horizontal)"));
  EXPECT_THAT(text.out, HasSubstr("43.810 Hz"));
  EXPECT_THAT(text.out, HasSubstr("378.32 deg/s"));
  const CommandRun json = Vilc({"camera", "limits", "--spec", kSpec, "--json"});
  ASSERT_EQ(json.code, kExitOk) << json.err;
  const nlohmann::json j = nlohmann::json::parse(json.out);
  EXPECT_NEAR(j["min_translation_x"].get<double>(), 4.583333e-4, 1e-9);
  EXPECT_NEAR(j["max_frame_rate"].get<double>(), 43.81009, 1e-5);
  EXPECT_NEAR(j["max_blur_free_speed_center"].get<double>() * 180.0 / M_PI, 10.50422, 1e-4);
}

TEST(CameraCommands, LimitsBadSpec) {
  const TempDir dir;
  WriteText(dir / "bad.yaml", "resolution: [2048, 1088\n");
  const CommandRun malformed = Vilc({"camera", "limits", "--spec", dir / "bad.yaml"});
  EXPECT_EQ(malformed.code, kExitInvalidInput);
  EXPECT_THAT(malformed.err, HasSubstr(dir / "bad.yaml"));
  EXPECT_THAT(malformed.err, HasSubstr("malformed YAML"));
  std::ifstream in(kSpec);
  std::string spec((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  spec.replace(spec.find("focal_length: 6.0e-3"), 20, "focal_length: 0");
  WriteText(dir / "zero.yaml", spec);
  const CommandRun zero = Vilc({"camera", "limits", "--spec", dir / "zero.yaml"});
  EXPECT_EQ(zero.code, kExitInvalidInput);
  EXPECT_THAT(zero.err, HasSubstr(dir / "zero.yaml"));
  EXPECT_THAT(zero.err, HasSubstr("focal_length must be positive"));
  // A zero exposure printed `null` blur-free speeds with exit 0.
  std::ifstream again(kSpec);
  spec.assign(std::istreambuf_iterator<char>(again), std::istreambuf_iterator<char>());
  spec.replace(spec.find("exposure: 5.0e-3"), 16, "exposure: 0");
  WriteText(dir / "no_exposure.yaml", spec);
  const CommandRun no_exposure =
      Vilc({"camera", "limits", "--spec", dir / "no_exposure.yaml", "--json"});
  EXPECT_EQ(no_exposure.code, kExitInvalidInput);
  EXPECT_EQ(no_exposure.out, "");
  EXPECT_THAT(no_exposure.err, HasSubstr("exposure = 0 s is outside the accepted range"));
}

// Nested 100,000 deep, a camera file crashed OpenCV's parser (SIGSEGV), and
// a URDF nested 60,000 deep TinyXML's.
TEST(CameraCommands, DeeplyNestedInputsAreErrorsNotCrashes) {
  const TempDir dir;
  WriteText(dir / "deep.yml",
            "%YAML:1.0\n---\ncamera_matrix: " + testing::NestedYamlLists(100000) + "\n");
  WriteText(dir / "deep.urdf",
            "<robot name=\"r\">" + testing::NestedXmlElements(60000) + "</robot>\n");
  const std::string camera = std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus.yaml";
  for (const auto& [camera_file, robot, bad] :
       {std::tuple{dir / "deep.yml", std::string("irb120"), dir / "deep.yml"},
        std::tuple{camera, dir / "deep.urdf", dir / "deep.urdf"}}) {
    const CommandRun run =
        Vilc({"calibrate", "hand-eye", "--camera", camera_file, "--images", dir / "none.txt",
              "--flange-poses", dir / "none.csv", "--robot", robot, "--out", dir / "he.yaml"});
    EXPECT_EQ(run.code, kExitInvalidInput);
    EXPECT_THAT(run.err, HasSubstr(bad + ": nesting depth "));
    EXPECT_THAT(run.err, HasSubstr(" exceeds the limit of 64"));
  }
}

// A synthetic eye-in-hand cell: a 9x6 board with 25 mm squares rendered by
// warping a generated board image into a 640x480 pinhole camera from known
// poses, and the flange poses that put the camera there.
class HandEyeCell {
 public:
  static constexpr int kPixelsPerSquare = 40;
  static constexpr int kMarginSquares = 1;

  HandEyeCell() {
    board_.cols = 9;
    board_.rows = 6;
    board_.square_size = 0.025;
    // White margin of one square around (cols + 1) x (rows + 1) squares.
    const int squares_x = board_.cols + 1 + 2 * kMarginSquares;
    const int squares_y = board_.rows + 1 + 2 * kMarginSquares;
    board_image_ = cv::Mat(squares_y * kPixelsPerSquare, squares_x * kPixelsPerSquare, CV_8UC1,
                           cv::Scalar(255));
    for (int i = 0; i <= board_.rows; ++i) {
      for (int j = 0; j <= board_.cols; ++j) {
        if ((i + j) % 2 == 0) {
          const cv::Rect square((j + kMarginSquares) * kPixelsPerSquare,
                                (i + kMarginSquares) * kPixelsPerSquare, kPixelsPerSquare,
                                kPixelsPerSquare);
          board_image_(square).setTo(cv::Scalar(0));
        }
      }
    }
  }

  const CameraModel& camera() const { return camera_; }
  const Pose& flange_from_camera() const { return flange_from_camera_; }

  // Renders the board seen from camera_from_board (board frame: corner 0 at
  // the origin, x along the 9-corner rows, as ChessboardPoints).
  cv::Mat Render(const Pose& camera_from_board) const {
    // Board-image pixel centre b maps to the board plane point
    // X = ((b + 0.5) / S - margin - 1) * square: square edges lie on pixel
    // boundaries, and inner corner 0 is one square in from the margin.
    const double s = board_.square_size / kPixelsPerSquare;
    const double offset = (0.5 / kPixelsPerSquare - kMarginSquares - 1) * board_.square_size;
    Eigen::Matrix3d A;
    A << s, 0, offset, 0, s, offset, 0, 0, 1;
    Eigen::Matrix3d Rt;
    Rt.col(0) = camera_from_board.linear().col(0);
    Rt.col(1) = camera_from_board.linear().col(1);
    Rt.col(2) = camera_from_board.translation();
    const Eigen::Matrix3d H = camera_.CameraMatrix() * Rt * A;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        Hcv.at<double>(r, c) = H(r, c);
      }
    }
    cv::Mat image;
    cv::warpPerspective(board_image_, image, Hcv, cv::Size(camera_.width, camera_.height),
                        cv::INTER_AREA, cv::BORDER_CONSTANT, cv::Scalar(160));
    cv::GaussianBlur(image, image, cv::Size(3, 3), 0.6);
    return image;
  }

  // Writes `count` images, the flange poses (CSV with rotation vectors) and
  // the camera file into `dir`.
  void Write(const TempDir& dir, int count) const {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::string csv = "tx,ty,tz,rx,ry,rz\n";
    std::string list;
    const Eigen::Vector3d centre(0.1, 0.0625, 0.0);
    for (int i = 0; i < count; ++i) {
      // Camera 0.4-0.5 m from the board centre, tilted up to ~20 degrees,
      // rolled up to ~15 degrees (the corner order stays unambiguous).
      const Eigen::Matrix3d R =
          ExpSO3(Eigen::Vector3d(0.35 * unit(rng), 0.35 * unit(rng), 0.25 * unit(rng)));
      const Eigen::Vector3d t = -(R * centre) + Eigen::Vector3d(0.02 * unit(rng), 0.02 * unit(rng),
                                                                0.45 + 0.05 * unit(rng));
      const Pose camera_from_board = MakePose(R, t);
      const std::string name = fmt::format("view{:02d}.png", i);
      cv::imwrite(dir / name, Render(camera_from_board));
      list += name + "\n";
      const Pose base_from_flange =
          base_from_target_ * camera_from_board.inverse() * flange_from_camera_.inverse();
      const Vector6d v = PoseToVector(base_from_flange);
      csv += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", v[0], v[1], v[2],
                         v[3], v[4], v[5]);
    }
    WriteText(dir / "images.txt", list);
    WriteText(dir / "flange.csv", csv);
    VILC_CHECK(WriteRosCameraInfo(dir / "cam.yaml", MakeCameraInfo(camera_, "sim")).ok(), "");
  }

 private:
  ChessboardOptions board_;
  cv::Mat board_image_;
  CameraModel camera_ = CameraModel::Pinhole(640, 480, 600.0, 600.0);
  Pose flange_from_camera_ =
      PoseFromPositionRotationVector({0.01, -0.06, 0.05}, {0.0, 0.0, M_PI / 2.0});
  Pose base_from_target_ = PoseFromPositionRotationVector({0.5, -0.1, 0.02}, {M_PI, 0.0, 0.1});
};

TEST(CameraCommands, HandEyeOnRenderedImages) {
  const TempDir dir;
  const HandEyeCell cell;
  cell.Write(dir, 10);
  const std::string out = dir / "hand_eye.yaml";
  const CommandRun run = Vilc({"calibrate", "hand-eye", "--camera", dir / "cam.yaml", "--images",
                               dir / "images.txt", "--flange-poses", dir / "flange.csv", "--board",
                               "9x6", "--square", "0.025", "--out", out});
  ASSERT_EQ(run.code, kExitOk) << run.err << run.out;
  EXPECT_THAT(run.out, HasSubstr("hand-eye (refined) from 10 of 10 views"));
  EXPECT_THAT(run.out, HasSubstr("daniilidis"));
  EXPECT_THAT(run.err, HasSubstr("[10/10]"));

  // The file is what a rig reads with `hand_eye:`.
  WriteText(dir / "rig.yaml", "robot: irb120\nhand_eye: hand_eye.yaml\n");
  StatusOr<Rig> rig = LoadRig(dir / "rig.yaml");
  ASSERT_TRUE(rig.ok()) << rig.status().ToString();
  const PoseDistance error = Distance(rig->flange_from_camera, cell.flange_from_camera());
  RecordProperty("rendered_refined_error_mm", fmt::format("{:.4f}", 1e3 * error.position));
  RecordProperty("rendered_refined_error_mrad", fmt::format("{:.4f}", 1e3 * error.rotation));
  EXPECT_LT(error.position, 1e-3);
  EXPECT_LT(error.rotation, 2e-3);

  // The same flange poses as TUM lines give the same result.
  std::vector<StampedPose> tum;
  {
    std::ifstream in(dir / "flange.csv");
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      StatusOr<std::vector<double>> v = ParseDoubleList(line, 6);
      ASSERT_TRUE(v.ok());
      tum.push_back(
          {static_cast<double>(tum.size()), PoseFromVector(Eigen::Map<const Vector6d>(v->data()))});
    }
  }
  ASSERT_TRUE(WriteTumTrajectory(dir / "flange.tum", tum).ok());
  const CommandRun from_tum =
      Vilc({"calibrate", "hand-eye", "--camera", dir / "cam.yaml", "--images", dir / "images.txt",
            "--flange-poses", dir / "flange.tum", "--out", dir / "tum.yaml"});
  ASSERT_EQ(from_tum.code, kExitOk) << from_tum.err;
  WriteText(dir / "rig_tum.yaml", "robot: irb120\nhand_eye: tum.yaml\n");
  StatusOr<Rig> rig_tum = LoadRig(dir / "rig_tum.yaml");
  ASSERT_TRUE(rig_tum.ok()) << rig_tum.status().ToString();
  EXPECT_LT(Distance(rig_tum->flange_from_camera, rig->flange_from_camera).position, 1e-9);

  // A closed-form method on its own.
  const CommandRun park =
      Vilc({"calibrate", "hand-eye", "--camera", dir / "cam.yaml", "--images", dir / "images.txt",
            "--flange-poses", dir / "flange.csv", "--method", "park", "--out", dir / "park.yaml"});
  ASSERT_EQ(park.code, kExitOk) << park.err;
  EXPECT_THAT(park.out, HasSubstr("hand-eye (park)"));
}

TEST(CameraCommands, HandEyeBadInput) {
  const TempDir dir;
  const HandEyeCell cell;
  cell.Write(dir, 4);
  const auto hand_eye = [&](const std::string& images, const std::string& poses,
                            const std::string& camera) {
    return Vilc({"calibrate", "hand-eye", "--camera", camera, "--images", images, "--flange-poses",
                 poses, "--out", dir / "he.yaml"});
  };
  // Mismatched counts.
  WriteText(dir / "three.txt", "view00.png\nview01.png\nview02.png\n");
  const CommandRun counts = hand_eye(dir / "three.txt", dir / "flange.csv", dir / "cam.yaml");
  EXPECT_EQ(counts.code, kExitInvalidInput);
  EXPECT_THAT(counts.err, HasSubstr("3 images in"));
  EXPECT_THAT(counts.err, HasSubstr("but 4 flange poses in '" + dir / "flange.csv"));
  // Boards found in fewer than 3 views.
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(200));
  cv::imwrite(dir / "blank1.png", blank);
  cv::imwrite(dir / "blank2.png", blank);
  WriteText(dir / "mostly_blank.txt", "view00.png\nview01.png\nblank1.png\nblank2.png\n");
  const CommandRun few = hand_eye(dir / "mostly_blank.txt", dir / "flange.csv", dir / "cam.yaml");
  EXPECT_EQ(few.code, kExitInvalidInput);
  EXPECT_THAT(few.err, HasSubstr("found in 2 of 4 images; hand-eye needs at least 3"));
  // Missing image.
  WriteText(dir / "missing.txt", "view00.png\nview01.png\nview02.png\nnope.png\n");
  const CommandRun missing = hand_eye(dir / "missing.txt", dir / "flange.csv", dir / "cam.yaml");
  EXPECT_THAT(missing.err, HasSubstr("image '" + dir / "nope.png" + "' does not exist"));
  // Malformed camera YAML and a zero focal length.
  WriteText(dir / "broken.yaml", "image_width: [640\n");
  const CommandRun broken = hand_eye(dir / "images.txt", dir / "flange.csv", dir / "broken.yaml");
  EXPECT_EQ(broken.code, kExitInvalidInput);
  EXPECT_THAT(broken.err, HasSubstr(dir / "broken.yaml"));
  const std::string zero_text =
      FormatRosCameraInfo(MakeCameraInfo(CameraModel::Pinhole(640, 480, 600.0, 600.0), "z"));
  std::string z = zero_text;
  z.replace(z.find("data: [600"), 10, "data: [0  ");
  WriteText(dir / "zero.yaml", z);
  const CommandRun zero_f = hand_eye(dir / "images.txt", dir / "flange.csv", dir / "zero.yaml");
  EXPECT_EQ(zero_f.code, kExitInvalidInput);
  EXPECT_THAT(zero_f.err, HasSubstr(dir / "zero.yaml"));
  EXPECT_THAT(zero_f.err, HasSubstr("fx"));
  // A malformed pose line.
  WriteText(dir / "bad_poses.csv", "0,0,0,0,0,0\n1,2,3\n");
  const CommandRun bad_poses =
      hand_eye(dir / "images.txt", dir / "bad_poses.csv", dir / "cam.yaml");
  EXPECT_EQ(bad_poses.code, kExitInvalidInput);
  EXPECT_THAT(bad_poses.err, HasSubstr("bad_poses.csv line 2: expected 6 values"));
  // Joint values need as many values as the robot has joints.
  WriteText(dir / "joints.csv", "0,0,0,0,0\n0,0,0,0,0\n0,0,0,0,0\n0,0,0,0,0\n");
  const CommandRun joints =
      Vilc({"calibrate", "hand-eye", "--camera", dir / "cam.yaml", "--images", dir / "images.txt",
            "--flange-poses", dir / "joints.csv", "--robot", "irb120", "--out", dir / "he.yaml"});
  EXPECT_EQ(joints.code, kExitInvalidInput);
  EXPECT_THAT(joints.err, HasSubstr("joints.csv line 1: expected 6 joint values for"));
  // Unknown method.
  const CommandRun method =
      Vilc({"calibrate", "hand-eye", "--camera", dir / "cam.yaml", "--images", dir / "images.txt",
            "--flange-poses", dir / "flange.csv", "--method", "andreff", "--out", dir / "he.yaml"});
  EXPECT_EQ(method.code, kExitInvalidInput);
  EXPECT_THAT(method.err, HasSubstr("unknown hand-eye method 'andreff'"));
  EXPECT_FALSE(fs::exists(dir / "he.yaml"));
}

}  // namespace
}  // namespace vilc
