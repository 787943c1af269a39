#pragma once

// Learning laws: the change of the commanded waypoints for the next run from
// the joint errors of this run (docs/method.md §6). Signals along the
// trajectory are N x n matrices: row i is waypoint i, column k joint k.
// Errors are e_j = q_hat_j - q_gt (M40), so every law moves the command
// against the error. With the plant y = P u + d (M44) and P = I, a law with
// the lifted gain L gives e_{j+1} = (I - L) e_j.
//
//  - "thesis": PD-type law with the low-pass blend of the previous update
//    (thesis 3.21-3.22, M41-M42):
//      du_j[i] = Kp e_j[i] + Kd (e_j[i] - e_j[i-1]) / dt_i,   e_j[-1] := e_j[0]
//      u_{j+1} = u_j - (alpha du_j + (1 - alpha) du_{j-1})
//    Per mode the error follows e_{j+1} = (1 - alpha l) e_j - (1 - alpha) l e_{j-1},
//    l = kp + kd / dt_i; for a constant offset l = kp and the asymptotic rate is
//    the larger root of z^2 - (1 - alpha kp) z + (1 - alpha) kp (M43a).
//  - "norm-optimal": the lifted solution of thesis 2.20-2.21 (M48-M49),
//      du = -(P^T We P + Wc + Wdu)^-1 (P^T We e_j + Wc c_j),  c_j = u_j - u_1.
//  - "adaptive": a Kalman filter on the repeating disturbance d = e_j - c_j
//    per waypoint (M49a-M49c); its gain is large while the error is far above
//    the measurement noise (an innovation gate inflates the filter covariance
//    when the innovation is inconsistent with it) and shrinks as the estimate
//    averages the noise down.
//  - "predictive": the adaptive law's filter with a second state per waypoint,
//    the disturbance's change from one run to the next (a constant-velocity
//    model in the run domain, M49d-M49f). It commands the disturbance it
//    predicts for the next run, so a disturbance that drifts at a steady rate
//    (the creep of a flexible mount, thesis Fig. 4.9) is cancelled without the
//    lag of a law that only holds its last estimate (internal-model principle:
//    a ramp needs a double integrator in the run domain).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/util/range_check.h"
#include "vilc/util/status.h"

namespace vilc {

// One run's input to a law.
struct LawInput {
  Eigen::MatrixXd error;       // N x n, e_j (rows of unusable waypoints are 0)
  std::vector<bool> usable;    // N: the error row is an estimate
  Eigen::VectorXd dt;          // N: dt[i] = t_i - t_{i-1} (s); dt[0] is unused
  Eigen::MatrixXd correction;  // N x n, c_j = u_j - u_1 (the correction commanded in run j)
  // Joint-space measurement covariance per waypoint (n x n), or empty.
  std::vector<std::optional<Eigen::MatrixXd>> covariance;
};

class LearningLaw {
 public:
  virtual ~LearningLaw() = default;
  virtual std::string name() const = 0;
  // delta = u_{j+1} - u_j before the Q-filter and the safety projection (N x n).
  virtual Eigen::MatrixXd Update(const LawInput& input) = 0;
  // Multiplies the learning gain by `factor` in (0, 1] (after a rollback).
  virtual void ScaleGain(double factor) = 0;
  // Forgets the memory of past runs (after a rollback to an older command).
  virtual void Reset() = 0;
};

// The accepted range of every option of the laws (docs/ilc.md, "Ranges");
// Validate() refuses a value outside, naming the law, the option and the range.
inline constexpr ValueRange kThesisKpRange = PositiveRange(1.0);
inline constexpr ValueRange kThesisKdRange = ClosedRange(0.0, 0.1, "s");
inline constexpr ValueRange kThesisAlphaRange = PositiveRange(1.0);
// Weights relative to each other: 1000 times the error's weight learns
// 0.1 % of the error per run, learning in name only.
inline constexpr ValueRange kErrorWeightRange = PositiveRange(1e3);
inline constexpr ValueRange kPenaltyWeightRange = ClosedRange(0.0, 1e3);
// Standard deviations of a joint's disturbance, its change and its
// measurement: beyond a few radians they say nothing.
inline constexpr ValueRange kDisturbanceStdRange = PositiveRange(10.0, "rad");
inline constexpr ValueRange kPerRunStdRange = ClosedRange(0.0, 1.0, "rad per run");
inline constexpr ValueRange kPositivePerRunStdRange = PositiveRange(1.0, "rad per run");
inline constexpr ValueRange kMeasurementStdRange = PositiveRange(1.0, "rad");
inline constexpr ValueRange kCovarianceScaleRange = PositiveRange(1e3);
inline constexpr ValueRange kMaxGainRange = PositiveRange(1.0);
inline constexpr ValueRange kInnovationGateRange = PositiveRange(1e6);

struct ThesisLawOptions {
  double kp = 0.2;      // Kp = kp I (Table 4.4)
  double kd = 0.002;    // Kd = kd I, s (Table 4.4)
  double alpha = 0.75;  // blend of this and the previous update (Table 4.4)
  Status Validate() const;
};

struct NormOptimalLawOptions {
  double error_weight = 1.0;       // We = error_weight I
  double correction_weight = 0.0;  // Wc = correction_weight I (penalises c = u - u_1)
  double change_weight = 0.25;     // Wdu = change_weight I
  // Plant model P (nN x nN, row-major by waypoint: index i * n + k); empty = I.
  Eigen::MatrixXd plant;
  Status Validate() const;
};

struct AdaptiveLawOptions {
  double initial_disturbance_std = 0.5;  // rad: prior of the disturbance
  double process_noise_std = 1e-5;       // rad per run: the disturbance may drift
  // Used where the odometry gives no covariance (rad); and the floor of the
  // measurement standard deviation, which keeps the filter well conditioned.
  double default_measurement_std = 1e-4;
  double min_measurement_std = 1e-8;
  double max_gain = 1.0;  // cap on the largest singular value of the Kalman gain
  // Normalised innovation squared above which the disturbance estimate is
  // treated as wrong and its covariance inflated (chi^2 with 6 dof exceeds 50 with probability
  // 5e-9).
  double innovation_gate = 50.0;
  Status Validate() const;
};

struct PredictiveLawOptions {
  double initial_disturbance_std = 0.5;  // rad: prior of the disturbance
  double initial_rate_std = 0.005;       // rad per run: prior of its change per run
  double process_noise_std = 1e-5;       // rad: random change of the disturbance per run
  // rad per run: how much the drift rate may change from one run to the next
  // (the logarithmic creep of the thesis mount slows by 4-9 % per run).
  double rate_noise_std = 2e-4;
  double default_measurement_std = 1e-4;  // rad, where the odometry gives no covariance
  // Floor of the measurement standard deviation per joint (rad). The
  // odometry's covariance holds the pixel noise only; the errors of the map
  // and of the feature positions between viewpoints are larger, and a filter
  // that believed the covariance would extrapolate their run-to-run changes.
  double min_measurement_std = 5e-4;
  // The odometry's joint covariance is multiplied by this factor squared:
  // its shape (the direction near a wrist singularity where IK amplifies the
  // noise) is right, its size is the pixel noise's only.
  double covariance_scale = 1.0;
  double max_gain = 1.0;          // cap on the largest singular value of the disturbance gain
  double innovation_gate = 50.0;  // as in AdaptiveLawOptions
  Status Validate() const;
};

// The learning laws (the header's top). Configuration files and flags name
// them; the name is parsed once, where a configuration is read.
enum class LearningLawKind { kThesis, kNormOptimal, kAdaptive, kPredictive };
// "thesis", "norm-optimal", "adaptive", "predictive".
const char* LearningLawName(LearningLawKind law);
// The law of a name; an unknown one is an error naming the valid ones:
// "unknown learning law 'p-type' (thesis, norm-optimal, adaptive, predictive)".
StatusOr<LearningLawKind> ParseLearningLaw(const std::string& name);
// Every law, in the order above, and their names.
std::vector<LearningLawKind> LearningLaws();
std::vector<std::string> LearningLawNames();

struct LearningLawOptions {
  ThesisLawOptions thesis;
  NormOptimalLawOptions norm_optimal;
  AdaptiveLawOptions adaptive;
  PredictiveLawOptions predictive;
  // Every law's options; the message starts with the field ("thesis: ...").
  Status Validate() const;
};

// Invalid input: invalid options for the chosen law (the options of the
// other laws are not used and not checked).
StatusOr<std::unique_ptr<LearningLaw>> MakeLearningLaw(LearningLawKind law,
                                                       const LearningLawOptions& options);

// The asymptotic contraction rate of the thesis law on one mode with lifted
// gain l = kp + kd / dt (l = kp for a constant offset): the largest modulus of
// the roots of z^2 - (1 - alpha l) z + (1 - alpha) l (docs/method.md M43a).
double ThesisLawRate(double l, double alpha);

}  // namespace vilc
