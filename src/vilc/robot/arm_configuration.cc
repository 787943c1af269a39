#include "vilc/robot/arm_configuration.h"

#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include <fmt/format.h>

namespace vilc {
namespace {

constexpr double kAxesMeetTolerance = 1e-6;  // m
constexpr double kParallelTolerance = 1e-9;  // |z2 x z3|
// 1 - (u.w)^2 below this: the two lines are parallel and have no closest points.
constexpr double kParallelLinesTolerance = 1e-12;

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
  if (denominator < kParallelLinesTolerance) {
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

namespace {

constexpr double kSamePoseTolerance = 1e-9;  // m and rad

// q with every revolute joint moved by the multiple of 2 pi that brings it
// nearest the seed within the limits; empty if a joint has no such value.
std::optional<JointVector> NearestTurns(const KinematicModel& model, JointVector q,
                                        const JointVector& seed) {
  constexpr double kTurn = 2.0 * M_PI;
  for (int k = 0; k < model.num_joints(); ++k) {
    if (model.joints()[k].type != JointType::kRevolute) {
      continue;
    }
    std::optional<double> best;
    const double nearest = std::round((seed[k] - q[k]) / kTurn);
    for (const double n : {nearest, nearest - 1.0, nearest + 1.0}) {
      const double v = q[k] + n * kTurn;
      const bool inside = v >= model.lower_limits()[k] && v <= model.upper_limits()[k];
      if (inside && (!best || std::abs(v - seed[k]) < std::abs(*best - seed[k]))) {
        best = v;
      }
    }
    if (!best) {
      return std::nullopt;
    }
    q[k] = *best;
  }
  return q;
}

bool SamePose(const Pose& a, const Pose& b) {
  return (a.translation() - b.translation()).norm() <= kSamePoseTolerance &&
         Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() <= kSamePoseTolerance;
}

// Whether q is on the wrist branch of `seed` (always, for a singular seed
// wrist or an arm without a spherical wrist).
bool OnSeedWristBranch(const KinematicModel& model, const JointVector& q,
                       const std::optional<ArmConfiguration>& seed) {
  if (!seed || seed->wrist == 0) {
    return true;
  }
  const std::optional<ArmConfiguration> c = SphericalWristConfiguration(model, q);
  return c && c->wrist == seed->wrist;
}

}  // namespace

JointVector NearestOnSeedBranch(const KinematicModel& model, const JointVector& q,
                                const JointVector& seed) {
  VILC_CHECK(q.size() == model.num_joints() && seed.size() == model.num_joints(),
             "NearestOnSeedBranch: {} and {} joints for a {}-joint model", q.size(), seed.size(),
             model.num_joints());
  std::vector<JointVector> copies = {q};
  const std::optional<ArmConfiguration> seed_branch = SphericalWristConfiguration(model, seed);
  if (seed_branch) {
    JointVector flip = q;
    flip[3] += M_PI;
    flip[4] = -flip[4];
    flip[5] += M_PI;
    copies.push_back(flip);
  }
  const Pose pose = model.FlangePose(q);
  std::optional<JointVector> best;
  for (const JointVector& copy : copies) {
    const std::optional<JointVector> turned = NearestTurns(model, copy, seed);
    if (!turned || !OnSeedWristBranch(model, *turned, seed_branch) ||
        !SamePose(model.FlangePose(*turned), pose)) {
      continue;
    }
    if (!best || (*turned - seed).norm() < (*best - seed).norm()) {
      best = turned;
    }
  }
  return best ? *best : q;
}

}  // namespace vilc
