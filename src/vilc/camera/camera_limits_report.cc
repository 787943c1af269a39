#include "vilc/camera/camera_limits_report.h"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace vilc {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

}  // namespace

std::string CameraLimitsJson(const CameraSpec& spec, const CameraLimits& l) {
  const nlohmann::ordered_json json = {
      {"camera", spec.name},
      {"working_distance", spec.working_distance},
      {"overlap", spec.overlap},
      {"min_translation_x", l.min_translation_x},
      {"min_translation_y", l.min_translation_y},
      {"fov_horizontal", l.fov_horizontal},
      {"fov_vertical", l.fov_vertical},
      {"min_angle", l.min_angle},
      {"min_angle_vertical", l.min_angle_vertical},
      {"transfer_time", l.transfer_time},
      {"max_frame_rate", l.max_frame_rate},
      {"max_rotation_speed_horizontal", l.max_rotation_speed_horizontal},
      {"max_rotation_speed_vertical", l.max_rotation_speed_vertical},
      {"pixel_angle_center", l.pixel_angle_center},
      {"pixel_angle_border", l.pixel_angle_border},
      {"max_blur_free_speed_center", l.max_blur_free_speed_center},
      {"max_blur_free_speed_border", l.max_blur_free_speed_border},
      {"units", "m, rad, s, Hz, rad/s"}};
  return json.dump(2);
}

std::string CameraLimitsText(const CameraSpec& spec, const CameraLimits& l) {
  return fmt::format(
             "camera {} ({}x{} px, {:.2f} um pixels, f = {:.2f} mm, {} {:.3g} Gbit/s, {} bit, "
             "exposure {:.2f} ms)\n",
             spec.name, spec.width_px, spec.height_px, 1e6 * spec.pixel_size,
             1e3 * spec.focal_length, spec.interface, 1e-9 * spec.bandwidth, spec.bits_per_pixel,
             1e3 * spec.exposure) +
         fmt::format(
             "  min detectable translation (3.1) at {:.3f} m: {:.4f} mm (x), {:.4f} mm (y)\n"
             "  field of view (3.2):                 {:.3f} x {:.3f} deg\n"
             "  min detectable angle (3.3):          {:.5f} deg (horizontal), {:.5f} deg "
             "(vertical)\n"
             "  max frame rate (3.4):                {:.3f} Hz (read-out {:.3f} ms)\n"
             "  max rotation speed (3.5), {:.0f} % overlap: {:.2f} deg/s (horizontal FoV), {:.2f} "
             "deg/s (vertical FoV)\n"
             "  max speed for < 1 px blur:           {:.3f} deg/s (image centre), {:.3f} deg/s "
             "(border)\n",
             spec.working_distance, 1e3 * l.min_translation_x, 1e3 * l.min_translation_y,
             kDegPerRad * l.fov_horizontal, kDegPerRad * l.fov_vertical, kDegPerRad * l.min_angle,
             kDegPerRad * l.min_angle_vertical, l.max_frame_rate, 1e3 * l.transfer_time,
             100.0 * spec.overlap, kDegPerRad * l.max_rotation_speed_horizontal,
             kDegPerRad * l.max_rotation_speed_vertical, kDegPerRad * l.max_blur_free_speed_center,
             kDegPerRad * l.max_blur_free_speed_border);
}

}  // namespace vilc
