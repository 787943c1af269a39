#include "vilc/sim/ilc_study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include <nlohmann/json.hpp>

namespace vilc {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Acceptance 5: on the kinematic-only simulation (truth model with joint
// offsets and link errors, thesis path, perfect sensor, no images) every law
// goes from ~0.25 m / 0.35 rad to below 3 mm / 4 mrad; the best law within 10
// runs, measured against the thesis law in the same study.
TEST(IlcStudy, EveryLawReachesTheThesisThresholds) {
  IlcStudyOptions options;
  options.runs = 40;
  StatusOr<IlcStudy> study = RunIlcStudy(options);
  ASSERT_TRUE(study.ok()) << study.status().ToString();
  ASSERT_EQ(study->laws.size(), 3u);
  int best = 1000;
  int thesis = -1;
  for (const IlcStudyLaw& law : study->laws) {
    ASSERT_FALSE(law.runs.empty());
    EXPECT_GT(law.runs.front().ate_position, 0.24) << LearningLawName(law.law);
    EXPECT_GT(law.runs.front().ate_rotation, 0.3) << LearningLawName(law.law);
    EXPECT_GT(law.runs_to_threshold, 0) << LearningLawName(law.law);
    const IlcStudyRun& last = law.runs.back();
    EXPECT_LT(last.ate_position, 3e-3) << LearningLawName(law.law);
    EXPECT_LT(last.ate_rotation, 4e-3) << LearningLawName(law.law);
    int not_usable = 0;
    for (const IlcStudyRun& r : law.runs) {
      not_usable += r.waypoints_not_usable;
    }
    EXPECT_EQ(not_usable, 0) << LearningLawName(law.law);
    if (law.law == LearningLawKind::kThesis) {
      thesis = law.runs_to_threshold;
    } else {
      best = std::min(best, law.runs_to_threshold);
    }
    std::cout << LearningLawName(law.law) << ": " << law.runs.front().ate_position << " m / "
              << law.runs.front().ate_rotation << " rad -> below 3 mm / 4 mrad at run "
              << law.runs_to_threshold
              << " (Table 4.6 window: " << law.convergence_iteration_position << " / "
              << law.convergence_iteration_rotation << ")\n";
  }
  EXPECT_LE(best, 10);
  EXPECT_GT(thesis, best);
}

TEST(IlcStudy, RejectsIncompleteOptions) {
  IlcStudyOptions options;
  options.runs = 0;
  EXPECT_EQ(RunIlcStudy(options).status().message(),
            "the study needs >= 1 run, >= 1 law and 6 values per DH error");
  options.runs = 1;
  options.a_error = {0.0, 0.0};
  EXPECT_FALSE(RunIlcStudy(options).ok());
  options = {};
  options.laws = {};
  EXPECT_FALSE(RunIlcStudy(options).ok());
}

TEST(IlcStudy, SplitsLawNames) {
  EXPECT_THAT(SplitLawNames("thesis,,adaptive,"), ElementsAre("thesis", "adaptive"));
  EXPECT_THAT(SplitLawNames("norm-optimal"), ElementsAre("norm-optimal"));
  EXPECT_TRUE(SplitLawNames(",").empty());
}

TEST(IlcStudy, AppliesSettingsGivenAsText) {
  IlcStudyText text;
  text.laws = "adaptive,predictive";
  text.a_error = "0.001, 0, 0, 0, 0, 0.002";
  const IlcStudyOptions defaults;
  const IlcStudyOptions options = ApplyStudyText(defaults, text).value();
  EXPECT_THAT(options.laws, ElementsAre(LearningLawKind::kAdaptive, LearningLawKind::kPredictive));
  EXPECT_THAT(options.a_error, ElementsAre(0.001, 0.0, 0.0, 0.0, 0.0, 0.002));
  EXPECT_EQ(options.joint_offset, defaults.joint_offset);
  EXPECT_EQ(options.d_error, defaults.d_error);
  EXPECT_EQ(IlcStudyText{}.laws, "thesis,norm-optimal,adaptive");
  text.d_error = "1,2";
  EXPECT_THAT(ApplyStudyText(defaults, text).status().message(), HasSubstr("--d-error: "));
  text.laws = "thesis,p-type";
  EXPECT_EQ(ApplyStudyText(defaults, text).status().message(),
            "--laws: unknown learning law 'p-type' (thesis, norm-optimal, adaptive, predictive)");
}

// The JSON of a hand-made study: the ratio against the thesis law and the
// totals over the runs.
TEST(IlcStudy, JsonSumsTheRunsAndComparesWithTheThesisLaw) {
  IlcStudy study;
  IlcStudyRun a{.ate_position = 0.2,
                .ate_rotation = 0.3,
                .joint_error_rms = 0.1,
                .waypoints_not_usable = 1,
                .waypoints_clamped = 2,
                .rolled_back = true,
                .flags = {{"clamped_step", 2}}};
  IlcStudyRun b{.ate_position = 0.001,
                .ate_rotation = 0.002,
                .joint_error_rms = 0.0005,
                .waypoints_not_usable = 0,
                .waypoints_clamped = 1,
                .rolled_back = false,
                .flags = {{"clamped_step", 1}, {"scaled_velocity", 1}}};
  study.laws.push_back({.law = LearningLawKind::kAdaptive,
                        .runs = {a, b},
                        .runs_to_threshold = 2,
                        .convergence_iteration_position = 2,
                        .convergence_iteration_rotation = -1});
  study.laws.push_back({.law = LearningLawKind::kThesis,
                        .runs = {a, a, a, b},
                        .runs_to_threshold = 4,
                        .convergence_iteration_position = -1,
                        .convergence_iteration_rotation = -1});
  const StatusOr<std::string> text = study.ToJson();
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  const nlohmann::json json = nlohmann::json::parse(*text);
  EXPECT_EQ(json["baseline"], "thesis");
  const nlohmann::json& adaptive = json["laws"][0];
  EXPECT_DOUBLE_EQ(adaptive["runs_ratio_vs_thesis"].get<double>(), 0.5);
  EXPECT_EQ(adaptive["ate_position_m"], nlohmann::json({0.2, 0.001}));
  EXPECT_EQ(adaptive["waypoints_not_usable"], 1);
  EXPECT_EQ(adaptive["waypoints_clamped"], 3);
  EXPECT_EQ(adaptive["rollbacks"], 1);
  EXPECT_EQ(adaptive["flags"]["clamped_step"], 3);
  EXPECT_EQ(adaptive["flags"]["scaled_velocity"], 1);
  EXPECT_EQ(json["laws"][1]["rollbacks"], 3);
  EXPECT_DOUBLE_EQ(json["laws"][1]["runs_ratio_vs_thesis"].get<double>(), 1.0);
}

// A law that diverged has ATEs that are not numbers: the study is an error
// naming the run, never a null in the JSON.
TEST(IlcStudy, JsonOfADivergedLawIsAnError) {
  IlcStudyRun converging;
  converging.ate_position = 0.2;
  IlcStudyRun diverged;
  diverged.ate_position = std::nan("");
  IlcStudy study;
  study.laws.push_back({.law = LearningLawKind::kThesis,
                        .runs = {converging, diverged},
                        .runs_to_threshold = -1,
                        .convergence_iteration_position = -1,
                        .convergence_iteration_rotation = -1});
  const StatusOr<std::string> json = study.ToJson();
  EXPECT_EQ(json.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(json.status().message(),
            "the study: laws[0].ate_position_m[1] is not a finite number: the result is not "
            "usable");
}

}  // namespace
}  // namespace vilc
