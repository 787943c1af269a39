// Odometry timings, each against its baseline in the same run (docs/odometry.md):
//  - the pose solve for 1000 features with depth (1 px noise) against cv::solvePnP
//    (SOLVEPNP_ITERATIVE) on the same data;
//  - the whole per-waypoint estimate at 2048x1088 (SIFT of the current image, matching
//    against the reference features, RANSAC, solve) against the same pipeline done the
//    thesis way (demo residuals by autodiff, x0 = 0, no RANSAC);
//  - the wall time of `vilc snr-study --preset quick`.
//   odometry_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/so3.h"
#include "vilc/odometry/image_pipeline.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/snr_study.h"
#include "vilc/sim/synthetic.h"
#include "vilc/sim/thesis_trajectory.h"

namespace vilc {
namespace {

const std::string kSource = VILC_SOURCE_DIR;

CameraModel Photonfocus() {
  return ReadCameraModel(kSource + "/configs/cameras/photonfocus.yaml").value();
}

Pose Deviation() {
  return MakePose(ExpSO3(Eigen::Vector3d::Constant(0.002)), Eigen::Vector3d::Constant(0.002));
}

// 1000 features with depth visible in both views.
const SyntheticFeatures& ThousandWithDepth() {
  static const SyntheticFeatures features = [] {
    DeterministicRandom random(5);
    SyntheticOptions options;
    options.num_points = 2600;
    options.pixel_sigma = 1.0;
    SyntheticFeatures f = MakeSyntheticFeatures(Photonfocus(), Deviation(), options, &random);
    f.matches.with_depth.resize(1000);
    return f;
  }();
  return features;
}

void BM_SolvePose1000Depth(benchmark::State& state) {
  const ResidualForm form = state.range(0) == 0 ? ResidualForm::kMl : ResidualForm::kDemo;
  const Eigen::Matrix3d k = Photonfocus().CameraMatrix();
  const SyntheticFeatures& f = ThousandWithDepth();
  SolverOptions options;
  options.residuals = form;
  for (auto _ : state) {
    const PoseEstimate e = SolvePose(k, f.matches, Pose::Identity(), options);
    benchmark::DoNotOptimize(e.current_from_reference);
    if (!e.ok()) {
      state.SkipWithError(e.message.c_str());
      return;
    }
  }
  state.SetLabel(ResidualFormName(form));
}
BENCHMARK(BM_SolvePose1000Depth)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_OpenCvSolvePnPIterative1000(benchmark::State& state) {
  const Eigen::Matrix3d k = Photonfocus().CameraMatrix();
  const SyntheticFeatures& f = ThousandWithDepth();
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const DepthCorrespondence& m : f.matches.with_depth) {
    object.emplace_back(m.reference_point.x(), m.reference_point.y(), m.reference_point.z());
    image.emplace_back(m.current_pixel.x(), m.current_pixel.y());
  }
  cv::Mat k_cv;
  cv::eigen2cv(k, k_cv);
  for (auto _ : state) {
    cv::Mat rvec;
    cv::Mat tvec;
    cv::solvePnP(object, image, k_cv, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
    benchmark::DoNotOptimize(tvec.data);
  }
}
BENCHMARK(BM_OpenCvSolvePnPIterative1000)->Unit(benchmark::kMicrosecond);

// Reference view and a displaced current view at waypoint 11 of the thesis path.
struct WaypointImages {
  CameraModel camera;
  ReferenceView reference;
  cv::Mat current;
};

const WaypointImages* Images() {
  static const std::unique_ptr<WaypointImages> images = []() -> std::unique_ptr<WaypointImages> {
    StatusOr<Scene> scene = LoadScene(kSource + "/configs/scenes/thesis_cell.yaml");
    StatusOr<Rig> rig = LoadRig(kSource + "/configs/rigs/irb120_photonfocus.yaml");
    if (!scene.ok() || !rig.ok()) {
      return nullptr;
    }
    StatusOr<ThesisPath> path = MakeThesisPath(rig->robot);
    const CameraModel camera = Photonfocus();
    StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, camera);
    if (!path.ok() || !renderer.ok()) {
      return nullptr;
    }
    const Pose world_from_reference = rig->WorldFromCamera(path->joints[11]);
    const RenderResult reference = (*renderer)->Render(world_from_reference);
    const RenderResult current = (*renderer)->Render(world_from_reference * Deviation().inverse());
    StatusOr<ReferenceView> view = MakeReferenceView(camera, reference.image, reference.depth, 1.0);
    if (!view.ok()) {
      return nullptr;
    }
    return std::make_unique<WaypointImages>(
        WaypointImages{camera, std::move(view).value(), current.image});
  }();
  return images.get();
}

void BM_WaypointEstimate2048x1088(benchmark::State& state) {
  const bool thesis_way = state.range(0) == 1;
  const WaypointImages* images = Images();
  if (images == nullptr) {
    state.SkipWithError("cannot render the thesis cell");
    return;
  }
  PairOptions options;
  if (thesis_way) {
    options.estimator.solver.residuals = ResidualForm::kDemo;
    options.estimator.solver.loss = RobustLoss::kNone;
    options.estimator.ransac = false;
  }
  for (auto _ : state) {
    const PairResult result =
        EstimatePair(images->camera, images->reference, images->current, options);
    benchmark::DoNotOptimize(result.estimate.current_from_reference);
    state.counters["matches"] = result.matches;
    state.counters["t_error_mm"] =
        1e3 *
        (result.estimate.current_from_reference.translation() - Deviation().translation()).norm();
  }
  state.SetLabel(thesis_way ? "thesis way (demo, x0 = 0, no RANSAC)" : "vilc (ml, RANSAC)");
}
BENCHMARK(BM_WaypointEstimate2048x1088)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_QuickSnrStudy(benchmark::State& state) {
  const StudyPreset preset = MakeStudyPreset("quick").value();
  const CameraModel camera = Photonfocus();
  for (auto _ : state) {
    const std::vector<StudyResult> results = RunStudy(preset, camera);
    benchmark::DoNotOptimize(results.data());
  }
}
BENCHMARK(BM_QuickSnrStudy)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace vilc

BENCHMARK_MAIN();
