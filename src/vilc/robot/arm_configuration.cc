#include "vilc/robot/arm_configuration.h"

#include <cmath>

#include <fmt/format.h>

namespace vilc {
namespace {

constexpr double kAxesMeetTolerance = 1e-6;  // m
constexpr double kParallelTolerance = 1e-9;  // |z2 x z3|

int Sign(double value) {
  if (std::abs(value) <= kConfigurationSingularTolerance) {
    return 0;
  }
  return value > 0.0 ? 1 : -1;
}

// Closest points of two lines p + s u and r + t w; empty when parallel.
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> ClosestPoints(const Eigen::Vector3d& p,
                                                                         const Eigen::Vector3d& u,
                                                                         const Eigen::Vector3d& r,
                                                                         const Eigen::Vector3d& w) {
  const Eigen::Vector3d d = p - r;
  const double b = u.dot(w);
  const double denominator = 1.0 - b * b;  // u, w are unit vectors
  if (denominator < 1e-12) {
    return std::nullopt;
  }
  const double s = (b * w.dot(d) - u.dot(d)) / denominator;
  const double t = (w.dot(d) - b * u.dot(d)) / denominator;
  return std::make_pair(p + s * u, r + t * w);
}

double DistanceToLine(const Eigen::Vector3d& x, const Eigen::Vector3d& p,
                      const Eigen::Vector3d& u) {
  return (x - p - (x - p).dot(u) * u).norm();
}

}  // namespace

std::string ArmConfiguration::ToString() const {
  return fmt::format("shoulder {:+d}, elbow {:+d}, wrist {:+d}", shoulder, elbow, wrist);
}

std::optional<ArmConfiguration> SphericalWristConfiguration(const KinematicModel& model,
                                                            const JointVector& q) {
  if (model.num_joints() != 6) {
    return std::nullopt;
  }
  for (const Joint& joint : model.joints()) {
    if (joint.type != JointType::kRevolute) {
      return std::nullopt;
    }
  }
  const KinematicModel::JointAxes axes = model.JointAxesAt(q);
  const auto& z = axes.direction;
  const auto& o = axes.point;
  const auto meet = ClosestPoints(o[3], z[3], o[4], z[4]);
  if (!meet || (meet->first - meet->second).norm() > kAxesMeetTolerance) {
    return std::nullopt;
  }
  const Eigen::Vector3d centre = 0.5 * (meet->first + meet->second);
  if (DistanceToLine(centre, o[5], z[5]) > kAxesMeetTolerance ||
      z[1].cross(z[2]).norm() > kParallelTolerance) {
    return std::nullopt;
  }
  ArmConfiguration configuration;
  configuration.shoulder = Sign(z[0].dot(z[1].cross(centre - o[0])));
  configuration.elbow = Sign(z[1].dot((o[2] - o[1]).cross(centre - o[2])));
  configuration.wrist = Sign(z[4].dot(z[3].cross(z[5])));
  return configuration;
}

}  // namespace vilc
