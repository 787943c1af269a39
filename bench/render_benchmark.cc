// Render time of the thesis cell through the Photonfocus camera at full
// (2048x1088) and half (1024x544) resolution, from a typical camera pose of
// the IRB 120 (0.45 m above the base, looking at the bench and the front wall).
// Reported as the median of repetitions:
//   render_benchmark --benchmark_repetitions=10 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <string>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/sim/renderer.h"

namespace vilc {
namespace {

const std::string kSource = VILC_SOURCE_DIR;

// Camera at (0.35, 0.1, 0.45) m looking along +x, tilted 25 deg down:
// camera z (forward) = world +x rotated down, camera y (image down) = world -z.
Pose BenchmarkPose() {
  const Eigen::Matrix3d looking_along_x =
      (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(-0.44, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return MakePose(looking_along_x * tilt, {0.35, 0.1, 0.45});
}

void BM_RenderThesisCell(benchmark::State& state) {
  const int scale = static_cast<int>(state.range(0));
  RendererOptions options;
  options.max_anisotropy = static_cast<double>(state.range(1));
  StatusOr<Scene> scene = LoadScene(kSource + "/configs/scenes/thesis_cell.yaml");
  StatusOr<CameraModel> camera = ReadCameraModel(kSource + "/configs/cameras/photonfocus.yaml");
  if (!scene.ok() || !camera.ok()) {
    state.SkipWithError("cannot load the scene or the camera");
    return;
  }
  CameraModel c = *camera;
  c.width /= scale;
  c.height /= scale;
  c.fx /= scale;
  c.fy /= scale;
  c.cx = (c.cx + 0.5) / scale - 0.5;  // the same field of view, pixel centres kept
  c.cy = (c.cy + 0.5) / scale - 0.5;
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, c, options);
  if (!renderer.ok()) {
    state.SkipWithError(renderer.status().ToString().c_str());
    return;
  }
  SensorOptions sensor;
  sensor.noise_sigma = 1.0;
  for (auto _ : state) {
    RenderResult result = (*renderer)->Render(BenchmarkPose(), sensor);
    benchmark::DoNotOptimize(result.image.data);
  }
  state.SetLabel(std::to_string(c.width) + "x" + std::to_string(c.height) + " anisotropy " +
                 std::to_string(state.range(1)));
}
// Args: resolution divisor (1: 2048x1088, 2: 1024x544), anisotropy (16 or 1 = off).
BENCHMARK(BM_RenderThesisCell)
    ->Args({1, 16})
    ->Args({2, 16})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace vilc
