#include "vilc/ilc/learning_law.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>

#include "vilc/util/status_path.h"

namespace vilc {
namespace {

Status CheckSizes(const LawInput& input) {
  const Eigen::Index rows = input.error.rows();
  if (rows == 0 || input.correction.rows() != rows ||
      input.correction.cols() != input.error.cols() ||
      static_cast<Eigen::Index>(input.usable.size()) != rows || input.dt.size() != rows ||
      (!input.covariance.empty() && static_cast<Eigen::Index>(input.covariance.size()) != rows)) {
    return InvalidArgument("learning law input sizes do not match");
  }
  return Status::Ok();
}

// The measurement covariance of waypoint i for the Kalman laws: the
// odometry's joint covariance times scale^2 where it is given (default_std^2 I
// otherwise), plus the floor min_std^2 I.
Eigen::MatrixXd MeasurementCovariance(const LawInput& input, Eigen::Index i, Eigen::Index n,
                                      double default_std, double scale, double min_std) {
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(n, n) * std::pow(default_std, 2);
  if (!input.covariance.empty() && input.covariance[i] && input.covariance[i]->rows() == n &&
      input.covariance[i]->allFinite()) {
    R = std::pow(scale, 2) * *input.covariance[i];
  }
  R.diagonal().array() += std::pow(min_std, 2);
  return R;
}

// The factor (<= 1) that caps the largest singular value of `gain` at max_gain.
double GainCapFactor(const Eigen::MatrixXd& gain, double max_gain) {
  const double largest = Eigen::JacobiSVD<Eigen::MatrixXd>(gain).singularValues()(0);
  return largest > max_gain ? max_gain / largest : 1.0;
}

// Thesis 3.21-3.22 (M41-M42).
class ThesisLaw final : public LearningLaw {
 public:
  explicit ThesisLaw(ThesisLawOptions options) : options_(options) {}
  std::string name() const override { return "thesis"; }

  Eigen::MatrixXd Update(const LawInput& input) override {
    VILC_CHECK(CheckSizes(input).ok(), "thesis law: input sizes do not match");
    const Eigen::Index count = input.error.rows();
    Eigen::MatrixXd du = options_.kp * input.error;
    // Backward difference along the trajectory; 0 at i = 0 (e[-1] := e[0]) and
    // next to a waypoint without an estimate.
    for (Eigen::Index i = 1; i < count; ++i) {
      if (input.usable[i] && input.usable[i - 1]) {
        du.row(i) += options_.kd * (input.error.row(i) - input.error.row(i - 1)) / input.dt[i];
      }
    }
    du *= gain_scale_;
    if (previous_.rows() != du.rows() || previous_.cols() != du.cols()) {
      previous_ = Eigen::MatrixXd::Zero(du.rows(), du.cols());  // du_0 := 0
    }
    Eigen::MatrixXd delta = -(options_.alpha * du + (1.0 - options_.alpha) * previous_);
    previous_ = du;
    return delta;
  }
  void ScaleGain(double factor) override { gain_scale_ *= factor; }
  void Reset() override { previous_.resize(0, 0); }

 private:
  ThesisLawOptions options_;
  double gain_scale_ = 1.0;
  Eigen::MatrixXd previous_;  // du_{j-1}
};

// Thesis 2.20-2.21 in the form M49.
class NormOptimalLaw final : public LearningLaw {
 public:
  explicit NormOptimalLaw(NormOptimalLawOptions options) : options_(std::move(options)) {}
  std::string name() const override { return "norm-optimal"; }

  Eigen::MatrixXd Update(const LawInput& input) override {
    VILC_CHECK(CheckSizes(input).ok(), "norm-optimal law: input sizes do not match");
    const Eigen::Index count = input.error.rows();
    const Eigen::Index n = input.error.cols();
    const double we = options_.error_weight;
    const double wc = options_.correction_weight;
    const double wdu = options_.change_weight;
    if (options_.plant.size() == 0) {
      // P = I: every waypoint and joint decouples.
      return -gain_scale_ * (we * input.error + wc * input.correction) / (we + wc + wdu);
    }
    VILC_CHECK(options_.plant.rows() == count * n && options_.plant.cols() == count * n,
               "norm-optimal law: plant model is {}x{} for {} waypoints of {} joints",
               options_.plant.rows(), options_.plant.cols(), count, n);
    if (!factor_) {
      const Eigen::MatrixXd& P = options_.plant;
      Eigen::MatrixXd M = we * P.transpose() * P;
      M.diagonal().array() += wc + wdu;
      factor_.emplace(M);
    }
    // Lifted vectors, waypoint-major: index i * n + k.
    const Eigen::MatrixXd e_rows = input.error.transpose();
    const Eigen::MatrixXd c_rows = input.correction.transpose();
    const Eigen::VectorXd e = Eigen::Map<const Eigen::VectorXd>(e_rows.data(), count * n);
    const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(c_rows.data(), count * n);
    const Eigen::VectorXd rhs = we * options_.plant.transpose() * e + wc * c;
    const Eigen::VectorXd du = -gain_scale_ * factor_->solve(rhs);
    return Eigen::Map<const Eigen::MatrixXd>(du.data(), n, count).transpose();
  }
  void ScaleGain(double factor) override { gain_scale_ *= factor; }
  void Reset() override {}

 private:
  NormOptimalLawOptions options_;
  double gain_scale_ = 1.0;
  std::optional<Eigen::LDLT<Eigen::MatrixXd>> factor_;
};

// A Kalman filter per waypoint on the repeating joint disturbance d, with
// the plant y = u + d (P = I, M44) and the measurement z = e_j - c_j = d + v,
// v ~ N(0, R) with R the joint covariance of the waypoint (M49a-M49c):
//   predict:  S_j^- = S_{j-1} + s_q^2 I (+ nu nu^T if nu^T (S_j^- + R)^-1 nu > gate)
//   gain:     K_j = S_j^- (S_j^- + R)^-1            (capped at max_gain)
//   update:   d^_j = d^_{j-1} + K_j (z_j - d^_{j-1}),
//             S_j = (I - K_j) S_j^- (I - K_j)^T + K_j R K_j^T   (Joseph form)
//   command:  c_{j+1} = -d^_j, i.e. delta = -d^_j - c_j.
class AdaptiveLaw final : public LearningLaw {
 public:
  explicit AdaptiveLaw(AdaptiveLawOptions options) : options_(options) {}
  std::string name() const override { return "adaptive"; }

  Eigen::MatrixXd Update(const LawInput& input) override {
    VILC_CHECK(CheckSizes(input).ok(), "adaptive law: input sizes do not match");
    const Eigen::Index count = input.error.rows();
    const Eigen::Index n = input.error.cols();
    if (estimate_.rows() != count || estimate_.cols() != n) {
      estimate_ = Eigen::MatrixXd::Zero(count, n);
      covariance_.assign(
          count, Eigen::MatrixXd::Identity(n, n) * std::pow(options_.initial_disturbance_std, 2));
      reseed_ = false;
    }
    if (reseed_) {
      // After a rollback: the disturbance estimate that the current command
      // cancels, with the full prior uncertainty.
      estimate_ = -input.correction;
      for (Eigen::MatrixXd& s : covariance_) {
        s = Eigen::MatrixXd::Identity(n, n) * std::pow(options_.initial_disturbance_std, 2);
      }
      reseed_ = false;
    }
    const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n);
    for (Eigen::Index i = 0; i < count; ++i) {
      if (!input.usable[i]) {
        continue;
      }
      const Eigen::MatrixXd R = MeasurementCovariance(input, i, n, options_.default_measurement_std,
                                                      1.0, options_.min_measurement_std);
      Eigen::MatrixXd& S = covariance_[i];
      S.diagonal().array() += std::pow(options_.process_noise_std, 2);
      const Eigen::VectorXd z = (input.error.row(i) - input.correction.row(i)).transpose();
      const Eigen::VectorXd innovation = z - estimate_.row(i).transpose();
      // Innovation gate: an innovation far outside S + R says the estimate is
      // not yet at the noise floor (or the plant is not the identity): make
      // room for it, S += nu nu^T, which keeps the gain near 1 for it.
      if (innovation.dot((S + R).ldlt().solve(innovation)) > options_.innovation_gate) {
        S += innovation * innovation.transpose();
      }
      // K = S (S + R)^-1 = ((S + R)^-T S^T)^T with S, R symmetric.
      Eigen::MatrixXd K = (S + R).ldlt().solve(S).transpose();
      K *= GainCapFactor(K, options_.max_gain) * gain_scale_;
      estimate_.row(i) += (K * innovation).transpose();
      const Eigen::MatrixXd A = identity - K;
      S = A * S * A.transpose() + K * R * K.transpose();
    }
    Eigen::MatrixXd delta = -estimate_ - input.correction;
    for (Eigen::Index i = 0; i < count; ++i) {
      if (!input.usable[i]) {
        delta.row(i).setZero();
      }
    }
    return delta;
  }
  void ScaleGain(double factor) override { gain_scale_ *= factor; }
  void Reset() override { reseed_ = true; }

 private:
  AdaptiveLawOptions options_;
  double gain_scale_ = 1.0;
  bool reseed_ = false;
  Eigen::MatrixXd estimate_;                 // d^ per waypoint (N x n)
  std::vector<Eigen::MatrixXd> covariance_;  // S per waypoint (n x n)
};

// The adaptive law's filter with the disturbance's change per run as a
// second state (M49d-M49f). Per waypoint, x = [d; r] (2n), the plant y = u + d
// and the measurement z_j = e_j - c_j = H x_j + v, H = [I 0]:
//   run model:  x_{j+1} = F x_j + w,  F = [I I; 0 I],  w ~ N(0, diag(s_q^2 I, s_r^2 I))
//   update:     nu = z_j - H x^-,  K = P^- H^T (H P^- H^T + R)^-1,  x = x^- + K nu
//               (the gate inflates the disturbance block, P^-_dd += nu nu^T, when
//               nu^T (H P^- H^T + R)^-1 nu > gate: a jump, not a drift)
//   predict:    x^-_{j+1} = F x_j,  P^-_{j+1} = F P_j F^T + Q
//   command:    c_{j+1} = -H x^-_{j+1} = -(d^_j + r^_j).
class PredictiveLaw final : public LearningLaw {
 public:
  explicit PredictiveLaw(PredictiveLawOptions options) : options_(options) {}
  std::string name() const override { return "predictive"; }

  Eigen::MatrixXd Update(const LawInput& input) override {
    VILC_CHECK(CheckSizes(input).ok(), "predictive law: input sizes do not match");
    const Eigen::Index count = input.error.rows();
    const Eigen::Index n = input.error.cols();
    if (state_.rows() != count || state_.cols() != 2 * n) {
      Initialise(count, n, Eigen::MatrixXd::Zero(count, n));
    } else if (reseed_) {
      // After a rollback: the disturbance the current command cancels, no drift.
      Initialise(count, n, -input.correction);
    }
    Eigen::MatrixXd delta = Eigen::MatrixXd::Zero(count, n);
    for (Eigen::Index i = 0; i < count; ++i) {
      if (input.usable[i]) {
        const Eigen::VectorXd z = (input.error.row(i) - input.correction.row(i)).transpose();
        Correct(z,
                MeasurementCovariance(input, i, n, options_.default_measurement_std,
                                      options_.covariance_scale, options_.min_measurement_std),
                i);
      }
      Predict(i, n);
      if (input.usable[i]) {
        delta.row(i) = -state_.row(i).head(n) - input.correction.row(i);
      }
    }
    return delta;
  }
  void ScaleGain(double factor) override { gain_scale_ *= factor; }
  void Reset() override { reseed_ = true; }

 private:
  void Initialise(Eigen::Index count, Eigen::Index n, const Eigen::MatrixXd& disturbance) {
    state_ = Eigen::MatrixXd::Zero(count, 2 * n);
    state_.leftCols(n) = disturbance;
    Eigen::VectorXd prior(2 * n);
    prior << Eigen::VectorXd::Constant(n, std::pow(options_.initial_disturbance_std, 2)),
        Eigen::VectorXd::Constant(n, std::pow(options_.initial_rate_std, 2));
    covariance_.assign(count, Eigen::MatrixXd(prior.asDiagonal()));
    reseed_ = false;
  }

  // The measurement update of waypoint i with z = H x + v, v ~ N(0, R).
  void Correct(const Eigen::VectorXd& z, const Eigen::MatrixXd& R, Eigen::Index i) {
    const Eigen::Index n = z.size();
    Eigen::MatrixXd& P = covariance_[i];
    const Eigen::VectorXd innovation = z - state_.row(i).head(n).transpose();
    if (innovation.dot((P.topLeftCorner(n, n) + R).ldlt().solve(innovation)) >
        options_.innovation_gate) {
      P.topLeftCorner(n, n) += innovation * innovation.transpose();
    }
    // K = P H^T (H P H^T + R)^-1, with P H^T = P.leftCols(n) and H P H^T = P_dd.
    Eigen::MatrixXd K =
        (P.topLeftCorner(n, n) + R).ldlt().solve(P.leftCols(n).transpose()).transpose();
    K *= GainCapFactor(K.topRows(n), options_.max_gain) * gain_scale_;
    state_.row(i) += (K * innovation).transpose();
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2 * n, 2 * n);
    A.leftCols(n) -= K;  // I - K H
    P = A * P * A.transpose() + K * R * K.transpose();
  }

  // x = F x, P = F P F^T + Q with F = [I I; 0 I].
  void Predict(Eigen::Index i, Eigen::Index n) {
    state_.row(i).head(n) += state_.row(i).tail(n);
    Eigen::MatrixXd F = Eigen::MatrixXd::Identity(2 * n, 2 * n);
    F.topRightCorner(n, n).setIdentity();
    Eigen::MatrixXd& P = covariance_[i];
    P = F * P * F.transpose();
    P.diagonal().head(n).array() += std::pow(options_.process_noise_std, 2);
    P.diagonal().tail(n).array() += std::pow(options_.rate_noise_std, 2);
  }

  PredictiveLawOptions options_;
  double gain_scale_ = 1.0;
  bool reseed_ = false;
  Eigen::MatrixXd state_;  // [d^ r^] per waypoint, predicted for the next run (N x 2n)
  std::vector<Eigen::MatrixXd> covariance_;  // P^- per waypoint (2n x 2n)
};

}  // namespace

namespace {

// "<law> needs <field> in <range>, got <value>" when `value` is outside.
Status Need(const char* law, const char* field, double value, const ValueRange& range) {
  if (range.Contains(value)) {
    return Status::Ok();
  }
  return InvalidArgument("{} needs {} in {}, got {}", law, field, range.ToString(), value);
}

// A floor or gate that need only be > 0: infinity switches it off.
constexpr ValueRange kPositiveOrInfinite = PositiveRange(std::numeric_limits<double>::infinity());

}  // namespace

Status ThesisLawOptions::Validate() const {
  constexpr const char* kLaw = "thesis law";
  return FirstError({Need(kLaw, "kp", kp, kThesisKpRange), Need(kLaw, "kd", kd, kThesisKdRange),
                     Need(kLaw, "alpha", alpha, kThesisAlphaRange)});
}

Status NormOptimalLawOptions::Validate() const {
  constexpr const char* kLaw = "norm-optimal law";
  if (Status status =
          FirstError({Need(kLaw, "error_weight", error_weight, kErrorWeightRange),
                      Need(kLaw, "correction_weight", correction_weight, kPenaltyWeightRange),
                      Need(kLaw, "change_weight", change_weight, kPenaltyWeightRange)});
      !status.ok()) {
    return status;
  }
  if (plant.size() != 0 && (plant.rows() != plant.cols() || !plant.allFinite())) {
    return InvalidArgument("norm-optimal law needs a finite square plant model, got {}x{}",
                           plant.rows(), plant.cols());
  }
  return Status::Ok();
}

// min_measurement_std and innovation_gate need only be > 0 (an infinite
// floor or gate is accepted, as it always was).
Status AdaptiveLawOptions::Validate() const {
  constexpr const char* kLaw = "adaptive law";
  return FirstError(
      {Need(kLaw, "initial_disturbance_std", initial_disturbance_std, kDisturbanceStdRange),
       Need(kLaw, "process_noise_std", process_noise_std, kPerRunStdRange),
       Need(kLaw, "default_measurement_std", default_measurement_std, kMeasurementStdRange),
       Need(kLaw, "min_measurement_std", min_measurement_std, kPositiveOrInfinite),
       Need(kLaw, "max_gain", max_gain, kMaxGainRange),
       Need(kLaw, "innovation_gate", innovation_gate, kPositiveOrInfinite)});
}

Status PredictiveLawOptions::Validate() const {
  constexpr const char* kLaw = "predictive law";
  return FirstError(
      {Need(kLaw, "initial_disturbance_std", initial_disturbance_std, kDisturbanceStdRange),
       Need(kLaw, "initial_rate_std", initial_rate_std, kPositivePerRunStdRange),
       Need(kLaw, "process_noise_std", process_noise_std, kPerRunStdRange),
       Need(kLaw, "rate_noise_std", rate_noise_std, kPerRunStdRange),
       Need(kLaw, "default_measurement_std", default_measurement_std, kMeasurementStdRange),
       Need(kLaw, "min_measurement_std", min_measurement_std, kMeasurementStdRange),
       Need(kLaw, "covariance_scale", covariance_scale, kCovarianceScaleRange),
       Need(kLaw, "max_gain", max_gain, kMaxGainRange),
       Need(kLaw, "innovation_gate", innovation_gate, kInnovationGateRange)});
}

namespace {

// The law with validated options, or the options' error.
template <typename Law, typename Options>
StatusOr<std::unique_ptr<LearningLaw>> MakeValidLaw(const Options& options) {
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  return std::unique_ptr<LearningLaw>(std::make_unique<Law>(options));
}

}  // namespace

Status LearningLawOptions::Validate() const {
  return FirstError({WithPath(thesis.Validate(), "thesis: "),
                     WithPath(norm_optimal.Validate(), "norm_optimal: "),
                     WithPath(adaptive.Validate(), "adaptive: "),
                     WithPath(predictive.Validate(), "predictive: ")});
}

const char* LearningLawName(LearningLawKind law) {
  switch (law) {
    case LearningLawKind::kThesis:
      return "thesis";
    case LearningLawKind::kNormOptimal:
      return "norm-optimal";
    case LearningLawKind::kAdaptive:
      return "adaptive";
    case LearningLawKind::kPredictive:
      return "predictive";
  }
  return "unknown";
}

std::vector<LearningLawKind> LearningLaws() {
  return {LearningLawKind::kThesis, LearningLawKind::kNormOptimal, LearningLawKind::kAdaptive,
          LearningLawKind::kPredictive};
}

std::vector<std::string> LearningLawNames() {
  std::vector<std::string> names;
  for (LearningLawKind law : LearningLaws()) {
    names.emplace_back(LearningLawName(law));
  }
  return names;
}

StatusOr<LearningLawKind> ParseLearningLaw(const std::string& name) {
  std::string names;
  for (LearningLawKind law : LearningLaws()) {
    if (name == LearningLawName(law)) {
      return law;
    }
    names += std::string(names.empty() ? "" : ", ") + LearningLawName(law);
  }
  return InvalidArgument("unknown learning law '{}' ({})", name, names);
}

StatusOr<std::unique_ptr<LearningLaw>> MakeLearningLaw(LearningLawKind law,
                                                       const LearningLawOptions& options) {
  switch (law) {
    case LearningLawKind::kThesis:
      return MakeValidLaw<ThesisLaw>(options.thesis);
    case LearningLawKind::kNormOptimal:
      return MakeValidLaw<NormOptimalLaw>(options.norm_optimal);
    case LearningLawKind::kAdaptive:
      return MakeValidLaw<AdaptiveLaw>(options.adaptive);
    case LearningLawKind::kPredictive:
      return MakeValidLaw<PredictiveLaw>(options.predictive);
  }
  return InvalidArgument("unknown learning law {}", static_cast<int>(law));
}

double ThesisLawRate(double l, double alpha) {
  const double b = 1.0 - alpha * l;
  const double c = (1.0 - alpha) * l;
  const double discriminant = b * b - 4.0 * c;
  if (discriminant < 0.0) {
    return std::sqrt(c);  // complex pair: |z|^2 = c
  }
  const double root = std::sqrt(discriminant);
  return std::max(std::abs(0.5 * (b + root)), std::abs(0.5 * (b - root)));
}

}  // namespace vilc
