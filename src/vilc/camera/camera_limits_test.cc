#include "vilc/camera/camera_limits.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace vilc {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = M_PI / 180.0;

const std::string kSpec = std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_dr1.yaml";

CameraSpec Photonfocus() {
  StatusOr<CameraSpec> spec = ReadCameraSpec(kSpec);
  VILC_CHECK(spec.ok(), "{}", spec.status().ToString());
  return *spec;
}

TEST(CameraLimits, ReadsShippedSpec) {
  const CameraSpec spec = Photonfocus();
  EXPECT_EQ(spec.name, "photonfocus_dr1_d2048x1088");
  EXPECT_EQ(spec.width_px, 2048);
  EXPECT_EQ(spec.height_px, 1088);
  EXPECT_DOUBLE_EQ(spec.pixel_size, 5.5e-6);
  EXPECT_DOUBLE_EQ(spec.sensor_width, 11.26e-3);
  EXPECT_DOUBLE_EQ(spec.focal_length, 6e-3);
  EXPECT_DOUBLE_EQ(spec.bandwidth, 1e9);
  EXPECT_EQ(spec.bits_per_pixel, 8);
  EXPECT_EQ(spec.interface, "GigE");
}

// Values worked out by hand (docs/camera_limits.md shows the arithmetic).
TEST(CameraLimits, PhotonfocusAgainstHandComputedValues) {
  const CameraLimits limits = ComputeCameraLimits(Photonfocus());
  // Eq. 3.1: 0.5 m / 6 mm * 5.5 um = 0.458333 mm.
  EXPECT_NEAR(limits.min_translation_x, 0.5 * 5.5e-6 / 6e-3, 1e-15);
  EXPECT_NEAR(limits.min_translation_x, 4.58333e-4, 1e-9);
  EXPECT_DOUBLE_EQ(limits.min_translation_y, limits.min_translation_x);
  // Eq. 3.2: 2 atan(11.26 / 12) = 86.3556 deg, 2 atan(5.98 / 12) = 52.9772 deg.
  EXPECT_NEAR(limits.fov_horizontal / kDeg, 86.35558, 1e-5);
  EXPECT_NEAR(limits.fov_vertical / kDeg, 52.97721, 1e-5);
  // Eq. 3.3: 86.3556 / 2048 = 0.0421658 deg.
  EXPECT_NEAR(limits.min_angle / kDeg, 0.0421658, 1e-7);
  EXPECT_NEAR(limits.min_angle_vertical / kDeg, 52.97721 / 1088, 1e-7);
  // Eq. 3.4: 2048 * 1088 * 8 bit / 1 Gbit/s = 17.8258 ms; 1 / 22.8258 ms = 43.8101 Hz.
  EXPECT_NEAR(limits.transfer_time, 0.017825792, 1e-12);
  EXPECT_NEAR(limits.max_frame_rate, 43.81009, 1e-5);
  // Eq. 3.5: 86.3556 deg * 43.8101 Hz * 0.1 = 378.325 deg/s.
  EXPECT_NEAR(limits.max_rotation_speed_horizontal / kDeg, 378.3246, 1e-3);
  EXPECT_NEAR(limits.max_rotation_speed_vertical / kDeg, 232.0936, 1e-3);
  // Blur: atan(5.5 um / 6 mm) = 0.0525211 deg per pixel on the axis, / 5 ms.
  EXPECT_NEAR(limits.pixel_angle_center / kDeg, 0.0525211, 1e-7);
  EXPECT_NEAR(limits.max_blur_free_speed_center / kDeg, 10.50422, 1e-4);
  // At the border (43.18 deg off axis) cos^2 = 0.5317: 0.0279298 deg per pixel.
  EXPECT_NEAR(limits.pixel_angle_border / kDeg, 0.0279298, 1e-6);
  EXPECT_NEAR(limits.max_blur_free_speed_border / kDeg, 5.58596, 1e-4);
}

TEST(CameraLimits, ScalesAsTheEquationsSay) {
  CameraSpec spec = Photonfocus();
  const CameraLimits base = ComputeCameraLimits(spec);
  spec.working_distance *= 2.0;
  EXPECT_NEAR(ComputeCameraLimits(spec).min_translation_x, 2.0 * base.min_translation_x, 1e-15);
  spec.overlap = 0.8;  // twice the new view per frame
  EXPECT_NEAR(ComputeCameraLimits(spec).max_rotation_speed_horizontal,
              2.0 * base.max_rotation_speed_horizontal, 1e-9);
  spec.exposure = 1e-6;  // the shortest exposure: nearly read-out only, 1 / 17.8268 ms
  EXPECT_NEAR(ComputeCameraLimits(spec).max_frame_rate, 1.0 / (1e-6 + 0.017825792), 1e-9);
  EXPECT_NEAR(ComputeCameraLimits(spec).max_blur_free_speed_center, base.pixel_angle_center / 1e-6,
              1e-6);
}

TEST(CameraLimits, ClearErrors) {
  const std::string good =
      "resolution: [2048, 1088]\npixel_size: 5.5e-6\nsensor_size: [11.26e-3, 5.98e-3]\n"
      "bandwidth: 1.0e9\nbits_per_pixel: 8\nexposure: 5.0e-3\noverlap: 0.9\n"
      "working_distance: 0.5\n";
  EXPECT_TRUE(ParseCameraSpec(good + "focal_length: 6e-3\n", "a.yaml").ok());
  EXPECT_THAT(ParseCameraSpec(good + "focal_length: 0\n", "a.yaml").status().message(),
              HasSubstr("a.yaml: focal_length must be positive (m), got 0"));
  EXPECT_THAT(ParseCameraSpec(good + "focal_length: -6e-3\n", "a.yaml").status().message(),
              HasSubstr("focal_length must be positive"));
  EXPECT_THAT(ParseCameraSpec(good, "a.yaml").status().message(),
              HasSubstr("a.yaml: missing key 'focal_length'"));
  EXPECT_THAT(ParseCameraSpec("resolution: [2048, 1088\n", "b.yaml").status().message(),
              HasSubstr("b.yaml: malformed YAML"));
  EXPECT_THAT(ParseCameraSpec(good + "focal_length: abc\n", "a.yaml").status().message(),
              HasSubstr("'focal_length' must be a finite number"));
  EXPECT_THAT(ParseCameraSpec("resolution: [2048]\n", "a.yaml").status().message(),
              HasSubstr("'resolution' must be a list of two numbers"));
  CameraSpec spec = Photonfocus();
  spec.sensor_width = 8.8e-3;
  EXPECT_THAT(spec.Validate().message(), HasSubstr("disagrees with resolution * pixel_size"));
  spec = Photonfocus();
  spec.overlap = 1.0;
  EXPECT_THAT(spec.Validate().message(), HasSubstr("overlap must be a fraction in [0, 1)"));
  EXPECT_THAT(ReadCameraSpec("/nonexistent/spec.yaml").status().message(),
              HasSubstr("/nonexistent/spec.yaml"));
  spec.overlap = 0.5;
  spec.focal_length = 0.0;
  EXPECT_THROW(ComputeCameraLimits(spec), ContractViolation);
}

TEST(CameraLimits, RefusesNumbersNoCameraHas) {
  const std::string spec =
      "resolution: [2048, 1088]\npixel_size: 5.5e-6\nsensor_size: [11.26e-3, 5.98e-3]\n"
      "focal_length: 6e-3\nbandwidth: 1.0e9\nbits_per_pixel: 8\noverlap: 0.9\n"
      "working_distance: 0.5\n";
  auto error = [&](const std::string& extra) {
    return ParseCameraSpec(spec + extra, "a.yaml").status().message();
  };
  EXPECT_TRUE(ParseCameraSpec(spec + "exposure: 5e-3\n", "a.yaml").ok());
  EXPECT_EQ(error("exposure: 1e6\n"),
            "a.yaml: exposure = 1000000 s is outside the accepted range [1e-06, 10] s");
  // A zero exposure made the blur-free speeds infinite (null in the JSON).
  EXPECT_EQ(error("exposure: 0\n"),
            "a.yaml: exposure = 0 s is outside the accepted range [1e-06, 10] s");
  std::string text = spec + "exposure: 5e-3\n";
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return ParseCameraSpec(t, "a.yaml").status().message();
  };
  // Converting 1e300 to int was undefined behaviour.
  EXPECT_EQ(replaced("[2048, 1088]", "[1e300, 1088]"),
            "a.yaml: 'resolution' = 1e+300 must be a whole number in [0, 32768]");
  EXPECT_EQ(replaced("bits_per_pixel: 8", "bits_per_pixel: 1e300"),
            "a.yaml: 'bits_per_pixel' = 1e+300 must be a whole number in [0, 64]");
  EXPECT_EQ(
      replaced("working_distance: 0.5", "working_distance: 1e9"),
      "a.yaml: working_distance = 1000000000 m is outside the accepted range [0.001, 1000] m");
  EXPECT_EQ(replaced("bandwidth: 1.0e9", "bandwidth: 1e300"),
            "a.yaml: bandwidth = 1e+300 bit/s is outside the accepted range [1000, 1000000000000] "
            "bit/s");
  EXPECT_EQ(ParseCameraSpec(text + "name: {a: 1}\n", "a.yaml").status().message(),
            "a.yaml: 'name' must be a string");
}

}  // namespace
}  // namespace vilc
