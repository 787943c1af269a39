#include "vilc/app/ilc_commands.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "vilc/app/cli_testing.h"

namespace vilc {
namespace {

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
    EXPECT_GT(law.runs.front().ate_position, 0.24) << law.law;
    EXPECT_GT(law.runs.front().ate_rotation, 0.3) << law.law;
    EXPECT_GT(law.runs_to_threshold, 0) << law.law;
    const IlcStudyRun& last = law.runs.back();
    EXPECT_LT(last.ate_position, 3e-3) << law.law;
    EXPECT_LT(last.ate_rotation, 4e-3) << law.law;
    int not_usable = 0;
    for (const IlcStudyRun& r : law.runs) {
      not_usable += r.waypoints_not_usable;
    }
    EXPECT_EQ(not_usable, 0) << law.law;
    if (law.law == "thesis") {
      thesis = law.runs_to_threshold;
    } else {
      best = std::min(best, law.runs_to_threshold);
    }
    std::cout << law.law << ": " << law.runs.front().ate_position << " m / "
              << law.runs.front().ate_rotation << " rad -> below 3 mm / 4 mrad at run "
              << law.runs_to_threshold
              << " (Table 4.6 window: " << law.convergence_iteration_position << " / "
              << law.convergence_iteration_rotation << ")\n";
  }
  EXPECT_LE(best, 10);
  EXPECT_GT(thesis, best);
}

TEST(IlcStudy, CommandPrintsJson) {
  const auto run = testing::Vilc({"bench", "ilc", "--runs", "3", "--laws", "thesis,adaptive"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  ASSERT_EQ(j["laws"].size(), 2u);
  EXPECT_EQ(j["laws"][0]["law"], "thesis");
  EXPECT_EQ(j["laws"][1]["ate_position_m"].size(), 3u);
  const auto bad = testing::Vilc({"bench", "ilc", "--laws", "p-type"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown learning law 'p-type'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace vilc
