#include "vilc/mapping/feature_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <opencv2/core.hpp>

#include "vilc/mapping/map_evaluation.h"
#include "vilc/mapping/map_testing.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

const std::string kSource = VILC_SOURCE_DIR;

// The first kViews waypoints of the thesis path, rendered once per test
// program with 1 grey level of noise, with their depth buffers.
constexpr int kViews = 6;

struct SimulatedRun {
  CameraModel camera;
  std::vector<MapInputImage> inputs;
  std::vector<cv::Mat> depth;
};

const SimulatedRun& Simulated() {
  static const SimulatedRun* run = [] {
    auto* r = new SimulatedRun;
    r->camera = testing::SmallPhotonfocusCamera(kSource);
    const Scene scene = LoadScene(kSource + "/configs/scenes/thesis_cell.yaml").value();
    const Rig rig = LoadRig(kSource + "/configs/rigs/irb120_photonfocus.yaml").value();
    const ThesisPath path = MakeThesisPath(rig.robot).value();
    const std::unique_ptr<Renderer> renderer = Renderer::Create(scene, r->camera).value();
    for (int i = 0; i < kViews; ++i) {
      SensorOptions sensor;
      sensor.noise_sigma = 1.0;
      sensor.noise_seed = 100 + i;
      const Pose world_from_camera = rig.WorldFromCamera(path.joints[i]);
      RenderResult image = renderer->Render(world_from_camera, sensor);
      EXPECT_TRUE(image.status.ok()) << image.status.ToString();
      r->inputs.push_back({"waypoint_" + std::to_string(i), image.image, world_from_camera});
      r->depth.push_back(image.depth);
    }
    return r;
  }();
  return *run;
}

MapOptions Options(TriangulationMethod method) {
  MapOptions o;
  o.triangulation.method = method;
  return o;
}

// Acceptance 1 and 2 at test scale (the full-resolution numbers come from
// bench/map_benchmark): depth errors against the depth buffer and tracks
// mixing scene points, for both triangulation methods.
// Two views 10 cm apart along x, both looking along +z, of a 7x7 grid of
// points on the plane z = 1 m (20 px apart in the image) with one
// distinct random descriptor per point, the same in both views. Two extra
// features sit in the middle of the grid: one whose second-view pixel has
// the disparity of a point at 0.6 m (a repeated texture element shifted
// along the epipolar line: consistent in both views, off the surface its
// neighbours see), one whose second view lies on the wrong side (no point
// in front of both cameras).
struct TwoViewScene {
  CameraModel camera = CameraModel::Pinhole(640, 480, 500.0, 500.0);
  std::vector<MapInputImage> inputs;
  std::vector<ImageFeatures> features;
  int off_surface = -1;  // keypoint index of the two extra features
  int behind = -1;
};

TwoViewScene MakeTwoViewScene() {
  TwoViewScene scene;
  const Eigen::Vector3d baseline(0.1, 0.0, 0.0);
  for (int view = 0; view < 2; ++view) {
    scene.inputs.push_back({"view_" + std::to_string(view), cv::Mat(480, 640, CV_8UC1, 128),
                            MakePose(Eigen::Matrix3d::Identity(), view * baseline)});
  }
  cv::RNG rng(7);
  std::vector<std::pair<Eigen::Vector2d, double>> pixel_and_disparity;  // in view 0
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 7; ++j) {
      pixel_and_disparity.push_back({{260.0 + 20.0 * i, 180.0 + 20.0 * j}, 500.0 * 0.1 / 1.0});
    }
  }
  scene.off_surface = static_cast<int>(pixel_and_disparity.size());
  pixel_and_disparity.push_back({{330.0, 250.0}, 500.0 * 0.1 / 0.6});
  scene.behind = static_cast<int>(pixel_and_disparity.size());
  pixel_and_disparity.push_back({{310.0, 230.0}, -30.0});
  const int n = static_cast<int>(pixel_and_disparity.size());
  cv::Mat descriptors(n, kSiftDescriptorSize, CV_32FC1);
  rng.fill(descriptors, cv::RNG::UNIFORM, 0.0, 100.0);
  for (int view = 0; view < 2; ++view) {
    ImageFeatures f;
    for (const auto& [pixel, disparity] : pixel_and_disparity) {
      Keypoint k;
      // A camera moved by +x sees the point shifted by -disparity.
      k.pixel = pixel - Eigen::Vector2d(view * disparity, 0.0);
      k.size = 3.0;
      f.keypoints.push_back(k);
    }
    f.descriptors = descriptors.clone();
    scene.features.push_back(f);
  }
  return scene;
}

TEST(FeatureMapTest, SplitsTracksWithoutAPointInFrontOrOffTheirNeighboursSurface) {
  const TwoViewScene scene = MakeTwoViewScene();
  MapBuildReport report;
  const FeatureMap map = BuildFeatureMapFromFeatures(scene.camera, scene.inputs, scene.features,
                                                     Options(TriangulationMethod::kStrong), &report)
                             .value();
  EXPECT_EQ(report.split_inconsistent, 1);
  EXPECT_EQ(report.split_unsupported, 1);
  for (int view = 0; view < 2; ++view) {
    const ReferenceImage& image = map.images[view];
    for (int k = 0; k < image.features.size(); ++k) {
      const Track& track = map.tracks[image.track[k]];
      if (k == scene.off_surface || k == scene.behind) {
        EXPECT_EQ(track.observations.size(), 1u) << "view " << view << " keypoint " << k;
        EXPECT_EQ(image.depth[k], kNoDepth);
      } else {
        ASSERT_EQ(track.observations.size(), 2u) << "view " << view << " keypoint " << k;
        EXPECT_NEAR(image.depth[k], 1.0, 1e-6);
      }
    }
  }
  // Without the checks both wrong tracks stay: the first triangulates at
  // 0.6 m, the second is kept as an untriangulated two-view track.
  MapOptions off = Options(TriangulationMethod::kStrong);
  off.split_inconsistent = false;
  off.depth_support_radius_px = 0.0;
  const FeatureMap unchecked =
      BuildFeatureMapFromFeatures(scene.camera, scene.inputs, scene.features, off).value();
  EXPECT_NEAR(unchecked.images[0].depth[scene.off_surface], 0.6, 1e-6);
  EXPECT_EQ(unchecked.tracks[unchecked.images[0].track[scene.behind]].observations.size(), 2u);
  EXPECT_FALSE(unchecked.tracks[unchecked.images[0].track[scene.behind]].triangulated);
}

TEST(FeatureMapTest, DepthsAgreeWithTheRenderedDepth) {
  const SimulatedRun& run = Simulated();
  MapBuildReport report;
  FeatureMap map =
      BuildFeatureMap(run.camera, run.inputs, Options(TriangulationMethod::kStrong), &report)
          .value();
  EXPECT_TRUE(report.warnings.empty());
  ASSERT_EQ(map.images.size(), static_cast<size_t>(kViews));
  EXPECT_GT(map.NumMultiView(), 1000);
  const DepthErrorStats strong = EvaluateDepths(map, run.depth);
  for (double f : strong.fraction_with_depth) {
    EXPECT_GT(f, 0.6);
  }
  // 1 px at 640x340 is 3.2 px of the full camera: the goals (0.3 %, 1 %)
  // scale accordingly.
  EXPECT_LT(strong.median_relative, 0.003);
  EXPECT_LT(strong.p95_relative, 0.03);
  const AssociationStats associations = EvaluateAssociations(map, run.depth, 0.005, 1.0);
  EXPECT_GT(associations.verifiable, 1000);
  EXPECT_LT(associations.wrong_fraction(), 0.04);

  ASSERT_TRUE(
      TriangulateFeatureMap(Options(TriangulationMethod::kThesis).triangulation, 1, &map, &report)
          .ok());
  EXPECT_EQ(map.method, TriangulationMethod::kThesis);
  const DepthErrorStats thesis = EvaluateDepths(map, run.depth);
  EXPECT_LT(thesis.median_relative, 0.004);
  EXPECT_LT(thesis.p95_relative, 0.04);
  EXPECT_GT(thesis.with_depth, strong.with_depth * 9 / 10);
  // The strong method is the more accurate one.
  EXPECT_LT(strong.median_relative, thesis.median_relative);
}

// The reference run's poses come from the nominal robot model, which is
// off by about a millimetre and a milliradian at every waypoint. Triangulated
// from such poses the depths are off by a few tenths of a percent; the bundle
// adjustment with those poses as priors makes them consistent with the
// images again.
TEST(BundleAdjustmentTest, RestoresTheDepthsWhenTheKnownPosesAreOff) {
  const SimulatedRun& run = Simulated();
  std::vector<MapInputImage> inputs = run.inputs;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1e-3);  // 1 mm, 1 mrad per axis
  for (MapInputImage& input : inputs) {
    const Eigen::Vector3d rotation(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d translation(normal(rng), normal(rng), normal(rng));
    input.world_from_camera =
        input.world_from_camera * PoseFromPositionRotationVector(translation, rotation);
  }
  MapOptions options = Options(TriangulationMethod::kStrong);
  options.adjustment.enabled = false;
  const FeatureMap plain = BuildFeatureMap(run.camera, inputs, options).value();
  options.adjustment.enabled = true;
  MapBuildReport report;
  const FeatureMap adjusted = BuildFeatureMap(run.camera, inputs, options, &report).value();
  ASSERT_TRUE(report.adjustment.ran) << report.adjustment.message;
  EXPECT_EQ(report.adjustment.cameras, kViews);
  EXPECT_LT(report.adjustment.final_rms_px, report.adjustment.initial_rms_px);
  const DepthErrorStats before = EvaluateDepths(plain, run.depth);
  const DepthErrorStats after = EvaluateDepths(adjusted, run.depth);
  std::cout << report.adjustment.message << "; median depth error " << before.median_relative
            << " -> " << after.median_relative << ", 95th percentile " << before.p95_relative
            << " -> " << after.p95_relative << ", with depth " << before.with_depth << " -> "
            << after.with_depth << "\n";
  EXPECT_LT(after.median_relative, 0.5 * before.median_relative);
  EXPECT_LT(after.p95_relative, before.p95_relative);
  EXPECT_GT(after.with_depth, before.with_depth * 9 / 10);
  // Close to the map from the true poses (DepthsAgreeWithTheRenderedDepth).
  EXPECT_LT(after.median_relative, 0.003);
}

// Acceptance 4: the same map with 1 and 2 threads, bit for bit.
TEST(FeatureMapTest, SameMapWithOneAndTwoThreads) {
  const SimulatedRun& run = Simulated();
  std::vector<MapInputImage> inputs(run.inputs.begin(), run.inputs.begin() + 5);
  auto build = [&](int threads) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    cv::setNumThreads(threads);
    FeatureMap map =
        BuildFeatureMap(run.camera, inputs, Options(TriangulationMethod::kStrong)).value();
    cv::setNumThreads(-1);
    return map;
  };
  const FeatureMap one = build(1);
  const FeatureMap two = build(2);
  ASSERT_EQ(one.tracks.size(), two.tracks.size());
  ASSERT_GT(one.NumTriangulated(), 500);
  for (size_t t = 0; t < one.tracks.size(); ++t) {
    ASSERT_EQ(one.tracks[t].observations.size(), two.tracks[t].observations.size());
    for (size_t k = 0; k < one.tracks[t].observations.size(); ++k) {
      EXPECT_EQ(one.tracks[t].observations[k].image, two.tracks[t].observations[k].image);
      EXPECT_EQ(one.tracks[t].observations[k].keypoint, two.tracks[t].observations[k].keypoint);
    }
    EXPECT_EQ(one.tracks[t].triangulated, two.tracks[t].triangulated);
    EXPECT_EQ(one.tracks[t].point_in_world, two.tracks[t].point_in_world);
  }
  for (size_t i = 0; i < one.images.size(); ++i) {
    EXPECT_EQ(one.images[i].depth, two.images[i].depth);
  }
}

// Acceptance 5: an image without texture and one that failed to load are
// skipped with a warning naming them; the rest still builds.
TEST(FeatureMapTest, BadImagesAreSkippedWithWarnings) {
  const SimulatedRun& run = Simulated();
  std::vector<MapInputImage> inputs(run.inputs.begin(), run.inputs.begin() + 4);
  inputs[1].image = cv::Mat(run.camera.height, run.camera.width, CV_8UC1, cv::Scalar(90));
  inputs[2].image = cv::Mat();
  MapBuildReport report;
  StatusOr<FeatureMap> map =
      BuildFeatureMap(run.camera, inputs, Options(TriangulationMethod::kStrong), &report);
  ASSERT_TRUE(map.ok()) << map.status().ToString();
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_THAT(report.warnings[0], HasSubstr("waypoint_1"));
  EXPECT_THAT(report.warnings[0], HasSubstr("no SIFT features"));
  EXPECT_THAT(report.warnings[1], HasSubstr("waypoint_2"));
  EXPECT_THAT(report.warnings[1], HasSubstr("could not be read"));
  EXPECT_FALSE(map->images[1].usable);
  EXPECT_FALSE(map->images[2].usable);
  // Two usable views three waypoints apart: still a depth for 40 % of their features.
  EXPECT_GT(map->images[0].NumWithDepth(), map->images[0].features.size() * 2 / 5);
  EXPECT_GT(map->images[3].NumWithDepth(), map->images[3].features.size() * 2 / 5);

  // A wrongly sized image is skipped too.
  inputs[1].image = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
  report = {};
  ASSERT_TRUE(BuildFeatureMap(run.camera, inputs, MapOptions{}, &report).ok());
  EXPECT_THAT(report.warnings[0], HasSubstr("the image is 10x10 but the camera is 640x340"));
}

TEST(FeatureMapTest, IdenticalPosesHaveNoBaseline) {
  const SimulatedRun& run = Simulated();
  std::vector<MapInputImage> inputs(run.inputs.begin(), run.inputs.begin() + 3);
  for (MapInputImage& in : inputs) {
    in.world_from_camera = run.inputs[0].world_from_camera;
  }
  StatusOr<FeatureMap> map = BuildFeatureMap(run.camera, inputs, MapOptions{});
  ASSERT_FALSE(map.ok());
  EXPECT_EQ(map.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(map.status().message(), HasSubstr("no baseline"));
}

TEST(FeatureMapTest, NeedsTwoUsableImages) {
  const SimulatedRun& run = Simulated();
  std::vector<MapInputImage> inputs(run.inputs.begin(), run.inputs.begin() + 2);
  inputs[1].image = cv::Mat();
  StatusOr<FeatureMap> map = BuildFeatureMap(run.camera, inputs, MapOptions{});
  ASSERT_FALSE(map.ok());
  EXPECT_THAT(map.status().message(), HasSubstr("only 1 of 2 images are usable"));
}

struct MapOptionCase {
  void (*set)(MapOptions*);
  const char* message;
};

TEST(MapOptionsTest, ValidateNamesTheParameter) {
  MapOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.adjustment.enabled = false;
  o.adjustment.pixel_sigma = 0.0;  // not used, not checked
  EXPECT_TRUE(o.Validate().ok());
  const std::vector<MapOptionCase> cases = {
      {[](MapOptions* m) { m->sift.octave_layers = 0; }, "sift.octave_layers must be >= 1, got 0"},
      {[](MapOptions* m) { m->match.ratio = 0.0; },
       "match.ratio must lie in (0, 1] (1 disables the test), got 0"},
      {[](MapOptions* m) { m->triangulation.ransac_iterations = 0; },
       "triangulation.ransac_iterations must be >= 1, got 0"},
      {[](MapOptions* m) { m->adjustment.pixel_sigma = 0.0; },
       "adjustment.pixel_sigma must be > 0, got 0"},
      {[](MapOptions* m) { m->multi_descriptor_ratio = 0.0; },
       "multi_descriptor_ratio must lie in (0, 1], got 0"},
      {[](MapOptions* m) { m->max_epipolar_px = -1.0; },
       "max_epipolar_px must be >= 0 (0 disables), got -1"},
      {[](MapOptions* m) { m->match_views = -1; },
       "match_views must be >= 0 (0 = all earlier images), got -1"},
      {[](MapOptions* m) { m->depth_support_radius_px = -2.0; },
       "depth_support_radius_px must be >= 0 (0 disables), got -2"},
      {[](MapOptions* m) { m->depth_support_tolerance = 0.0; },
       "depth_support_tolerance must be > 0, got 0"},
      {[](MapOptions* m) { m->depth_support_min = 0; }, "depth_support_min must be >= 1, got 0"},
      {[](MapOptions* m) { m->min_baseline = -1.0; }, "min_baseline must be >= 0, got -1"},
  };
  for (const MapOptionCase& c : cases) {
    o = {};
    c.set(&o);
    EXPECT_EQ(o.Validate().message(), c.message);
  }
}

// A hand-made map: two images, three tracks.
using testing::SmallMap;

// The entries that take options check them first and leave the map alone.
TEST(MapOptionsTest, EntriesReturnTheValidationError) {
  MapOptions bad;
  bad.triangulation.min_angle_deg = 90.0;
  const char* message = "triangulation.min_angle_deg must lie in [0, 90), got 90";
  const FeatureMap small = SmallMap();
  std::vector<MapInputImage> inputs(2);
  EXPECT_EQ(BuildFeatureMap(small.camera, inputs, bad).status().message(), message);
  EXPECT_EQ(BuildFeatureMapFromFeatures(small.camera, inputs, std::vector<ImageFeatures>(2), bad)
                .status()
                .message(),
            message);
  FeatureMap map = small;
  const Status triangulated = TriangulateFeatureMap(bad.triangulation, 1, &map);
  EXPECT_EQ(triangulated.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(triangulated.message(), "min_angle_deg must lie in [0, 90), got 90");
  EXPECT_EQ(SplitUnsupportedTracks(bad, &map).status().message(), message);
  EXPECT_EQ(map.images[0].depth, small.images[0].depth);
  EXPECT_EQ(map.tracks.size(), small.tracks.size());
  BundleAdjustmentOptions adjustment;
  adjustment.prior_rotation_sigma = std::numeric_limits<double>::infinity();
  EXPECT_EQ(AdjustFeatureMap(adjustment, &map).message(),
            "prior_rotation_sigma must be finite, got inf");
  EXPECT_TRUE(map.images[1].world_from_camera.isApprox(small.images[1].world_from_camera, 0.0));
}

TEST(BundleAdjustmentOptionsTest, ValidateNamesTheParameter) {
  BundleAdjustmentOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.huber_sigmas = 0.0;
  EXPECT_EQ(o.Validate().message(), "huber_sigmas must be > 0, got 0");
  o = {};
  o.prior_position_sigma = -1e-3;
  EXPECT_EQ(o.Validate().message(), "prior_position_sigma must be > 0, got -0.001");
  o = {};
  o.max_reprojection_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(o.Validate().message(), "max_reprojection_px must be > 0, got nan");
  o = {};
  o.max_iterations = 0;
  EXPECT_EQ(o.Validate().message(), "max_iterations must be >= 1, got 0");
}

TEST(MapEvaluationTest, TruthDepthInterpolatesAndRejectsEdges) {
  cv::Mat depth(4, 4, CV_32FC1, cv::Scalar(2.0f));
  depth.at<float>(1, 2) = 2.01f;
  EXPECT_NEAR(*TruthDepthAt(depth, {1.5, 0.5}), 2.0025, 1e-6);
  depth.at<float>(2, 2) = 3.0f;  // a depth edge
  EXPECT_FALSE(TruthDepthAt(depth, {1.5, 1.5}).has_value());
  depth.at<float>(0, 0) = 0.0f;  // no geometry
  EXPECT_FALSE(TruthDepthAt(depth, {0.2, 0.2}).has_value());
  EXPECT_FALSE(TruthDepthAt(depth, {3.5, 0.5}).has_value());  // outside
}

}  // namespace
}  // namespace vilc
