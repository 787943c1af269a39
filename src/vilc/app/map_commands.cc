#include "vilc/app/map_commands.h"

#include <memory>
#include <string>
#include <vector>

#include "vilc/app/cli.h"
#include "vilc/mapping/map_files.h"

namespace vilc {
namespace {

struct MapArgs {
  MapFilesRequest request;
  bool json = false;
};

int RunMap(const MapArgs& args, std::ostream& out, std::ostream& err) {
  std::vector<std::string> warnings;
  StatusOr<MapFiles> files = BuildMapFiles(args.request, &warnings);
  ReportWarnings(err, warnings);
  if (!files.ok()) {
    return ReportError(err, files.status());
  }
  out << (args.json ? MapSummaryJson(*files, -1) + "\n" : MapSummaryText(*files, args.request.out));
  return kExitOk;
}

}  // namespace

void RegisterMapCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<MapArgs>();
  MapFilesRequest& r = args->request;
  CLI::App* map = app.add_subcommand(
      "map", "Build the reference feature map from images with known camera poses");
  map->add_option("--camera", r.camera, "camera file (ROS camera_info or OpenCV)")->required();
  map->add_option("--images", r.images,
                  "text file with one image path per line (relative to the file)")
      ->required();
  map->add_option("--poses", r.poses,
                  "TUM trajectory, world_from_camera, one pose per image in list order")
      ->required();
  map->add_option("--out", r.out, "output directory (map.vmap, points.ply, summary.json)")
      ->required();
  map->add_option("--method", r.method, "triangulation: strong | thesis")->capture_default_str();
  map->add_option("--matcher", r.matcher, "flann | brute_force")->capture_default_str();
  map->add_option("--threads", r.threads, "worker threads (0 = all cores)");
  map->add_option("--max-features", r.max_features, "SIFT features per image (0 = all)");
  map->add_option("--contrast-threshold", r.contrast_threshold, "SIFT contrast threshold")
      ->capture_default_str();
  map->add_flag("--no-double-image", r.no_double_image,
                "SIFT from the image's own resolution (about 4x faster, half the features)");
  map->add_option("--ratio", r.ratio, "ratio of the matching tests")->capture_default_str();
  map->add_option("--max-epipolar-px", r.max_epipolar_px,
                  "geometric gate on the known poses, pixels (0 = off)")
      ->capture_default_str();
  map->add_option("--match-views", r.match_views,
                  "match against the map features of this many most similar earlier views "
                  "(0 = the whole map)")
      ->capture_default_str();
  map->add_flag("--json", args->json, "print the summary as JSON");
  map->callback([args, &out, &err, exit_code] { *exit_code = RunMap(*args, out, err); });
}

}  // namespace vilc
