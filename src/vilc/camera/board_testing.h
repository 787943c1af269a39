#pragma once

// Test helper: a chessboard seen by a pinhole camera. The board image (a
// white margin of one square around (cols + 1) x (rows + 1) squares) is
// warped into the camera by the homography of the board plane, so the
// corners lie exactly where the camera model projects ChessboardPoints.

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "vilc/camera/calibration.h"
#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"

namespace vilc::testing {

class BoardRenderer {
 public:
  static constexpr int kPixelsPerSquare = 40;
  static constexpr int kMarginSquares = 1;

  BoardRenderer(const CameraModel& camera, const ChessboardOptions& board)
      : camera_(camera), board_(board) {
    const int squares_x = board_.cols + 1 + 2 * kMarginSquares;
    const int squares_y = board_.rows + 1 + 2 * kMarginSquares;
    image_ = cv::Mat(squares_y * kPixelsPerSquare, squares_x * kPixelsPerSquare, CV_8UC1,
                     cv::Scalar(255));
    for (int i = 0; i <= board_.rows; ++i) {
      for (int j = 0; j <= board_.cols; ++j) {
        if ((i + j) % 2 == 0) {
          image_(cv::Rect((j + kMarginSquares) * kPixelsPerSquare,
                          (i + kMarginSquares) * kPixelsPerSquare, kPixelsPerSquare,
                          kPixelsPerSquare))
              .setTo(cv::Scalar(0));
        }
      }
    }
  }

  // The board seen from camera_from_board (board frame: corner 0 at the
  // origin, x along the rows of `cols` corners, as ChessboardPoints).
  cv::Mat Render(const Pose& camera_from_board) const {
    // Board-image pixel centre b maps to the board point
    // X = ((b + 0.5) / S - margin - 1) * square.
    const double s = board_.square_size / kPixelsPerSquare;
    const double offset = (0.5 / kPixelsPerSquare - kMarginSquares - 1) * board_.square_size;
    Eigen::Matrix3d board_from_pixel;
    board_from_pixel << s, 0, offset, 0, s, offset, 0, 0, 1;
    Eigen::Matrix3d rt;
    rt.col(0) = camera_from_board.linear().col(0);
    rt.col(1) = camera_from_board.linear().col(1);
    rt.col(2) = camera_from_board.translation();
    const Eigen::Matrix3d h = camera_.CameraMatrix() * rt * board_from_pixel;
    cv::Mat h_cv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        h_cv.at<double>(r, c) = h(r, c);
      }
    }
    cv::Mat view;
    cv::warpPerspective(image_, view, h_cv, cv::Size(camera_.width, camera_.height), cv::INTER_AREA,
                        cv::BORDER_CONSTANT, cv::Scalar(160));
    cv::GaussianBlur(view, view, cv::Size(3, 3), 0.6);
    return view;
  }

 private:
  CameraModel camera_;
  ChessboardOptions board_;
  cv::Mat image_;
};

}  // namespace vilc::testing
