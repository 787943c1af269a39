#include "vilc/sim/snr_study.h"

#include <gtest/gtest.h>

#include <cmath>

#include "vilc/robot/options_testing.h"
#include "vilc/sim/synthetic.h"

namespace vilc {
namespace {

CameraModel SmallPinhole() { return CameraModel::Pinhole(64, 48, 50.0, 50.0); }

TEST(SyntheticOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<SyntheticOptions>({
      {[](auto& o) { o.num_points = -1; }, "num_points must be >= 0, got -1"},
      {[](auto& o) { o.box_min.z() = 11.0; },
       "box_min and box_max must be finite with box_min <= box_max"},
      {[](auto& o) { o.box_max.x() = NAN; },
       "box_min and box_max must be finite with box_min <= box_max"},
      {[](auto& o) { o.depth_ratio = 1.2; }, "depth_ratio must be in [0, 1], got 1.2"},
      {[](auto& o) { o.pixel_sigma = -1.0; }, "pixel_sigma must be finite and >= 0, got -1"},
  });
  SyntheticOptions invalid;
  invalid.depth_ratio = -0.5;
  DeterministicRandom random(1);
  EXPECT_THROW(MakeSyntheticFeatures(SmallPinhole(), Pose::Identity(), invalid, &random),
               ContractViolation);
}

TEST(StudyConfig, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<StudyConfig>({
      {[](auto& c) { c.magnitude = -0.001; }, "magnitude must be finite and >= 0, got -0.001"},
      {[](auto& c) { c.depth_ratio = NAN; }, "depth_ratio must be in [0, 1], got nan"},
      {[](auto& c) { c.num_points = 0; }, "num_points must be >= 1, got 0"},
      {[](auto& c) { c.noise = INFINITY; }, "noise must be finite and >= 0, got inf px"},
  });
}

TEST(StudyPreset, ValidateNamesTheBadFieldAndTheConfiguration) {
  StatusOr<StudyPreset> quick = MakeStudyPreset("quick");
  ASSERT_TRUE(quick.ok()) << quick.status().ToString();
  testing::ExpectValidateMessages<StudyPreset>(
      {
          {[](auto& p) { p.trials = 0; }, "trials must be >= 1, got 0"},
          {[](auto& p) { p.configs[3].num_points = -5; },
           "configs[3]: num_points must be >= 1, got -5"},
      },
      *quick);
  for (const char* name : {"thesis", "efficiency"}) {
    StatusOr<StudyPreset> preset = MakeStudyPreset(name);
    ASSERT_TRUE(preset.ok()) << name;
    EXPECT_TRUE(preset->Validate().ok()) << name << ": " << preset->Validate().message();
  }
  StudyPreset invalid = *quick;
  invalid.trials = -1;
  EXPECT_THROW(RunStudy(invalid, SmallPinhole()), ContractViolation);
}

}  // namespace
}  // namespace vilc
