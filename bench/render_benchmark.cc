// Render time of the thesis cell through the Photonfocus camera at full
// (2048x1088) and half (1024x544) resolution, from a typical camera pose of
// the IRB 120 (0.45 m above the base, looking at the bench and the front wall).
// Reported as the median of repetitions:
//   render_benchmark --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// Counters give the time of each stage of Render() (renderer.h, RenderTiming).
//
// BM_SimulatedThesisRun: one whole later run of the `thesis` scenario, 23
// waypoints with motion blur (render, blur sub-frames, sensor), at both
// resolutions; the counter renders_per_image is the mean number of renders
// per image (1 + blur sub-frames), setup_s the one-off cell creation (scene,
// truth models, texture generation and upload).

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scenario.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/file_io.h"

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

// The same field of view at 1/scale of the resolution, pixel centres kept.
CameraModel Downscaled(CameraModel c, int scale) {
  c.width /= scale;
  c.height /= scale;
  c.fx /= scale;
  c.fy /= scale;
  c.cx = (c.cx + 0.5) / scale - 0.5;
  c.cy = (c.cy + 0.5) / scale - 0.5;
  return c;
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
  const CameraModel c = Downscaled(*camera, scale);
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, c, options);
  if (!renderer.ok()) {
    state.SkipWithError(renderer.status().ToString().c_str());
    return;
  }
  SensorOptions sensor;
  sensor.noise_sigma = 1.0;
  RenderTiming total;
  for (auto _ : state) {
    RenderResult result = (*renderer)->Render(BenchmarkPose(), sensor);
    benchmark::DoNotOptimize(result.image.data);
    total.draw += result.timing.draw;
    total.readback += result.timing.readback;
    total.distort += result.timing.distort;
    total.sensor += result.timing.sensor;
  }
  // Mean time per stage, milliseconds (renderer.h: RenderTiming).
  const double n = static_cast<double>(state.iterations());
  state.counters["draw_ms"] = 1e3 * total.draw / n;
  state.counters["readback_ms"] = 1e3 * total.readback / n;
  state.counters["distort_ms"] = 1e3 * total.distort / n;
  state.counters["sensor_ms"] = 1e3 * total.sensor / n;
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

void BM_SimulatedThesisRun(benchmark::State& state) {
  const int scale = static_cast<int>(state.range(0));
  StatusOr<Scenario> scenario = LoadScenario(kSource + "/configs/scenarios/thesis.yaml");
  StatusOr<CameraModel> camera = ReadCameraModel(scenario.ok() ? scenario->camera_file : "");
  if (!scenario.ok() || !camera.ok()) {
    state.SkipWithError("cannot load the thesis scenario");
    return;
  }
  const std::string camera_file =
      (std::filesystem::temp_directory_path() / fmt::format("vilc_bench_camera_{}.yaml", scale))
          .string();
  const CameraModel c = Downscaled(*camera, scale);
  if (!WriteRosCameraInfo(camera_file, MakeCameraInfo(c, "scaled")).ok()) {
    state.SkipWithError("cannot write the scaled camera");
    return;
  }
  scenario->camera_file = camera_file;
  const auto start = std::chrono::steady_clock::now();
  StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario);
  if (cell.ok() && !(*cell)->GetRenderer().ok()) {  // texture generation and upload
    state.SkipWithError("cannot create the renderer");
    return;
  }
  const double setup =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::filesystem::remove(camera_file);
  if (!cell.ok()) {
    state.SkipWithError(cell.status().ToString().c_str());
    return;
  }
  double renders = 0.0;
  int images = 0;
  for (auto _ : state) {
    StatusOr<SimulatedRun> run = (*cell)->Execute((*cell)->nominal_waypoints(), 1);
    if (!run.ok()) {
      state.SkipWithError(run.status().ToString().c_str());
      return;
    }
    for (const int samples : run->blur_samples) {
      renders += samples > 1 ? samples + 1 : 1;
      ++images;
    }
  }
  state.counters["setup_s"] = setup;
  state.counters["renders_per_image"] = renders / images;
  state.SetLabel(std::to_string(c.width) + "x" + std::to_string(c.height) + ", 23 waypoints");
}
BENCHMARK(BM_SimulatedThesisRun)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
}  // namespace vilc
