#include "vilc/ilc/joint_error.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "vilc/geometry/so3.h"
#include "vilc/robot/arm_configuration.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/sim/robot_truth.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

// The camera 5 cm in front of the flange, looking along the flange z axis,
// slightly off-centre so translation and rotation errors do not separate.
Pose FlangeFromCamera() {
  return PoseFromPositionRotationVector(Eigen::Vector3d(0.01, -0.02, 0.05),
                                        Eigen::Vector3d(0.02, -0.01, 0.03));
}

JointVector Vec(std::initializer_list<double> values) {
  JointVector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) {
    v[i++] = x;
  }
  return v;
}

class JointErrorTest : public ::testing::Test {
 protected:
  void SetUp() override { path_ = *MakeThesisPath(model_); }

  // Perfect odometry of a later run by the truth model `truth` against a
  // reference run by the nominal robot, at the commanded joints q_gt.
  std::vector<CameraDeviation> Observe(const RobotTruth& truth) const {
    const JointErrorEstimator estimator(model_, FlangeFromCamera());
    std::vector<CameraDeviation> observations;
    for (const JointVector& q : path_.joints) {
      const Pose world_from_current = truth.TrueFlangePose(q) * FlangeFromCamera();
      observations.push_back(
          PerfectDeviation(estimator.WorldFromReferenceCamera(q), world_from_current));
    }
    return observations;
  }

  RobotTruth TruthWithJointOffsets(const JointVector& offset) const {
    RobotTruthOptions options;
    options.dh.joint_offset = offset;
    return *RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), FlangeFromCamera(), options);
  }

  KinematicModel model_ = Irb120Model();
  ThesisPath path_;
};

// Acceptance 2: a known joint offset of the true arm comes back as the
// joint error at every waypoint, within 1e-9 rad, for every run number.
TEST_F(JointErrorTest, RecoversTrueJointOffsetsThroughIk) {
  const JointVector offset = Vec({0.012, -0.021, 0.017, 0.033, -0.024, 0.028});
  const std::vector<CameraDeviation> observations = Observe(TruthWithJointOffsets(offset));
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  for (const int iteration : {1, 10, 100}) {
    StatusOr<JointErrors> errors = estimator.Estimate(path_.joints, observations, iteration);
    ASSERT_TRUE(errors.ok()) << errors.status().ToString();
    double worst = 0.0;
    for (size_t i = 0; i < path_.joints.size(); ++i) {
      ASSERT_EQ(errors->status[i], WaypointErrorStatus::kOk) << i << " " << errors->message[i];
      EXPECT_TRUE(errors->usable[i]);
      worst = std::max(worst, (errors->error[i] - offset).cwiseAbs().maxCoeff());
      EXPECT_EQ(SphericalWristConfiguration(model_, errors->observed[i]),
                SphericalWristConfiguration(model_, path_.joints[i]));
    }
    EXPECT_LT(worst, 1e-9) << "iteration " << iteration;
    RecordProperty("max_offset_error_rad_iteration_" + std::to_string(iteration),
                   std::to_string(worst));
  }
}

// Large offsets (the kinematic study's ~0.25 m camera error) still come back
// exactly while they fit in the window of eq. 3.20.
TEST_F(JointErrorTest, RecoversLargeOffsetsInsideTheWindow) {
  const JointVector offset = Vec({0.15, -0.12, 0.14, 0.2, -0.1, 0.2});
  const std::vector<CameraDeviation> observations = Observe(TruthWithJointOffsets(offset));
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  StatusOr<JointErrors> errors = estimator.Estimate(path_.joints, observations, 1);
  ASSERT_TRUE(errors.ok());
  for (size_t i = 0; i < path_.joints.size(); ++i) {
    ASSERT_EQ(errors->status[i], WaypointErrorStatus::kOk) << i << " " << errors->message[i];
    EXPECT_MATRIX_NEAR(errors->error[i], offset, 1e-9);
  }
}

// An offset of q5 that carries the wrist through its singularity: the same
// flange pose exists on the reference's wrist branch only with q4, q6 turned
// by pi, outside the window. The estimator never returns the flipped arm.
TEST_F(JointErrorTest, NeverJumpsArmConfiguration) {
  const JointVector offset = Vec({0.0, 0.0, 0.0, 0.0, -0.9, 0.0});
  const std::vector<CameraDeviation> observations = Observe(TruthWithJointOffsets(offset));
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  for (const int iteration : {1, 5, 20}) {
    StatusOr<JointErrors> errors = estimator.Estimate(path_.joints, observations, iteration);
    ASSERT_TRUE(errors.ok());
    int flips_avoided = 0;
    for (size_t i = 0; i < path_.joints.size(); ++i) {
      const auto reference = SphericalWristConfiguration(model_, path_.joints[i]);
      const auto observed = SphericalWristConfiguration(model_, errors->observed[i]);
      ASSERT_TRUE(reference && observed);
      if (errors->usable[i]) {
        EXPECT_EQ(observed->wrist, reference->wrist) << "waypoint " << i;
        EXPECT_EQ(observed->elbow, reference->elbow) << "waypoint " << i;
        EXPECT_EQ(observed->shoulder, reference->shoulder) << "waypoint " << i;
      } else {
        EXPECT_NE(errors->status[i], WaypointErrorStatus::kOk);
        EXPECT_FALSE(errors->message[i].empty());
        EXPECT_MATRIX_NEAR(errors->error[i], JointVector::Zero(6), 0.0);
        ++flips_avoided;
      }
    }
    // q5 is 0.25-0.76 rad on the path: q5 - 0.9 < 0 flips the wrist everywhere.
    EXPECT_EQ(flips_avoided, static_cast<int>(path_.joints.size())) << "iteration " << iteration;
  }
}

// The Jacobian pseudo-inverse shortcut agrees with the IK for small errors,
// to second order in the error.
TEST_F(JointErrorTest, SmallErrorShortcutAgreesWithIk) {
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  for (const double scale : {1e-3, 1e-4, 1e-5}) {
    const JointVector offset = scale * Vec({1.0, -0.7, 0.5, 1.2, -0.9, 0.8});
    const std::vector<CameraDeviation> observations = Observe(TruthWithJointOffsets(offset));
    StatusOr<JointErrors> errors = estimator.Estimate(path_.joints, observations, 1);
    ASSERT_TRUE(errors.ok());
    double worst = 0.0;
    for (size_t i = 0; i < path_.joints.size(); ++i) {
      const JointVector shortcut = estimator.SmallErrorJointError(path_.joints[i], observations[i]);
      worst = std::max(worst, (shortcut - errors->error[i]).cwiseAbs().maxCoeff());
    }
    // Second order: |difference| ~ c |offset|^2 with c of order 1.
    EXPECT_LT(worst, 20.0 * scale * scale) << "scale " << scale;
    EXPECT_GT(worst, 0.0);
  }
}

// Hand-computed case for M37: a camera moved by delta along its own x axis
// has t = -delta (docs/method.md 5.4), and the flange moves with it.
TEST_F(JointErrorTest, TargetFlangePoseFollowsMethodEquation37) {
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  const JointVector& q = path_.joints[5];
  CameraDeviation observation;
  observation.status = DeviationStatus::kOk;
  observation.current_from_reference.translation() = Eigen::Vector3d(-0.01, 0.0, 0.0);
  const Pose expected_camera = estimator.WorldFromReferenceCamera(q) *
                               MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, 0, 0));
  EXPECT_MATRIX_NEAR(estimator.TargetFlangePose(q, observation).matrix(),
                     (expected_camera * FlangeFromCamera().inverse()).matrix(), 1e-15);
}

TEST_F(JointErrorTest, FailedAndFallbackWaypointsCarryTheirStatus) {
  const JointVector offset = Vec({0.01, 0.01, -0.01, 0.02, 0.01, -0.02});
  std::vector<CameraDeviation> observations = Observe(TruthWithJointOffsets(offset));
  observations[3].status = DeviationStatus::kFailed;
  observations[4].status = DeviationStatus::kFallback;
  observations[6].current_from_reference.translation().x() = std::nan("");
  // unreachable
  observations[7].current_from_reference.translation() = Eigen::Vector3d(10.0, 0.0, 0.0);
  const JointErrorEstimator keep(model_, FlangeFromCamera());
  StatusOr<JointErrors> errors = keep.Estimate(path_.joints, observations, 1);
  ASSERT_TRUE(errors.ok());
  EXPECT_EQ(errors->status[3], WaypointErrorStatus::kOdometryFailed);
  EXPECT_FALSE(errors->usable[3]);
  EXPECT_MATRIX_NEAR(errors->error[3], JointVector::Zero(6), 0.0);
  EXPECT_MATRIX_NEAR(errors->observed[3], path_.joints[3], 0.0);
  EXPECT_EQ(errors->status[4], WaypointErrorStatus::kOdometryFallback);
  EXPECT_TRUE(errors->usable[4]);
  EXPECT_MATRIX_NEAR(errors->error[4], offset, 1e-9);
  EXPECT_EQ(errors->status[6], WaypointErrorStatus::kInvalidInput);
  EXPECT_FALSE(errors->usable[6]);
  EXPECT_EQ(errors->status[7], WaypointErrorStatus::kIkFailed);
  EXPECT_NE(errors->message[7].find("unreachable"), std::string::npos) << errors->message[7];
  EXPECT_FALSE(errors->usable[7]);

  JointErrorOptions options;
  options.failed_policy = FailedWaypointPolicy::kPreviousWaypoint;
  options.use_fallback_estimates = false;
  const JointErrorEstimator previous(model_, FlangeFromCamera(), options);
  errors = previous.Estimate(path_.joints, observations, 1);
  ASSERT_TRUE(errors.ok());
  EXPECT_EQ(errors->status[3], WaypointErrorStatus::kPreviousWaypointError);
  EXPECT_NE(errors->message[3].find("odometry_failed"), std::string::npos) << errors->message[3];
  EXPECT_TRUE(errors->usable[3]);
  EXPECT_MATRIX_NEAR(errors->error[3], errors->error[2], 0.0);
  // The fallback estimate is not used: it carries waypoint 3's (i.e. 2's) error.
  EXPECT_EQ(errors->status[4], WaypointErrorStatus::kPreviousWaypointError);
  EXPECT_MATRIX_NEAR(errors->error[4], errors->error[2], 0.0);
}

TEST_F(JointErrorTest, RejectsMismatchedInput) {
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  std::vector<CameraDeviation> observations(path_.joints.size() - 1);
  StatusOr<JointErrors> errors = estimator.Estimate(path_.joints, observations, 1);
  ASSERT_FALSE(errors.ok());
  EXPECT_NE(errors.status().message().find("23 reference waypoints but 22"), std::string::npos)
      << errors.status().message();
  std::vector<JointVector> bad = path_.joints;
  bad[2] = Vec({0.0, 0.0, 0.0});
  errors = estimator.Estimate(bad, std::vector<CameraDeviation>(bad.size()), 1);
  ASSERT_FALSE(errors.ok());
  EXPECT_NE(errors.status().message().find("reference waypoint 2"), std::string::npos);
}

// The joint covariance is J_x Sigma J_x^T: symmetric, positive semidefinite,
// and it scales with Sigma.
TEST_F(JointErrorTest, PropagatesOdometryCovariance) {
  const JointErrorEstimator estimator(model_, FlangeFromCamera());
  CameraDeviation observation;
  observation.covariance = Matrix6d::Identity() * 1e-6;
  const auto small = estimator.JointCovariance(path_.joints[2], observation);
  observation.covariance = Matrix6d::Identity() * 4e-6;
  const auto large = estimator.JointCovariance(path_.joints[2], observation);
  ASSERT_TRUE(small && large);
  EXPECT_MATRIX_NEAR(*small, small->transpose(), 1e-15);
  EXPECT_MATRIX_NEAR(*large, 4.0 * *small, 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(*small).eigenvalues().minCoeff(),
            -1e-15);
  observation.covariance = Matrix6d::Zero();  // unknown
  EXPECT_FALSE(estimator.JointCovariance(path_.joints[2], observation));
  observation.covariance = Matrix6d::Identity() * std::nan("");  // not one: unknown too
  EXPECT_FALSE(estimator.JointCovariance(path_.joints[2], observation));
}

// The flange model: a large rigid change of the mount (0.3 rad droop, 6 cm)
// is removed exactly in one step, u' = q_j - e, at every waypoint of the thesis
// path, also near its wrist singularity; the thesis model (M37-M40) is not
// exact for it.
TEST_F(JointErrorTest, FlangeModelRemovesAMountChangeInOneStep) {
  const Pose mount_change = PoseFromPositionRotationVector(Eigen::Vector3d(0.005, 0.0, -0.06),
                                                           Eigen::Vector3d(0.0, 0.3, 0.0));
  const Pose flange_from_camera = FlangeFromCamera();
  std::vector<CameraDeviation> observations;
  for (const JointVector& q : path_.joints) {
    const Pose reference = model_.FlangePose(q) * flange_from_camera;
    const Pose current = model_.FlangePose(q) * flange_from_camera * mount_change;
    observations.push_back(PerfectDeviation(reference, current));
  }
  JointErrorOptions options;
  options.model = JointErrorModel::kFlange;
  const JointErrorEstimator flange(model_, flange_from_camera, options);
  StatusOr<JointErrors> errors = flange.Estimate(path_.joints, observations, 1, &path_.joints);
  ASSERT_TRUE(errors.ok()) << errors.status().ToString();
  const JointErrorEstimator thesis(model_, flange_from_camera);
  StatusOr<JointErrors> thesis_errors = thesis.Estimate(path_.joints, observations, 1);
  ASSERT_TRUE(thesis_errors.ok());
  double worst_thesis = 0.0;
  for (size_t i = 0; i < path_.joints.size(); ++i) {
    ASSERT_TRUE(errors->usable[i]) << i << ": " << errors->message[i];
    const Pose target = model_.FlangePose(path_.joints[i]) * flange_from_camera;
    const JointVector corrected = path_.joints[i] - errors->error[i];
    const Pose reached = model_.FlangePose(corrected) * flange_from_camera * mount_change;
    EXPECT_LT((reached.translation() - target.translation()).norm(), 1e-9) << i;
    EXPECT_LT(RotationAngle(reached.linear() * target.linear().transpose()), 1e-9) << i;
    if (thesis_errors->usable[i]) {
      const JointVector by_thesis = path_.joints[i] - thesis_errors->error[i];
      const Pose thesis_reached = model_.FlangePose(by_thesis) * flange_from_camera * mount_change;
      worst_thesis =
          std::max(worst_thesis, (thesis_reached.translation() - target.translation()).norm());
    }
  }
  EXPECT_GT(worst_thesis, 1e-3);
}

// Waypoint 3 of the thesis path after many runs of the creeping mount: J4
// sits at its limit (2.7925 rad minus the 0.01 margin). A camera error that
// needs J4 beyond the limit is reachable only on the flipped wrist, which an
// IK restart finds, pi away in J4 and J6; the waypoint is then not used.
// The same error in the other direction is an ordinary correction.
TEST(JointErrorFlange, APoseReachableOnlyOnTheFlippedWristIsNotUsed) {
  const KinematicModel model = Irb120Model();
  const Pose flange_from_camera = FlangeFromCamera();
  const JointVector run = Vec({-0.1022, -0.0536, 0.4271, 2.7825, 0.2952, -2.8118});
  JointErrorOptions options;
  options.model = JointErrorModel::kFlange;
  const JointErrorEstimator estimator(model, flange_from_camera, options);
  const Pose world_from_reference = estimator.WorldFromReferenceCamera(run);
  // The observation whose flange target T*_W_F is FK(q): inverting
  // T*_W_F = A T_Cj_Cgt A^-1 FK(q_j) with A = T_W_Cgt.
  const auto observe = [&](const JointVector& q) {
    const Pose current_from_reference = world_from_reference.inverse() * model.FlangePose(q) *
                                        model.FlangePose(run).inverse() * world_from_reference;
    CameraDeviation o;
    o.status = DeviationStatus::kOk;
    o.current_from_reference = current_from_reference;
    return o;
  };
  const JointVector beyond = Vec({-0.1022, -0.0536, 0.4271, 2.8325, 0.2952, -2.8118});
  const JointVector inside = Vec({-0.1022, -0.0536, 0.4271, 2.7325, 0.2952, -2.8118});
  const std::vector<JointVector> reference = {run, run};
  const std::vector<JointVector> reached = {run, run};
  StatusOr<JointErrors> errors =
      estimator.Estimate(reference, {observe(beyond), observe(inside)}, 50, &reached);
  ASSERT_TRUE(errors.ok()) << errors.status().ToString();
  EXPECT_FALSE(errors->usable[0]);
  EXPECT_EQ(errors->status[0], WaypointErrorStatus::kConfigurationChanged) << errors->message[0];
  EXPECT_EQ(errors->error[0].norm(), 0.0);
  ASSERT_TRUE(errors->usable[1]) << errors->message[1];
  EXPECT_LT((errors->error[1] - Vec({0, 0, 0, 0.05, 0, 0})).norm(), 1e-8)
      << errors->error[1].transpose();
}

TEST(JointErrorModel, NamesAndTheFlangeModelNeedsTheRunJoints) {
  EXPECT_EQ(*ParseJointErrorModel("flange"), JointErrorModel::kFlange);
  EXPECT_STREQ(JointErrorModelName(JointErrorModel::kThesis), "thesis");
  EXPECT_FALSE(ParseJointErrorModel("joint").ok());
  const KinematicModel model = Irb120Model();
  JointErrorOptions options;
  options.model = JointErrorModel::kFlange;
  const JointErrorEstimator estimator(model, FlangeFromCamera(), options);
  const std::vector<JointVector> q = {JointVector::Zero(6)};
  const std::vector<CameraDeviation> observation(1);
  EXPECT_FALSE(estimator.Estimate(q, observation, 1).ok());
}

TEST(JointErrorOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<JointErrorOptions>({
      {[](auto& o) { o.ik.max_restarts = -1; }, "ik: max_restarts must not be negative, got -1"},
      {[](auto& o) { o.ik.rotation_tolerance = 0.0; },
       "ik: rotation_tolerance must be positive, got 0"},
      {[](auto& o) { o.window_boundary_tolerance = -1e-7; },
       "window_boundary_tolerance must be >= 0, got -1e-07"},
  });
  JointErrorOptions invalid;
  invalid.window_boundary_tolerance = -1.0;
  EXPECT_THROW(JointErrorEstimator(Irb120Model(), FlangeFromCamera(), invalid), ContractViolation);
}

}  // namespace
}  // namespace vilc
