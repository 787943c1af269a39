#include "vilc/camera/camera_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "vilc/util/deep_text_testing.h"
#include "vilc/util/eigen_testing.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::Repeat;
namespace fs = std::filesystem;

constexpr char kOpenCvSampleIntrinsics[] =
    "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";

// The text ROS camera_calibration (calibrator.py, MonoCalibrator.yaml()) writes:
// six decimals ("%8f") for every entry.
constexpr char kRosCalibratorOutput[] = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [535.915734, 0.000000, 342.283155, 0.000000, 535.915734, 235.570829, 0.000000, 0.000000, 1.000000]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.266373, -0.038589, 0.001783, -0.000281, 0.238392]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.000000, 0.000000, 0.000000, 0.000000, 1.000000, 0.000000, 0.000000, 0.000000, 1.000000]
projection_matrix:
  rows: 3
  cols: 4
  data: [449.207611, 0.000000, 343.530807, 0.000000, 0.000000, 486.115112, 233.870184, 0.000000, 0.000000, 0.000000, 1.000000, 0.000000]
)";

CameraInfo SampleInfo() {
  CameraModel camera = CameraModel::Pinhole(640, 480, 535.91573396163199, 535.91573396163199);
  camera.cx = 342.28315473308373;
  camera.cy = 235.57082909788173;
  camera.skew = 0.1;
  camera.distortion = {-0.26637260909660682, -0.038588898922304653, 1.7831947042852964e-03,
                       -2.8122100441115472e-04, 0.23839153080878486};
  CameraInfo info = MakeCameraInfo(camera, "left camera: 1");
  info.projection(0, 0) = 449.20761108398438;  // as if ROS had written an optimal new K
  return info;
}

void ExpectSameInfo(const CameraInfo& a, const CameraInfo& b) {
  EXPECT_EQ(a.camera_name, b.camera_name);
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_EQ(a.camera.height, b.camera.height);
  EXPECT_MATRIX_NEAR(a.camera.Intrinsics(), b.camera.Intrinsics(), 0.0);  // bit-exact
  EXPECT_MATRIX_NEAR(a.rectification, b.rectification, 0.0);
  EXPECT_MATRIX_NEAR(a.projection, b.projection, 0.0);
}

class CameraIoTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& text) {
    return temp_.Write(name, text);
  }
  std::string Path(const std::string& name) const { return temp_ / name; }
  // The error of reading the ROS calibrator's output with `from` replaced by
  // `to`, written as bad.yaml.
  std::string ErrorWith(const std::string& from, const std::string& to) {
    std::string text = kRosCalibratorOutput;
    text.replace(text.find(from), from.size(), to);
    return ReadCameraInfo(Write("bad.yaml", text)).status().message();
  }
  testing::TempDir temp_;
  const fs::path& dir_ = temp_.path();
};

TEST_F(CameraIoTest, ReadsRosCalibratorOutput) {
  StatusOr<CameraInfo> info = ReadCameraInfo(Write("ost.yaml", kRosCalibratorOutput));
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->camera_name, "narrow_stereo");
  EXPECT_EQ(info->camera.width, 640);
  EXPECT_EQ(info->camera.height, 480);
  EXPECT_DOUBLE_EQ(info->camera.fx, 535.915734);
  EXPECT_DOUBLE_EQ(info->camera.cy, 235.570829);
  EXPECT_DOUBLE_EQ(info->camera.distortion.k3, 0.238392);
  EXPECT_DOUBLE_EQ(info->projection(0, 0), 449.207611);
  EXPECT_DOUBLE_EQ(info->projection(1, 2), 233.870184);
}

TEST_F(CameraIoTest, RosRoundTripIsLossless) {
  const CameraInfo info = SampleInfo();
  ASSERT_TRUE(WriteRosCameraInfo(Path("cam.yaml"), info).ok());
  StatusOr<CameraInfo> read = ReadCameraInfo(Path("cam.yaml"));
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectSameInfo(*read, info);
  // And text -> model -> text gives the same text.
  EXPECT_EQ(FormatRosCameraInfo(*read), FormatRosCameraInfo(info));
  // No temporary file is left behind by the atomic write.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(CameraIoTest, OpenCvRoundTripIsLosslessInYamlAndXml) {
  CameraInfo info = SampleInfo();
  info.projection = MakeCameraInfo(info.camera, "").projection;  // OpenCV files hold no P
  for (const char* name : {"cam.yml", "cam.xml"}) {
    ASSERT_TRUE(WriteOpenCvCameraFile(Path(name), info).ok());
    StatusOr<CameraInfo> read = ReadCameraInfo(Path(name));
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    ExpectSameInfo(*read, info);
  }
  EXPECT_THAT(WriteOpenCvCameraFile(Path("cam.txt"), info).message(), HasSubstr(".xml, .yml"));
}

TEST_F(CameraIoTest, ReadsOpenCvSampleIntrinsics) {
  if (!fs::exists(kOpenCvSampleIntrinsics)) {
    GTEST_SKIP() << kOpenCvSampleIntrinsics << " is not installed (Debian package opencv-doc)";
  }
  StatusOr<CameraModel> camera = ReadCameraModel(kOpenCvSampleIntrinsics);
  ASSERT_TRUE(camera.ok()) << camera.status().ToString();
  EXPECT_EQ(camera->width, 640);
  EXPECT_EQ(camera->height, 480);
  EXPECT_DOUBLE_EQ(camera->fx, 5.3591573396163199e+02);
  EXPECT_DOUBLE_EQ(camera->fy, 5.3591573396163199e+02);
  EXPECT_DOUBLE_EQ(camera->cx, 3.4228315473308373e+02);
  EXPECT_DOUBLE_EQ(camera->cy, 2.3557082909788173e+02);
  EXPECT_DOUBLE_EQ(camera->distortion.k1, -2.6637260909660682e-01);
  EXPECT_DOUBLE_EQ(camera->distortion.k3, 2.3839153080878486e-01);
}

TEST_F(CameraIoTest, AcceptsOpenCvTutorialKeys) {
  // The spelling of OpenCV's camera_calibration tutorial (out_camera_data.yml).
  const std::string path = Write("tutorial.yml", R"(%YAML:1.0
---
image_Width: 640
image_Height: 480
Camera_Matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 600., 0., 319.5, 0., 601., 239.5, 0., 0., 1. ]
Distortion_Coefficients: !!opencv-matrix
   rows: 8
   cols: 1
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0., 0., 0., 0. ]
)");
  StatusOr<CameraModel> camera = ReadCameraModel(path);
  ASSERT_TRUE(camera.ok()) << camera.status().ToString();
  EXPECT_EQ(camera->fy, 601.0);
  EXPECT_EQ(camera->distortion.k1, -0.1);
}

TEST_F(CameraIoTest, ShippedPhotonfocusFile) {
  StatusOr<CameraInfo> info =
      ReadCameraInfo(std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus.yaml");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  const CameraModel& camera = info->camera;
  EXPECT_EQ(camera.width, 2048);
  EXPECT_EQ(camera.height, 1088);
  EXPECT_DOUBLE_EQ(camera.fx, 6e-3 / 5.5e-6);
  EXPECT_DOUBLE_EQ(camera.fy, 6e-3 / 5.5e-6);
  EXPECT_EQ(camera.cx, 1023.5);
  EXPECT_EQ(camera.cy, 543.5);
  EXPECT_TRUE(camera.distortion.IsZero());
  ExpectSameInfo(*info,
                 MakeCameraInfo(CameraModel::Pinhole(2048, 1088, 6e-3 / 5.5e-6, 6e-3 / 5.5e-6),
                                "photonfocus_dr1_d2048x1088"));
}

TEST_F(CameraIoTest, ClearErrors) {
  auto error = [&](const std::string& text) {
    return ReadCameraInfo(Write("bad.yaml", text)).status().message();
  };
  const std::string good = kRosCalibratorOutput;
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  EXPECT_EQ(ReadCameraInfo(Path("none.yaml")).status().code(), StatusCode::kNotFound);
  EXPECT_THAT(ReadCameraInfo(Path("none.yaml")).status().message(), HasSubstr("none.yaml"));
  EXPECT_THAT(error("image_width: [640\n"), HasSubstr("bad.yaml: malformed YAML"));
  EXPECT_THAT(error(replace("image_width: 640\n", "")),
              HasSubstr("bad.yaml: missing 'image_width'"));
  EXPECT_THAT(error(replace("image_height: 480", "image_height: tall")),
              HasSubstr("'image_height' must be an integer"));
  EXPECT_THAT(
      error(replace("0.000000, 1.000000]\ndistortion_model", "0.000000]\ndistortion_model")),
      HasSubstr("camera_matrix.data must be a list of 9 numbers, got 8"));
  EXPECT_THAT(error(replace("data: [535.915734", "data: [-535.915734")),
              HasSubstr("bad.yaml: camera fx must be a positive finite number, got -535.915734"));
  EXPECT_THAT(error(replace("0.000000, 535.915734", "0.000000, 0")),
              HasSubstr("camera fy must be a positive"));
  EXPECT_THAT(error(replace("plumb_bob", "equidistant")),
              HasSubstr("distortion_model must be plumb_bob, got 'equidistant'"));
  EXPECT_THAT(error(replace("-0.266373", ".nan")), HasSubstr("not a finite number"));
  EXPECT_THAT(error(replace("  rows: 3\n  cols: 4", "  rows: 4\n  cols: 3")),
              HasSubstr("'projection_matrix' must be 3x4, got 4x3"));
  EXPECT_THAT(error(replace("1.000000]\ndistortion_model", "2.000000]\ndistortion_model")),
              HasSubstr("camera_matrix must be [fx, skew, cx, 0, fy, cy, 0, 0, 1]"));
  EXPECT_THAT(error("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"),
              HasSubstr("bad.yaml: missing 'camera_matrix'"));
  EXPECT_THAT(error("%YAML:1.0\n---\ncamera_matrix: 3\n"), HasSubstr("missing image size"));
}

// Nested 100,000 deep, OpenCV's FileStorage overflowed the stack (SIGSEGV).
TEST_F(CameraIoTest, RefusesDeepNestingBeforeTheParserSeesIt) {
  const std::string deep = Repeat("[", 100000) + Repeat("]", 100000);
  const struct {
    const char* name;
    std::string text;
    int depth;
  } cases[] = {
      {"flow.yml", "%YAML:1.0\n---\nimage_width: " + deep + "\n", 100003},
      {"block.yml", "%YAML:1.0\n---\nx:\n" + Repeat("- ", 100000) + "1\n", 200002},
      // OpenCV nests `a: a: ...` as maps and `---...-1` as sequences.
      {"colons.yml", "%YAML:1.0\n---\nx: " + Repeat("a: ", 100000) + "1\n", 100003},
      {"dashes.yml", "%YAML:1.0\n---\nx:\n " + Repeat("-", 100000) + "1\n", 200002},
      {"deep.xml",
       "<?xml version=\"1.0\"?>\n<opencv_storage>" + Repeat("<a>", 100000) +
           Repeat("</a>", 100000) + "</opencv_storage>\n",
       100001},
      {"ros.yaml", "image_width: " + deep + "\n", 100003},
  };
  for (const auto& c : cases) {
    const std::string path = Write(c.name, c.text);
    const Status status = ReadCameraModel(path).status();
    EXPECT_EQ(status.code(), StatusCode::kParseError) << c.name;
    EXPECT_THAT(
        status.message(),
        HasSubstr(fmt::format("{}: nesting depth {} exceeds the limit of 64", path, c.depth)));
  }
}

TEST_F(CameraIoTest, RefusesAFileOverTheSizeLimit) {
  const std::string path =
      Write("big.yaml", kRosCalibratorOutput + std::string(kMaxInputFileBytes, '#'));
  EXPECT_THAT(ReadCameraInfo(path).status().message(),
              HasSubstr(path + ": " +
                        std::to_string(kMaxInputFileBytes + sizeof(kRosCalibratorOutput) - 1) +
                        " bytes exceeds the limit of 16777216 bytes (16 MiB)"));
}

TEST_F(CameraIoTest, ShippedCameraFilesArePlausible) {
  for (const char* name :
       {"photonfocus.yaml", "photonfocus_binned2.yaml", "photonfocus_binned4.yaml"}) {
    const std::string path = std::string(VILC_SOURCE_DIR) + "/configs/cameras/" + name;
    StatusOr<CameraModel> camera = ReadCameraModel(path);
    ASSERT_TRUE(camera.ok()) << camera.status().ToString();
    EXPECT_TRUE(CheckPlausibleIntrinsics(*camera).ok());
  }
}

TEST_F(CameraIoTest, RefusesIntrinsicsNoRealCameraHas) {
  const std::string file = Path("bad.yaml") + ": ";
  EXPECT_EQ(ErrorWith("data: [535.915734", "data: [5e6"),
            file +
                "camera_matrix: fx = 5000000 is outside the accepted range [32, 64000] (0.05 "
                "to 100 times the larger image side, 640 px)");
  EXPECT_EQ(ErrorWith("0.000000, 535.915734", "0.000000, 20"),
            file +
                "camera_matrix: fy = 20 is outside the accepted range [32, 64000] (0.05 to 100 "
                "times the larger image side, 640 px)");
  EXPECT_EQ(ErrorWith("342.283155", "1000"),
            file +
                "camera_matrix: cx = 1000 is outside the accepted range [-160.5, 799.5] "
                "(within the image or 0.25 of its side outside)");
  EXPECT_THAT(ErrorWith("535.915734, 0.000000, 342", "535.915734, 60, 342"),
              ::testing::AllOf(HasSubstr(file + "camera_matrix: skew = 60 is outside"),
                               HasSubstr("(at most 0.1 fx)")));
  // A map built with k1 = 1e200 had 0 points, exit 0.
  EXPECT_EQ(ErrorWith("-0.266373", "1e200"),
            file +
                "distortion_coefficients: k1 = 1e+200 is outside the accepted range [-1000, "
                "1000] (a real lens' radial distortion)");
  EXPECT_THAT(ErrorWith("-0.038589", "1e6"), HasSubstr("k2 = 1000000 is outside"));
  EXPECT_THAT(ErrorWith("0.001783", "-2"),
              HasSubstr("p1 = -2 is outside the accepted range [-1, 1]"));
  EXPECT_THAT(ErrorWith("image_width: 640", "image_width: 100000"),
              HasSubstr("image size 100000x480 is outside the accepted range [1, 32768] px"));
  // Writing refuses them too: a file vilc could not read back.
  CameraInfo info = SampleInfo();
  info.camera.distortion.k3 = 2e3;
  EXPECT_THAT(WriteRosCameraInfo(Path("w.yaml"), info).message(),
              HasSubstr("k3 = 2000 is outside"));
  EXPECT_FALSE(fs::exists(Path("w.yaml")));
}

TEST_F(CameraIoTest, KeysOfTheWrongKindAreNamed) {
  const std::string file = Path("bad.yaml") + ": ";
  EXPECT_EQ(ErrorWith("camera_name: narrow_stereo", "camera_name: {a: 1}"),
            file + "'camera_name' must be a string");
  EXPECT_EQ(ErrorWith("distortion_model: plumb_bob", "distortion_model: [plumb_bob]"),
            file + "'distortion_model' must be a string");
  EXPECT_EQ(
      ErrorWith("  rows: 3\n  cols: 3\n  data: [535", "  rows: three\n  cols: 3\n  data: [535"),
      file + "'camera_matrix' rows and cols must be integers");
  // OpenCV asserted isMap() with its own text and no file name.
  EXPECT_EQ(ReadCameraInfo(Write("seq.yml", "%YAML:1.0\n- 1\n- 2\n")).status().message(),
            Path("seq.yml") + ": an OpenCV camera file must be a mapping (image_width, ...)");
  const std::string matrix = ReadCameraInfo(Write("m.yml",
                                                  "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
                                                  "camera_matrix: {a: 1}\n"))
                                 .status()
                                 .message();
  EXPECT_EQ(
      matrix,
      Path("m.yml") + ": 'camera_matrix' must have integer rows and cols with at most 14 entries");
  const std::string data = ReadCameraInfo(Write("d.yml",
                                                "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
                                                "camera_matrix: !!opencv-matrix\n"
                                                "  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 2]\n"))
                               .status()
                               .message();
  EXPECT_THAT(data, ::testing::StartsWith(Path("d.yml") +
                                          ": 'camera_matrix' is not an OpenCV matrix: OpenCV"));
  EXPECT_NE(data.back(), '\n');
}

// Inputs the fuzzer found (fuzz/corpus/camera): each crashed or aborted
// inside OpenCV 4.6 before it was refused here.
TEST_F(CameraIoTest, OpenCvFilesThatCrashedTheParserAreErrors) {
  const std::string header = "%YAML:1.0\nimage_width: 640\nimage_height: 480\n";
  const struct {
    const char* name;
    std::string text;
    std::string message;
  } cases[] = {
      // rows x cols doubles were allocated before the data was counted (16 GiB).
      {"big.yml",
       header + "camera_matrix: !!opencv-matrix\n  rows: 65536\n  cols: 32768\n  dt: d\n"
                "  data: [ 1. ]\n",
       "'camera_matrix' must have integer rows and cols with at most 14 entries"},
      {"negative.yml",
       header + "camera_matrix: !!opencv-matrix\n  rows: -3\n  cols: 3\n  dt: d\n"
                "  data: [ 1. ]\n",
       "'camera_matrix' must have integer rows and cols with at most 14 entries"},
      // The XML parser read past the end of a text that stops inside a tag.
      {"cut.xml", "<?xml a=", "an OpenCV XML file must end with </opencv_storage>"},
      {"cut2.xml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>640</image_width",
       "an OpenCV XML file must end with </opencv_storage>"},
      // OpenCV parsed up to the NUL, then read past the end as above.
      {"nul.xml",
       std::string("<?xml version=\0\0\"1.0\"?>\n<opencv_storage>\n</opencv_storage>\n", 59),
       "a NUL byte at offset 14: not a text file"},
      // An empty key inside a mapping threw std::length_error.
      {"empty_key.yml", "%YAML:1.0\na:\n  b: 1\n  : d\n", "malformed OpenCV FileStorage file"},
  };
  for (const auto& c : cases) {
    const std::string path = Write(c.name, c.text);
    const Status status = ReadCameraModel(path).status();
    EXPECT_EQ(status.code(), StatusCode::kParseError) << c.name;
    EXPECT_THAT(status.message(), ::testing::StartsWith(path + ": " + c.message)) << c.name;
  }
}

}  // namespace
}  // namespace vilc
