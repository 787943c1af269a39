// Near-seed IK: vilc's damped least squares against KDL's
// ChainIkSolverPos_LMA on the same poses and seeds (IRB 120, random q within
// limits -> FK -> IK from a seed within 0.1 rad per joint).
//
// Google Benchmark reports the mean time per solve for each solver; after the
// run, every solve is also timed individually and the medians, the ratio
// vilc / KDL and the success rates are printed as JSON on stdout.
//
// KDL is run twice: with its default settings (eps = 1e-5 on the weighted
// error, rotation weight 0.01) and with settings that reach vilc's success
// criterion (1e-6 m and 1e-6 rad: unit weights, eps = 1e-7).

#include <benchmark/benchmark.h>
#include <kdl/chain.hpp>
#include <kdl/chainiksolverpos_lma.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>
#include <vector>

#include "vilc/robot/inverse_kinematics.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/kdl_testing.h"

namespace vilc {
namespace {

constexpr int kProblems = 2000;

struct Problem {
  JointVector truth;
  JointVector seed;
  Pose target;
  KDL::Frame target_kdl;
  KDL::JntArray seed_kdl{6};
};

using testing::Irb120KdlChain;

const KinematicModel& Robot() {
  static const KinematicModel robot = Irb120Model();
  return robot;
}

const std::vector<Problem>& Problems() {
  static const std::vector<Problem> problems = [] {
    std::mt19937_64 rng(2024);
    const KinematicModel& robot = Robot();
    std::vector<Problem> list(kProblems);
    for (Problem& p : list) {
      p.truth.resize(6);
      p.seed.resize(6);
      for (int i = 0; i < 6; ++i) {
        const double lo = robot.lower_limits()[i];
        const double hi = robot.upper_limits()[i];
        p.truth[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
        p.seed[i] =
            std::clamp(p.truth[i] + std::uniform_real_distribution<double>(-0.1, 0.1)(rng), lo, hi);
        p.seed_kdl(i) = p.seed[i];
      }
      p.target = robot.FlangePose(p.truth);
      const Eigen::Matrix4d m = p.target.matrix();
      p.target_kdl = KDL::Frame(KDL::Rotation(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2),
                                              m(2, 0), m(2, 1), m(2, 2)),
                                KDL::Vector(m(0, 3), m(1, 3), m(2, 3)));
    }
    return list;
  }();
  return problems;
}

std::unique_ptr<KDL::ChainIkSolverPos_LMA> MakeKdl(const KDL::Chain& chain, bool matched) {
  if (!matched) {
    return std::make_unique<KDL::ChainIkSolverPos_LMA>(chain);
  }
  Eigen::Matrix<double, 6, 1> weights = Eigen::Matrix<double, 6, 1>::Ones();
  return std::make_unique<KDL::ChainIkSolverPos_LMA>(chain, weights, 1e-7);
}

bool Good(const Pose& target, const JointVector& q) {
  const PoseDistance d = Distance(Robot().FlangePose(q), target);
  return Robot().WithinLimits(q) && d.position <= 1e-6 && d.rotation <= 1e-6;
}

void BM_VilcNearSeed(benchmark::State& state) {
  const IkSolver solver(Robot());
  size_t k = 0;
  for (auto _ : state) {
    const Problem& p = Problems()[k++ % kProblems];
    benchmark::DoNotOptimize(solver.Solve(p.target, p.seed));
  }
}
BENCHMARK(BM_VilcNearSeed);

void BM_KdlLmaNearSeed(benchmark::State& state) {
  const KDL::Chain chain = Irb120KdlChain();
  const auto solver = MakeKdl(chain, state.range(0) != 0);
  KDL::JntArray out(6);
  size_t k = 0;
  for (auto _ : state) {
    const Problem& p = Problems()[k++ % kProblems];
    benchmark::DoNotOptimize(solver->CartToJnt(p.seed_kdl, p.target_kdl, out));
  }
}
BENCHMARK(BM_KdlLmaNearSeed)->Arg(0)->Arg(1)->ArgName("accuracy_matched");

template <typename Solve>
double MedianMicroseconds(Solve&& solve, int* good) {
  std::vector<double> times;
  *good = 0;
  for (const Problem& p : Problems()) {
    const auto start = std::chrono::steady_clock::now();
    const bool ok = solve(p);
    times.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count());
    *good += ok ? 1 : 0;
  }
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  return times[times.size() / 2];
}

void PrintComparison() {
  const IkSolver vilc_solver(Robot());
  const KDL::Chain chain = Irb120KdlChain();
  const auto kdl_default = MakeKdl(chain, false);
  const auto kdl_matched = MakeKdl(chain, true);
  KDL::JntArray out(6);
  const auto kdl_solve = [&](KDL::ChainIkSolverPos_LMA& solver) {
    return [&](const Problem& p) {
      solver.CartToJnt(p.seed_kdl, p.target_kdl, out);
      JointVector q(6);
      for (int i = 0; i < 6; ++i) {
        q[i] = out(i);
      }
      return Good(p.target, q);
    };
  };
  int vilc_good = 0;
  int default_good = 0;
  int matched_good = 0;
  const double vilc_us = MedianMicroseconds(
      [&](const Problem& p) {
        const IkResult r = vilc_solver.Solve(p.target, p.seed);
        return r.ok() && Good(p.target, r.q);
      },
      &vilc_good);
  const double default_us = MedianMicroseconds(kdl_solve(*kdl_default), &default_good);
  const double matched_us = MedianMicroseconds(kdl_solve(*kdl_matched), &matched_good);
  std::cout << "{\n"
            << "  \"problems\": " << kProblems << ",\n"
            << "  \"vilc_median_us\": " << vilc_us << ",\n"
            << "  \"vilc_success_rate\": " << static_cast<double>(vilc_good) / kProblems << ",\n"
            << "  \"kdl_lma_default_median_us\": " << default_us << ",\n"
            << "  \"kdl_lma_default_success_rate\": "
            << static_cast<double>(default_good) / kProblems << ",\n"
            << "  \"kdl_lma_matched_median_us\": " << matched_us << ",\n"
            << "  \"kdl_lma_matched_success_rate\": "
            << static_cast<double>(matched_good) / kProblems << ",\n"
            << "  \"ratio_vilc_over_kdl_default\": " << vilc_us / default_us << ",\n"
            << "  \"ratio_vilc_over_kdl_matched\": " << vilc_us / matched_us << "\n"
            << "}\n";
}

}  // namespace
}  // namespace vilc

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  vilc::PrintComparison();
  return 0;
}
