#pragma once

// The reference feature map (thesis 3.2.1) from files (`vilc map`): a list
// of images with one known camera pose each (TUM, world_from_camera), the
// map settings given as text, and the output directory: map.vmap (binary
// map), points.ply (point cloud) and summary.json.

#include <string>
#include <vector>

#include "vilc/mapping/feature_map.h"
#include "vilc/util/status.h"

namespace vilc {

// One image path per line; '#' starts a comment; relative paths are taken
// from the list file's directory.
StatusOr<std::vector<std::string>> ReadImageList(const std::string& path);

struct MapFilesRequest {
  std::string camera;             // camera file
  std::string images;             // ReadImageList
  std::string poses;              // TUM trajectory, one pose per image in list order
  std::string out;                // output directory, created when missing
  std::string method = "strong";  // triangulation: strong | thesis
  std::string matcher = "flann";  // flann | brute_force
  int threads = 0;                // worker threads, 0 = all cores
  int max_features = 0;           // SIFT features per image, 0 = all
  double contrast_threshold = MapOptions{}.sift.contrast_threshold;
  double ratio = MapOptions{}.match.ratio;  // of both matching tests
  double max_epipolar_px = MapOptions{}.max_epipolar_px;
  int match_views = MapOptions{}.match_views;
  bool no_double_image = false;  // SIFT from the image's own resolution
};

// The validated MapOptions of a request.
StatusOr<MapOptions> MakeMapOptions(const MapFilesRequest& request);

struct MapFiles {
  FeatureMap map;
  MapBuildReport report;
};

// Builds the map and writes the three files. The warnings of the build are
// appended to `warnings` also when it fails.
StatusOr<MapFiles> BuildMapFiles(const MapFilesRequest& request,
                                 std::vector<std::string>* warnings);

// The summary: counts, median reprojection error, timing, warnings and the
// depth coverage of every image; as JSON (indent as nlohmann's dump: -1 =
// one line) or as text naming the files written to `dir`.
std::string MapSummaryJson(const MapFiles& files, int indent);
std::string MapSummaryText(const MapFiles& files, const std::string& dir);

}  // namespace vilc
