#include "vilc/robot/ik_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "vilc/robot/irb120.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

TEST(IkReport, SolvesEveryNearSeedSampleAndCountsTheSolves) {
  IkReportOptions options;
  options.samples = 40;
  options.seed = 3;
  StatusOr<IkReport> report = RunIkReport(Irb120Model(), options);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_EQ(report->robot, Irb120Model().name());
  EXPECT_EQ(report->near_seed.solved, 40);
  EXPECT_GE(report->random_seed.solved, 39);
  EXPECT_EQ(report->near_seed.microseconds.size(), 40u);
  EXPECT_EQ(report->random_seed.microseconds.size(), 40u);
  EXPECT_GT(report->near_seed.iterations, 0);
  // The near seed is within 0.1 rad: nearly always the generating branch.
  EXPECT_GE(report->near_seed.same_branch, 36);

  const nlohmann::json json = nlohmann::json::parse(report->ToJson().value());
  const nlohmann::json& near = json["near_seed"];
  EXPECT_EQ(near["samples"], 40);
  EXPECT_DOUBLE_EQ(near["success_rate"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(near["same_branch_rate"].get<double>(), report->near_seed.same_branch / 40.0);
  EXPECT_DOUBLE_EQ(near["mean_iterations"].get<double>(), report->near_seed.iterations / 40.0);
  const std::vector<double>& t = report->random_seed.microseconds;
  EXPECT_DOUBLE_EQ(json["random_seed"]["max_us"].get<double>(),
                   *std::max_element(t.begin(), t.end()));
  EXPECT_FALSE(json["random_seed"].contains("same_branch_rate"));
  EXPECT_THAT(report->Text(), HasSubstr("IK report for " + report->robot +
                                        " (40 random reachable poses, seed 3)\n"));
  EXPECT_THAT(report->Text(), HasSubstr("  near_seed    success 100.00 %"));
}

TEST(IkReport, SameSeedSameSolves) {
  IkReportOptions options;
  options.samples = 10;
  const IkReport a = RunIkReport(Irb120Model(), options).value();
  const IkReport b = RunIkReport(Irb120Model(), options).value();
  EXPECT_EQ(a.near_seed.iterations, b.near_seed.iterations);
  EXPECT_EQ(a.random_seed.iterations, b.random_seed.iterations);
}

TEST(IkReport, RejectsBadOptions) {
  IkReportOptions options;
  options.samples = 0;
  EXPECT_EQ(RunIkReport(Irb120Model(), options).status().message(),
            "--samples must be positive and --near-radius above 0");
  options.samples = 5;
  options.near_radius = 0.0;
  EXPECT_FALSE(RunIkReport(Irb120Model(), options).ok());
  // A radius of 1e308 would draw seeds from an overflowing range (NaN).
  options.near_radius = 1e308;
  EXPECT_EQ(RunIkReport(Irb120Model(), options).status().message(),
            "--samples must be at most 1000000 and --near-radius at most 2 pi, got 5 and 1e+308");
}

// JSON has no NaN: a report whose figures are not numbers is an error naming
// the figure, never null.
TEST(IkReport, JsonOfANonFiniteFigureIsAnError) {
  IkReport report;
  report.options.samples = 1;
  report.near_seed.microseconds = {12.0};
  report.random_seed.microseconds = {std::nan("")};
  const StatusOr<std::string> json = report.ToJson();
  EXPECT_EQ(json.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(json.status().message(),
            "the IK report: random_seed.median_us is not a finite number: the result is not "
            "usable");
}

}  // namespace
}  // namespace vilc
