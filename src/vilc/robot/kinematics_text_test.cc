#include "vilc/robot/kinematics_text.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/geometry/se3.h"
#include "vilc/geometry/so3.h"
#include "vilc/robot/irb120.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// FK and IK of the built-in arm agree to this (m, rad).
constexpr double kIkTolerance = 1e-9;

TEST(KinematicsText, ParsesJointVectorsForTheModel) {
  const KinematicModel model = Irb120Model();
  StatusOr<JointVector> q = ParseJointVector("0.1, -0.2,0.3,0.4,0.5,0.6", model, "--q");
  ASSERT_TRUE(q.ok()) << q.status().ToString();
  ASSERT_EQ(q->size(), 6);
  EXPECT_DOUBLE_EQ((*q)[1], -0.2);
  EXPECT_DOUBLE_EQ((*q)[5], 0.6);
  StatusOr<JointVector> short_q = ParseJointVector("1,2", model, "--seed");
  ASSERT_FALSE(short_q.ok());
  EXPECT_EQ(short_q.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(short_q.status().message(), HasSubstr("--seed: "));
  EXPECT_THAT(short_q.status().message(), HasSubstr("6"));
}

TEST(KinematicsText, RefusesJointValuesNoJointReaches) {
  const KinematicModel model = Irb120Model();
  // 1e308 rad made `robot fk` print null positions with exit 0.
  EXPECT_EQ(ParseJointVector("0,0,1e308,0,0,0", model, "--q").status().message(),
            "--q: q3 = 1e+308 is outside [-100, 100] (rad or m)");
  EXPECT_EQ(ParseJointVector("-100.5,0,0,0,0,0", model, "--seed").status().message(),
            "--seed: q1 = -100.5 is outside [-100, 100] (rad or m)");
  EXPECT_TRUE(ParseJointVector("-100,0,0,0,0,100", model, "--q").ok());
}

TEST(KinematicsText, CheckFinitePoseNamesTheResult) {
  EXPECT_TRUE(CheckFinitePose(Pose::Identity(), "the flange pose").ok());
  Pose pose = Pose::Identity();
  pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CheckFinitePose(pose, "the flange pose").message(),
            "the flange pose is not finite (the inputs are outside the model's range)");
}

TEST(KinematicsText, ParsesBranchPolicies) {
  EXPECT_EQ(ParseIkBranchPolicy("any").value(), IkBranchPolicy::kAny);
  EXPECT_EQ(ParseIkBranchPolicy("prefer").value(), IkBranchPolicy::kPreferSeed);
  EXPECT_EQ(ParseIkBranchPolicy("require").value(), IkBranchPolicy::kRequireSeed);
  StatusOr<IkBranchPolicy> bad = ParseIkBranchPolicy("seed");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "--branch must be any, prefer or require, not 'seed'");
}

TEST(KinematicsText, FlangePoseJsonHoldsThePose) {
  const Pose pose = PoseFromPositionRotationVector({0.3, -0.1, 0.6}, {0.2, -0.4, 1.1});
  const nlohmann::json json = nlohmann::json::parse(FlangePoseJson(pose).value());
  Eigen::Vector3d r;
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(json["position"][k].get<double>(), pose.translation()[k]);
    r[k] = json["rotation_vector"][k].get<double>();
  }
  EXPECT_LT((ExpSO3(r) - pose.linear()).norm(), 1e-12);
  ASSERT_EQ(json["matrix"].size(), 4u);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      EXPECT_DOUBLE_EQ(json["matrix"][i][j].get<double>(), pose.matrix()(i, j));
    }
  }
}

TEST(KinematicsText, FlangePoseTextHasSixDecimals) {
  const Pose pose = PoseFromPositionRotationVector({0.1, -0.2, 0.3}, {0.0, 0.0, 0.5});
  EXPECT_EQ(FlangePoseText(pose),
            "flange position [m]:        0.100000 -0.200000 0.300000\n"
            "flange rotation vector [rad]: 0.000000 0.000000 0.500000\n");
}

TEST(KinematicsText, SolvesAQueryToTheFkPose) {
  const KinematicModel model = Irb120Model();
  JointVector truth(6);
  truth << 0.2, 0.3, 0.1, -0.4, 0.6, 0.5;
  const Vector6d target = PoseToVector(model.FlangePose(truth));
  IkQuery query;
  query.pose = fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", target[0], target[1],
                           target[2], target[3], target[4], target[5]);
  query.seed = "0.25,0.25,0.15,-0.35,0.55,0.45";
  StatusOr<IkResult> result = SolveIkQuery(model, query);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_TRUE(result->ok()) << result->message;
  const PoseDistance d = Distance(model.FlangePose(result->q), PoseFromVector(target));
  EXPECT_LT(d.position, kIkTolerance);
  EXPECT_LT(d.rotation, kIkTolerance);
}

TEST(KinematicsText, RejectsMalformedQueriesInOrder) {
  const KinematicModel model = Irb120Model();
  IkQuery query;
  query.pose = "1,2";
  query.seed = "0,0";
  query.branch = "x";
  EXPECT_THAT(SolveIkQuery(model, query).status().message(), HasSubstr("--pose: "));
  query.pose = "0.3,0,0.5,0,0,0";
  EXPECT_THAT(SolveIkQuery(model, query).status().message(), HasSubstr("--seed: "));
  query.seed = "0,0,0,0,0,0";
  EXPECT_THAT(SolveIkQuery(model, query).status().message(), HasSubstr("--branch must be"));
  query.branch = "any";
  query.max_restarts = -1;
  EXPECT_FALSE(SolveIkQuery(model, query).ok());
}

TEST(KinematicsText, RefusesTargetsNoArmReaches) {
  const KinematicModel model = Irb120Model();
  IkQuery query;
  query.seed = "0,0,0,0,0,0";
  query.pose = "1e308,0,0,0,0,0";
  EXPECT_EQ(SolveIkQuery(model, query).status().message(),
            "--pose: the position (1e+308, 0, 0) is 1e+308 m from the base, outside [0, 1000] m");
  query.pose = "0.3,0,0.5,0,0,1e308";
  EXPECT_EQ(SolveIkQuery(model, query).status().message(),
            "--pose: the rotation vector (0, 0, 1e+308) has norm 1e+308 rad, outside [0, 2 pi]");
  query.pose = "0.3,0,0.5,0,0,6.3";
  EXPECT_THAT(SolveIkQuery(model, query).status().message(), HasSubstr("norm 6.3 rad"));
  query.pose = "0.3,0,0.5,0,0,6.28";  // the long way round is still a rotation
  EXPECT_TRUE(SolveIkQuery(model, query).ok());
  query.pose = "0.3,0,0.5,0,0,0";
  query.max_restarts = 2147483647;  // the attempt count (seeded + restarts) overflowed an int
  EXPECT_EQ(SolveIkQuery(model, query).status().message(),
            "max_restarts must be at most 100000, got 2147483647");
}

TEST(KinematicsText, IkResultAsJsonAndText) {
  IkResult result;
  result.status = IkStatus::kOk;
  result.q = JointVector::LinSpaced(3, 0.5, 1.5);
  result.position_error = 2e-11;
  result.rotation_error = 3e-12;
  result.iterations = 7;
  result.restarts = 1;
  EXPECT_EQ(IkResultJson(result).value(),
            R"({"status":"ok","q":[0.5,1.0,1.5],"position_error":2e-11,)"
            R"("rotation_error":3e-12,"iterations":7,"restarts":1})");
  EXPECT_EQ(IkResultText(result),
            "status: ok\nq [rad]: 0.500000000 1.000000000 1.500000000\n"
            "position error: 2e-11 m, rotation error: 3e-12 rad, 7 iterations, 1 restarts\n");
  result.message = "no solution";
  EXPECT_THAT(IkResultJson(result).value(), HasSubstr(R"("message":"no solution"})"));
  EXPECT_THAT(IkResultText(result), HasSubstr("restarts\nno solution\n"));
}

// JSON has no NaN: the JSON forms refuse a result that is not a number (the
// commands refuse it earlier; this is the second check), naming the entry.
TEST(KinematicsText, JsonOfANonFiniteResultIsAnError) {
  Pose pose = PoseFromPositionRotationVector({0.3, -0.1, 0.6}, {0.2, -0.4, 1.1});
  pose.translation().z() = std::numeric_limits<double>::infinity();
  const StatusOr<std::string> flange = FlangePoseJson(pose);
  EXPECT_EQ(flange.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(flange.status().message(),
            "the flange pose: position[2] is not a finite number: the result is not usable");
  IkResult result;
  result.q = JointVector::Zero(3);
  result.q[1] = std::nan("");
  EXPECT_EQ(IkResultJson(result).status().message(),
            "the IK result: q[1] is not a finite number: the result is not usable");
  result.q[1] = 0.0;
  result.rotation_error = std::nan("");
  EXPECT_EQ(IkResultJson(result).status().message(),
            "the IK result: rotation_error is not a finite number: the result is not usable");
}

}  // namespace
}  // namespace vilc
