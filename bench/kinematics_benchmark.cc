// Hot loops of the robot module: forward kinematics and FK + Jacobian.

#include <benchmark/benchmark.h>

#include "vilc/robot/irb120.h"

namespace vilc {
namespace {

void BM_FlangePose(benchmark::State& state) {
  const KinematicModel robot = Irb120Model();
  JointVector q(6);
  q << 0.1, -0.2, 0.3, -0.4, 0.5, -0.6;
  for (auto _ : state) {
    benchmark::DoNotOptimize(robot.FlangePose(q));
    q[0] += 1e-9;
  }
}
BENCHMARK(BM_FlangePose);

void BM_ToolPoseAndJacobian(benchmark::State& state) {
  const KinematicModel robot = Irb120Model();
  JointVector q(6);
  q << 0.1, -0.2, 0.3, -0.4, 0.5, -0.6;
  Pose pose;
  Jacobian J;
  for (auto _ : state) {
    robot.ToolPoseAndJacobian(q, Pose::Identity(), &pose, &J);
    benchmark::DoNotOptimize(J.data());
    q[0] += 1e-9;
  }
}
BENCHMARK(BM_ToolPoseAndJacobian);

}  // namespace
}  // namespace vilc
