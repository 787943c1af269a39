#pragma once

// Camera-selection limits of thesis section 3.1.2: what a camera, lens and
// interface can resolve and how fast the arm may move before the visual
// odometry loses it. All quantities in SI units (m, s, rad, bit/s).
//
//   eq. 3.1  dx_min = p_z / f * du               smallest detectable translation at depth p_z
//            (du = one pixel = pixel_size on the sensor, so dx_min = p_z * pixel_size / f)
//   eq. 3.2  Theta = 2 atan(sensor size / (2 f))  field of view, horizontal and vertical
//   eq. 3.3  alpha_min = Theta_horiz / width_px  smallest detectable rotation about x and y
//   eq. 3.4  FPS_max = 1 / (exposure + width * height * bits / bandwidth)
//   eq. 3.5  omega_max = FoV * FPS_max * (1 - overlap)   fastest rotation that keeps `overlap`
//            of the field of view shared between consecutive frames
//
// Motion blur (the thesis's Figure 3.3): during the exposure t_e a rotation at
// omega sweeps the image by omega t_e; it stays below one pixel while
// omega <= pixel angle / t_e. The pixel angle is atan(pixel_size / f) on the
// optical axis; towards the image border a pixel subtends less
// (d(theta) = pixel_size / f * cos^2(theta)), so the border of the field of
// view blurs first.

#include <string>

#include "vilc/util/status.h"

namespace vilc {

struct CameraSpec {
  std::string name;
  int width_px = 0;
  int height_px = 0;
  double pixel_size = 0.0;        // m, square pixels
  double sensor_width = 0.0;      // m, active area
  double sensor_height = 0.0;     // m
  double focal_length = 0.0;      // m
  std::string interface;          // for reports ("GigE")
  double bandwidth = 0.0;         // bit/s of the interface
  int bits_per_pixel = 8;         // 8 grey, 24 RGB
  double exposure = 0.0;          // s
  double overlap = 0.0;           // fraction of the FoV shared by consecutive frames, [0, 1)
  double working_distance = 0.0;  // m, depth p_z of the scene for eq. 3.1

  // Positive, finite values within the ranges of kCameraSpecRanges; overlap
  // in [0, 1); the sensor size must agree with resolution * pixel size within
  // kSensorSizeTolerance.
  Status Validate() const;
};

// Relative disagreement allowed between sensor size and resolution * pixel
// size (data sheets round the active area: 2048 * 5.5 um = 11.264 mm, listed as 11.26).
inline constexpr double kSensorSizeTolerance = 0.02;

// The accepted range of each spec number, wide enough for every camera a robot
// could carry: pixels of 0.1 um (phone sensors: 0.56 um) to 1 mm (X-ray
// panels), lenses of 0.1 mm to 10 m, interfaces of 1 kbit/s to 1 Tbit/s, 1 to
// 64 bits per pixel, exposures of 1 us (global shutters) to 10 s, scenes 1 mm
// to 1 km away. The
// resolution is limited by kMaxImageSide (camera_model.h).
struct SpecRange {
  const char* key;
  double low;
  double high;
  const char* unit;
};
inline constexpr SpecRange kPixelSizeRange{"pixel_size", 1e-7, 1e-3, "m"};
inline constexpr SpecRange kFocalLengthRange{"focal_length", 1e-4, 10.0, "m"};
inline constexpr SpecRange kBandwidthRange{"bandwidth", 1e3, 1e12, "bit/s"};
inline constexpr SpecRange kBitsPerPixelRange{"bits_per_pixel", 1.0, 64.0, "bits"};
inline constexpr SpecRange kExposureRange{"exposure", 1e-6, 10.0, "s"};
inline constexpr SpecRange kWorkingDistanceRange{"working_distance", 1e-3, 1e3, "m"};

struct CameraLimits {
  double min_translation_x = 0.0;              // m at the working distance (eq. 3.1)
  double min_translation_y = 0.0;              // m
  double fov_horizontal = 0.0;                 // rad (eq. 3.2)
  double fov_vertical = 0.0;                   // rad
  double min_angle = 0.0;                      // rad, Theta_horiz / width (eq. 3.3)
  double min_angle_vertical = 0.0;             // rad, Theta_vert / height (same idea, other axis)
  double transfer_time = 0.0;                  // s, width * height * bits / bandwidth
  double max_frame_rate = 0.0;                 // Hz (eq. 3.4)
  double max_rotation_speed_horizontal = 0.0;  // rad/s, eq. 3.5 with Theta_horiz
  double max_rotation_speed_vertical = 0.0;    // rad/s, eq. 3.5 with Theta_vert
  double pixel_angle_center = 0.0;             // rad, atan(pixel_size / f)
  double pixel_angle_border = 0.0;             // rad, at the horizontal border of the FoV
  double max_blur_free_speed_center = 0.0;     // rad/s, pixel_angle_center / exposure
  double max_blur_free_speed_border = 0.0;     // rad/s, pixel_angle_border / exposure
};

// The spec must be valid (contract: call Validate first).
CameraLimits ComputeCameraLimits(const CameraSpec& spec);

// A camera spec YAML file (see configs/cameras/photonfocus_dr1.yaml):
//
//   name: photonfocus_dr1
//   resolution: [2048, 1088]          # px
//   pixel_size: 5.5e-6                # m
//   sensor_size: [11.26e-3, 5.98e-3]  # m
//   focal_length: 6.0e-3              # m
//   interface: GigE
//   bandwidth: 1.0e9                  # bit/s
//   bits_per_pixel: 8
//   exposure: 5.0e-3                  # s
//   overlap: 0.9                      # fraction
//   working_distance: 0.5             # m
//
// Errors name the file and the key; the spec is validated.
StatusOr<CameraSpec> ParseCameraSpec(const std::string& text, const std::string& source);
StatusOr<CameraSpec> ReadCameraSpec(const std::string& path);

}  // namespace vilc
