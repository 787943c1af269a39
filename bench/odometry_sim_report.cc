// Odometry on rendered images of the thesis cell (issue acceptance 4): the reference
// run's images and depth at the 23 waypoints of the thesis path, and current images with
// known deviations (R, t) = T_Cj_Cgt from 0.5 mm / 0.5 mrad up to 0.25 m / 0.3 rad. For
// every deviation level and waypoint: the estimate against the truth, the status and the
// run-level fallback. Prints a table and writes JSON (--json FILE).
//   odometry_sim_report [--residuals ml|demo] [--levels t:r,t:r,...] [--json FILE]

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/so3.h"
#include "vilc/odometry/image_pipeline.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/random.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"

namespace vilc {
namespace {

const std::string kSource = VILC_SOURCE_DIR;

struct Level {
  double translation;  // m, |t|
  double rotation;     // rad, angle of R
};

Eigen::Vector3d RandomUnit(DeterministicRandom* random) {
  Eigen::Vector3d v(random->Normal(), random->Normal(), random->Normal());
  return v.normalized();
}

double Median(std::vector<double> v) {
  if (v.empty()) {
    return 0.0;
  }
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

int Run(int argc, char** argv) {
  std::string residuals = "ml";
  std::string json_path;
  std::vector<Level> levels = {{0.0005, 0.0005}, {0.001, 0.001}, {0.005, 0.005}, {0.01, 0.01},
                               {0.05, 0.05},     {0.1, 0.1},     {0.25, 0.3}};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--residuals") == 0) {
      residuals = argv[i + 1];
    } else if (std::strcmp(argv[i], "--json") == 0) {
      json_path = argv[i + 1];
    } else if (std::strcmp(argv[i], "--levels") == 0) {
      // "t:r,t:r,..." in m and rad
      levels.clear();
      std::string list = argv[i + 1];
      size_t start = 0;
      while (start < list.size()) {
        const size_t end = std::min(list.find(',', start), list.size());
        const std::string item = list.substr(start, end - start);
        const size_t colon = item.find(':');
        if (colon == std::string::npos) {
          std::fprintf(stderr, "--levels: expected t:r, got '%s'\n", item.c_str());
          return 2;
        }
        levels.push_back({std::stod(item.substr(0, colon)), std::stod(item.substr(colon + 1))});
        start = end + 1;
      }
    }
  }
  StatusOr<Scene> scene = LoadScene(kSource + "/configs/scenes/thesis_cell.yaml");
  StatusOr<CameraModel> camera = ReadCameraModel(kSource + "/configs/cameras/photonfocus.yaml");
  StatusOr<Rig> rig = LoadRig(kSource + "/configs/rigs/irb120_photonfocus.yaml");
  if (!scene.ok() || !camera.ok() || !rig.ok()) {
    std::fprintf(stderr, "cannot load the configuration\n");
    return 2;
  }
  StatusOr<ThesisPath> path = MakeThesisPath(rig->robot);
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, *camera);
  if (!path.ok() || !renderer.ok()) {
    std::fprintf(stderr, "cannot build the path or the renderer\n");
    return 2;
  }
  const int n = kThesisWaypoints;
  std::vector<Pose> world_from_reference(n);
  std::vector<RenderResult> reference_images(n);
  for (int i = 0; i < n; ++i) {
    world_from_reference[i] = rig->WorldFromCamera(path->joints[i]);
    reference_images[i] = (*renderer)->Render(world_from_reference[i]);
  }
  std::vector<std::unique_ptr<ReferenceView>> views(n);
  tbb::parallel_for(0, n, [&](int i) {
    StatusOr<ReferenceView> view =
        MakeReferenceView(*camera, reference_images[i].image, reference_images[i].depth, 1.0);
    if (view.ok()) {
      views[i] = std::make_unique<ReferenceView>(std::move(view).value());
    }
  });
  PairOptions options;
  options.estimator.solver.residuals =
      residuals == "demo" ? ResidualForm::kDemo : ResidualForm::kMl;

  nlohmann::ordered_json report = nlohmann::ordered_json::array();
  std::printf("residuals %s; errors of the estimate (or of the fallback) against the truth\n",
              residuals.c_str());
  std::printf("%-18s %5s %6s %12s %12s %12s %12s %8s\n", "level |t| / angle", "ok", "fallbk",
              "med t [mm]", "max t [mm]", "med r [mrad]", "max r [mrad]", "matches");
  for (const Level& level : levels) {
    std::vector<Pose> truth(n);
    std::vector<cv::Mat> current(n);
    std::vector<std::string> render_status(n);
    for (int i = 0; i < n; ++i) {
      DeterministicRandom random(1000 + static_cast<uint64_t>(i));
      truth[i] = MakePose(ExpSO3(level.rotation * RandomUnit(&random)),
                          level.translation * RandomUnit(&random));
      const RenderResult r = (*renderer)->Render(world_from_reference[i] * truth[i].inverse());
      render_status[i] = r.status.ok() ? "ok" : r.status.message();
      current[i] = r.image;
    }
    std::vector<PairResult> results(n);
    tbb::parallel_for(0, n, [&](int i) {
      if (views[i] != nullptr) {
        results[i] = EstimatePair(*camera, *views[i], current[i], options);
      } else {
        results[i].estimate.message = "no reference view";
      }
    });
    std::vector<PoseEstimate> estimates;
    for (const PairResult& r : results) {
      estimates.push_back(r.estimate);
    }
    ApplyFallback(&estimates);
    std::vector<double> t_errors;
    std::vector<double> r_errors;
    int ok = 0;
    int fallback = 0;
    double matches = 0;
    for (int i = 0; i < n; ++i) {
      const PoseEstimate& e = estimates[i];
      const bool has_estimate = e.ok() || e.fallback;
      const double t_error =
          (e.current_from_reference.translation() - truth[i].translation()).norm();
      const double r_error =
          RotationAngle(e.current_from_reference.linear().transpose() * truth[i].linear());
      if (has_estimate) {
        t_errors.push_back(t_error);
        r_errors.push_back(r_error);
      }
      ok += e.ok() ? 1 : 0;
      fallback += e.fallback ? 1 : 0;
      matches += results[i].matches;
      report.push_back({{"translation_m", level.translation},
                        {"rotation_rad", level.rotation},
                        {"waypoint", i},
                        {"render", render_status[i]},
                        {"status", OdometryStatusName(e.status)},
                        {"message", e.message},
                        {"fallback", e.fallback},
                        {"fallback_source", e.fallback_source},
                        {"matches", results[i].matches},
                        {"inliers", e.depth_inliers + e.bearing_inliers},
                        {"translation_error_m", has_estimate ? t_error : -1.0},
                        {"rotation_error_rad", has_estimate ? r_error : -1.0}});
    }
    std::printf("%7.4f m %6.4f rad %5d %6d %12.3f %12.3f %12.3f %12.3f %8.0f\n", level.translation,
                level.rotation, ok, fallback, 1e3 * Median(t_errors),
                t_errors.empty() ? 0.0 : 1e3 * *std::max_element(t_errors.begin(), t_errors.end()),
                1e3 * Median(r_errors),
                r_errors.empty() ? 0.0 : 1e3 * *std::max_element(r_errors.begin(), r_errors.end()),
                matches / n);
    std::fflush(stdout);
  }
  if (!json_path.empty()) {
    std::ofstream(json_path) << report.dump(1) << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace vilc

int main(int argc, char** argv) { return vilc::Run(argc, argv); }
