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
//   - the build's CPU time per stage and the load average around it (the
//     machine may be shared: wall times alone say little then);
//   --dump-wrong FILE writes one JSON line per wrong track (observations,
//   truth points, depth range around each keypoint, the true correspondent
//   of the farthest pair) for finding out why it is wrong; --skip-thesis
//   leaves out the thesis method's second build; --no-double-image starts
//   SIFT at the image's own resolution (SiftOptions::double_image);
//   --no-adjustment leaves out the bundle adjustment (the triangulated
//   depths of each method as they are).
//
//   map_benchmark [--threads N] [--scale S] [--match-views M] [--ratio R]
//                 [--max-epipolar-px E] [--flann-trees T] [--flann-checks C]
//                 [--no-baseline] [--support-radius PX] [--support-tolerance F]
//                 [--contrast-threshold C] [--no-double-image] [--no-adjustment]
//                 [--skip-thesis] [--dump-wrong FILE]

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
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
#include "vilc/mapping/map_testing.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"

namespace vilc {
namespace {

const std::string kSource = VILC_SOURCE_DIR;

// The machine's 1-minute load average (the benchmark's machine may be shared).
double LoadAverage() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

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

// Largest over smallest depth minus one in a square of the given radius
// around a pixel (how much the surface varies under a keypoint), -1 if none.
double DepthRange(const cv::Mat& depth, const Eigen::Vector2d& pixel, double radius) {
  const int r = static_cast<int>(std::ceil(radius));
  const int u = static_cast<int>(std::lround(pixel.x()));
  const int v = static_cast<int>(std::lround(pixel.y()));
  float lo = 1e9f;
  float hi = 0.0f;
  for (int y = std::max(0, v - r); y <= std::min(depth.rows - 1, v + r); ++y) {
    for (int x = std::max(0, u - r); x <= std::min(depth.cols - 1, u + r); ++x) {
      const float d = depth.at<float>(y, x);
      if (d > 0) {
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
    }
  }
  return hi > 0 ? hi / lo - 1.0 : -1.0;
}

// The keypoint of image b nearest to where a's truth point projects.
nlohmann::ordered_json TrueCorrespondent(const FeatureMap& map, const std::vector<cv::Mat>& truth,
                                         const Observation& oa, const Observation& ob) {
  const ReferenceImage& ia = map.images[oa.image];
  const ReferenceImage& ib = map.images[ob.image];
  const Keypoint& ka = ia.features.keypoints[oa.keypoint];
  const std::optional<double> d = TruthDepthAt(truth[oa.image], ka.pixel);
  if (!d) {
    return nullptr;
  }
  const Eigen::Vector3d p = ia.world_from_camera * (*map.camera.Unproject(ka.pixel) * *d);
  const std::optional<Eigen::Vector2d> proj =
      map.camera.Project(ib.world_from_camera.inverse() * p);
  if (!proj) {
    return nullptr;
  }
  int best = -1;
  double bd = 1e9;
  for (int k = 0; k < ib.features.size(); ++k) {
    const double dd = (ib.features.keypoints[k].pixel - *proj).norm();
    if (dd < bd) {
      bd = dd;
      best = k;
    }
  }
  const cv::Mat qa = ia.features.descriptors.row(oa.keypoint);
  const int tb = ib.track[best];
  return {{"kp", best},
          {"px", bd},
          {"track", tb},
          {"track_n", map.tracks[tb].observations.size()},
          {"desc_to_a", cv::norm(qa, ib.features.descriptors.row(best), cv::NORM_L2)},
          {"wrong_desc_to_a", cv::norm(qa, ib.features.descriptors.row(ob.keypoint), cv::NORM_L2)},
          {"size", ib.features.keypoints[best].size}};
}

// --dump-wrong: one JSON line per track that either association check
// rejects, with what is needed to see why (see the header comment).
void DumpWrong(const FeatureMap& map, const std::vector<cv::Mat>& truth, const std::string& path) {
  std::vector<int> image_wrong;
  EvaluateAssociationsInImage(map, truth, 2.0, 1.0, &image_wrong);
  std::ofstream out(path);
  const double focal = 0.5 * (map.camera.fx + map.camera.fy);
  for (size_t t = 0; t < map.tracks.size(); ++t) {
    const Track& track = map.tracks[t];
    if (track.observations.size() < 2) {
      continue;
    }
    nlohmann::ordered_json obs = nlohmann::ordered_json::array();
    std::vector<Eigen::Vector3d> pts;
    std::vector<double> rad;
    std::vector<int> idx;
    for (size_t k = 0; k < track.observations.size(); ++k) {
      const Observation& o = track.observations[k];
      const ReferenceImage& image = map.images[o.image];
      const Keypoint& kp = image.features.keypoints[o.keypoint];
      const std::optional<double> d = TruthDepthAt(truth[o.image], kp.pixel);
      nlohmann::ordered_json j = {
          {"image", o.image},
          {"kp", o.keypoint},
          {"u", kp.pixel.x()},
          {"v", kp.pixel.y()},
          {"size", kp.size},
          {"depth", image.depth[o.keypoint]},
          {"edge1", DepthRange(truth[o.image], kp.pixel, 1.5)},
          {"edge_region", DepthRange(truth[o.image], kp.pixel, std::max(2.0, kp.size / 2))}};
      if (d) {
        StatusOr<Eigen::Vector3d> ray = map.camera.Unproject(kp.pixel);
        const Eigen::Vector3d p = image.world_from_camera * (*ray * *d);
        j["truth_depth"] = *d;
        j["truth"] = {p.x(), p.y(), p.z()};
        pts.push_back(p);
        rad.push_back(0.5 * kp.size * *d / focal);
        idx.push_back(static_cast<int>(k));
      }
      obs.push_back(j);
    }
    if (pts.size() < 2) {
      continue;
    }
    double worst = 0;
    int wa = -1;
    int wb = -1;
    bool mixed = false;
    for (size_t a = 0; a < pts.size(); ++a) {
      for (size_t b = a + 1; b < pts.size(); ++b) {
        const double dist = (pts[a] - pts[b]).norm();
        const double allowed = std::max(0.005, std::max(rad[a], rad[b]));
        mixed = mixed || dist > allowed;
        if (dist - allowed > worst || wa < 0) {
          worst = dist - allowed;
          wa = idx[a];
          wb = idx[b];
        }
      }
    }
    const bool in_image =
        std::binary_search(image_wrong.begin(), image_wrong.end(), static_cast<int>(t));
    if (!mixed && !in_image) {
      continue;
    }
    // Pixel offset in image a between a's keypoint and the projection of b's truth point.
    const Observation& oa = track.observations[wa];
    const Observation& ob = track.observations[wb];
    const Keypoint& ka = map.images[oa.image].features.keypoints[oa.keypoint];
    const std::optional<double> db =
        TruthDepthAt(truth[ob.image], map.images[ob.image].features.keypoints[ob.keypoint].pixel);
    const Eigen::Vector3d pb =
        map.images[ob.image].world_from_camera *
        (*map.camera.Unproject(map.images[ob.image].features.keypoints[ob.keypoint].pixel) * *db);
    const std::optional<Eigen::Vector2d> proj =
        map.camera.Project(map.images[oa.image].world_from_camera.inverse() * pb);
    nlohmann::ordered_json j = {
        {"track", t},
        {"metric_wrong", mixed},
        {"image_wrong", in_image},
        {"n", track.observations.size()},
        {"triangulated", track.triangulated},
        {"reproj", track.mean_reprojection_px},
        {"excess_m", worst},
        {"a", oa.image},
        {"b", ob.image},
        {"baseline", (map.images[oa.image].world_from_camera.translation() -
                      map.images[ob.image].world_from_camera.translation())
                         .norm()},
        {"offset_px_in_a", proj ? (*proj - ka.pixel).norm() : -1.0},
        {"true_in_b", TrueCorrespondent(map, truth, oa, ob)},
        {"true_in_a", TrueCorrespondent(map, truth, ob, oa)},
        {"point", {track.point_in_world.x(), track.point_in_world.y(), track.point_in_world.z()}},
        {"obs", obs}};
    out << j.dump() << "\n";
  }
}

int Run(int argc, char** argv) {
  int threads = 2;
  double scale = 1.0;
  bool baseline = true;
  bool skip_thesis = false;
  double support_radius = MapOptions{}.depth_support_radius_px;
  double support_tolerance = MapOptions{}.depth_support_tolerance;
  std::string dump_wrong;
  int match_views = MapOptions{}.match_views;
  double ratio = MapOptions{}.match.ratio;
  double epipolar = MapOptions{}.max_epipolar_px;
  int trees = MapOptions{}.match.flann_trees;
  int checks = MapOptions{}.match.flann_checks;
  bool double_image = MapOptions{}.sift.double_image;
  double contrast = MapOptions{}.sift.contrast_threshold;
  bool adjustment = MapOptions{}.adjustment.enabled;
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
    } else if (a == "--support-radius" && i + 1 < argc) {
      support_radius = std::atof(argv[++i]);
    } else if (a == "--support-tolerance" && i + 1 < argc) {
      support_tolerance = std::atof(argv[++i]);
    } else if (a == "--contrast-threshold" && i + 1 < argc) {
      contrast = std::atof(argv[++i]);
    } else if (a == "--no-adjustment") {
      adjustment = false;
    } else if (a == "--no-double-image") {
      double_image = false;
    } else if (a == "--skip-thesis") {
      skip_thesis = true;
    } else if (a == "--dump-wrong" && i + 1 < argc) {
      dump_wrong = argv[++i];
    } else {
      std::cerr << "usage: map_benchmark [--threads N] [--scale S] [--match-views M] [--ratio R] "
                   "[--max-epipolar-px E] [--flann-trees T] [--flann-checks C] [--no-baseline] "
                   "[--support-radius PX] [--support-tolerance F] [--contrast-threshold C] "
                   "[--no-double-image] [--no-adjustment] "
                   "[--skip-thesis] [--dump-wrong FILE]\n";
      return 2;
    }
  }
  const Scene scene = OrDie(LoadScene(kSource + "/configs/scenes/thesis_cell.yaml"), "scene");
  const CameraModel camera = testing::ScaledCamera(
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
  options.sift.double_image = double_image;
  options.sift.contrast_threshold = contrast;
  options.adjustment.enabled = adjustment;
  options.match.ratio = ratio;
  options.multi_descriptor_ratio = ratio;  // the same ratio for both tests
  options.max_epipolar_px = epipolar;
  options.match.flann_trees = trees;
  options.match.flann_checks = checks;
  options.depth_support_radius_px = support_radius;
  options.depth_support_tolerance = support_tolerance;
  const double load_before = LoadAverage();
  MapBuildReport report;
  FeatureMap map = OrDie(BuildFeatureMap(camera, inputs, options, &report), "map");
  const double total_s =
      report.extraction_s + report.matching_s + report.triangulation_s + report.adjustment_s;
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

  // In the images: 1, 2 px or the SIFT region radius.
  for (const double tolerance : {1.0, 2.0}) {
    const AssociationStats a = EvaluateAssociationsInImage(map, truth, tolerance, 1.0);
    associations["image_" + std::to_string(static_cast<int>(tolerance)) + "px_or_region_radius"] = {
        {"tracks_multi_view", a.tracks},
        {"verifiable", a.verifiable},
        {"wrong", a.wrong},
        {"wrong_fraction", a.wrong_fraction()},
        {"triangulated_verifiable", a.triangulated_verifiable},
        {"triangulated_wrong", a.triangulated_wrong}};
  }
  if (!dump_wrong.empty()) {
    DumpWrong(map, truth, dump_wrong);
  }
  if (skip_thesis) {
    std::cout << "time " << report.extraction_s << " " << report.extraction_cpu_s << " "
              << report.matching_s << " " << report.matching_cpu_s << " " << report.triangulation_s
              << " " << report.triangulation_cpu_s << " load " << load_before << " "
              << LoadAverage() << " split " << report.split_inconsistent << " "
              << report.split_unsupported << " tracks " << map.tracks.size() << " multi "
              << map.NumMultiView() << " triangulated " << map.NumTriangulated() << "\n";
    std::cout << associations.dump(2) << "\n"
              << DepthJson(strong, strong_triangulation_s).dump(2) << "\n";
    return 0;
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
      {"sift_double_image", double_image},
      {"sift_contrast_threshold", contrast},
      {"adjustment", adjustment},
      {"render_s", render_s},
      {"features", features},
      {"tracks", map.tracks.size()},
      {"tracks_multi_view", map.NumMultiView()},
      {"timing_s",
       {{"extraction", report.extraction_s},
        {"matching", report.matching_s},
        {"triangulation", report.triangulation_s},
        {"adjustment", report.adjustment_s},
        {"total", total_s},
        {"extraction_cpu", report.extraction_cpu_s},
        {"matching_cpu", report.matching_cpu_s},
        {"triangulation_cpu", report.triangulation_cpu_s},
        {"adjustment_cpu", report.adjustment_cpu_s},
        {"total_cpu", report.extraction_cpu_s + report.matching_cpu_s + report.triangulation_cpu_s +
                          report.adjustment_cpu_s},
        {"load_average_1min_before", load_before},
        {"load_average_1min_after", LoadAverage()},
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
