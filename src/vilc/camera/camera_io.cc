#include "vilc/camera/camera_io.h"

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <opencv2/core.hpp>

#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

// ---------------------------------------------------------------------------
// Shared checks

// K must be [fx skew cx; 0 fy cy; 0 0 1].
Status SetCameraMatrix(const std::vector<double>& k, const std::string& source,
                       CameraModel* camera) {
  if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
    return ParseError("{}: camera_matrix must be [fx, skew, cx, 0, fy, cy, 0, 0, 1], got [{}]",
                      source, fmt::join(k, ", "));
  }
  camera->fx = k[0];
  camera->skew = k[1];
  camera->cx = k[2];
  camera->fy = k[4];
  camera->cy = k[5];
  return Status::Ok();
}

// plumb_bob has five coefficients; ROS writes none for an ideal camera and
// some tools write four (k3 = 0). Longer OpenCV vectors are allowed only if
// the terms beyond plumb_bob are zero.
Status SetDistortion(const std::vector<double>& d, const std::string& source, CameraModel* camera) {
  if (d.size() != 0 && d.size() != 4 && d.size() != 5 && d.size() != 8 && d.size() != 12 &&
      d.size() != 14) {
    return ParseError(
        "{}: distortion_coefficients must have 5 entries (k1, k2, p1, p2, k3), got {}", source,
        d.size());
  }
  for (size_t i = 5; i < d.size(); ++i) {
    if (d[i] != 0.0) {
      return ParseError(
          "{}: distortion coefficient {} is {}; only plumb_bob (k1, k2, p1, p2, k3) is supported",
          source, i, d[i]);
    }
  }
  Distortion::Vector v = Distortion::Vector::Zero();
  for (size_t i = 0; i < std::min<size_t>(d.size(), 5); ++i) {
    v[static_cast<int>(i)] = d[i];
  }
  camera->distortion = Distortion::FromVector(v);
  return Status::Ok();
}

// Validate() and the ranges of a real camera (CheckPlausibleIntrinsics).
Status ValidateCamera(const CameraInfo& info, const std::string& source) {
  if (Status s = CheckPlausibleIntrinsics(info.camera); !s.ok()) {
    return InvalidArgument("{}: {}", source, s.message());
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// ROS camera_info YAML

StatusOr<std::vector<double>> ReadRosMatrix(const YAML::Node& root, const char* key, int rows,
                                            int cols, const std::string& source) {
  const YAML::Node node = root[key];
  if (!node) {
    return ParseError("{}: missing '{}'", source, key);
  }
  if (!node.IsMap() || !node["rows"] || !node["cols"] || !node["data"]) {
    return ParseError("{}: '{}' must be a map with rows, cols and data", source, key);
  }
  int file_rows = 0;
  int file_cols = 0;
  if (!YAML::convert<int>::decode(node["rows"], file_rows) ||
      !YAML::convert<int>::decode(node["cols"], file_cols)) {
    return ParseError("{}: '{}' rows and cols must be integers", source, key);
  }
  // cols < 0 means "any length" (the distortion vector).
  if (file_rows != rows || (cols >= 0 && file_cols != cols)) {
    return ParseError("{}: '{}' must be {}x{}, got {}x{}", source, key, rows, cols, file_rows,
                      file_cols);
  }
  const YAML::Node data = node["data"];
  const size_t expected = static_cast<size_t>(rows) * static_cast<size_t>(file_cols);
  if (!data.IsSequence() || data.size() != expected) {
    return ParseError("{}: {}.data must be a list of {} numbers, got {}", source, key, expected,
                      data.IsSequence() ? std::to_string(data.size()) : "no list");
  }
  std::vector<double> values;
  for (const YAML::Node& item : data) {
    double value = 0.0;
    if (!YAML::convert<double>::decode(item, value) || !std::isfinite(value)) {
      return ParseError("{}: {}.data contains '{}', which is not a finite number", source, key,
                        item.IsScalar() ? item.Scalar() : std::string("a non-scalar"));
    }
    values.push_back(value);
  }
  return values;
}

StatusOr<int> ReadRosInt(const YAML::Node& root, const char* key, const std::string& source) {
  int value = 0;
  if (!root[key]) {
    return ParseError("{}: missing '{}'", source, key);
  }
  if (!YAML::convert<int>::decode(root[key], value)) {
    return ParseError("{}: '{}' must be an integer", source, key);
  }
  return value;
}

StatusOr<CameraInfo> ParseRosNode(const YAML::Node& root, const std::string& source) {
  if (!root.IsMap()) {
    return ParseError("{}: not a camera_info map", source);
  }
  CameraInfo info;
  StatusOr<int> width = ReadRosInt(root, "image_width", source);
  if (!width.ok()) {
    return width.status();
  }
  StatusOr<int> height = ReadRosInt(root, "image_height", source);
  if (!height.ok()) {
    return height.status();
  }
  info.camera.width = *width;
  info.camera.height = *height;
  StatusOr<std::string> name = ReadYamlString(root, "camera_name", source);
  StatusOr<std::string> model = ReadYamlString(root, "distortion_model", source);
  if (!name.ok() || !model.ok()) {
    return !name.ok() ? name.status() : model.status();
  }
  info.camera_name = *name;
  StatusOr<std::vector<double>> k = ReadRosMatrix(root, "camera_matrix", 3, 3, source);
  if (!k.ok()) {
    return k.status();
  }
  if (Status s = SetCameraMatrix(*k, source, &info.camera); !s.ok()) {
    return s;
  }
  if (*model != "plumb_bob" && *model != "rational_polynomial") {
    return ParseError("{}: distortion_model must be plumb_bob, got '{}'", source, *model);
  }
  StatusOr<std::vector<double>> d = ReadRosMatrix(root, "distortion_coefficients", 1, -1, source);
  if (!d.ok()) {
    return d.status();
  }
  if (Status s = SetDistortion(*d, source, &info.camera); !s.ok()) {
    return s;
  }
  // R and P are optional: a monocular camera_info without them gets the defaults.
  const CameraInfo defaults = MakeCameraInfo(info.camera, info.camera_name);
  info.rectification = defaults.rectification;
  info.projection = defaults.projection;
  if (root["rectification_matrix"]) {
    StatusOr<std::vector<double>> r = ReadRosMatrix(root, "rectification_matrix", 3, 3, source);
    if (!r.ok()) {
      return r.status();
    }
    info.rectification = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r->data());
  }
  if (root["projection_matrix"]) {
    StatusOr<std::vector<double>> p = ReadRosMatrix(root, "projection_matrix", 3, 4, source);
    if (!p.ok()) {
      return p.status();
    }
    info.projection = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(p->data());
  }
  if (Status s = ValidateCamera(info, source); !s.ok()) {
    return s;
  }
  return info;
}

// "  data: [a, b, ...]" with the shortest round-trip form of each number.
template <typename Derived>
std::string RosMatrix(const char* key, const Eigen::MatrixBase<Derived>& m) {
  std::vector<double> row_major;
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      row_major.push_back(m(r, c));
    }
  }
  return fmt::format("{}:\n  rows: {}\n  cols: {}\n  data: [{}]\n", key, m.rows(), m.cols(),
                     fmt::join(row_major, ", "));
}

// ---------------------------------------------------------------------------
// OpenCV FileStorage

// cv::Exception::what() without its trailing newline.
std::string CvMessage(const cv::Exception& e) {
  std::string text = e.what();
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) {
    text.pop_back();
  }
  return text;
}

cv::FileNode FirstNode(const cv::FileStorage& fs, std::initializer_list<const char*> keys,
                       std::string* found) {
  for (const char* key : keys) {
    cv::FileNode node = fs[key];
    if (!node.empty()) {
      *found = key;
      return node;
    }
  }
  return {};
}

// The most entries of a matrix in an OpenCV camera file.
constexpr int64_t kMaxCvMatrixEntries = 14;

StatusOr<std::vector<double>> ReadCvMatrix(const cv::FileStorage& fs,
                                           std::initializer_list<const char*> keys,
                                           const std::string& source) {
  std::string key;
  const cv::FileNode node = FirstNode(fs, keys, &key);
  if (node.empty()) {
    return ParseError("{}: missing '{}'", source, *keys.begin());
  }
  // OpenCV allocates rows x cols elements before it counts the data (a
  // matrix of 65536 x 32768 doubles is 16 GB); those of a camera file have
  // at most 14 (the longest OpenCV distortion vector).
  if (node.isMap()) {
    const cv::FileNode rows = node["rows"];
    const cv::FileNode cols = node["cols"];
    if (!rows.isInt() || !cols.isInt() || static_cast<int>(rows) < 1 ||
        static_cast<int>(cols) < 1 ||
        static_cast<int64_t>(static_cast<int>(rows)) * static_cast<int>(cols) >
            kMaxCvMatrixEntries) {
      return ParseError("{}: '{}' must have integer rows and cols with at most {} entries", source,
                        key, kMaxCvMatrixEntries);
    }
  }
  cv::Mat mat;
  try {
    node >> mat;
  } catch (const cv::Exception& e) {
    return ParseError("{}: '{}' is not an OpenCV matrix: {}", source, key, CvMessage(e));
  }
  if (mat.empty() || mat.channels() != 1) {
    return ParseError("{}: '{}' is not a single-channel OpenCV matrix", source, key);
  }
  cv::Mat values;
  mat.convertTo(values, CV_64F);
  values = values.reshape(1, 1);
  std::vector<double> out(values.begin<double>(), values.end<double>());
  for (double v : out) {
    if (!std::isfinite(v)) {
      return ParseError("{}: '{}' contains {}, which is not a finite number", source, key, v);
    }
  }
  return out;
}

StatusOr<cv::Size> ReadCvImageSize(const cv::FileStorage& fs, const std::string& source) {
  std::string key;
  const cv::FileNode width = FirstNode(fs, {"image_width", "image_Width"}, &key);
  const cv::FileNode height = FirstNode(fs, {"image_height", "image_Height"}, &key);
  if (width.isInt() && height.isInt()) {
    return cv::Size(static_cast<int>(width), static_cast<int>(height));
  }
  const cv::FileNode size = FirstNode(fs, {"image_size", "imageSize"}, &key);
  if (size.isSeq() && size.size() == 2 && size[0].isInt() && size[1].isInt()) {
    return cv::Size(static_cast<int>(size[0]), static_cast<int>(size[1]));
  }
  return ParseError("{}: missing image size (integers image_width and image_height)", source);
}

// The camera of an open FileStorage whose root is a mapping.
StatusOr<CameraInfo> ParseOpenCvStorage(const cv::FileStorage& fs, const std::string& source) {
  CameraInfo info;
  StatusOr<cv::Size> size = ReadCvImageSize(fs, source);
  if (!size.ok()) {
    return size.status();
  }
  info.camera.width = size->width;
  info.camera.height = size->height;
  StatusOr<std::vector<double>> k =
      ReadCvMatrix(fs, {"camera_matrix", "Camera_Matrix", "cameraMatrix", "K"}, source);
  if (!k.ok()) {
    return k.status();
  }
  if (k->size() != 9) {
    return ParseError("{}: camera_matrix must be 3x3, got {} entries", source, k->size());
  }
  if (Status s = SetCameraMatrix(*k, source, &info.camera); !s.ok()) {
    return s;
  }
  StatusOr<std::vector<double>> d = ReadCvMatrix(
      fs, {"distortion_coefficients", "Distortion_Coefficients", "distCoeffs", "dist_coeffs", "D"},
      source);
  if (!d.ok()) {
    return d.status();
  }
  if (Status s = SetDistortion(*d, source, &info.camera); !s.ok()) {
    return s;
  }
  const cv::FileNode name = fs["camera_name"];
  info.camera_name = name.isString() ? name.string() : "";
  const CameraInfo defaults = MakeCameraInfo(info.camera, info.camera_name);
  info.rectification = defaults.rectification;
  info.projection = defaults.projection;
  if (Status s = ValidateCamera(info, source); !s.ok()) {
    return s;
  }
  return info;
}

bool EndsWithStorageTag(const std::string& text) {
  const size_t end = text.find_last_not_of(" \t\r\n");
  return end != std::string::npos &&
         std::string_view(text).substr(0, end + 1).ends_with("</opencv_storage>");
}

bool IsOpenCvText(const std::string& text) {
  const size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) {
    return false;
  }
  const std::string_view head = std::string_view(text).substr(start);
  return head.starts_with("%YAML:") || head.starts_with("<?xml") ||
         head.starts_with("<opencv_storage");
}

}  // namespace

CameraInfo MakeCameraInfo(const CameraModel& camera, const std::string& camera_name) {
  CameraInfo info;
  info.camera_name = camera_name;
  info.camera = camera;
  info.rectification.setIdentity();
  info.projection.setZero();
  info.projection.leftCols<3>() = camera.Undistorted().CameraMatrix();
  return info;
}

StatusOr<CameraInfo> ParseRosCameraInfo(const std::string& text, const std::string& source) {
  if (Status s = CheckStructuredText(text, NestedSyntax::kYaml, source); !s.ok()) {
    return s;
  }
  try {
    const YAML::Node root = YAML::Load(text);
    if (Status s = CheckNoDuplicateKeys(root, source); !s.ok()) {
      return s;
    }
    return ParseRosNode(root, source);
  } catch (const YAML::Exception& e) {
    return ParseError("{}: malformed YAML: {}", source, e.what());
  }
}

std::string FormatRosCameraInfo(const CameraInfo& info) {
  YAML::Emitter name;
  name << info.camera_name;
  const CameraModel& c = info.camera;
  std::string out = fmt::format("image_width: {}\nimage_height: {}\ncamera_name: {}\n", c.width,
                                c.height, name.c_str());
  out += RosMatrix("camera_matrix", c.CameraMatrix());
  out += "distortion_model: plumb_bob\n";
  out += RosMatrix("distortion_coefficients", c.distortion.AsVector().transpose());
  out += RosMatrix("rectification_matrix", info.rectification);
  out += RosMatrix("projection_matrix", info.projection);
  return out;
}

Status WriteRosCameraInfo(const std::string& path, const CameraInfo& info) {
  if (Status s = ValidateCamera(info, path); !s.ok()) {
    return s;
  }
  return WriteFileAtomic(path, FormatRosCameraInfo(info));
}

StatusOr<CameraInfo> ParseOpenCvCameraFile(const std::string& text, const std::string& source) {
  // OpenCV reads XML when the text starts with '<', YAML (or JSON) otherwise.
  const size_t start = text.find_first_not_of(" \t\r\n");
  const bool xml = start != std::string::npos && text[start] == '<';
  if (Status s = CheckStructuredText(text, xml ? NestedSyntax::kXml : NestedSyntax::kYaml, source);
      !s.ok()) {
    return s;
  }
  // OpenCV 4.6's XML parser reads past the end of a text that stops inside
  // a tag (`<a x=`: a read of address 0). Every OpenCV writer ends the file
  // with the root's closing tag, so a text that does not end so is refused.
  if (xml && !EndsWithStorageTag(text)) {
    return ParseError("{}: an OpenCV XML file must end with </opencv_storage>", source);
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY) || !fs.isOpened()) {
      return ParseError("{}: not an OpenCV FileStorage file", source);
    }
    if (!fs.root().isMap()) {
      return ParseError("{}: an OpenCV camera file must be a mapping (image_width, ...)", source);
    }
    return ParseOpenCvStorage(fs, source);
  } catch (const cv::Exception& e) {
    return ParseError("{}: malformed OpenCV FileStorage file: {}", source, CvMessage(e));
  } catch (const std::exception& e) {
    // OpenCV's parser rethrows what it meets, e.g. std::length_error for an
    // empty key inside a mapping.
    return ParseError("{}: malformed OpenCV FileStorage file: {}", source, e.what());
  }
}

Status WriteOpenCvCameraFile(const std::string& path, const CameraInfo& info) {
  if (Status s = ValidateCamera(info, path); !s.ok()) {
    return s;
  }
  const std::string extension = std::filesystem::path(path).extension().string();
  if (extension != ".xml" && extension != ".yml" && extension != ".yaml") {
    return InvalidArgument("{}: an OpenCV camera file must end in .xml, .yml or .yaml", path);
  }
  const Eigen::Matrix3d K = info.camera.CameraMatrix();
  const Distortion::Vector d = info.camera.distortion.AsVector();
  // OpenCV writes doubles with 17 significant digits, so the file is lossless.
  cv::FileStorage fs(extension == ".xml" ? ".xml" : ".yml",
                     cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "camera_name" << info.camera_name;
  fs << "image_width" << info.camera.width;
  fs << "image_height" << info.camera.height;
  fs << "camera_matrix"
     << cv::Mat(cv::Matx33d(K(0, 0), K(0, 1), K(0, 2), K(1, 0), K(1, 1), K(1, 2), K(2, 0), K(2, 1),
                            K(2, 2)));
  fs << "distortion_coefficients" << cv::Mat(cv::Vec<double, 5>(d[0], d[1], d[2], d[3], d[4]));
  return WriteFileAtomic(path, fs.releaseAndGetString());
}

StatusOr<CameraInfo> ReadCameraInfo(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  if (IsOpenCvText(*text)) {
    return ParseOpenCvCameraFile(*text, path);
  }
  return ParseRosCameraInfo(*text, path);
}

StatusOr<CameraModel> ReadCameraModel(const std::string& path) {
  StatusOr<CameraInfo> info = ReadCameraInfo(path);
  if (!info.ok()) {
    return info.status();
  }
  return info->camera;
}

}  // namespace vilc
