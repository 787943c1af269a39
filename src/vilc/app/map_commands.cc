#include "vilc/app/map_commands.h"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

struct MapArgs {
  std::string camera;
  std::string images;
  std::string poses;
  std::string out;
  std::string method = "strong";
  std::string matcher = "flann";
  int threads = 0;
  int max_features = 0;
  double contrast_threshold = MapOptions{}.sift.contrast_threshold;
  double ratio = MapOptions{}.match.ratio;
  double max_epipolar_px = MapOptions{}.max_epipolar_px;
  int match_views = MapOptions{}.match_views;
  bool no_double_image = false;
  bool json = false;
};

int Fail(std::ostream& err, const Status& status) {
  err << "error: " << status.message() << "\n";
  return kExitInvalidInput;
}

// One image path per line; '#' starts a comment; relative paths are taken
// from the list file's directory.
StatusOr<std::vector<std::string>> ReadImageList(const std::string& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  std::vector<std::string> images;
  std::istringstream lines(*text);
  std::string line;
  while (std::getline(lines, line)) {
    line = line.substr(0, line.find('#'));
    line.erase(0, line.find_first_not_of(" \t\r"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (line.empty()) {
      continue;
    }
    const std::filesystem::path p(line);
    images.push_back(p.is_absolute() ? p.string() : (base / p).string());
  }
  if (images.empty()) {
    return InvalidArgument("image list '{}' names no images", path);
  }
  return images;
}

StatusOr<MapOptions> MakeOptions(const MapArgs& args) {
  MapOptions options;
  StatusOr<TriangulationMethod> method = ParseTriangulationMethod(args.method);
  if (!method.ok()) {
    return method.status();
  }
  options.triangulation.method = *method;
  if (args.matcher == "flann") {
    options.match.matcher = MatcherType::kFlannKdTree;
  } else if (args.matcher == "brute_force") {
    options.match.matcher = MatcherType::kBruteForce;
  } else {
    return InvalidArgument("unknown --matcher '{}' (flann | brute_force)", args.matcher);
  }
  options.sift.max_features = args.max_features;
  options.sift.contrast_threshold = args.contrast_threshold;
  options.sift.double_image = !args.no_double_image;
  options.match.ratio = args.ratio;
  options.multi_descriptor_ratio = args.ratio;
  options.max_epipolar_px = args.max_epipolar_px;
  options.match_views = args.match_views;
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  return options;
}

double Median(std::vector<double> v) {
  if (v.empty()) {
    return 0.0;
  }
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

nlohmann::ordered_json Summary(const FeatureMap& map, const MapBuildReport& report) {
  int usable = 0;
  int features = 0;
  nlohmann::ordered_json per_image = nlohmann::ordered_json::array();
  for (const ReferenceImage& image : map.images) {
    usable += image.usable ? 1 : 0;
    features += image.features.size();
    const int with = image.NumWithDepth();
    per_image.push_back(
        {{"name", image.name},
         {"usable", image.usable},
         {"features", image.features.size()},
         {"with_depth", with},
         {"depth_fraction",
          image.features.empty() ? 0.0 : static_cast<double>(with) / image.features.size()}});
  }
  std::vector<double> reprojection;
  for (const Track& t : map.tracks) {
    if (t.triangulated) {
      reprojection.push_back(t.mean_reprojection_px);
    }
  }
  return {{"method", TriangulationMethodName(map.method)},
          {"images", map.images.size()},
          {"usable_images", usable},
          {"features", features},
          {"tracks", map.tracks.size()},
          {"tracks_multi_view", map.NumMultiView()},
          {"triangulated", map.NumTriangulated()},
          {"median_reprojection_px", Median(reprojection)},
          {"timing_s",
           {{"extraction", report.extraction_s},
            {"matching", report.matching_s},
            {"triangulation", report.triangulation_s},
            {"adjustment", report.adjustment_s}}},
          {"adjustment", report.adjustment.message},
          {"warnings", report.warnings},
          {"per_image", per_image}};
}

void PrintSummary(const nlohmann::ordered_json& s, const std::string& dir, std::ostream& out) {
  out << fmt::format("map of {} images ({} usable), {} triangulation\n", s["images"].get<int>(),
                     s["usable_images"].get<int>(), s["method"].get<std::string>());
  out << fmt::format("  features {}, tracks {} ({} seen in 2+ images), triangulated {}\n",
                     s["features"].get<int>(), s["tracks"].get<int>(),
                     s["tracks_multi_view"].get<int>(), s["triangulated"].get<int>());
  out << fmt::format("  median reprojection error {:.3f} px\n",
                     s["median_reprojection_px"].get<double>());
  const auto& t = s["timing_s"];
  out << fmt::format(
      "  time: extraction {:.2f} s, matching {:.2f} s, triangulation {:.2f} s, adjustment {:.2f} "
      "s\n",
      t["extraction"].get<double>(), t["matching"].get<double>(), t["triangulation"].get<double>(),
      t["adjustment"].get<double>());
  if (!s["adjustment"].get<std::string>().empty()) {
    out << "  bundle adjustment: " << s["adjustment"].get<std::string>() << "\n";
  }
  out << "  depth coverage per image:\n";
  for (const auto& image : s["per_image"]) {
    out << fmt::format("    {:<32} {:>6} features {:>6.1f} % with depth{}\n",
                       image["name"].get<std::string>(), image["features"].get<int>(),
                       100.0 * image["depth_fraction"].get<double>(),
                       image["usable"].get<bool>() ? "" : "  (skipped)");
  }
  out << fmt::format("  written: {}/map.vmap, {}/points.ply, {}/summary.json\n", dir, dir, dir);
}

int RunMap(const MapArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<MapOptions> options = MakeOptions(args);
  if (!options.ok()) {
    return Fail(err, options.status());
  }
  StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
  if (!camera.ok()) {
    return Fail(err, camera.status());
  }
  StatusOr<std::vector<std::string>> paths = ReadImageList(args.images);
  if (!paths.ok()) {
    return Fail(err, paths.status());
  }
  StatusOr<std::vector<StampedPose>> poses = ReadTumTrajectory(args.poses);
  if (!poses.ok()) {
    return Fail(err, poses.status());
  }
  if (poses->size() != paths->size()) {
    return Fail(err, InvalidArgument("{} has {} poses but {} lists {} images: one pose per image",
                                     args.poses, poses->size(), args.images, paths->size()));
  }
  std::unique_ptr<tbb::global_control> limit;
  if (args.threads > 0) {
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  args.threads);
    cv::setNumThreads(args.threads);
  }
  std::vector<MapInputImage> inputs(paths->size());
  for (size_t i = 0; i < paths->size(); ++i) {
    inputs[i].name = std::filesystem::path((*paths)[i]).filename().string();
    inputs[i].image = cv::imread((*paths)[i], cv::IMREAD_COLOR);  // empty if unreadable
    inputs[i].world_from_camera = (*poses)[i].pose;
  }
  MapBuildReport report;
  StatusOr<FeatureMap> map = BuildFeatureMap(*camera, inputs, *options, &report);
  for (const std::string& w : report.warnings) {
    err << "warning: " << w << "\n";
  }
  if (!map.ok()) {
    return Fail(err, map.status());
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) {
    return Fail(err, IoError("cannot create '{}': {}", args.out, ec.message()));
  }
  const nlohmann::ordered_json summary = Summary(*map, report);
  for (const Status& s :
       {SaveFeatureMap(*map, args.out + "/map.vmap"), ExportPly(*map, args.out + "/points.ply"),
        WriteFileAtomic(args.out + "/summary.json", summary.dump(2) + "\n")}) {
    if (!s.ok()) {
      return Fail(err, s);
    }
  }
  if (args.json) {
    out << summary.dump() << "\n";
  } else {
    PrintSummary(summary, args.out, out);
  }
  return kExitOk;
}

}  // namespace

void RegisterMapCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* map = app.add_subcommand(
      "map", "Build the reference feature map from images with known camera poses");
  map->add_option("--camera", args->camera, "camera file (ROS camera_info or OpenCV)")->required();
  map->add_option("--images", args->images,
                  "text file with one image path per line (relative to the file)")
      ->required();
  map->add_option("--poses", args->poses,
                  "TUM trajectory, world_from_camera, one pose per image in list order")
      ->required();
  map->add_option("--out", args->out, "output directory (map.vmap, points.ply, summary.json)")
      ->required();
  map->add_option("--method", args->method, "triangulation: strong | thesis")
      ->capture_default_str();
  map->add_option("--matcher", args->matcher, "flann | brute_force")->capture_default_str();
  map->add_option("--threads", args->threads, "worker threads (0 = all cores)");
  map->add_option("--max-features", args->max_features, "SIFT features per image (0 = all)");
  map->add_option("--contrast-threshold", args->contrast_threshold, "SIFT contrast threshold")
      ->capture_default_str();
  map->add_flag("--no-double-image", args->no_double_image,
                "SIFT from the image's own resolution (about 4x faster, half the features)");
  map->add_option("--ratio", args->ratio, "ratio of the matching tests")->capture_default_str();
  map->add_option("--max-epipolar-px", args->max_epipolar_px,
                  "geometric gate on the known poses, pixels (0 = off)")
      ->capture_default_str();
  map->add_option("--match-views", args->match_views,
                  "match against the map features of this many most similar earlier views "
                  "(0 = the whole map)")
      ->capture_default_str();
  map->add_flag("--json", args->json, "print the summary as JSON");
  map->callback([args, &out, &err, exit_code] { *exit_code = RunMap(*args, out, err); });
}

}  // namespace vilc
