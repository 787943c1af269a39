#include "vilc/sim/thesis_trajectory.h"

#include <cmath>
#include <numbers>

#include "vilc/geometry/so3.h"
#include "vilc/robot/inverse_kinematics.h"

namespace vilc {
namespace {

constexpr double kTiltDown = 30.0 * std::numbers::pi / 180.0;

// tool0 at q = 0 (x down, y left, z forward) pitched down about base y.
Eigen::Matrix3d FlangeOrientation() {
  Eigen::Matrix3d tool0;
  tool0.col(0) = -Eigen::Vector3d::UnitZ();
  tool0.col(1) = Eigen::Vector3d::UnitY();
  tool0.col(2) = Eigen::Vector3d::UnitX();
  return ExpSO3(kTiltDown * Eigen::Vector3d::UnitY()) * tool0;
}

}  // namespace

Eigen::Vector3d ThesisCornerA() { return {0.30, -0.12, 0.50}; }
Eigen::Vector3d ThesisCornerB() { return {0.30, 0.12, 0.50}; }
Eigen::Vector3d ThesisCornerC() { return {0.30, 0.0, 0.66}; }

JointVector Irb120NominalAccelerationLimits() {
  JointVector a(6);
  a << 15.0, 12.0, 15.0, 25.0, 25.0, 35.0;
  return a;
}

StatusOr<ThesisPath> MakeThesisPath(const KinematicModel& robot) {
  const std::vector<Eigen::Vector3d> corners = {ThesisCornerA(), ThesisCornerB(), ThesisCornerC(),
                                                ThesisCornerA()};
  std::vector<double> lengths;
  double perimeter = 0.0;
  for (size_t k = 0; k + 1 < corners.size(); ++k) {
    lengths.push_back((corners[k + 1] - corners[k]).norm());
    perimeter += lengths.back();
  }
  // Intervals per side in proportion to its length (22 in all).
  constexpr int kIntervals = kThesisWaypoints - 1;
  std::vector<int> intervals;
  int assigned = 0;
  for (size_t k = 0; k < lengths.size(); ++k) {
    const int count = k + 1 < lengths.size()
                          ? static_cast<int>(std::lround(kIntervals * lengths[k] / perimeter))
                          : kIntervals - assigned;
    intervals.push_back(count);
    assigned += count;
  }
  ThesisPath path;
  path.corner_b = intervals[0];
  path.corner_c = intervals[0] + intervals[1];
  const Eigen::Matrix3d rotation = FlangeOrientation();
  for (size_t k = 0; k < intervals.size(); ++k) {
    for (int s = 0; s < intervals[k]; ++s) {
      const double f = static_cast<double>(s) / intervals[k];
      path.base_from_flange.push_back(
          MakePose(rotation, (1.0 - f) * corners[k] + f * corners[k + 1]));
    }
  }
  path.base_from_flange.push_back(MakePose(rotation, corners.back()));

  // IK along the path, each waypoint seeded with the previous solution; the
  // first from an elbow-up, wrist-tilted configuration in front of the robot.
  IkOptions options;
  options.branch_policy = IkBranchPolicy::kRequireSeed;
  const IkSolver solver(robot, options);
  JointVector seed(robot.num_joints());
  seed << 0.0, 0.2, 0.2, 0.0, 0.6, 0.0;
  for (size_t i = 0; i < path.base_from_flange.size(); ++i) {
    const IkResult result = solver.Solve(path.base_from_flange[i], seed);
    if (!result.ok()) {
      return InvalidArgument("thesis path waypoint {} is not reachable: {}", i, result.message);
    }
    path.joints.push_back(result.q);
    seed = result.q;
  }
  return path;
}

}  // namespace vilc
