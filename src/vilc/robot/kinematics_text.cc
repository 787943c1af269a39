#include "vilc/robot/kinematics_text.h"

#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/geometry/se3.h"
#include "vilc/robot/joint_table.h"
#include "vilc/util/json_check.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

using Json = nlohmann::ordered_json;

std::vector<double> ToVector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return {v.data(), v.data() + v.size()};
}

StatusOr<IkOptions> MakeIkOptions(const IkQuery& query) {
  IkOptions options;
  StatusOr<IkBranchPolicy> branch = ParseIkBranchPolicy(query.branch);
  if (!branch.ok()) {
    return branch.status();
  }
  options.branch_policy = *branch;
  options.max_restarts = query.max_restarts;
  options.search_window =
      query.iteration >= 0 ? ShrinkingSearchWindow(query.iteration) : query.window;
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  return options;
}

// "tx,ty,tz,rx,ry,rz" within kMaxTargetDistance and kMaxRotationVectorNorm.
StatusOr<Vector6d> ParseTargetPose(const std::string& text) {
  StatusOr<std::vector<double>> values = ParseDoubleList(text, 6);
  if (!values.ok()) {
    return InvalidArgument("--pose: {}", values.status().message());
  }
  const Vector6d pose = Eigen::Map<const Vector6d>(values->data());
  const double distance = pose.head<3>().stableNorm();
  if (!(distance <= kMaxTargetDistance)) {
    return InvalidArgument("--pose: the position ({}) is {:.6g} m from the base, outside [0, {}] m",
                           fmt::join(values->begin(), values->begin() + 3, ", "), distance,
                           kMaxTargetDistance);
  }
  const double angle = pose.tail<3>().stableNorm();
  if (!(angle <= kMaxRotationVectorNorm)) {
    return InvalidArgument(
        "--pose: the rotation vector ({}) has norm {:.6g} rad, outside [0, 2 pi]",
        fmt::join(values->begin() + 3, values->end(), ", "), angle);
  }
  return pose;
}

}  // namespace

StatusOr<JointVector> ParseJointVector(const std::string& text, const KinematicModel& model,
                                       const char* what) {
  StatusOr<std::vector<double>> values = ParseDoubleList(text, model.num_joints());
  if (!values.ok()) {
    return InvalidArgument("{}: {}", what, values.status().message());
  }
  JointVector q(model.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    q[i] = (*values)[i];
    if (!(std::abs(q[i]) <= kMaxJointMagnitude)) {
      return InvalidArgument("{}: q{} = {} is outside [{}, {}] (rad or m)", what, i + 1, q[i],
                             -kMaxJointMagnitude, kMaxJointMagnitude);
    }
  }
  return q;
}

Status CheckFinitePose(const Pose& pose, const char* what) {
  if (!pose.matrix().allFinite()) {
    return InvalidArgument("{} is not finite (the inputs are outside the model's range)", what);
  }
  return Status::Ok();
}

StatusOr<IkBranchPolicy> ParseIkBranchPolicy(const std::string& text) {
  if (text == "any") {
    return IkBranchPolicy::kAny;
  }
  if (text == "prefer") {
    return IkBranchPolicy::kPreferSeed;
  }
  if (text == "require") {
    return IkBranchPolicy::kRequireSeed;
  }
  return InvalidArgument("--branch must be any, prefer or require, not '{}'", text);
}

StatusOr<std::string> FlangePoseJson(const Pose& base_from_flange) {
  Json matrix = Json::array();
  for (int r = 0; r < 4; ++r) {
    matrix.push_back(ToVector(base_from_flange.matrix().row(r).transpose()));
  }
  const Vector6d v = PoseToVector(base_from_flange);
  const Json json = {{"position", ToVector(v.head<3>())},
                     {"rotation_vector", ToVector(v.tail<3>())},
                     {"matrix", matrix}};
  return DumpFinite(json, "the flange pose");
}

std::string FlangePoseText(const Pose& base_from_flange) {
  const Vector6d v = PoseToVector(base_from_flange);
  return fmt::format("flange position [m]:        {:.6f} {:.6f} {:.6f}\n", v[0], v[1], v[2]) +
         fmt::format("flange rotation vector [rad]: {:.6f} {:.6f} {:.6f}\n", v[3], v[4], v[5]);
}

StatusOr<IkResult> SolveIkQuery(const KinematicModel& model, const IkQuery& query) {
  StatusOr<Vector6d> pose = ParseTargetPose(query.pose);
  if (!pose.ok()) {
    return pose.status();
  }
  StatusOr<JointVector> seed = ParseJointVector(query.seed, model, "--seed");
  StatusOr<IkOptions> options = MakeIkOptions(query);
  if (!seed.ok() || !options.ok()) {
    return !seed.ok() ? seed.status() : options.status();
  }
  IkResult result = IkSolver(model, *options).Solve(PoseFromVector(*pose), *seed);
  if (!result.q.allFinite() || !std::isfinite(result.position_error) ||
      !std::isfinite(result.rotation_error)) {
    return InvalidArgument("the IK solution is not finite (status {})",
                           IkStatusName(result.status));
  }
  return result;
}

StatusOr<std::string> IkResultJson(const IkResult& result) {
  Json json = {{"status", IkStatusName(result.status)},   {"q", ToVector(result.q)},
               {"position_error", result.position_error}, {"rotation_error", result.rotation_error},
               {"iterations", result.iterations},         {"restarts", result.restarts}};
  if (!result.message.empty()) {
    json["message"] = result.message;
  }
  return DumpFinite(json, "the IK result");
}

std::string IkResultText(const IkResult& result) {
  std::string text = fmt::format(
      "status: {}\nq [rad]: {:.9f}\nposition error: {:.3g} m, rotation error: "
      "{:.3g} rad, {} iterations, {} restarts\n",
      IkStatusName(result.status), fmt::join(ToVector(result.q), " "), result.position_error,
      result.rotation_error, result.iterations, result.restarts);
  if (!result.message.empty()) {
    text += result.message + "\n";
  }
  return text;
}

}  // namespace vilc
