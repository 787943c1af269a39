#pragma once

// The pose deviation between two images from files (`vilc estimate-pair`,
// docs/odometry.md): the reference side is an image with an optional 16-bit
// depth image, or one reference image of a map directory (`vilc map --out`,
// SESSION/reference/map: its features with the map's depths); the current
// side an image. The result's JSON form.

#include <string>
#include <vector>

#include "vilc/odometry/image_pipeline.h"
#include "vilc/util/status.h"

namespace vilc {

struct PairFilesRequest {
  std::string camera;     // camera file; with reference_map optional (checked against the map's)
  std::string reference;  // reference image, or ...
  std::string reference_depth;   // (its depth PNG, 0 = no depth)
  std::string reference_map;     // ... a map directory
  int waypoint = -1;             // with reference_map: the reference image's index
  double depth_scale = 0.001;    // metres per depth unit (TUM: 1/5000, mm: 0.001)
  std::string current;           // current image
  std::string residuals = "ml";  // demo (thesis) or ml
  double sigma = 1.0;            // keypoint noise, pixels
  bool no_ransac = false;        // start at zero motion without outlier rejection (thesis)
};

// Reads the inputs and estimates the deviation. A status for invalid
// requests and inputs (also an estimate with status kInvalidInput); the
// estimator's outcome otherwise is in the result. The reference view's
// warnings are appended to `warnings` once both images are read.
StatusOr<PairResult> EstimatePairFromFiles(const PairFilesRequest& request,
                                           std::vector<std::string>* warnings);

// status, message, rotation vector and translation of T_Cj_Cgt, inlier and
// match counts, the 6x6 covariance (tx ty tz rx ry rz), errors and
// iterations; indent as nlohmann's dump (-1 = one line).
std::string PairResultJson(const PairResult& result, int indent);

}  // namespace vilc
