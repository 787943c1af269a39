#include "vilc/camera/calibration.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

Pose PoseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Eigen::Vector3d r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return MakePose(ExpSO3(r), t);
}

// RMS of |u - Project(camera_from_board * X)| over one view.
double ViewRms(const CameraModel& camera, const Pose& camera_from_board,
               const std::vector<Eigen::Vector3d>& points_in_board,
               const std::vector<Eigen::Vector2d>& corners) {
  double sum_squared = 0.0;
  for (size_t j = 0; j < corners.size(); ++j) {
    const std::optional<Eigen::Vector2d> pixel =
        camera.Project(camera_from_board * points_in_board[j]);
    VILC_CHECK(pixel.has_value(), "calibrated board corner {} lies behind the camera", j);
    sum_squared += (*pixel - corners[j]).squaredNorm();
  }
  return std::sqrt(sum_squared / static_cast<double>(corners.size()));
}

// cv::cornerSubPix stops after this many iterations or when a corner moves less than this
// (px), as OpenCV's calibration sample.
constexpr int kSubpixelIterations = 30;
constexpr double kSubpixelEpsilon = 1e-4;
// Our reprojection RMS must agree with OpenCV's to this share (of at least 1 px).
constexpr double kRmsAgreement = 1e-3;

// The board corners and every view's detected corners as cv::calibrateCamera takes them
// (float); an error names a view with the wrong number of corners.
struct OpenCvViews {
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
};

StatusOr<OpenCvViews> ToOpenCvViews(const std::vector<ChessboardView>& views,
                                    const std::vector<Eigen::Vector3d>& board,
                                    const ChessboardOptions& options) {
  std::vector<cv::Point3f> object(board.size());
  std::transform(board.begin(), board.end(), object.begin(), [](const Eigen::Vector3d& p) {
    return cv::Point3f(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0F);
  });
  OpenCvViews out;
  for (const ChessboardView& view : views) {
    if (view.corners.size() != board.size()) {
      return InvalidArgument("view '{}' has {} corners, the {}x{} board has {}", view.image_path,
                             view.corners.size(), options.cols, options.rows, board.size());
    }
    std::vector<cv::Point2f> corners;
    for (const Eigen::Vector2d& c : view.corners) {
      corners.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
    }
    out.object_points.push_back(object);
    out.image_points.push_back(std::move(corners));
  }
  return out;
}

// The result of cv::calibrateCamera: K, the distortion (k1 k2 p1 p2 k3), one board pose per
// view and OpenCV's reprojection RMS.
struct OpenCvCalibration {
  cv::Mat K;
  cv::Mat D;
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  double rms = 0.0;
};

StatusOr<OpenCvCalibration> RunCalibrateCamera(const OpenCvViews& views, int width, int height,
                                               bool fix_aspect_ratio) {
  // With CALIB_FIX_ASPECT_RATIO OpenCV keeps the fx / fy of the initial
  // matrix, which is the identity: square pixels.
  OpenCvCalibration out;
  out.K = cv::Mat::eye(3, 3, CV_64F);
  out.D = cv::Mat::zeros(5, 1, CV_64F);
  const int flags = fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0;
  try {
    out.rms = cv::calibrateCamera(views.object_points, views.image_points, cv::Size(width, height),
                                  out.K, out.D, out.rvecs, out.tvecs, flags);
  } catch (const cv::Exception& e) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("cv::calibrateCamera failed: {}", e.what()));
  }
  return out;
}

CameraModel CameraFromOpenCv(const OpenCvCalibration& calibration, int width, int height) {
  const cv::Mat& K = calibration.K;
  const cv::Mat& D = calibration.D;
  CameraModel camera;
  camera.width = width;
  camera.height = height;
  camera.fx = K.at<double>(0, 0);
  camera.fy = K.at<double>(1, 1);
  camera.cx = K.at<double>(0, 2);
  camera.cy = K.at<double>(1, 2);
  camera.distortion = {D.at<double>(0), D.at<double>(1), D.at<double>(2), D.at<double>(3),
                       D.at<double>(4)};
  return camera;
}

// Per-view errors with our own projection, and the overall RMS: this also cross-checks the
// camera model against OpenCV's (the overall RMS must agree). OpenCV fits the float copies
// of the corners; they are evaluated too.
void FillViewErrors(const std::vector<ChessboardView>& views,
                    const std::vector<Eigen::Vector3d>& board, const OpenCvViews& cv_views,
                    const OpenCvCalibration& calibration, CalibrationResult* result) {
  double sum_squared = 0.0;
  for (size_t i = 0; i < views.size(); ++i) {
    CalibratedView view;
    view.image_path = views[i].image_path;
    view.camera_from_board = PoseFromRvecTvec(calibration.rvecs[i], calibration.tvecs[i]);
    std::vector<Eigen::Vector2d> corners;
    for (const cv::Point2f& c : cv_views.image_points[i]) {
      corners.emplace_back(c.x, c.y);
    }
    view.rms_px = ViewRms(result->camera, view.camera_from_board, board, corners);
    sum_squared += view.rms_px * view.rms_px * static_cast<double>(corners.size());
    result->views.push_back(std::move(view));
  }
  result->rms_px = std::sqrt(sum_squared / static_cast<double>(views.size() * board.size()));
  VILC_CHECK(
      std::abs(result->rms_px - calibration.rms) <= kRmsAgreement * std::max(1.0, calibration.rms),
      "reprojection RMS {} disagrees with OpenCV's {}", result->rms_px, calibration.rms);
}

}  // namespace

Status ChessboardOptions::Validate() const {
  if (cols < 2) {
    return InvalidArgument("cols must be >= 2 (inner corners), got {}", cols);
  }
  if (rows < 2) {
    return InvalidArgument("rows must be >= 2 (inner corners), got {}", rows);
  }
  if (cols == rows) {
    // A square board is symmetric under a 90-degree turn, so the corner order
    // (and with it the board pose) is ambiguous between views.
    return InvalidArgument(
        "cols and rows must differ: the {}x{} board is square, its corner order ambiguous", cols,
        rows);
  }
  if (!(square_size > 0.0)) {
    return InvalidArgument("square_size must be > 0 (m), got {}", square_size);
  }
  if (!std::isfinite(square_size)) {
    return InvalidArgument("square_size must be finite, got {}", square_size);
  }
  if (subpixel_half_window < 1) {
    return InvalidArgument("subpixel_half_window must be >= 1, got {}", subpixel_half_window);
  }
  return Status::Ok();
}

Status CalibrationOptions::Validate() const {
  if (Status s = board.Validate(); !s.ok()) {
    return InvalidArgument("board.{}", s.message());
  }
  if (min_views < kMinCalibrationViews) {
    return InvalidArgument("min_views must be >= {} (Zhang's method), got {}", kMinCalibrationViews,
                           min_views);
  }
  return Status::Ok();
}

std::vector<Eigen::Vector3d> ChessboardPoints(const ChessboardOptions& board) {
  const Status valid = board.Validate();
  VILC_CHECK(valid.ok(), "ChessboardPoints needs a valid board: {}", valid.message());
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<size_t>(board.num_corners()));
  for (int i = 0; i < board.rows; ++i) {
    for (int j = 0; j < board.cols; ++j) {
      points.emplace_back(j * board.square_size, i * board.square_size, 0.0);
    }
  }
  return points;
}

std::optional<std::vector<Eigen::Vector2d>> DetectChessboard(const cv::Mat& gray,
                                                             const ChessboardOptions& board) {
  VILC_CHECK(gray.type() == CV_8UC1, "DetectChessboard needs an 8-bit grey image, got type {}",
             gray.type());
  const Status valid = board.Validate();
  VILC_CHECK(valid.ok(), "DetectChessboard needs a valid board: {}", valid.message());
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.cols, board.rows);
  if (!cv::findChessboardCorners(
          gray, pattern, corners,
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_FAST_CHECK | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return std::nullopt;
  }
  const int w = board.subpixel_half_window;
  cv::cornerSubPix(gray, corners, cv::Size(w, w), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                    kSubpixelIterations, kSubpixelEpsilon));
  std::vector<Eigen::Vector2d> out;
  out.reserve(corners.size());
  for (const cv::Point2f& c : corners) {
    out.emplace_back(c.x, c.y);
  }
  return out;
}

StatusOr<CalibrationResult> CalibrateFromViews(const std::vector<ChessboardView>& views, int width,
                                               int height, const CalibrationOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (width <= 0 || height <= 0) {
    return InvalidArgument("image size must be positive, got {}x{}", width, height);
  }
  if (static_cast<int>(views.size()) < options.min_views) {
    return InvalidArgument("the chessboard was found in {} views; calibration needs at least {}",
                           views.size(), options.min_views);
  }
  const std::vector<Eigen::Vector3d> board = ChessboardPoints(options.board);
  const StatusOr<OpenCvViews> cv_views = ToOpenCvViews(views, board, options.board);
  if (!cv_views.ok()) {
    return cv_views.status();
  }
  const StatusOr<OpenCvCalibration> calibration =
      RunCalibrateCamera(*cv_views, width, height, options.fix_aspect_ratio);
  if (!calibration.ok()) {
    return calibration.status();
  }
  CalibrationResult result;
  result.camera = CameraFromOpenCv(*calibration, width, height);
  if (Status s = result.camera.Validate(); !s.ok()) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("calibration gave an invalid camera: {}", s.message()));
  }
  FillViewErrors(views, board, *cv_views, *calibration, &result);
  return result;
}

StatusOr<CalibrationResult> CalibrateFromImages(const std::vector<std::string>& image_paths,
                                                const CalibrationOptions& options,
                                                const CalibrationProgress& progress) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (image_paths.empty()) {
    return InvalidArgument("no calibration images given");
  }
  std::vector<ChessboardView> views;
  std::vector<SkippedImage> skipped;
  cv::Size size;
  for (size_t i = 0; i < image_paths.size(); ++i) {
    const std::string& path = image_paths[i];
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      return NotFound("calibration image '{}' does not exist", path);
    }
    const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (gray.empty()) {
      return IoError("calibration image '{}' cannot be read as an image", path);
    }
    if (size.empty()) {
      size = gray.size();
    } else if (gray.size() != size) {
      return InvalidArgument("calibration image '{}' is {}x{}, but '{}' is {}x{}", path, gray.cols,
                             gray.rows, image_paths.front(), size.width, size.height);
    }
    std::optional<std::vector<Eigen::Vector2d>> corners = DetectChessboard(gray, options.board);
    if (corners) {
      views.push_back({path, std::move(*corners)});
    } else {
      skipped.push_back({path, fmt::format("{}x{} chessboard not found", options.board.cols,
                                           options.board.rows)});
    }
    if (progress) {
      progress(static_cast<int>(i + 1), static_cast<int>(image_paths.size()), path);
    }
  }
  StatusOr<CalibrationResult> result = CalibrateFromViews(views, size.width, size.height, options);
  if (!result.ok()) {
    return Status(result.status().code(),
                  fmt::format("{} ({} of {} images skipped)", result.status().message(),
                              skipped.size(), image_paths.size()));
  }
  CalibrationResult out = std::move(result).value();
  out.skipped = std::move(skipped);
  return out;
}

std::string CalibrationResult::Summary() const {
  const CameraModel& c = camera;
  std::string out = fmt::format(
      "camera {}x{}: fx = {:.3f}, fy = {:.3f}, cx = {:.3f}, cy = {:.3f} px\n"
      "distortion k1 = {:.5f}, k2 = {:.5f}, p1 = {:.6f}, p2 = {:.6f}, k3 = {:.5f}\n"
      "reprojection RMS {:.4f} px over {} views\n",
      c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.distortion.k1, c.distortion.k2, c.distortion.p1,
      c.distortion.p2, c.distortion.k3, rms_px, views.size());
  std::vector<size_t> order(views.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return views[a].rms_px > views[b].rms_px; });
  for (size_t k = 0; k < std::min<size_t>(3, order.size()); ++k) {
    out += fmt::format("  worst view {}: {:.4f} px  {}\n", k + 1, views[order[k]].rms_px,
                       views[order[k]].image_path);
  }
  for (const SkippedImage& s : skipped) {
    out += fmt::format("  skipped {}: {}\n", s.image_path, s.reason);
  }
  return out;
}

}  // namespace vilc
