#include "vilc/odometry/image_pipeline.h"

#include <cmath>
#include <limits>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "vilc/odometry/odometry_testing.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"

namespace vilc {
namespace {

using testing::RotationError;
using testing::SimultaneousMotion;
using testing::TranslationError;

// Each part of PairOptions is validated with its path in the message, before the images
// are looked at.
TEST(PairOptions, InvalidPartsAreNamedByTheirPath) {
  EXPECT_TRUE(PairOptions{}.Validate().ok());
  const CameraModel camera = CameraModel::Pinhole(64, 48, 50.0, 50.0);
  const cv::Mat image(48, 64, CV_8UC1, cv::Scalar(128));
  PairOptions options;
  options.estimator.solver.pixel_sigma = 0.0;
  const PairResult result = EstimatePair(camera, ReferenceView{}, image, options);
  EXPECT_EQ(result.estimate.status, OdometryStatus::kInvalidInput);
  EXPECT_EQ(result.estimate.message, "estimator.solver.pixel_sigma must be > 0, got 0");
  options = {};
  options.estimator.min_inliers = -2;
  EXPECT_EQ(options.Validate().message(), "estimator.min_inliers must be >= 0, got -2");
  options = {};
  options.sift.octave_layers = 0;
  EXPECT_EQ(options.Validate().message(), "sift.octave_layers must be >= 1, got 0");
  options = {};
  options.match.ratio = 0.0;
  EXPECT_EQ(EstimatePair(camera, ReferenceView{}, image, options).estimate.message,
            "match.ratio must lie in (0, 1] (1 disables the test), got 0");
  SiftOptions sift;
  sift.sigma = -1.0;
  EXPECT_EQ(MakeReferenceView(camera, image, cv::Mat(), 0.0, sift).status().message(),
            "sift.sigma must be > 0, got -1");
}

// The thesis cell seen through a small camera with the Photonfocus field of view.
class ImagePipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string root = VILC_SOURCE_DIR;
    StatusOr<Scene> scene = LoadScene(root + "/configs/scenes/thesis_cell.yaml");
    ASSERT_TRUE(scene.ok()) << scene.status().ToString();
    camera_ = CameraModel::Pinhole(512, 272, 1090.909 / 4.0, 1090.909 / 4.0);
    StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, camera_);
    ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
    StatusOr<Rig> rig = LoadRig(root + "/configs/rigs/irb120_photonfocus.yaml");
    ASSERT_TRUE(rig.ok()) << rig.status().ToString();
    StatusOr<ThesisPath> path = MakeThesisPath(rig->robot);
    ASSERT_TRUE(path.ok()) << path.status().ToString();
    world_from_reference_ = rig->WorldFromCamera(path->joints[5]);
    renderer_ = std::move(renderer).value().release();
    const RenderResult reference = renderer_->Render(world_from_reference_);
    ASSERT_TRUE(reference.status.ok()) << reference.status.ToString();
    reference_image_ = reference.image;
    reference_depth_ = reference.depth;
  }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  // The current image for (R, t) = T_Cj_Cgt: world_from_current = world_from_reference (R, t)^-1.
  static cv::Mat Current(const Pose& current_from_reference) {
    return renderer_->Render(world_from_reference_ * current_from_reference.inverse()).image;
  }

  static inline CameraModel camera_;
  static inline Renderer* renderer_ = nullptr;
  static inline Pose world_from_reference_;
  static inline cv::Mat reference_image_;
  static inline cv::Mat reference_depth_;

  void RecoversAKnownDeviationFromRenderedImages() {
    StatusOr<ReferenceView> reference =
        MakeReferenceView(camera_, reference_image_, reference_depth_, 1.0);
    ASSERT_TRUE(reference.ok()) << reference.status().ToString();
    EXPECT_GT(reference->with_depth, 50);
    const Pose truth = SimultaneousMotion(0.004, 0.004);
    const cv::Mat current = Current(truth);
    for (ResidualForm form : {ResidualForm::kDemo, ResidualForm::kMl}) {
      PairOptions options;
      options.estimator.solver.residuals = form;
      const PairResult result = EstimatePair(camera_, *reference, current, options);
      ASSERT_TRUE(result.estimate.ok()) << result.estimate.message;
      EXPECT_GT(result.matches, 30);
      // A 4x smaller image than the thesis camera: about 1 mm and 1 mrad.
      EXPECT_LT(TranslationError(result.estimate.current_from_reference, truth), 1.5e-3)
          << ResidualFormName(form);
      EXPECT_LT(RotationError(result.estimate.current_from_reference, truth), 1.5e-3);
    }
  }

  void SixteenBitDepthWithScaleGivesTheSamePoints() {
    cv::Mat millimetres;
    reference_depth_.convertTo(millimetres, CV_16UC1, 1000.0);
    StatusOr<ReferenceView> metres =
        MakeReferenceView(camera_, reference_image_, reference_depth_, 1.0);
    StatusOr<ReferenceView> scaled =
        MakeReferenceView(camera_, reference_image_, millimetres, 0.001);
    ASSERT_TRUE(metres.ok() && scaled.ok());
    ASSERT_EQ(metres->points.size(), scaled->points.size());
    for (size_t i = 0; i < metres->points.size(); ++i) {
      if (metres->points[i].allFinite() && scaled->points[i].allFinite()) {
        EXPECT_NEAR(metres->points[i].z(), scaled->points[i].z(), 0.6e-3);
      }
    }
  }

  // Acceptance 6 at the image level.
  void BadImagesGiveAStatus() {
    StatusOr<ReferenceView> reference =
        MakeReferenceView(camera_, reference_image_, reference_depth_, 1.0);
    ASSERT_TRUE(reference.ok());
    const PairResult empty = EstimatePair(camera_, *reference, cv::Mat(), {});
    EXPECT_EQ(empty.estimate.status, OdometryStatus::kInvalidInput);
    EXPECT_NE(empty.estimate.message.find("empty"), std::string::npos);
    cv::Mat wrong_size;
    cv::resize(reference_image_, wrong_size, cv::Size(256, 136));
    const PairResult mismatched = EstimatePair(camera_, *reference, wrong_size, {});
    EXPECT_EQ(mismatched.estimate.status, OdometryStatus::kInvalidInput);
    // A textureless image has no features.
    const PairResult blank = EstimatePair(
        camera_, *reference, cv::Mat(camera_.height, camera_.width, CV_8UC1, cv::Scalar(128)), {});
    EXPECT_EQ(blank.estimate.status, OdometryStatus::kTooFewMatches);
    EXPECT_FALSE(MakeReferenceView(camera_, cv::Mat(), reference_depth_, 1.0).ok());
    EXPECT_FALSE(MakeReferenceView(camera_, reference_image_, cv::Mat(10, 10, CV_32FC1), 1.0).ok());
    EXPECT_FALSE(MakeReferenceView(camera_, wrong_size, cv::Mat(), 1.0).ok());
  }

  void NanDepthIsUsedAsNoDepth() {
    cv::Mat depth = reference_depth_.clone();
    depth.setTo(std::numeric_limits<float>::quiet_NaN());
    StatusOr<ReferenceView> reference = MakeReferenceView(camera_, reference_image_, depth, 1.0);
    ASSERT_TRUE(reference.ok());
    EXPECT_EQ(reference->with_depth, 0);
    ASSERT_FALSE(reference->warnings.empty());
    const PairResult result =
        EstimatePair(camera_, *reference, Current(SimultaneousMotion(0.004, 0.004)), {});
    // Without depth the scale is not observable: a status, not a silent zero motion.
    EXPECT_EQ(result.estimate.status, OdometryStatus::kScaleUnobservable)
        << result.estimate.message;
    EXPECT_FALSE(result.estimate.ok());
  }
};

// One test: building the renderer for the thesis cell dominates the run time, and
// ctest runs every test in its own process.
TEST_F(ImagePipelineTest, RenderedPairsAndBadInput) {
  {
    SCOPED_TRACE("known deviation");
    RecoversAKnownDeviationFromRenderedImages();
  }
  {
    SCOPED_TRACE("16-bit depth");
    SixteenBitDepthWithScaleGivesTheSamePoints();
  }
  {
    SCOPED_TRACE("bad images");
    BadImagesGiveAStatus();
  }
  {
    SCOPED_TRACE("NaN depth");
    NanDepthIsUsedAsNoDepth();
  }
}

}  // namespace
}  // namespace vilc
