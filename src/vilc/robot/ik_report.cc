#include "vilc/robot/ik_report.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/geometry/se3.h"
#include "vilc/robot/arm_configuration.h"
#include "vilc/robot/inverse_kinematics.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

using Json = nlohmann::ordered_json;

// The success criterion on the solution's own FK, as in the acceptance tests.
constexpr double kSolvedPositionTolerance = 1e-6;  // m
constexpr double kSolvedRotationTolerance = 1e-6;  // rad
// The sampling range of a joint without limits.
constexpr double kUnlimitedRange = 3.14159;

Json ScenarioJson(const IkScenarioStats& s, int samples, bool with_branch) {
  std::vector<double> t = s.microseconds;
  std::sort(t.begin(), t.end());
  const auto at = [&](double f) { return t[static_cast<size_t>(f * (t.size() - 1))]; };
  double total = 0.0;
  for (double v : t) {
    total += v;
  }
  Json json = {{"samples", samples},
               {"success_rate", static_cast<double>(s.solved) / samples},
               {"median_us", at(0.5)},
               {"p95_us", at(0.95)},
               {"max_us", t.back()},
               {"mean_us", total / samples},
               {"mean_iterations", static_cast<double>(s.iterations) / samples},
               {"max_restarts", s.max_restarts}};
  if (with_branch) {
    json["same_branch_rate"] = static_cast<double>(s.same_branch) / samples;
  }
  return json;
}

Json ReportJson(const IkReport& report) {
  return {{"robot", report.robot},
          {"criterion",
           "position error <= 1e-6 m and rotation error <= 1e-6 rad, "
           "within joint limits"},
          {"near_seed", ScenarioJson(report.near_seed, report.options.samples, true)},
          {"random_seed", ScenarioJson(report.random_seed, report.options.samples, false)}};
}

JointVector RandomWithin(const KinematicModel& model, std::mt19937_64& rng) {
  JointVector q(model.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    const double lo =
        std::isfinite(model.lower_limits()[i]) ? model.lower_limits()[i] : -kUnlimitedRange;
    const double hi =
        std::isfinite(model.upper_limits()[i]) ? model.upper_limits()[i] : kUnlimitedRange;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

void SolveAndRecord(const IkSolver& solver, const KinematicModel& model, const JointVector& truth,
                    const JointVector& seed, IkScenarioStats* stats) {
  const Pose target = model.FlangePose(truth);
  const auto start = std::chrono::steady_clock::now();
  const IkResult result = solver.Solve(target, seed);
  const auto stop = std::chrono::steady_clock::now();
  stats->microseconds.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
  stats->iterations += result.iterations;
  stats->max_restarts = std::max(stats->max_restarts, result.restarts);
  const PoseDistance d = Distance(model.FlangePose(result.q), target);
  if (result.ok() && model.WithinLimits(result.q) && d.position <= kSolvedPositionTolerance &&
      d.rotation <= kSolvedRotationTolerance) {
    ++stats->solved;
  }
  if (SphericalWristConfiguration(model, truth) == SphericalWristConfiguration(model, result.q)) {
    ++stats->same_branch;
  }
}

}  // namespace

StatusOr<IkReport> RunIkReport(const KinematicModel& model, const IkReportOptions& options) {
  if (options.samples < 1 || !(options.near_radius > 0.0)) {
    return InvalidArgument("--samples must be positive and --near-radius above 0");
  }
  if (options.samples > kMaxIkReportSamples || !(options.near_radius <= kMaxNearRadius)) {
    return InvalidArgument(
        "--samples must be at most {} and --near-radius at most 2 pi, got {} and {}",
        kMaxIkReportSamples, options.samples, options.near_radius);
  }
  IkOptions any;
  any.branch_policy = IkBranchPolicy::kAny;
  const IkSolver near_solver(model);
  const IkSolver far_solver(model, any);
  std::mt19937_64 rng(options.seed);
  IkReport report{.robot = model.name(), .options = options, .near_seed = {}, .random_seed = {}};
  for (int k = 0; k < options.samples; ++k) {
    const JointVector truth = RandomWithin(model, rng);
    JointVector seed = truth;
    for (int i = 0; i < seed.size(); ++i) {
      seed[i] = std::clamp(truth[i] + std::uniform_real_distribution<double>(
                                          -options.near_radius, options.near_radius)(rng),
                           model.lower_limits()[i], model.upper_limits()[i]);
    }
    SolveAndRecord(near_solver, model, truth, seed, &report.near_seed);
    SolveAndRecord(far_solver, model, truth, RandomWithin(model, rng), &report.random_seed);
  }
  return report;
}

StatusOr<std::string> IkReport::ToJson() const {
  return DumpFinite(ReportJson(*this), "the IK report", 2);
}

std::string IkReport::Text() const {
  const Json report = ReportJson(*this);
  std::string text = fmt::format("IK report for {} ({} random reachable poses, seed {})\n", robot,
                                 options.samples, options.seed);
  for (const char* key : {"near_seed", "random_seed"}) {
    const Json& s = report[key];
    text += fmt::format(
        "  {:<12} success {:.2f} %  median {:.1f} us  p95 {:.1f} us  mean {:.2f} "
        "iterations\n",
        key, 100.0 * s["success_rate"].get<double>(), s["median_us"].get<double>(),
        s["p95_us"].get<double>(), s["mean_iterations"].get<double>());
  }
  text += fmt::format("  near seed on the generating branch: {:.2f} %\n",
                      100.0 * report["near_seed"]["same_branch_rate"].get<double>());
  return text;
}

}  // namespace vilc
