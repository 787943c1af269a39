#pragma once

// Test helpers shared by the simulator's and the sim commands' tests.

#include <string>

namespace vilc::testing {

#ifdef VILC_SOURCE_DIR
// The source tree's configs/ (vilc_add_test defines VILC_SOURCE_DIR).
inline const std::string kConfigs = std::string(VILC_SOURCE_DIR) + "/configs";
#endif

// The Photonfocus camera of configs/cameras/photonfocus.yaml scaled down 8x
// (256x136, fx = fy = 1090.9 / 8, the same field of view), as ROS
// camera_info YAML: rendering the thesis cell stays fast in tests.
inline constexpr char kSmallPhotonfocusCameraInfo[] = R"(image_width: 256
image_height: 136
camera_name: small
camera_matrix: {rows: 3, cols: 3, data: [136.36, 0, 127.5, 0, 136.36, 67.5, 0, 0, 1]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}
rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}
projection_matrix: {rows: 3, cols: 4, data: [136.36, 0, 127.5, 0, 0, 136.36, 67.5, 0, 0, 0, 1, 0]}
)";

}  // namespace vilc::testing
