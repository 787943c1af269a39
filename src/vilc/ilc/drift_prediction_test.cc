#include "vilc/ilc/drift_prediction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "vilc/geometry/so3.h"
#include "vilc/ilc/controller.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

Pose DriftTestFlangeFromCamera() {
  return PoseFromPositionRotationVector(Eigen::Vector3d(0.01, -0.02, 0.05),
                                        Eigen::Vector3d(0.02, -0.01, 0.03));
}

Vector6d Twist(double rho_x, double rho_y, double rho_z, double phi_x, double phi_y, double phi_z) {
  Vector6d twist;
  twist << rho_x, rho_y, rho_z, phi_x, phi_y, phi_z;
  return twist;
}

class DriftPredictionTest : public ::testing::Test {
 protected:
  void SetUp() override { path_ = *MakeThesisPath(model_); }

  // Perfect odometry of the camera on `mount` per waypoint, the arm at `joints`.
  std::vector<CameraDeviation> Observe(const std::vector<JointVector>& joints,
                                       const std::vector<Pose>& mount) const {
    std::vector<CameraDeviation> observations;
    for (size_t i = 0; i < joints.size(); ++i) {
      const Pose world_from_reference =
          model_.FlangePose(path_.joints[i]) * DriftTestFlangeFromCamera();
      const Pose world_from_current = model_.FlangePose(joints[i]) * mount[i];
      observations.push_back(PerfectDeviation(world_from_reference, world_from_current));
    }
    return observations;
  }

  // The flange_from_camera that an observation implies at `joints` (M49g).
  Pose MountOf(const CameraDeviation& observation, size_t i, const JointVector& joints) const {
    const Pose world_from_reference =
        model_.FlangePose(path_.joints[i]) * DriftTestFlangeFromCamera();
    return model_.FlangePose(joints).inverse() * world_from_reference *
           observation.current_from_reference.inverse();
  }

  // The mount in run j: FlangeFromCamera * Exp(j * rate[i]).
  std::vector<Pose> Mount(int run, const std::vector<Vector6d>& rate) const {
    std::vector<Pose> mount;
    for (const Vector6d& r : rate) {
      mount.push_back(DriftTestFlangeFromCamera() * ExpSE3(static_cast<double>(run) * r));
    }
    return mount;
  }

  KinematicModel model_ = Irb120Model();
  ThesisPath path_;
};

// A mount that changes by the same twist in every run is predicted exactly
// one run ahead (gain 1): the smoothing along the path keeps a constant rate.
TEST_F(DriftPredictionTest, AConstantDriftIsPredictedOneRunAhead) {
  const std::vector<Vector6d> rate(path_.joints.size(),
                                   Twist(5e-4, -2e-4, 1e-4, 2e-3, -1e-3, 5e-4));
  DriftPredictionOptions options;
  options.gain = 1.0;
  DriftPredictor predictor(model_, DriftTestFlangeFromCamera(), options);
  std::vector<JointVector> joints = path_.joints;
  for (int run = 1; run <= 3; ++run) {
    // Each run reaches other joints, as a learning run would.
    for (JointVector& q : joints) {
      q += JointVector::Constant(6, 0.01);
    }
    StatusOr<std::vector<CameraDeviation>> predicted =
        predictor.Predict(run, path_.joints, Observe(joints, Mount(run, rate)), joints);
    ASSERT_TRUE(predicted.ok()) << predicted.status().ToString();
    // Run 1 has no change yet: the prediction is the observation.
    const std::vector<Pose> expected = Mount(run == 1 ? 1 : run + 1, rate);
    for (size_t i = 0; i < joints.size(); ++i) {
      const Pose got = MountOf((*predicted)[i], i, joints[i]);
      EXPECT_LT(Distance(got, expected[i]).position, 1e-12) << "run " << run << " wp " << i;
      EXPECT_LT(Distance(got, expected[i]).rotation, 1e-12) << "run " << run << " wp " << i;
    }
  }
}

// The rate seen at each waypoint, smoothed along the path by the normalised
// Gaussian of M49i: checked against the filter written out by hand, with a
// waypoint whose estimate failed in run 2 (no rate of its own, not counted).
TEST_F(DriftPredictionTest, TheRateIsSmoothedAlongThePathWithoutFailedWaypoints) {
  const size_t count = path_.joints.size();
  std::vector<Vector6d> rate(count);
  for (size_t i = 0; i < count; ++i) {
    // A smooth part and a part alternating from waypoint to waypoint.
    rate[i] = Twist(1e-4 * static_cast<double>(i), 0, 0, 1e-3, (i % 2 == 0 ? 1.0 : -1.0) * 3e-3, 0);
  }
  DriftPredictionOptions options;
  options.gain = 1.0;
  options.waypoint_sigma = 1.5;
  DriftPredictor predictor(model_, DriftTestFlangeFromCamera(), options);
  ASSERT_TRUE(
      predictor.Predict(1, path_.joints, Observe(path_.joints, Mount(1, rate)), path_.joints).ok());
  std::vector<CameraDeviation> second = Observe(path_.joints, Mount(2, rate));
  const size_t failed = 7;
  second[failed].status = DeviationStatus::kFailed;
  StatusOr<std::vector<CameraDeviation>> predicted =
      predictor.Predict(2, path_.joints, second, path_.joints);
  ASSERT_TRUE(predicted.ok());
  EXPECT_EQ((*predicted)[failed].status, DeviationStatus::kFailed);
  const int radius = 5;  // ceil(3 sigma)
  for (size_t i = 0; i < count; ++i) {
    Vector6d sum = Vector6d::Zero();
    double weight = 0.0;
    for (int k = -radius; k <= radius; ++k) {
      const int m = static_cast<int>(i) + k;
      if (m < 0 || m >= static_cast<int>(count) || m == static_cast<int>(failed)) {
        continue;
      }
      const double w = std::exp(-0.5 * k * k / (1.5 * 1.5));
      // The change per run of Exp(j r) is exactly r.
      sum += w * rate[static_cast<size_t>(m)];
      weight += w;
    }
    EXPECT_LT((predictor.rate()[i] - sum / weight).norm(), 1e-12) << "waypoint " << i;
  }
  // The alternating part keeps less than 2 % of its amplitude in the middle
  // (1e-4 without the missing waypoint, whose weight is 0.8 % of the sum).
  EXPECT_LT(std::abs(predictor.rate()[11][4]), 0.02 * 3e-3);
}

// Feeding a run again replaces it (a resumed session replays its runs), and
// gain 0 leaves every observation as it is.
TEST_F(DriftPredictionTest, TheSameRunAgainReplacesItAndGainZeroIsOff) {
  const std::vector<Vector6d> rate(path_.joints.size(), Twist(0, 0, 1e-3, 0, 2e-3, 0));
  DriftPredictionOptions options;
  options.gain = 0.5;
  DriftPredictor predictor(model_, DriftTestFlangeFromCamera(), options);
  ASSERT_TRUE(
      predictor.Predict(1, path_.joints, Observe(path_.joints, Mount(1, rate)), path_.joints).ok());
  const auto second = Observe(path_.joints, Mount(2, rate));
  const auto once = *predictor.Predict(2, path_.joints, second, path_.joints);
  const auto twice = *predictor.Predict(2, path_.joints, second, path_.joints);
  for (size_t i = 0; i < once.size(); ++i) {
    EXPECT_EQ(once[i].current_from_reference.linear(), twice[i].current_from_reference.linear());
    EXPECT_EQ(once[i].current_from_reference.translation(),
              twice[i].current_from_reference.translation());
    // Half a run ahead.
    EXPECT_LT(
        Distance(MountOf(once[i], i, path_.joints[i]), Mount(2, rate)[i] * ExpSE3(0.5 * rate[i]))
            .rotation,
        1e-12);
  }
  DriftPredictor off(model_, DriftTestFlangeFromCamera(), DriftPredictionOptions{});
  ASSERT_TRUE(
      off.Predict(1, path_.joints, Observe(path_.joints, Mount(1, rate)), path_.joints).ok());
  const auto unchanged = *off.Predict(2, path_.joints, second, path_.joints);
  for (size_t i = 0; i < unchanged.size(); ++i) {
    EXPECT_EQ(unchanged[i].current_from_reference.linear(),
              second[i].current_from_reference.linear());
    EXPECT_EQ(unchanged[i].current_from_reference.translation(),
              second[i].current_from_reference.translation());
  }
}

// M49h: the rate averages the changes over runs, r_j = gamma xi_j + (1 -
// gamma) r_{j-1}, starting from the first change. Changes 1 and 3 mrad per run
// (the same at every waypoint, so the smoothing along the path keeps them),
// gamma 0.5: a rate of 2 mrad per run after run 3, and a gap of two runs
// counts as two.
TEST_F(DriftPredictionTest, TheRateIsAveragedOverRuns) {
  DriftPredictionOptions options;
  options.gain = 1.0;
  options.run_smoothing = 0.5;
  DriftPredictor predictor(model_, DriftTestFlangeFromCamera(), options);
  const auto mount_at = [&](double angle) {
    return std::vector<Pose>(path_.joints.size(),
                             DriftTestFlangeFromCamera() * ExpSE3(Twist(0, 0, 0, 0, angle, 0)));
  };
  const std::vector<double> angle = {0.0, 1e-3, 4e-3};
  for (int run = 1; run <= 3; ++run) {
    ASSERT_TRUE(predictor
                    .Predict(run, path_.joints, Observe(path_.joints, mount_at(angle[run - 1])),
                             path_.joints)
                    .ok());
  }
  for (const Vector6d& r : predictor.rate()) {
    EXPECT_NEAR(r[4], 2e-3, 1e-15);
  }
  // Run 5 after run 3 (run 4 had no estimate): 6 mrad more in two runs.
  ASSERT_TRUE(
      predictor.Predict(5, path_.joints, Observe(path_.joints, mount_at(10e-3)), path_.joints)
          .ok());
  for (const Vector6d& r : predictor.rate()) {
    EXPECT_NEAR(r[4], 0.5 * 3e-3 + 0.5 * 2e-3, 1e-15);
  }
}

TEST_F(DriftPredictionTest, BadInputIsAClearError) {
  DriftPredictionOptions options;
  options.gain = 1.0;
  DriftPredictor predictor(model_, DriftTestFlangeFromCamera(), options);
  const std::vector<Pose> mount(path_.joints.size(), DriftTestFlangeFromCamera());
  const auto observations = Observe(path_.joints, mount);
  std::vector<JointVector> short_joints(path_.joints.begin(), path_.joints.end() - 1);
  EXPECT_NE(predictor.Predict(1, path_.joints, observations, short_joints)
                .status()
                .message()
                .find("23 reference waypoints, 23 odometry results and 22 run waypoints"),
            std::string::npos);
  std::vector<JointVector> five = path_.joints;
  five[3] = JointVector::Zero(5);
  EXPECT_FALSE(predictor.Predict(1, path_.joints, observations, five).ok());
  ASSERT_TRUE(predictor.Predict(2, path_.joints, observations, path_.joints).ok());
  EXPECT_NE(predictor.Predict(1, path_.joints, observations, path_.joints)
                .status()
                .message()
                .find("run 1 after run 2"),
            std::string::npos);
  options.run_smoothing = 0.0;
  EXPECT_FALSE(options.Validate().ok());
  options.run_smoothing = 1.0;
  options.waypoint_sigma = 0.0;
  EXPECT_FALSE(options.Validate().ok());
  options.waypoint_sigma = 2.0;
  options.gain = -1.0;
  EXPECT_FALSE(options.Validate().ok());
}

// The closed loop on the thesis path: a mount that turns by 2 mrad (and moves
// by 0.5 mm) per run, the flange error model, the norm-optimal law with gain
// g = 0.8, perfect odometry. Without prediction the error settles at the lag
// r / g = 1.25 r; with the drift predicted one run ahead, e_{j+1} =
// (1 - g)(e_j + r), so it settles at (1 - g) r / g = 0.25 r.
TEST_F(DriftPredictionTest, PredictionCutsTheLagOfTheNormOptimalLawFiveTimes) {
  const Vector6d r = Twist(5e-4, 0, 0, 0, 2e-3, 0);
  const std::vector<Vector6d> rate(path_.joints.size(), r);
  std::vector<double> times;
  for (size_t i = 0; i < path_.joints.size(); ++i) {
    times.push_back(0.2 * static_cast<double>(i));
  }
  JointErrorOptions error_options;
  error_options.model = JointErrorModel::kFlange;
  const JointErrorEstimator estimator(model_, DriftTestFlangeFromCamera(), error_options);
  for (const double gain : {0.0, 1.0}) {
    IlcOptions ilc;
    ilc.law = LearningLawKind::kNormOptimal;
    ilc.divergence.enabled = false;
    StatusOr<IlcController> controller = IlcController::Create(
        path_.joints, times, model_.lower_limits(), model_.upper_limits(), ilc);
    ASSERT_TRUE(controller.ok());
    DriftPredictionOptions options;
    options.gain = gain;
    DriftPredictor predictor(model_, DriftTestFlangeFromCamera(), options);
    double final_rotation = 0.0;
    for (int run = 1; run <= 20; ++run) {
      const std::vector<JointVector> joints = controller->command();
      const auto observations = Observe(joints, Mount(run, rate));
      final_rotation = 0.0;
      for (const CameraDeviation& o : observations) {
        final_rotation = std::max(final_rotation, RotationAngle(o.current_from_reference.linear()));
      }
      const auto predicted = *predictor.Predict(run, path_.joints, observations, joints);
      const StatusOr<JointErrors> errors =
          estimator.Estimate(path_.joints, predicted, run, &joints);
      ASSERT_TRUE(errors.ok());
      controller->Update(*errors);
    }
    const double expected = (gain == 0.0 ? 1.25 : 0.25) * 2e-3;
    EXPECT_NEAR(final_rotation, expected, 0.02 * expected) << "prediction gain " << gain;
  }
}

TEST(DriftPredictionOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<DriftPredictionOptions>({
      {[](auto& o) { o.gain = -1.0; }, "drift prediction gain must be in [0, 2], got -1"},
      {[](auto& o) { o.gain = 1e300; }, "drift prediction gain must be in [0, 2], got 1e+300"},
      {[](auto& o) { o.gain = std::numeric_limits<double>::infinity(); },
       "drift prediction gain must be in [0, 2], got inf"},
      {[](auto& o) { o.run_smoothing = 0.0; },
       "drift prediction run_smoothing must be in (0, 1], got 0"},
      {[](auto& o) { o.waypoint_sigma = 0.0; },
       "drift prediction waypoint_sigma must be in (0, 1000] waypoints, got 0"},
  });
  DriftPredictionOptions invalid;
  invalid.run_smoothing = 2.0;
  EXPECT_THROW(DriftPredictor(Irb120Model(), DriftTestFlangeFromCamera(), invalid),
               ContractViolation);
}

}  // namespace
}  // namespace vilc
