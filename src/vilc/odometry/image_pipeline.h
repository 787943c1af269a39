#pragma once

// Odometry between a reference image with sparse depth and a current image
// (thesis 3.2.2): SIFT features of the current image matched against the reference
// image's features (kNN + ratio test), then EstimatePose (RANSAC, final solve).

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vilc/camera/camera_model.h"
#include "vilc/features/features.h"
#include "vilc/odometry/pose_solver.h"
#include "vilc/util/status.h"

namespace vilc {

// The reference side: its features and, per keypoint, the point in reference-camera
// coordinates (NaN where there is no depth).
struct ReferenceView {
  ImageFeatures features;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> undistorted_pixels;  // per keypoint, pixels of camera.Undistorted()
  int with_depth = 0;
  std::vector<std::string> warnings;
};

struct PairOptions {
  EstimatorOptions estimator;
  SiftOptions sift;
  MatchOptions match;

  // Each part, its messages prefixed with its path: "estimator.solver.pixel_sigma ...".
  Status Validate() const;
};

// `depth`: empty (no depth), CV_16UC1 with `depth_scale` metres per unit (TUM / 7-Scenes:
// 0.001 or 1/5000; 0 = no depth) or CV_32FC1 in metres. Depth is Z along the optical
// axis, read at the keypoint's nearest pixel; 0, negative and non-finite values mean no
// depth (counted in warnings). Fails for an empty image, an image or depth whose size
// differs from the camera's, or invalid SIFT options (message prefixed "sift.").
StatusOr<ReferenceView> MakeReferenceView(const CameraModel& camera, const cv::Mat& image,
                                          const cv::Mat& depth, double depth_scale,
                                          const SiftOptions& sift = {});

struct PairResult {
  PoseEstimate estimate;
  int reference_features = 0;
  int current_features = 0;
  int matches = 0;
};

// The estimate's status says why when it fails: kInvalidInput for invalid options
// (PairOptions::Validate), an empty image or a size that differs from the camera's,
// kTooFewMatches, ... (pose_solver.h).
PairResult EstimatePair(const CameraModel& camera, const ReferenceView& reference,
                        const cv::Mat& current_image, const PairOptions& options);

// The correspondences of a set of feature matches (current = query, reference = train).
Correspondences MakeCorrespondences(const CameraModel& camera, const ReferenceView& reference,
                                    const ImageFeatures& current,
                                    const std::vector<FeatureMatch>& matches);

}  // namespace vilc
