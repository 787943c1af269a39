#include "vilc/camera/camera_limits_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace vilc {
namespace {

using ::testing::HasSubstr;

const std::string kDr1Spec = std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_dr1.yaml";

TEST(CameraLimitsReport, JsonHoldsEveryLimitInSiUnits) {
  const CameraSpec spec = ReadCameraSpec(kDr1Spec).value();
  const CameraLimits limits = ComputeCameraLimits(spec);
  const nlohmann::json json = nlohmann::json::parse(CameraLimitsJson(spec, limits));
  EXPECT_EQ(json["camera"], spec.name);
  EXPECT_EQ(json["units"], "m, rad, s, Hz, rad/s");
  EXPECT_DOUBLE_EQ(json["working_distance"].get<double>(), spec.working_distance);
  // Eq. 3.2, independently: the horizontal field of view of the sensor.
  EXPECT_NEAR(json["fov_horizontal"].get<double>(),
              2.0 * std::atan(spec.sensor_width / (2.0 * spec.focal_length)), 1e-12);
  EXPECT_DOUBLE_EQ(json["max_frame_rate"].get<double>(), limits.max_frame_rate);
  EXPECT_DOUBLE_EQ(json["max_blur_free_speed_border"].get<double>(),
                   limits.max_blur_free_speed_border);
  EXPECT_EQ(json.size(), 18u);
}

TEST(CameraLimitsReport, TextInMillimetresAndDegrees) {
  const CameraSpec spec = ReadCameraSpec(kDr1Spec).value();
  const CameraLimits limits = ComputeCameraLimits(spec);
  const std::string text = CameraLimitsText(spec, limits);
  // Eq. 3.1, independently: p_z * pixel_size / f, in mm.
  const double dx_mm = 1e3 * spec.working_distance * spec.pixel_size / spec.focal_length;
  EXPECT_THAT(text,
              HasSubstr(fmt::format("at {:.3f} m: {:.4f} mm (x)", spec.working_distance, dx_mm)));
  EXPECT_THAT(text, HasSubstr(fmt::format("camera {} ({}x{} px, 5.50 um pixels, f = 6.00 mm",
                                          spec.name, spec.width_px, spec.height_px)));
  EXPECT_THAT(text, HasSubstr(fmt::format("max frame rate (3.4):                {:.3f} Hz",
                                          limits.max_frame_rate)));
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 7);
}

}  // namespace
}  // namespace vilc
