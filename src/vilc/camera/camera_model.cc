#include "vilc/camera/camera_model.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>

#include <Eigen/LU>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <fmt/format.h>

namespace vilc {
namespace {

// The undistortion's Newton step fails where |det D| of the distortion Jacobian is below
// this: the radial polynomial folds back (outside the lens model's valid range).
constexpr double kMinDistortionJacobianDeterminant = 1e-12;

// Distortion (xd, yd) of normalised (x, y) and its 2x2 Jacobian D = d(xd, yd)/d(x, y).
// With s = r^2 and radial(s) = 1 + k1 s + k2 s^2 + k3 s^3, radial' = k1 + 2 k2 s + 3 k3 s^2,
// and ds/dx = 2x, ds/dy = 2y:
//   dxd/dx = radial + 2 x^2 radial' + 2 p1 y + 6 p2 x
//   dxd/dy = 2 x y radial' + 2 p1 x + 2 p2 y
//   dyd/dx = 2 x y radial' + 2 p1 x + 2 p2 y
//   dyd/dy = radial + 2 y^2 radial' + 6 p1 y + 2 p2 x
Eigen::Vector2d DistortWithJacobian(const Distortion& d, const Eigen::Vector2d& p,
                                    Eigen::Matrix2d* D) {
  const double x = p.x();
  const double y = p.y();
  const double s = x * x + y * y;
  const double radial = 1.0 + s * (d.k1 + s * (d.k2 + s * d.k3));
  Eigen::Vector2d distorted(x * radial + 2.0 * d.p1 * x * y + d.p2 * (s + 2.0 * x * x),
                            y * radial + d.p1 * (s + 2.0 * y * y) + 2.0 * d.p2 * x * y);
  if (D != nullptr) {
    const double radial_ds = d.k1 + s * (2.0 * d.k2 + 3.0 * d.k3 * s);
    const double off_diagonal = 2.0 * x * y * radial_ds + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    (*D) << radial + 2.0 * x * x * radial_ds + 2.0 * d.p1 * y + 6.0 * d.p2 * x, off_diagonal,
        off_diagonal, radial + 2.0 * y * y * radial_ds + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  }
  return distorted;
}

Status CheckPositiveFinite(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    return InvalidArgument("camera {} must be a positive finite number, got {}", name, value);
  }
  return Status::Ok();
}

}  // namespace

CameraModel CameraModel::Pinhole(int width, int height, double fx, double fy) {
  CameraModel camera;
  camera.width = width;
  camera.height = height;
  camera.fx = fx;
  camera.fy = fy;
  camera.cx = 0.5 * (width - 1);
  camera.cy = 0.5 * (height - 1);
  return camera;
}

Status CameraModel::Validate() const {
  if (width <= 0 || height <= 0) {
    return InvalidArgument("camera image size must be positive, got {}x{}", width, height);
  }
  if (Status s = CheckPositiveFinite(fx, "fx"); !s.ok()) {
    return s;
  }
  if (Status s = CheckPositiveFinite(fy, "fy"); !s.ok()) {
    return s;
  }
  const IntrinsicsVector all = Intrinsics();
  static constexpr const char* kNames[kNumIntrinsics] = {"fx", "fy", "cx", "cy", "skew",
                                                         "k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < kNumIntrinsics; ++i) {
    if (!std::isfinite(all[i])) {
      return InvalidArgument("camera {} must be finite, got {}", kNames[i], all[i]);
    }
  }
  return Status::Ok();
}

namespace {

Status CheckRange(double value, double low, double high, const char* key, const char* name,
                  const std::string& why) {
  if (!(value >= low && value <= high)) {
    return InvalidArgument("{}: {} = {} is outside the accepted range [{}, {}] ({})", key, name,
                           value, low, high, why);
  }
  return Status::Ok();
}

Status CheckPlausibleFocalLengths(const CameraModel& c) {
  const double side = std::max(c.width, c.height);
  const std::string why = fmt::format("{} to {} times the larger image side, {} px",
                                      kMinFocalPerImageSide, kMaxFocalPerImageSide, side);
  for (const auto& [value, name] : {std::pair{c.fx, "fx"}, std::pair{c.fy, "fy"}}) {
    if (Status s = CheckRange(value, kMinFocalPerImageSide * side, kMaxFocalPerImageSide * side,
                              "camera_matrix", name, why);
        !s.ok()) {
      return s;
    }
  }
  return CheckRange(c.skew, -kMaxSkewPerFocal * c.fx, kMaxSkewPerFocal * c.fx, "camera_matrix",
                    "skew", fmt::format("at most {} fx", kMaxSkewPerFocal));
}

// The image spans [-0.5, side - 0.5] (pixel centres at integers).
Status CheckPlausiblePrincipalPoint(const CameraModel& c) {
  for (const auto& [value, side, name] :
       {std::tuple{c.cx, c.width, "cx"}, std::tuple{c.cy, c.height, "cy"}}) {
    const double margin = kPrincipalPointMargin * side;
    if (Status s = CheckRange(
            value, -0.5 - margin, side - 0.5 + margin, "camera_matrix", name,
            fmt::format("within the image or {} of its side outside", kPrincipalPointMargin));
        !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

Status CheckPlausibleDistortion(const Distortion& d) {
  for (const auto& [value, name] :
       {std::pair{d.k1, "k1"}, std::pair{d.k2, "k2"}, std::pair{d.k3, "k3"}}) {
    if (Status s = CheckRange(value, -kMaxRadialDistortion, kMaxRadialDistortion,
                              "distortion_coefficients", name, "a real lens' radial distortion");
        !s.ok()) {
      return s;
    }
  }
  for (const auto& [value, name] : {std::pair{d.p1, "p1"}, std::pair{d.p2, "p2"}}) {
    if (Status s =
            CheckRange(value, -kMaxTangentialDistortion, kMaxTangentialDistortion,
                       "distortion_coefficients", name, "a real lens' tangential distortion");
        !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

}  // namespace

Status CheckPlausibleIntrinsics(const CameraModel& camera) {
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (camera.width > kMaxImageSide || camera.height > kMaxImageSide) {
    return InvalidArgument("image size {}x{} is outside the accepted range [1, {}] px a side",
                           camera.width, camera.height, kMaxImageSide);
  }
  if (Status s = CheckPlausibleFocalLengths(camera); !s.ok()) {
    return s;
  }
  if (Status s = CheckPlausiblePrincipalPoint(camera); !s.ok()) {
    return s;
  }
  return CheckPlausibleDistortion(camera.distortion);
}

Eigen::Matrix3d CameraModel::CameraMatrix() const {
  Eigen::Matrix3d K;
  K << fx, skew, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return K;
}

IntrinsicsVector CameraModel::Intrinsics() const {
  IntrinsicsVector v;
  v << fx, fy, cx, cy, skew, distortion.AsVector();
  return v;
}

void CameraModel::SetIntrinsics(const IntrinsicsVector& v) {
  fx = v[0];
  fy = v[1];
  cx = v[2];
  cy = v[3];
  skew = v[4];
  distortion = Distortion::FromVector(v.tail<5>());
}

CameraModel CameraModel::Undistorted() const {
  CameraModel camera = *this;
  camera.distortion = Distortion{};
  return camera;
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& normalized) const {
  return DistortWithJacobian(distortion, normalized, nullptr);
}

std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& point_in_camera) const {
  return Project(point_in_camera, nullptr, nullptr);
}

// Chain rule through the three stages p -> (x, y) -> (xd, yd) -> (u, v):
//   d(x, y)/dp     = [1/Z 0 -X/Z^2; 0 1/Z -Y/Z^2]
//   d(xd, yd)/d(x, y) = D (DistortWithJacobian)
//   d(u, v)/d(xd, yd) = A = [fx skew; 0 fy]
// so J_point = A D d(x, y)/dp. For the intrinsics, the pinhole part is linear
// (du/dfx = xd, du/dskew = yd, du/dcx = 1, dv/dfy = yd, dv/dcy = 1) and the
// distortion coefficients enter through A d(xd, yd)/d(k1, k2, p1, p2, k3) with
//   d xd / d(k1, k2, p1, p2, k3) = [x s, x s^2, 2 x y,     s + 2 x^2, x s^3]
//   d yd / d(k1, k2, p1, p2, k3) = [y s, y s^2, s + 2 y^2, 2 x y,     y s^3]
// with s = r^2.
std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& point_in_camera,
                                                    Matrix23d* J_point,
                                                    Matrix2xIntrinsics* J_intrinsics) const {
  const double z = point_in_camera.z();
  if (!(z >= kMinProjectionDepth)) {
    return std::nullopt;
  }
  const double inv_z = 1.0 / z;
  const Eigen::Vector2d normalized = point_in_camera.head<2>() * inv_z;
  Eigen::Matrix2d D;
  const Eigen::Vector2d d = DistortWithJacobian(distortion, normalized, &D);
  const Eigen::Vector2d pixel(fx * d.x() + skew * d.y() + cx, fy * d.y() + cy);

  Eigen::Matrix2d A;
  A << fx, skew, 0.0, fy;
  if (J_point != nullptr) {
    Matrix23d d_normalized;
    d_normalized << inv_z, 0.0, -normalized.x() * inv_z, 0.0, inv_z, -normalized.y() * inv_z;
    *J_point = A * D * d_normalized;
  }
  if (J_intrinsics != nullptr) {
    const double x = normalized.x();
    const double y = normalized.y();
    const double s = x * x + y * y;
    Eigen::Matrix<double, 2, 5> d_coefficients;
    d_coefficients << x * s, x * s * s, 2.0 * x * y, s + 2.0 * x * x, x * s * s * s,  //
        y * s, y * s * s, s + 2.0 * y * y, 2.0 * x * y, y * s * s * s;
    J_intrinsics->setZero();
    (*J_intrinsics)(0, 0) = d.x();  // du/dfx
    (*J_intrinsics)(1, 1) = d.y();  // dv/dfy
    (*J_intrinsics)(0, 2) = 1.0;    // du/dcx
    (*J_intrinsics)(1, 3) = 1.0;    // dv/dcy
    (*J_intrinsics)(0, 4) = d.y();  // du/dskew
    J_intrinsics->rightCols<5>() = A * d_coefficients;
  }
  return pixel;
}

// Solve Distort(x) = distorted for x by Newton's method:
//   x_{n+1} = x_n - D(x_n)^{-1} (Distort(x_n) - distorted),
// starting from x_0 = distorted (exact without distortion). D is close to the
// identity inside the field of view of any real lens, so the iteration
// converges quadratically in a handful of steps; a singular D (the radial
// polynomial folding back) or a residual that does not vanish is reported.
StatusOr<Eigen::Vector2d> CameraModel::Undistort(const Eigen::Vector2d& distorted) const {
  if (distortion.IsZero()) {
    return distorted;
  }
  Eigen::Vector2d x = distorted;
  Eigen::Matrix2d D;
  for (int iteration = 0; iteration < kUndistortionMaxIterations; ++iteration) {
    const Eigen::Vector2d residual = DistortWithJacobian(distortion, x, &D) - distorted;
    const double det = D.determinant();
    if (!std::isfinite(det) || std::abs(det) < kMinDistortionJacobianDeterminant) {
      return Status(StatusCode::kFailedPrecondition,
                    fmt::format("undistortion of ({}, {}) failed: distortion Jacobian is "
                                "singular at ({}, {}), outside the lens model's valid range",
                                distorted.x(), distorted.y(), x.x(), x.y()));
    }
    const Eigen::Vector2d step = D.inverse() * residual;
    x -= step;
    if (step.norm() < kUndistortionStep) {
      break;
    }
  }
  const double error = (Distort(x) - distorted).norm();
  if (!(error <= kUndistortionTolerance)) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("undistortion of ({}, {}) did not converge: residual {:.3g} after "
                              "{} iterations",
                              distorted.x(), distorted.y(), error, kUndistortionMaxIterations));
  }
  return x;
}

StatusOr<Eigen::Vector3d> CameraModel::Unproject(const Eigen::Vector2d& pixel) const {
  // Invert the upper-triangular pixel map A (xd, yd) + c.
  const double yd = (pixel.y() - cy) / fy;
  const double xd = (pixel.x() - cx - skew * yd) / fx;
  StatusOr<Eigen::Vector2d> normalized = Undistort(Eigen::Vector2d(xd, yd));
  if (!normalized.ok()) {
    return normalized.status();
  }
  return Eigen::Vector3d(normalized->x(), normalized->y(), 1.0);
}

bool CameraModel::InImage(const Eigen::Vector2d& pixel, double border) const {
  return pixel.x() >= -0.5 + border && pixel.x() < width - 0.5 - border &&
         pixel.y() >= -0.5 + border && pixel.y() < height - 0.5 - border;
}

StatusOr<UndistortionMaps> ComputeUndistortionMaps(const CameraModel& camera) {
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (camera.skew != 0.0) {
    return InvalidArgument("undistortion maps need skew = 0 (OpenCV ignores skew), got skew = {}",
                           camera.skew);
  }
  cv::Mat K;
  cv::Mat D;
  cv::eigen2cv(camera.CameraMatrix(), K);
  cv::eigen2cv(Eigen::Matrix<double, 1, 5>(camera.distortion.AsVector().transpose()), D);
  UndistortionMaps maps;
  cv::initUndistortRectifyMap(K, D, cv::Mat(), K, cv::Size(camera.width, camera.height), CV_32FC1,
                              maps.map_x, maps.map_y);
  return maps;
}

}  // namespace vilc
