#pragma once

// Pinhole camera with Brown-Conrady lens distortion (OpenCV's and ROS'
// "plumb_bob" model), in the camera optical frame of docs/method.md: z along
// the optical axis, x right and y down in the image. Pixel coordinates follow
// OpenCV: the centre of the top-left pixel is (0, 0).
//
// Projection of a point p = (X, Y, Z) in camera coordinates (thesis 2.22-2.26, M22):
//
//   x = X / Z,  y = Y / Z                                 normalised coordinates
//   r^2 = x^2 + y^2
//   radial = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   xd = x radial + 2 p1 x y + p2 (r^2 + 2 x^2)           distorted coordinates
//   yd = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u  = fx xd + skew yd + cx
//   v  = fy yd + cy
//
// This is exactly cv::projectPoints when skew = 0 (OpenCV ignores K(0, 1)).
// Unprojection inverts the pixel map in closed form and the distortion by
// Newton's method.
//
// The polynomial is a fit to the lens inside the calibrated field of view;
// far outside it (large r) the radial term can fold back, so points well
// outside the image may project to plausible-looking pixels. Use InImage on
// the result and do not unproject far beyond the image border.

#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vilc/util/status.h"

namespace vilc {

// Brown-Conrady coefficients in OpenCV plumb_bob order (k1, k2, p1, p2, k3).
struct Distortion {
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  double k3 = 0.0;

  using Vector = Eigen::Matrix<double, 5, 1>;
  Vector AsVector() const { return {k1, k2, p1, p2, k3}; }
  static Distortion FromVector(const Vector& d) { return {d[0], d[1], d[2], d[3], d[4]}; }
  bool IsZero() const { return AsVector().isZero(0.0); }
};

// Points closer to the camera plane than this (m) are not projected: the
// projection is undefined at Z = 0 and mirrored behind the camera.
inline constexpr double kMinProjectionDepth = 1e-9;

// Unprojection stops when the Newton step is below this (normalised units);
// the result must then reproduce the distorted coordinates to
// kUndistortionTolerance, or Unproject fails.
inline constexpr double kUndistortionStep = 1e-15;
inline constexpr double kUndistortionTolerance = 1e-12;
inline constexpr int kUndistortionMaxIterations = 50;

// Order of the intrinsic parameters in Jacobians and parameter vectors.
inline constexpr int kNumIntrinsics = 10;  // fx, fy, cx, cy, skew, k1, k2, p1, p2, k3
using IntrinsicsVector = Eigen::Matrix<double, kNumIntrinsics, 1>;
using Matrix23d = Eigen::Matrix<double, 2, 3>;
using Matrix2xIntrinsics = Eigen::Matrix<double, 2, kNumIntrinsics>;

struct CameraModel {
  int width = 0;    // pixels
  int height = 0;   // pixels
  double fx = 0.0;  // focal length in pixels along x
  double fy = 0.0;  // focal length in pixels along y
  double cx = 0.0;  // principal point, pixels
  double cy = 0.0;
  double skew = 0.0;  // K(0, 1); zero for every modern sensor
  Distortion distortion;

  // An undistorted pinhole camera from a focal length and an image size,
  // with the principal point in the image centre ((w - 1) / 2, (h - 1) / 2).
  static CameraModel Pinhole(int width, int height, double fx, double fy);

  // Positive size and focal lengths, finite parameters. A message names the
  // offending parameter.
  Status Validate() const;

  // K = [fx skew cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d CameraMatrix() const;
  // [fx, fy, cx, cy, skew, k1, k2, p1, p2, k3].
  IntrinsicsVector Intrinsics() const;
  void SetIntrinsics(const IntrinsicsVector& intrinsics);
  // The same camera without lens distortion (what UndistortionMaps produce).
  CameraModel Undistorted() const;

  // Normalised coordinates (x, y) -> distorted normalised coordinates (xd, yd).
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;

  // Pixel of a point in camera coordinates; nullopt if Z < kMinProjectionDepth.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_camera) const;
  // Project with the Jacobians of the pixel w.r.t. the point (2x3) and the
  // intrinsics (2x10, order of Intrinsics()). Either pointer may be null.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_camera, Matrix23d* J_point,
                                         Matrix2xIntrinsics* J_intrinsics) const;

  // The ray through a pixel as [x, y, 1] (normalised coordinates on the
  // plane Z = 1; call .normalized() for a unit vector). Fails with
  // kFailedPrecondition if the undistortion does not converge.
  StatusOr<Eigen::Vector3d> Unproject(const Eigen::Vector2d& pixel) const;
  // Inverse of Distort by Newton's method (see camera_model.cc).
  StatusOr<Eigen::Vector2d> Undistort(const Eigen::Vector2d& distorted) const;

  // True when the pixel lies on the sensor: -0.5 <= u < width - 0.5 and the
  // same for v (pixel i covers [i - 0.5, i + 0.5)). `border` shrinks the area.
  bool InImage(const Eigen::Vector2d& pixel, double border = 0.0) const;
};

// What a real camera and lens can be (CheckPlausibleIntrinsics). Sensors have
// at most some 15000 pixels a side. The focal length in pixels is the image
// side over 2 tan(half the field of view): 0.05 times the larger side is a
// 169 degree field of view (beyond what plumb_bob models), 100 times 0.57
// degrees. The principal point lies near the image centre; a crop may move it,
// but not by more than a quarter of the image outside the image. Skew is zero
// on every modern sensor; 0.1 fx is axes 84 degrees apart. Radial coefficients
// of real lenses are below 1 for k1 and some tens for k2 and k3, but a long
// lens leaves k3 weakly determined (r^6 is about 1e-5 at its image corner) and
// calibrations give some hundreds; tangential terms are below 0.01.
inline constexpr int kMaxImageSide = 32768;              // px
inline constexpr double kMinFocalPerImageSide = 0.05;    // fx, fy / max(width, height)
inline constexpr double kMaxFocalPerImageSide = 100.0;   // fx, fy / max(width, height)
inline constexpr double kPrincipalPointMargin = 0.25;    // of the image side, outside the image
inline constexpr double kMaxSkewPerFocal = 0.1;          // |skew| / fx
inline constexpr double kMaxRadialDistortion = 1000.0;   // |k1|, |k2|, |k3|
inline constexpr double kMaxTangentialDistortion = 1.0;  // |p1|, |p2|

// Ok when `camera` passes Validate() and every parameter lies in the ranges
// above; otherwise an error naming the file key, the parameter, its value and
// the accepted range ("camera_matrix: fx = 1e+09 px is outside [...]").
Status CheckPlausibleIntrinsics(const CameraModel& camera);

// Maps for cv::remap from the distorted image to the image of Undistorted()
// (same K, no distortion): undistorted(v, u) = distorted(map_y(v, u), map_x(v, u)).
struct UndistortionMaps {
  cv::Mat map_x;  // CV_32FC1, height x width
  cv::Mat map_y;
};
// Via cv::initUndistortRectifyMap. OpenCV ignores skew in the distorted
// camera, so a camera with skew != 0 is rejected.
StatusOr<UndistortionMaps> ComputeUndistortionMaps(const CameraModel& camera);

}  // namespace vilc
