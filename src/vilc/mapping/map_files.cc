#include "vilc/mapping/map_files.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/util/file_io.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

using Json = nlohmann::ordered_json;

double Median(std::vector<double> v) {
  if (v.empty()) {
    return 0.0;
  }
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

Json PerImageJson(const FeatureMap& map) {
  Json per_image = Json::array();
  for (const ReferenceImage& image : map.images) {
    const int with = image.NumWithDepth();
    per_image.push_back(
        {{"name", image.name},
         {"usable", image.usable},
         {"features", image.features.size()},
         {"with_depth", with},
         {"depth_fraction",
          image.features.empty() ? 0.0 : static_cast<double>(with) / image.features.size()}});
  }
  return per_image;
}

Json SummaryJson(const FeatureMap& map, const MapBuildReport& report) {
  int usable = 0;
  int features = 0;
  for (const ReferenceImage& image : map.images) {
    usable += image.usable ? 1 : 0;
    features += image.features.size();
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
          {"per_image", PerImageJson(map)}};
}

// The image paths of the list and their poses, one per image.
struct InputList {
  std::vector<std::string> paths;
  std::vector<StampedPose> poses;
};

StatusOr<InputList> ReadInputList(const MapFilesRequest& request) {
  StatusOr<std::vector<std::string>> paths = ReadImageList(request.images);
  if (!paths.ok()) {
    return paths.status();
  }
  StatusOr<std::vector<StampedPose>> poses = ReadTumTrajectory(request.poses);
  if (!poses.ok()) {
    return poses.status();
  }
  if (poses->size() != paths->size()) {
    return InvalidArgument("{} has {} poses but {} lists {} images: one pose per image",
                           request.poses, poses->size(), request.images, paths->size());
  }
  return InputList{std::move(paths).value(), std::move(poses).value()};
}

// The images with their poses; an unreadable image stays empty.
std::vector<MapInputImage> LoadInputs(const InputList& list) {
  std::vector<MapInputImage> inputs(list.paths.size());
  for (size_t i = 0; i < list.paths.size(); ++i) {
    inputs[i].name = std::filesystem::path(list.paths[i]).filename().string();
    inputs[i].image = cv::imread(list.paths[i], cv::IMREAD_COLOR);  // empty if unreadable
    inputs[i].world_from_camera = list.poses[i].pose;
  }
  return inputs;
}

Status WriteMapFiles(const MapFiles& files, const std::string& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", out, ec.message());
  }
  if (Status s = CheckJsonFinite(SummaryJson(files.map, files.report), out + "/summary.json");
      !s.ok()) {
    return s;
  }
  for (const Status& s :
       {SaveFeatureMap(files.map, out + "/map.vmap"), ExportPly(files.map, out + "/points.ply"),
        WriteFileAtomic(out + "/summary.json", MapSummaryJson(files, 2) + "\n")}) {
    if (!s.ok()) {
      return s;
    }
  }
  return {};
}

}  // namespace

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

StatusOr<MapOptions> MakeMapOptions(const MapFilesRequest& request) {
  MapOptions options;
  StatusOr<TriangulationMethod> method = ParseTriangulationMethod(request.method);
  if (!method.ok()) {
    return method.status();
  }
  options.triangulation.method = *method;
  if (request.matcher == "flann") {
    options.match.matcher = MatcherType::kFlannKdTree;
  } else if (request.matcher == "brute_force") {
    options.match.matcher = MatcherType::kBruteForce;
  } else {
    return InvalidArgument("unknown --matcher '{}' (flann | brute_force)", request.matcher);
  }
  options.sift.max_features = request.max_features;
  options.sift.contrast_threshold = request.contrast_threshold;
  options.sift.double_image = !request.no_double_image;
  options.match.ratio = request.ratio;
  options.multi_descriptor_ratio = request.ratio;
  options.max_epipolar_px = request.max_epipolar_px;
  options.match_views = request.match_views;
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  return options;
}

StatusOr<MapFiles> BuildMapFiles(const MapFilesRequest& request,
                                 std::vector<std::string>* warnings) {
  StatusOr<MapOptions> options = MakeMapOptions(request);
  if (!options.ok()) {
    return options.status();
  }
  StatusOr<CameraModel> camera = ReadCameraModel(request.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  StatusOr<InputList> list = ReadInputList(request);
  if (!list.ok()) {
    return list.status();
  }
  std::unique_ptr<tbb::global_control> limit;
  if (request.threads > 0) {
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  request.threads);
    cv::setNumThreads(request.threads);
  }
  MapFiles files;
  StatusOr<FeatureMap> map = BuildFeatureMap(*camera, LoadInputs(*list), *options, &files.report);
  warnings->insert(warnings->end(), files.report.warnings.begin(), files.report.warnings.end());
  if (!map.ok()) {
    return map.status();
  }
  files.map = std::move(map).value();
  if (Status s = WriteMapFiles(files, request.out); !s.ok()) {
    return s;
  }
  return files;
}

std::string MapSummaryJson(const MapFiles& files, int indent) {
  return SummaryJson(files.map, files.report).dump(indent);
}

std::string MapSummaryText(const MapFiles& files, const std::string& dir) {
  const Json s = SummaryJson(files.map, files.report);
  std::string text =
      fmt::format("map of {} images ({} usable), {} triangulation\n", s["images"].get<int>(),
                  s["usable_images"].get<int>(), s["method"].get<std::string>());
  text += fmt::format("  features {}, tracks {} ({} seen in 2+ images), triangulated {}\n",
                      s["features"].get<int>(), s["tracks"].get<int>(),
                      s["tracks_multi_view"].get<int>(), s["triangulated"].get<int>());
  text += fmt::format("  median reprojection error {:.3f} px\n",
                      s["median_reprojection_px"].get<double>());
  const auto& t = s["timing_s"];
  text += fmt::format(
      "  time: extraction {:.2f} s, matching {:.2f} s, triangulation {:.2f} s, adjustment {:.2f} "
      "s\n",
      t["extraction"].get<double>(), t["matching"].get<double>(), t["triangulation"].get<double>(),
      t["adjustment"].get<double>());
  if (!s["adjustment"].get<std::string>().empty()) {
    text += "  bundle adjustment: " + s["adjustment"].get<std::string>() + "\n";
  }
  text += "  depth coverage per image:\n";
  for (const auto& image : s["per_image"]) {
    text += fmt::format("    {:<32} {:>6} features {:>6.1f} % with depth{}\n",
                        image["name"].get<std::string>(), image["features"].get<int>(),
                        100.0 * image["depth_fraction"].get<double>(),
                        image["usable"].get<bool>() ? "" : "  (skipped)");
  }
  text += fmt::format("  written: {}/map.vmap, {}/points.ply, {}/summary.json\n", dir, dir, dir);
  return text;
}

}  // namespace vilc
