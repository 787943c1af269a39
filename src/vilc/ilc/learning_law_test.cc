#include "vilc/ilc/learning_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <random>

#include "vilc/ilc/controller.h"
#include "vilc/ilc/q_filter.h"
#include "vilc/robot/options_testing.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

constexpr int kWaypoints = 23;
constexpr int kJoints = 6;

LawInput MakeInput(const Eigen::MatrixXd& error, const Eigen::MatrixXd& correction, double dt) {
  LawInput input;
  input.error = error;
  input.correction = correction;
  input.usable.assign(static_cast<size_t>(error.rows()), true);
  input.dt = Eigen::VectorXd::Constant(error.rows(), dt);
  return input;
}

// The plant of acceptance 1: every waypoint is realised with the constant
// joint offset b, observed by a sensor with Gaussian noise sigma per joint,
// e_j = u_j + b - q_gt + v. Runs the law directly (no safety limits) and
// returns the true error RMS (without the noise) of runs 1..runs.
std::vector<double> RunOffsetPlant(const std::string& name, int runs, double sigma,
                                   uint64_t seed = 7) {
  LearningLawOptions options;
  std::unique_ptr<LearningLaw> law =
      std::move(MakeLearningLaw(ParseLearningLaw(name).value(), options)).value();
  Eigen::VectorXd b(kJoints);
  b << 0.05, -0.03, 0.04, 0.08, -0.06, 0.07;
  Eigen::MatrixXd correction = Eigen::MatrixXd::Zero(kWaypoints, kJoints);  // c_1 = 0
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sigma > 0.0 ? sigma : 1.0);
  std::vector<double> rms;
  for (int j = 1; j <= runs; ++j) {
    const Eigen::MatrixXd true_error = correction.rowwise() + b.transpose();
    rms.push_back(std::sqrt(true_error.squaredNorm() / kWaypoints));
    Eigen::MatrixXd measured = true_error;
    if (sigma > 0.0) {
      measured = measured.unaryExpr([&](double x) { return x + normal(rng); });
    }
    LawInput input = MakeInput(measured, correction, 0.4);
    if (sigma > 0.0) {
      input.covariance.assign(
          kWaypoints, Eigen::MatrixXd(Eigen::MatrixXd::Identity(kJoints, kJoints) * sigma * sigma));
    }
    correction += law->Update(input);
  }
  return rms;
}

// Acceptance 1: with a perfect sensor every law shrinks the error in every
// run (until it reaches the rounding floor).
TEST(LearningLaw, EveryLawShrinksAConstantOffsetEveryRun) {
  for (const std::string& name : LearningLawNames()) {
    const std::vector<double> rms = RunOffsetPlant(name, 120, 0.0);
    int runs_to_1e9 = -1;
    // The predictive law's drift state makes it overshoot by a little once
    // the error is 1e-8 of the start: its rate estimate is the last
    // residual's (second-order dynamics in the run domain).
    const double floor = name == "predictive" ? 1e-7 * rms[0] : 1e-13;
    for (size_t j = 1; j < rms.size(); ++j) {
      if (rms[j - 1] > floor) {
        EXPECT_LT(rms[j], rms[j - 1]) << name << " run " << j + 1;
      }
      if (runs_to_1e9 < 0 && rms[j] < 1e-9 * rms[0]) {
        runs_to_1e9 = static_cast<int>(j) + 1;
      }
    }
    EXPECT_LT(rms.back(), 1e-9 * rms.front()) << name;
    std::cout << name << ": run 2 / run 1 = " << rms[1] / rms[0]
              << ", first run below 1e-9 of the initial error: " << runs_to_1e9 << "\n";
  }
}

// Acceptance 1: the thesis law's measured rate equals the one derived from
// its recursion (docs/method.md M43a): e_{j+1} = (1 - alpha kp) e_j -
// (1 - alpha) kp e_{j-1}, asymptotic rate the larger root of
// z^2 - 0.85 z + 0.05 = 0, i.e. (0.85 + sqrt(0.5225)) / 2.
TEST(LearningLaw, ThesisLawRateEqualsTheDerivedRate) {
  const double derived = (0.85 + std::sqrt(0.85 * 0.85 - 4.0 * 0.05)) / 2.0;
  EXPECT_NEAR(ThesisLawRate(0.2, 0.75), derived, 1e-15);
  EXPECT_NEAR(derived, 0.786421, 1e-6);
  const std::vector<double> rms = RunOffsetPlant("thesis", 40, 0.0);
  // The whole sequence follows the recursion from e_1 = b, e_2 = 0.85 b.
  std::vector<double> predicted = {rms[0], 0.85 * rms[0]};
  for (size_t j = 2; j < rms.size(); ++j) {
    predicted.push_back(0.85 * predicted[j - 1] - 0.05 * predicted[j - 2]);
  }
  for (size_t j = 0; j < rms.size(); ++j) {
    EXPECT_NEAR(rms[j] / predicted[j], 1.0, 1e-12) << "run " << j + 1;
  }
  const double measured = rms[39] / rms[38];
  EXPECT_NEAR(measured, derived, 1e-12);
  std::cout << "thesis law: measured rate " << measured << ", derived " << derived << "\n";
  // Stability bound of the recursion for alpha = 0.75: 0 < l < 4.
  EXPECT_LT(ThesisLawRate(3.99, 0.75), 1.0);
  EXPECT_GT(ThesisLawRate(4.01, 0.75), 1.0);
}

// Acceptance 1: steady-state true error against the measurement noise.
// Integrating noise with gain g leaves sqrt(g / (2 - g)) sigma (for alpha =
// 1); the adaptive law's gain falls to the noise floor and averages it down.
TEST(LearningLaw, SteadyStateErrorUnderMeasurementNoise) {
  for (const double sigma : {1e-4, 1e-3}) {
    for (const std::string& name : LearningLawNames()) {
      const std::vector<double> rms = RunOffsetPlant(name, 400, sigma);
      double sum_sq = 0.0;
      for (size_t j = 200; j < rms.size(); ++j) {
        sum_sq += rms[j] * rms[j];
      }
      // Per joint and waypoint: the RMS over 6 joints divided by sqrt(6).
      const double ratio = std::sqrt(sum_sq / 200.0 / kJoints) / sigma;
      std::cout << name << ": sigma " << sigma << " rad, steady-state error / sigma = " << ratio
                << "\n";
      if (name == "norm-optimal") {
        // g = 1 / (1 + 0.25) = 0.8: sqrt(0.8 / 1.2) = 0.816.
        EXPECT_NEAR(ratio, std::sqrt(0.8 / 1.2), 0.08);
      } else if (name == "thesis") {
        EXPECT_LT(ratio, 0.6);
      } else if (name == "predictive") {
        // A drift state pays for following a ramp with noise: the filter
        // assumes a measurement error of at least 5e-4 rad and a drift rate
        // that changes by 2e-4 rad per run, a tracking index of 0.4 or less,
        // which leaves about the noise of a gain-0.8 law.
        EXPECT_LT(ratio, 1.0);
        EXPECT_GT(ratio, 0.5);
      } else {
        // Below the thesis law's sqrt(0.2 / 1.8) ~ 0.33 (its alpha filter
        // lowers that slightly) once the process noise is small against sigma.
        EXPECT_LT(ratio, sigma >= 1e-3 ? 0.1 : 0.3);
      }
    }
  }
}

// The derivative term of eq. 3.21 on a hand-computed ramp: e[i] = i * s for
// one joint, dt = 0.5 s: du[i] = kp i s + kd s / 0.5 for i >= 1, kp 0 s at i = 0.
TEST(LearningLaw, ThesisDerivativeAlongTheTrajectory) {
  LearningLawOptions options;
  options.thesis.alpha = 1.0;
  auto law = std::move(MakeLearningLaw(LearningLawKind::kThesis, options)).value();
  Eigen::MatrixXd error = Eigen::MatrixXd::Zero(4, 1);
  error << 0.0, 0.1, 0.2, 0.3;
  const Eigen::MatrixXd delta = law->Update(MakeInput(error, Eigen::MatrixXd::Zero(4, 1), 0.5));
  Eigen::MatrixXd expected(4, 1);
  expected << 0.0, -(0.02 + 0.0004), -(0.04 + 0.0004), -(0.06 + 0.0004);
  EXPECT_MATRIX_NEAR(delta, expected, 1e-15);
}

// M49 with a plant model, against the closed form evaluated independently.
TEST(LearningLaw, NormOptimalLiftedSolution) {
  LearningLawOptions options;
  options.norm_optimal.error_weight = 2.0;
  options.norm_optimal.correction_weight = 0.1;
  options.norm_optimal.change_weight = 0.5;
  Eigen::MatrixXd P(4, 4);  // 2 waypoints x 2 joints, waypoint-major
  P << 1.0, 0.1, 0.0, 0.0,  //
      0.0, 0.9, 0.0, 0.0,   //
      0.2, 0.0, 1.0, 0.0,   //
      0.0, 0.0, 0.05, 1.1;
  options.norm_optimal.plant = P;
  auto law = std::move(MakeLearningLaw(LearningLawKind::kNormOptimal, options)).value();
  Eigen::MatrixXd error(2, 2);
  error << 0.1, -0.2, 0.3, 0.05;
  Eigen::MatrixXd correction(2, 2);
  correction << 0.01, 0.0, -0.02, 0.03;
  const Eigen::MatrixXd delta = law->Update(MakeInput(error, correction, 1.0));
  Eigen::Vector4d e(0.1, -0.2, 0.3, 0.05);
  Eigen::Vector4d c(0.01, 0.0, -0.02, 0.03);
  const Eigen::Matrix4d M = 2.0 * P.transpose() * P + 0.6 * Eigen::Matrix4d::Identity();
  const Eigen::Vector4d expected = -M.inverse() * (2.0 * P.transpose() * e + 0.1 * c);
  EXPECT_NEAR(delta(0, 0), expected[0], 1e-14);
  EXPECT_NEAR(delta(0, 1), expected[1], 1e-14);
  EXPECT_NEAR(delta(1, 0), expected[2], 1e-14);
  EXPECT_NEAR(delta(1, 1), expected[3], 1e-14);
}

// The adaptive gain is large far above the noise and shrinks towards it:
// the first update cancels nearly all of the error, later ones average.
TEST(LearningLaw, AdaptiveGainShrinksToTheNoiseFloor) {
  LearningLawOptions options;
  options.adaptive.process_noise_std = 0.0;
  auto law = std::move(MakeLearningLaw(LearningLawKind::kAdaptive, options)).value();
  const double sigma = 1e-3;
  Eigen::MatrixXd correction = Eigen::MatrixXd::Zero(1, 1);
  std::vector<double> gains;
  for (int j = 0; j < 5; ++j) {
    Eigen::MatrixXd error = Eigen::MatrixXd::Constant(1, 1, 0.1) + correction;
    LawInput input = MakeInput(error, correction, 1.0);
    input.covariance = {Eigen::MatrixXd::Constant(1, 1, sigma * sigma)};
    const Eigen::MatrixXd delta = law->Update(input);
    gains.push_back(-delta(0, 0) / error(0, 0));
    correction += delta;
  }
  // Kalman gains of a constant with prior 0.25 rad^2 and R = 1e-6:
  // K_1 = 0.25 / (0.25 + 1e-6), then ~1/2, 1/3, 1/4 ... of the innovations.
  EXPECT_NEAR(gains[0], 0.25 / (0.25 + 1e-6 + 1e-16), 1e-9);
  EXPECT_GT(gains[0], 0.99);
  EXPECT_LT(std::abs(correction(0, 0) + 0.1), 1e-5);
}

// A disturbance that drifts by r per run, d_j = b + r (j - 1), seen by a
// perfect sensor (plant P = I). The norm-optimal law with gain g lags it by
// r / g for ever (e_{j+1} = (1 - g) e_j + r); the predictive law estimates the
// rate and cancels the drift (a type-2 loop in the run domain).
TEST(LearningLaw, PredictiveLawCancelsASteadyDrift) {
  const double r = 1e-3;  // rad per run: the thesis mount's creep at run 10 is 1.5e-3
  Eigen::VectorXd b(kJoints);
  b << 0.05, -0.03, 0.04, 0.08, -0.06, 0.07;
  const Eigen::VectorXd rate = Eigen::VectorXd::LinSpaced(kJoints, -r, r);
  std::map<std::string, double> final_error;
  for (const std::string name : {"norm-optimal", "adaptive", "predictive"}) {
    LearningLawOptions options;
    std::unique_ptr<LearningLaw> law =
        std::move(MakeLearningLaw(ParseLearningLaw(name).value(), options)).value();
    Eigen::MatrixXd correction = Eigen::MatrixXd::Zero(kWaypoints, kJoints);
    Eigen::MatrixXd error;
    for (int j = 1; j <= 40; ++j) {
      const Eigen::VectorXd d = b + rate * (j - 1);
      error = correction.rowwise() + d.transpose();
      correction += law->Update(MakeInput(error, correction, 0.4));
    }
    final_error[name] = error.cwiseAbs().maxCoeff();
  }
  std::cout << "ramp of 1e-3 rad/run, largest error at run 40: norm-optimal "
            << final_error["norm-optimal"] << ", adaptive " << final_error["adaptive"]
            << ", predictive " << final_error["predictive"] << " rad\n";
  EXPECT_NEAR(final_error["norm-optimal"], r / 0.8, 1e-9);  // r / g, g = 1 / 1.25
  EXPECT_GT(final_error["adaptive"], 0.1 * r);
  EXPECT_LT(final_error["predictive"], 1e-3 * r);
}

// Logarithmic creep of the thesis mount (sim/robot_truth.h), d_j = b (1 + c
// ln(1 + j / tau)) with c = 0.26, tau = 10 runs, measured with 2e-4 rad of
// noise: the predictive law follows it more closely than a law without a
// drift state from run 5 on.
TEST(LearningLaw, PredictiveLawFollowsLogarithmicCreep) {
  Eigen::VectorXd b(kJoints);
  b << 0.05, -0.03, 0.04, 0.08, -0.06, 0.07;
  const double sigma = 2e-4;
  std::map<std::string, double> late_rms;
  for (const std::string name : {"norm-optimal", "adaptive", "predictive"}) {
    LearningLawOptions options;
    std::unique_ptr<LearningLaw> law =
        std::move(MakeLearningLaw(ParseLearningLaw(name).value(), options)).value();
    std::mt19937_64 rng(11);
    std::normal_distribution<double> normal(0.0, sigma);
    Eigen::MatrixXd correction = Eigen::MatrixXd::Zero(kWaypoints, kJoints);
    double sum_sq = 0.0;
    for (int j = 1; j <= 15; ++j) {
      const Eigen::VectorXd d = b * (1.0 + 0.26 * std::log(1.0 + j / 10.0));
      const Eigen::MatrixXd error = correction.rowwise() + d.transpose();
      if (j >= 5) {
        sum_sq += error.squaredNorm() / error.size();
      }
      const Eigen::MatrixXd measured = error.unaryExpr([&](double x) { return x + normal(rng); });
      LawInput input = MakeInput(measured, correction, 0.4);
      input.covariance.assign(
          kWaypoints, Eigen::MatrixXd(Eigen::MatrixXd::Identity(kJoints, kJoints) * sigma * sigma));
      correction += law->Update(input);
    }
    late_rms[name] = std::sqrt(sum_sq / 11.0);
  }
  std::cout << "log creep, RMS error of runs 5-15: norm-optimal " << late_rms["norm-optimal"]
            << ", adaptive " << late_rms["adaptive"] << ", predictive " << late_rms["predictive"]
            << " rad\n";
  EXPECT_LT(late_rms["predictive"], 0.5 * late_rms["norm-optimal"]);
  EXPECT_LT(late_rms["predictive"], 0.5 * late_rms["adaptive"]);
}

TEST(LearningLaw, UnknownNameAndInvalidOptions) {
  LearningLawOptions options;
  EXPECT_EQ(ParseLearningLaw("pid").status().message(),
            "unknown learning law 'pid' (thesis, norm-optimal, adaptive, predictive)");
  options.thesis.alpha = 1.5;
  auto law = MakeLearningLaw(LearningLawKind::kThesis, options);
  ASSERT_FALSE(law.ok());
  EXPECT_NE(law.status().message().find("alpha"), std::string::npos);
  options.thesis.alpha = 0.75;
  options.predictive.max_gain = 1.5;
  law = MakeLearningLaw(LearningLawKind::kPredictive, options);
  ASSERT_FALSE(law.ok());
  EXPECT_NE(law.status().message().find("max_gain"), std::string::npos);
  options.predictive.max_gain = 1.0;
  options.predictive.rate_noise_std = std::nan("");
  EXPECT_FALSE(MakeLearningLaw(LearningLawKind::kPredictive, options).ok());
}

// The names are those of the configuration files, and parse back.
TEST(LearningLaw, NamesParseBackToTheirLaw) {
  EXPECT_EQ(LearningLawNames(),
            (std::vector<std::string>{"thesis", "norm-optimal", "adaptive", "predictive"}));
  for (LearningLawKind law : LearningLaws()) {
    StatusOr<LearningLawKind> back = ParseLearningLaw(LearningLawName(law));
    ASSERT_TRUE(back.ok()) << LearningLawName(law);
    EXPECT_EQ(*back, law);
  }
  EXPECT_EQ(*ParseLearningLaw("norm-optimal"), LearningLawKind::kNormOptimal);
  EXPECT_FALSE(ParseLearningLaw("Thesis").ok());
}

// Zero phase: a symmetric kernel leaves constants and (in the interior)
// straight lines unchanged and filters an impulse into a symmetric bump.
using testing::ExpectValidateMessages;

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ThesisLawOptions, ValidateNamesTheBadField) {
  ExpectValidateMessages<ThesisLawOptions>({
      {[](auto& o) { o.kp = 0.0; }, "thesis law needs kp in (0, 1], got 0"},
      {[](auto& o) { o.kp = kInf; }, "thesis law needs kp in (0, 1], got inf"},
      {[](auto& o) { o.kd = -0.001; }, "thesis law needs kd in [0, 0.1] s, got -0.001"},
      {[](auto& o) { o.alpha = 1.5; }, "thesis law needs alpha in (0, 1], got 1.5"},
  });
}

TEST(NormOptimalLawOptions, ValidateNamesTheBadField) {
  ExpectValidateMessages<NormOptimalLawOptions>({
      {[](auto& o) { o.error_weight = 0.0; },
       "norm-optimal law needs error_weight in (0, 1000], got 0"},
      {[](auto& o) { o.correction_weight = -1.0; },
       "norm-optimal law needs correction_weight in [0, 1000], got -1"},
      {[](auto& o) { o.change_weight = std::nan(""); },
       "norm-optimal law needs change_weight in [0, 1000], got nan"},
      {[](auto& o) { o.change_weight = 1e6; },
       "norm-optimal law needs change_weight in [0, 1000], got 1000000"},
      {[](auto& o) { o.plant = Eigen::MatrixXd::Identity(2, 3); },
       "norm-optimal law needs a finite square plant model, got 2x3"},
  });
}

TEST(AdaptiveLawOptions, ValidateNamesTheBadField) {
  ExpectValidateMessages<AdaptiveLawOptions>({
      {[](auto& o) { o.initial_disturbance_std = 0.0; },
       "adaptive law needs initial_disturbance_std in (0, 10] rad, got 0"},
      {[](auto& o) { o.process_noise_std = -1e-5; },
       "adaptive law needs process_noise_std in [0, 1] rad per run, got -1e-05"},
      {[](auto& o) { o.default_measurement_std = kInf; },
       "adaptive law needs default_measurement_std in (0, 1] rad, got inf"},
      {[](auto& o) { o.min_measurement_std = 0.0; },
       "adaptive law needs min_measurement_std in (0, inf], got 0"},
      {[](auto& o) { o.max_gain = 1.25; }, "adaptive law needs max_gain in (0, 1], got 1.25"},
      {[](auto& o) { o.innovation_gate = -50.0; },
       "adaptive law needs innovation_gate in (0, inf], got -50"},
  });
  AdaptiveLawOptions no_gate;  // an infinite gate never inflates the covariance
  no_gate.innovation_gate = kInf;
  EXPECT_TRUE(no_gate.Validate().ok());
}

TEST(PredictiveLawOptions, ValidateNamesTheBadField) {
  ExpectValidateMessages<PredictiveLawOptions>({
      {[](auto& o) { o.initial_disturbance_std = -0.5; },
       "predictive law needs initial_disturbance_std in (0, 10] rad, got -0.5"},
      {[](auto& o) { o.initial_rate_std = 0.0; },
       "predictive law needs initial_rate_std in (0, 1] rad per run, got 0"},
      {[](auto& o) { o.process_noise_std = kInf; },
       "predictive law needs process_noise_std in [0, 1] rad per run, got inf"},
      {[](auto& o) { o.rate_noise_std = std::nan(""); },
       "predictive law needs rate_noise_std in [0, 1] rad per run, got nan"},
      {[](auto& o) { o.default_measurement_std = 0.0; },
       "predictive law needs default_measurement_std in (0, 1] rad, got 0"},
      {[](auto& o) { o.min_measurement_std = kInf; },
       "predictive law needs min_measurement_std in (0, 1] rad, got inf"},
      {[](auto& o) { o.covariance_scale = -1.0; },
       "predictive law needs covariance_scale in (0, 1000], got -1"},
      {[](auto& o) { o.max_gain = 0.0; }, "predictive law needs max_gain in (0, 1], got 0"},
      {[](auto& o) { o.innovation_gate = kInf; },
       "predictive law needs innovation_gate in (0, 1000000], got inf"},
  });
}

// The parent names the law's field before the law's own message.
TEST(LearningLawOptions, ValidateNamesThePathOfTheBadField) {
  ExpectValidateMessages<LearningLawOptions>({
      {[](auto& o) { o.thesis.kd = -1.0; }, "thesis: thesis law needs kd in [0, 0.1] s, got -1"},
      {[](auto& o) { o.norm_optimal.change_weight = -0.25; },
       "norm_optimal: norm-optimal law needs change_weight in [0, 1000], got -0.25"},
      {[](auto& o) { o.adaptive.max_gain = 2.0; },
       "adaptive: adaptive law needs max_gain in (0, 1], got 2"},
      {[](auto& o) { o.predictive.covariance_scale = 0.0; },
       "predictive: predictive law needs covariance_scale in (0, 1000], got 0"},
  });
}

TEST(QFilterOptions, ValidateNamesTheBadField) {
  ExpectValidateMessages<QFilterOptions>({
      {[](auto& o) { o.sigma = 0.0; }, "Q-filter needs sigma in (0, 1000] waypoints, got 0"},
      {[](auto& o) { o.sigma = kInf; }, "Q-filter needs sigma in (0, 1000] waypoints, got inf"},
      {[](auto& o) { o.radius = -1; }, "Q-filter needs radius in [0, 10000] waypoints, got -1"},
  });
  QFilterOptions invalid;
  invalid.enabled = true;
  invalid.radius = -2;
  EXPECT_THROW(ApplyQFilter(invalid, Eigen::MatrixXd::Zero(3, 2)), ContractViolation);
}

TEST(QFilter, ZeroPhaseGaussian) {
  QFilterOptions options;
  options.enabled = true;
  options.sigma = 1.5;
  Eigen::MatrixXd ramp(15, 2);
  for (int i = 0; i < 15; ++i) {
    ramp(i, 0) = 1.0;
    ramp(i, 1) = 0.1 * i;
  }
  const Eigen::MatrixXd out = ApplyQFilter(options, ramp);
  EXPECT_MATRIX_NEAR(out.col(0), ramp.col(0), 1e-15);
  EXPECT_MATRIX_NEAR(out.col(1).segment(5, 5), ramp.col(1).segment(5, 5), 1e-14);
  Eigen::MatrixXd impulse = Eigen::MatrixXd::Zero(31, 1);
  impulse(15, 0) = 1.0;
  const Eigen::MatrixXd bump = ApplyQFilter(options, impulse);
  for (int k = 1; k <= 5; ++k) {
    EXPECT_NEAR(bump(15 - k, 0), bump(15 + k, 0), 1e-15);
    EXPECT_LT(bump(15 + k, 0), bump(15 + k - 1, 0));
  }
  EXPECT_NEAR(bump.sum(), 1.0, 1e-12);
  options.enabled = false;
  EXPECT_MATRIX_NEAR(ApplyQFilter(options, impulse), impulse, 0.0);
}

}  // namespace
}  // namespace vilc
