// Reference map of a simulated thesis run, measured against the renderer's
// truth, printed as JSON:
//   - the 23 waypoints of the thesis path (MakeThesisPath on the IRB 120),
//     camera poses world_from_camera = FK(q) * flange_from_camera of the
//     shipped rig, rendered through the Photonfocus camera (2048x1088, or
//     1/scale of it) with 1 grey level of Gaussian noise;
//   - map build time split into extraction / matching / triangulation, with
//     the given number of threads, against the baseline of the same run:
//     SIFT extraction alone, one image after the other on one thread (the
//     thesis pipeline's extraction step);
//   - per triangulation method (thesis, strong): fraction of features per
//     image with a depth, median / 95th-percentile relative depth error
//     against the depth buffer;
//   - wrong associations: tracks whose observations, back-projected with the
//     true depth, lie farther apart than a threshold (several thresholds).
//
//   map_benchmark [--threads N] [--scale S] [--match-views M] [--ratio R]
//                 [--max-epipolar-px E] [--flann-trees T] [--flann-checks C]
//                 [--no-baseline]

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/features/features.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/mapping/map_evaluation.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"

namespace vilc {
namespace {

const std::string kSource = VILC_SOURCE_DIR;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

template <typename T>
T OrDie(StatusOr<T> value, const char* what) {
  if (!value.ok()) {
    std::cerr << "map_benchmark: " << what << ": " << value.status().ToString() << "\n";
    std::exit(1);
  }
  return std::move(value).value();
}

CameraModel Scaled(CameraModel c, double scale) {
  c.width = static_cast<int>(c.width / scale);
  c.height = static_cast<int>(c.height / scale);
  c.fx /= scale;
  c.fy /= scale;
  c.cx = (c.cx + 0.5) / scale - 0.5;  // the same field of view, pixel centres kept
  c.cy = (c.cy + 0.5) / scale - 0.5;
  return c;
}

nlohmann::ordered_json DepthJson(const DepthErrorStats& s, double triangulation_s) {
  double min_fraction = 1.0;
  double sum = 0.0;
  for (double f : s.fraction_with_depth) {
    min_fraction = std::min(min_fraction, f);
    sum += f;
  }
  return {{"features", s.features},
          {"with_depth", s.with_depth},
          {"fraction_with_depth_mean", sum / static_cast<double>(s.fraction_with_depth.size())},
          {"fraction_with_depth_min", min_fraction},
          {"fraction_with_depth_per_image", s.fraction_with_depth},
          {"compared_with_truth", s.compared},
          {"median_relative_depth_error", s.median_relative},
          {"p95_relative_depth_error", s.p95_relative},
          {"max_relative_depth_error", s.max_relative},
          {"triangulation_s", triangulation_s}};
}

int Run(int argc, char** argv) {
  int threads = 2;
  double scale = 1.0;
  bool baseline = true;
  int match_views = MapOptions{}.match_views;
  double ratio = MapOptions{}.match.ratio;
  double epipolar = MapOptions{}.max_epipolar_px;
  int trees = MapOptions{}.match.flann_trees;
  int checks = MapOptions{}.match.flann_checks;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (a == "--scale" && i + 1 < argc) {
      scale = std::atof(argv[++i]);
    } else if (a == "--match-views" && i + 1 < argc) {
      match_views = std::atoi(argv[++i]);
    } else if (a == "--ratio" && i + 1 < argc) {
      ratio = std::atof(argv[++i]);
    } else if (a == "--max-epipolar-px" && i + 1 < argc) {
      epipolar = std::atof(argv[++i]);
    } else if (a == "--flann-trees" && i + 1 < argc) {
      trees = std::atoi(argv[++i]);
    } else if (a == "--flann-checks" && i + 1 < argc) {
      checks = std::atoi(argv[++i]);
    } else if (a == "--no-baseline") {
      baseline = false;
    } else {
      std::cerr << "usage: map_benchmark [--threads N] [--scale S] [--match-views M] [--ratio R] "
                   "[--max-epipolar-px E] [--flann-trees T] [--flann-checks C] [--no-baseline]\n";
      return 2;
    }
  }
  const Scene scene = OrDie(LoadScene(kSource + "/configs/scenes/thesis_cell.yaml"), "scene");
  const CameraModel camera = Scaled(
      OrDie(ReadCameraModel(kSource + "/configs/cameras/photonfocus.yaml"), "camera"), scale);
  const Rig rig = OrDie(LoadRig(kSource + "/configs/rigs/irb120_photonfocus.yaml"), "rig");
  const ThesisPath path = OrDie(MakeThesisPath(rig.robot), "thesis path");
  const std::unique_ptr<Renderer> renderer = OrDie(Renderer::Create(scene, camera), "renderer");

  const auto render_start = std::chrono::steady_clock::now();
  std::vector<MapInputImage> inputs;
  std::vector<cv::Mat> truth;
  for (int i = 0; i < kThesisWaypoints; ++i) {
    SensorOptions sensor;
    sensor.noise_sigma = 1.0;
    sensor.noise_seed = 1000 + i;
    const Pose world_from_camera = rig.WorldFromCamera(path.joints[i]);
    RenderResult r = renderer->Render(world_from_camera, sensor);
    if (!r.status.ok()) {
      std::cerr << "map_benchmark: waypoint " << i << ": " << r.status.ToString() << "\n";
      return 1;
    }
    inputs.push_back({"waypoint_" + std::to_string(i), r.image, world_from_camera});
    truth.push_back(r.depth);
  }
  const double render_s = Seconds(render_start);

  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  cv::setNumThreads(threads);

  double baseline_s = 0.0;
  if (baseline) {
    // The baseline: SIFT on one thread, image after image.
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    cv::setNumThreads(1);
    const auto start = std::chrono::steady_clock::now();
    for (const MapInputImage& in : inputs) {
      OrDie(ExtractSift(in.image), "baseline extraction");
    }
    baseline_s = Seconds(start);
    cv::setNumThreads(threads);
  }

  MapOptions options;
  options.triangulation.method = TriangulationMethod::kStrong;
  options.match_views = match_views;
  options.match.ratio = ratio;
  options.multi_descriptor_ratio = ratio;  // the same ratio for both tests
  options.max_epipolar_px = epipolar;
  options.match.flann_trees = trees;
  options.match.flann_checks = checks;
  MapBuildReport report;
  FeatureMap map = OrDie(BuildFeatureMap(camera, inputs, options, &report), "map");
  const double total_s = report.extraction_s + report.matching_s + report.triangulation_s;
  const DepthErrorStats strong = EvaluateDepths(map, truth);
  const double strong_triangulation_s = report.triangulation_s;

  nlohmann::ordered_json associations = nlohmann::ordered_json::object();
  // Purely metric thresholds, and the stated criterion: 5 mm or the radius
  // of the larger SIFT region on the surface.
  for (const auto& [threshold, fraction] : std::vector<std::pair<double, double>>{
           {0.002, 0.0}, {0.005, 0.0}, {0.01, 0.0}, {0.02, 0.0}, {0.005, 1.0}}) {
    const AssociationStats a = EvaluateAssociations(map, truth, threshold, fraction);
    associations[std::to_string(static_cast<int>(threshold * 1000)) + "mm" +
                 (fraction > 0.0 ? "_or_region_radius" : "")] = {
        {"tracks_multi_view", a.tracks},
        {"verifiable", a.verifiable},
        {"wrong", a.wrong},
        {"wrong_fraction", a.wrong_fraction()},
        {"triangulated_verifiable", a.triangulated_verifiable},
        {"triangulated_wrong", a.triangulated_wrong}};
  }

  // The thesis method on the same features: matching again, then its own
  // triangulation and outlier removal.
  std::vector<ImageFeatures> features_again;
  for (const ReferenceImage& image : map.images) {
    features_again.push_back(image.features);
  }
  MapOptions thesis_options = options;
  thesis_options.triangulation.method = TriangulationMethod::kThesis;
  MapBuildReport thesis_report;
  const FeatureMap thesis_map =
      OrDie(BuildFeatureMapFromFeatures(camera, inputs, std::move(features_again), thesis_options,
                                        &thesis_report),
            "thesis map");
  const DepthErrorStats thesis = EvaluateDepths(thesis_map, truth);
  const AssociationStats thesis_associations = EvaluateAssociations(thesis_map, truth, 0.005, 1.0);

  int features = 0;
  for (const ReferenceImage& image : map.images) {
    features += image.features.size();
  }
  nlohmann::ordered_json json = {
      {"camera", {{"width", camera.width}, {"height", camera.height}}},
      {"images", inputs.size()},
      {"noise_sigma", 1.0},
      {"threads", threads},
      {"match_views", match_views},
      {"ratio", ratio},
      {"max_epipolar_px", epipolar},
      {"flann_trees", trees},
      {"flann_checks", checks},
      {"render_s", render_s},
      {"features", features},
      {"tracks", map.tracks.size()},
      {"tracks_multi_view", map.NumMultiView()},
      {"timing_s",
       {{"extraction", report.extraction_s},
        {"matching", report.matching_s},
        {"triangulation", report.triangulation_s},
        {"total", total_s},
        {"baseline_sift_sequential_1_thread", baseline_s},
        {"total_over_baseline", baseline_s > 0.0 ? total_s / baseline_s : 0.0}}},
      {"strong", DepthJson(strong, strong_triangulation_s)},
      {"thesis", DepthJson(thesis, thesis_report.triangulation_s)},
      {"wrong_associations", associations},
      {"thesis_wrong_associations_5mm_or_region_radius",
       {{"verifiable", thesis_associations.verifiable},
        {"wrong", thesis_associations.wrong},
        {"wrong_fraction", thesis_associations.wrong_fraction()}}},
      {"warnings", report.warnings}};
  std::cout << json.dump(2) << "\n";
  return 0;
}

}  // namespace
}  // namespace vilc

int main(int argc, char** argv) {
  try {
    return vilc::Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "map_benchmark: " << e.what() << "\n";
    return 1;
  }
}
