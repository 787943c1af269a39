#pragma once

// ROS messages as vilc reads and writes them, in bags (ros_bag.h) and on
// topics (ros_driver.h): sensor_msgs/Image to 8-bit grey,
// sensor_msgs/CameraInfo to a camera model, poses to and from
// geometry_msgs/Pose values.

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/ros_bag_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

// The conversions made, by encoding.
using RosConversionCounts = std::map<std::string, int>;

// One image as 8-bit grey: mono8 as it is; mono16 scaled (v / 256); Bayer
// demosaiced and colour converted with OpenCV's weights, each counted in
// `counts` (may be null). Any other encoding, or fewer bytes than the size
// says, is an error starting with `where`.
StatusOr<cv::Mat> RosImageToGrey(const rosbag_io::ImageMessage& m, const std::string& where,
                                 RosConversionCounts* counts);

// "N images were ENCODING: how", one per converted encoding.
std::vector<std::string> RosConversionWarnings(const RosConversionCounts& counts);

// The camera of a camera_info (plumb_bob, or rational_polynomial with zero
// extra terms; K, R, P row-major).
StatusOr<CameraInfo> RosCameraInfoOf(const rosbag_io::CameraInfoMessage& m,
                                     const std::string& where);

// A pose as ROS values, the quaternion with w >= 0; and back (the quaternion
// normalised).
rosbag_io::PoseValues RosPoseValues(const Pose& pose);
Pose PoseOfRosValues(const rosbag_io::PoseValues& values);

}  // namespace vilc
