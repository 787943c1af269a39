#include "vilc/drivers/ros_messages.h"

#include <algorithm>
#include <map>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "vilc/camera/camera_model.h"

namespace vilc {
namespace {

// OpenCV's Bayer codes name the pattern from the second row and column (as
// cv_bridge maps them): ROS bayer_rggb8 is OpenCV's BayerBG.
std::optional<int> BayerCode(const std::string& encoding) {
  static const std::map<std::string, int> codes = {{"bayer_rggb8", cv::COLOR_BayerBG2GRAY},
                                                   {"bayer_bggr8", cv::COLOR_BayerRG2GRAY},
                                                   {"bayer_gbrg8", cv::COLOR_BayerGR2GRAY},
                                                   {"bayer_grbg8", cv::COLOR_BayerGB2GRAY}};
  const auto it = codes.find(encoding);
  return it == codes.end() ? std::nullopt : std::optional<int>(it->second);
}

std::optional<std::pair<int, int>> ColourLayout(const std::string& encoding) {
  static const std::map<std::string, std::pair<int, int>> layouts = {
      {"rgb8", {CV_8UC3, cv::COLOR_RGB2GRAY}},
      {"bgr8", {CV_8UC3, cv::COLOR_BGR2GRAY}},
      {"rgba8", {CV_8UC4, cv::COLOR_RGBA2GRAY}},
      {"bgra8", {CV_8UC4, cv::COLOR_BGRA2GRAY}}};
  const auto it = layouts.find(encoding);
  return it == layouts.end() ? std::nullopt : std::optional<std::pair<int, int>>(it->second);
}

// The message's pixels as a Mat of `type` (no copy); an error when the
// message holds fewer bytes than its size says.
StatusOr<cv::Mat> Wrap(const rosbag_io::ImageMessage& m, int type, const std::string& where) {
  const size_t row_bytes = static_cast<size_t>(m.width) * CV_ELEM_SIZE(type);
  if (m.width == 0 || m.height == 0 || m.step < row_bytes ||
      m.data.size() < static_cast<size_t>(m.step) * m.height) {
    return ParseError("{}: a {}x{} {} image with step {} and {} bytes of data", where, m.width,
                      m.height, m.encoding, m.step, m.data.size());
  }
  return cv::Mat(
      static_cast<int>(m.height), static_cast<int>(m.width), type,
      const_cast<uint8_t*>(m.data.data()),  // NOLINT(cppcoreguidelines-pro-type-const-cast)
      m.step);
}

cv::Mat Mono16ToMono8(const cv::Mat& wide, bool big_endian) {
  cv::Mat narrow(wide.rows, wide.cols, CV_8UC1);
  for (int r = 0; r < wide.rows; ++r) {
    const uint8_t* in = wide.ptr<uint8_t>(r);
    uint8_t* out = narrow.ptr<uint8_t>(r);
    // v / 256: the high byte, the first of a big-endian pixel.
    for (int c = 0; c < wide.cols; ++c) {
      out[c] = in[2 * c + (big_endian ? 0 : 1)];
    }
  }
  return narrow;
}

}  // namespace

StatusOr<cv::Mat> RosImageToGrey(const rosbag_io::ImageMessage& m, const std::string& where,
                                 RosConversionCounts* counts) {
  const std::string& e = m.encoding;
  const bool mono8 = e == "mono8" || e == "8UC1";
  const bool mono16 = e == "mono16" || e == "16UC1";
  const std::optional<int> bayer = BayerCode(e);
  const std::optional<std::pair<int, int>> colour = ColourLayout(e);
  if (!mono8 && !mono16 && !bayer && !colour) {
    return InvalidArgument(
        "{}: unsupported encoding '{}' (mono8, mono16, bayer_rggb8/bggr8/gbrg8/grbg8, rgb8, bgr8, "
        "rgba8, bgra8 are read)",
        where, e);
  }
  const int type = mono16 ? CV_16UC1 : colour ? colour->first : CV_8UC1;
  StatusOr<cv::Mat> wrapped = Wrap(m, type, where);
  if (!wrapped.ok()) {
    return wrapped.status();
  }
  cv::Mat grey;
  if (mono8) {
    return wrapped->clone();
  }
  if (counts != nullptr) {
    ++(*counts)[e];
  }
  if (mono16) {
    return Mono16ToMono8(*wrapped, m.big_endian);
  }
  cv::cvtColor(*wrapped, grey, bayer ? *bayer : colour->second);
  return grey;
}

std::vector<std::string> RosConversionWarnings(const RosConversionCounts& counts) {
  std::vector<std::string> warnings;
  for (const auto& [encoding, n] : counts) {
    const char* how = BayerCode(encoding)      ? "demosaiced to grey"
                      : ColourLayout(encoding) ? "converted to grey"
                                               : "scaled to 8 bit (v / 256)";
    warnings.push_back(fmt::format("{} images were {}: {}", n, encoding, how));
  }
  return warnings;
}

StatusOr<CameraInfo> RosCameraInfoOf(const rosbag_io::CameraInfoMessage& m,
                                     const std::string& where) {
  const std::string& model = m.distortion_model;
  const bool extra_zero =
      m.d.size() <= 5 || std::all_of(m.d.begin() + 5, m.d.end(), [](double v) { return v == 0.0; });
  if (!(model.empty() || model == "plumb_bob" || (model == "rational_polynomial" && extra_zero))) {
    return InvalidArgument("{}: distortion model '{}' (plumb_bob is read)", where, model);
  }
  // plumb_bob has 5 coefficients; more are read only when they are 0, as a
  // camera file's (camera_io.h), never dropped.
  if ((!m.d.empty() && m.d.size() < 5) || !extra_zero) {
    return InvalidArgument("{}: {} distortion coefficients (plumb_bob has 5; more only when 0)",
                           where, m.d.size());
  }
  CameraInfo info;
  info.camera_name = "bag";
  CameraModel& c = info.camera;
  c.width = static_cast<int>(m.width);
  c.height = static_cast<int>(m.height);
  c.fx = m.k[0];
  c.skew = m.k[1];
  c.cx = m.k[2];
  c.fy = m.k[4];
  c.cy = m.k[5];
  if (!m.d.empty()) {
    c.distortion =
        Distortion::FromVector(Distortion::Vector(m.d[0], m.d[1], m.d[2], m.d[3], m.d[4]));
  }
  // ROS stores the matrices row-major.
  info.rectification = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.r.data());
  info.projection = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(m.p.data());
  if (Status s = c.Validate(); !s.ok()) {
    return InvalidArgument("{}: {}", where, s.message());
  }
  if (Status s = CheckPlausibleIntrinsics(c); !s.ok()) {
    return InvalidArgument("{}: {}", where, s.message());
  }
  return info;
}

rosbag_io::PoseValues RosPoseValues(const Pose& pose) {
  Eigen::Quaterniond q(pose.rotation());
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();
  }
  rosbag_io::PoseValues v;
  v.position = {pose.translation().x(), pose.translation().y(), pose.translation().z()};
  v.orientation_xyzw = {q.x(), q.y(), q.z(), q.w()};
  return v;
}

Pose PoseOfRosValues(const rosbag_io::PoseValues& values) {
  const auto& o = values.orientation_xyzw;
  Pose pose = Pose::Identity();
  pose.linear() = Eigen::Quaterniond(o[3], o[0], o[1], o[2]).normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(values.position[0], values.position[1], values.position[2]);
  return pose;
}

}  // namespace vilc
