#pragma once

// Intrinsic calibration from chessboard images (Zhang's method, as OpenCV
// implements it in cv::calibrateCamera): detect the inner corners in every
// image, refine them to sub-pixel accuracy, then minimise the reprojection
// error
//
//   sum_views sum_corners || u_ij - Project(K, d, R_i X_j + t_i) ||^2
//
// over the intrinsics (fx, fy, cx, cy, k1, k2, p1, p2, k3; skew is fixed at 0)
// and one board pose (R_i, t_i) = camera_from_board per view. X_j are the
// corners in the board frame: x along the board rows, y down the columns,
// z = 0 on the board, (0, 0, 0) at the first detected corner.
//
// The detection settings match OpenCV's calibration sample
// (samples/cpp/calibration.cpp), so on its images the result reproduces its
// reference file.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

struct ChessboardOptions {
  int cols = 9;                // inner corners along a row (OpenCV's patternSize.width)
  int rows = 6;                // inner corners along a column
  double square_size = 0.025;  // m
  // cv::cornerSubPix search window: (2 n + 1) x (2 n + 1) pixels. OpenCV's
  // sample uses 11; keep it below half the square size in pixels.
  int subpixel_half_window = 11;

  // cols, rows >= 2 and different, square_size > 0 and finite,
  // subpixel_half_window >= 1. The message names the field.
  Status Validate() const;
  int num_corners() const { return cols * rows; }
};

// Zhang's method needs at least this many board poses (Zhang 2000, section 3.1).
inline constexpr int kMinCalibrationViews = 3;

struct CalibrationOptions {
  ChessboardOptions board;
  // Keep fx / fy = 1 (CALIB_FIX_ASPECT_RATIO): square pixels, one fewer
  // parameter, better conditioned with few views.
  bool fix_aspect_ratio = false;
  // Fewer views than this is an error: the problem is under-determined with
  // fewer than 3 board poses (Zhang 2000, section 3.1).
  int min_views = kMinCalibrationViews;

  // The board (messages prefixed "board.") and min_views >= 3.
  Status Validate() const;
};

// Board corners in the board frame, in the order DetectChessboard returns them.
// The board must be valid (contract, as for DetectChessboard).
std::vector<Eigen::Vector3d> ChessboardPoints(const ChessboardOptions& board);

// Inner corners of the board in an 8-bit grey image, refined to sub-pixel
// accuracy; nullopt if the whole board is not found. The board must be valid
// (contract: call board.Validate() first).
std::optional<std::vector<Eigen::Vector2d>> DetectChessboard(const cv::Mat& gray,
                                                             const ChessboardOptions& board);

// One image's detected corners.
struct ChessboardView {
  std::string image_path;  // for reports; may be empty
  std::vector<Eigen::Vector2d> corners;
};

struct CalibratedView {
  std::string image_path;
  Pose camera_from_board = Pose::Identity();
  double rms_px = 0.0;  // RMS over this view's corners of the reprojection error norm
};

struct SkippedImage {
  std::string image_path;
  std::string reason;
};

struct CalibrationResult {
  CameraModel camera;
  double rms_px = 0.0;  // RMS over all corners of the reprojection error norm
  std::vector<CalibratedView> views;
  std::vector<SkippedImage> skipped;  // images where the board was not found

  // A few lines for a person: intrinsics, RMS, worst views, skipped images.
  std::string Summary() const;
};

// Calibrates from detected corners of images of width x height pixels.
// Errors: invalid options, a view with the wrong number of corners, fewer
// than options.min_views views.
StatusOr<CalibrationResult> CalibrateFromViews(const std::vector<ChessboardView>& views, int width,
                                               int height, const CalibrationOptions& options);

// Called after each image: (images done, images total, path).
using CalibrationProgress = std::function<void(int, int, const std::string&)>;

// Reads and detects every image, then CalibrateFromViews. An image that is
// missing, unreadable or of a different size than the first is an error that
// names it; an image without the board is skipped and listed in `skipped`.
StatusOr<CalibrationResult> CalibrateFromImages(const std::vector<std::string>& image_paths,
                                                const CalibrationOptions& options,
                                                const CalibrationProgress& progress = {});

}  // namespace vilc
