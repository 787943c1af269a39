#include "vilc/report/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "vilc/report/plots.h"
#include "vilc/report/summary.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc::report {
namespace {

using PlainJson = nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr int kRuns = 12;

// Estimated position ATE of run r: halves each run from 0.25 m towards 0.4 mm.
double PositionEstimated(int r) { return 0.25 * std::pow(0.5, r - 1) + 0.0004; }
double RotationEstimated(int r) { return 0.3 * std::pow(0.5, r - 1) + 0.0009; }

PlainJson AteJson(double position, double rotation) {
  return {{"position_m", position}, {"rotation_rad", rotation}};
}

PlainJson Trial(const std::string& law, double speed, int converged_position,
                int converged_rotation, bool dynamic) {
  PlainJson runs = PlainJson::array();
  for (int r = 1; r <= kRuns; ++r) {
    PlainJson run = {
        {"run", r},
        {"ate_estimated", AteJson(PositionEstimated(r), RotationEstimated(r))},
        {"ate_true", AteJson(0.98 * PositionEstimated(r), 0.99 * RotationEstimated(r))},
        {"execution_time_s", 3.19 + 0.01 * r},
        {"joint_error_mean_estimated",
         {0.02 * std::pow(0.6, r), -0.01, 0.005, 0.0, 0.001, -0.6 * std::pow(0.6, r)}},
        {"failed_waypoints", 0},
        {"fallbacks", 0},
        {"clamps", 0},
        {"rolled_back", false}};
    if (dynamic) {
      run["dynamic_ate_estimated"] = AteJson(0.01 * std::pow(0.7, r), 0.02 * std::pow(0.7, r));
      run["dynamic_ate_true"] = AteJson(0.011 * std::pow(0.7, r), 0.021 * std::pow(0.7, r));
    }
    runs.push_back(run);
  }
  PlainJson trial = {
      {"name", fmt::format("{}@{:.0f}%", law, 100 * speed)},
      {"law", law},
      {"speed", speed},
      {"tcp_velocity_mps", {{"mean", 0.18}, {"std", 0.03}}},
      {"initial_ate", AteJson(0.246, 0.299)},
      {"initial_execution_time_s", 3.19},
      {"runs", runs},
      {"converged_run", {{"position", converged_position}, {"rotation", converged_rotation}}},
      {"converged_run_true", {{"position", converged_position + 1}, {"rotation", nullptr}}},
      {"final_ate_estimated",
       {{"position_m", 0.000412},
        {"rotation_rad", 0.00093},
        {"position_std_m", 0.00002},
        {"rotation_std_rad", 0.00005}}},
      {"final_ate_true",
       {{"position_m", 0.000405},
        {"rotation_rad", 0.00092},
        {"position_std_m", 0.00001},
        {"rotation_std_rad", 0.00004}}},
      {"execution_time_s",
       {{"initial", 3.19}, {"run_1", 3.2}, {"run_50", nullptr}, {"run_100", nullptr}}},
      {"counts",
       {{"clamps", 2},
        {"rollbacks", 1},
        {"fallbacks", 3},
        {"failed_waypoints", 0},
        {"waypoint_status", {{"ik_failed", 1}, {"configuration_changed", 4}}}}}};
  if (dynamic) {
    trial["dynamic_ate"] = {{"tcp_acceleration_mps2", 1.23}, {"inertia_n", 0.61},
                            {"position_m", 0.00210},         {"position_std_m", 0.00150},
                            {"rotation_rad", 0.00310},       {"rotation_std_rad", 0.00220}};
  }
  return trial;
}

PlainJson NamedTrial(const std::string& law, double speed, int converged_position,
                     int converged_rotation, const std::string& name) {
  PlainJson trial = Trial(law, speed, converged_position, converged_rotation, false);
  trial["name"] = name;
  return trial;
}

// Two trials at 40 % (the thesis law with dynamic ATE, and another law), a static baseline row
// and a drift section without rigid runs.
PlainJson FullSummary() {
  PlainJson drift_runs = PlainJson::array();
  for (int r = 1; r <= 10; ++r) {
    drift_runs.push_back({{"run", r},
                          {"ate_estimated", AteJson(0.007 * (r - 1), 0.01 * (r - 1))},
                          {"ate_true", AteJson(0.0069 * (r - 1), 0.0099 * (r - 1))}});
  }
  return {{"schema", "vilc-summary/1"},
          {"wall_time_s", 812.3},
          {"mode", "default"},
          {"config",
           {{"scenario", "thesis"},
            {"camera", {{"width", 512}, {"height", 272}}},
            {"laws", {"thesis", "norm-optimal"}},
            {"operator", "R&D <lab>"}}},
          {"trials",
           {Trial("thesis", 0.4, 6, 7, true),
            NamedTrial("norm-optimal", 0.4, 4, 5, "no <fast> & 'quoted'")}},
          {"static_baseline",
           {{{"speed", 0.4},
             {"runs", 20},
             {"tcp_velocity_mps", {{"mean", 0.1811}, {"std", 0.0302}}},
             {"ate_estimated",
              {{"position_m", 0.000533},
               {"position_std_m", 0.000041},
               {"rotation_rad", 0.00101},
               {"rotation_std_rad", 0.00012}}},
             {"ate_true",
              {{"position_m", 0.000021},
               {"position_std_m", 0.000003},
               {"rotation_rad", 0.00004},
               {"rotation_std_rad", 0.00001}}}}}},
          {"drift", {{"speed", 0.4}, {"runs", drift_runs}}}};
}

// Only the required fields: no optional section, no joint errors, no dynamic fields.
PlainJson MinimalSummary() {
  PlainJson summary = FullSummary();
  summary.erase("static_baseline");
  summary.erase("drift");
  for (PlainJson& trial : summary["trials"]) {
    for (const char* key : {"dynamic_ate", "execution_time_s", "counts", "tcp_velocity_mps",
                            "converged_run_true", "initial_execution_time_s"}) {
      trial.erase(key);
    }
    for (PlainJson& run : trial["runs"]) {
      for (const char* key : {"dynamic_ate_estimated", "dynamic_ate_true",
                              "joint_error_mean_estimated", "execution_time_s"}) {
        run.erase(key);
      }
    }
  }
  return summary;
}

size_t Count(const std::string& text, const std::string& needle) {
  size_t count = 0;
  for (size_t pos = text.find(needle); pos != std::string::npos;
       pos = text.find(needle, pos + needle.size())) {
    ++count;
  }
  return count;
}

std::string ReadReport(const testing::TempDir& dir) {
  const StatusOr<std::string> html = ReadTextFile(dir / "report.html");
  EXPECT_TRUE(html.ok()) << html.status().ToString();
  return html.ok() ? *html : std::string();
}

size_t CountSvgFiles(const std::filesystem::path& dir) {
  size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    count += entry.path().extension() == ".svg" ? 1 : 0;
  }
  return count;
}

TEST(WriteReport, FullSummaryHasEveryPlotAndTable) {
  testing::TempDir dir;
  const Status status = WriteReport(FullSummary(), dir.path().string());
  ASSERT_TRUE(status.ok()) << status.ToString();
  const std::string html = ReadReport(dir);

  // Fig 4.10 (2), Fig 4.11 (one per trial: 2), Fig 4.12 (2), Fig 4.9 (2).
  EXPECT_EQ(Count(html, "<svg"), 8u);
  EXPECT_EQ(CountSvgFiles(dir.path() / "plots"), 8u);
  for (const char* file :
       {"fig4_10_position.svg", "fig4_10_rotation.svg", "fig4_11_joints_trial1.svg",
        "fig4_11_joints_trial2.svg", "fig4_12_position.svg", "fig4_12_rotation.svg",
        "fig4_9_position.svg", "fig4_9_rotation.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "plots" / file)) << file;
  }
  // Axis labels and units of the plots (gnuplot writes them as SVG text).
  EXPECT_THAT(html, HasSubstr("ATE position [mm]"));
  EXPECT_THAT(html, HasSubstr("mean joint error [mrad]"));
  EXPECT_THAT(html, HasSubstr("joint 6"));

  // Header: wall time, mode, flattened config with escaped strings.
  EXPECT_THAT(html, HasSubstr("812.3 s (0 h 13 min 32 s)"));
  EXPECT_THAT(html, HasSubstr("<code>camera.width</code></td><td class=\"text\">512</td>"));
  EXPECT_THAT(html, HasSubstr("R&amp;D &lt;lab&gt;"));
  EXPECT_THAT(html, Not(HasSubstr("<lab>")));
  // A trial name with markup: escaped in the tables (HTML) and in the plot legends (gnuplot's SVG).
  EXPECT_THAT(html, HasSubstr("<td class=\"text\">no &lt;fast&gt; &amp; &#39;quoted&#39;</td>"));
  EXPECT_THAT(html, HasSubstr("<text>no &lt;fast> &amp; 'quoted'</text>"));
  EXPECT_THAT(html, Not(HasSubstr("<fast>")));

  // Per-trial table in mm / mrad: final ATE 0.000412 m -> 0.412 mm.
  EXPECT_THAT(html, HasSubstr("<td>0.412 &plusmn; 0.020</td>"));
  EXPECT_THAT(html, HasSubstr("<td>0.930 &plusmn; 0.050</td>"));
  EXPECT_THAT(html, HasSubstr("<td>0.405 &plusmn; 0.010</td>"));
  EXPECT_THAT(html, HasSubstr("<td>246.000 / 299.000</td>"));
  EXPECT_THAT(html, HasSubstr("<td>6 / 7</td>"));            // position est / true
  EXPECT_THAT(html, HasSubstr("<td>7 / not reached</td>"));  // rotation est / true
  EXPECT_THAT(html, HasSubstr("<td>2 / 1 / 3</td>"));        // clamps / rollbacks / fallbacks
  EXPECT_THAT(html, HasSubstr("<td>configuration_changed 4, ik_failed 1</td>"));

  // Table 4.6: the +-5 window around run 6 is runs 1..11, mean and population std of the
  // estimated position ATE in mm.
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int r = 1; r <= 11; ++r) {
    sum += 1e3 * PositionEstimated(r);
    sum_sq += 1e6 * PositionEstimated(r) * PositionEstimated(r);
  }
  const double mean = sum / 11.0;
  const double std = std::sqrt(sum_sq / 11.0 - mean * mean);
  EXPECT_THAT(html, HasSubstr(fmt::format("<td>6</td><td>{:.3f} &plusmn; {:.3f}</td>", mean, std)));
  EXPECT_THAT(html, HasSubstr("norm-optimal: 4 / 5"));  // other laws' convergence runs

  // Thesis reference values at 40 %: Tables 4.5, 4.6, 4.7, 4.8.
  EXPECT_THAT(html, HasSubstr("<td>0.1840 &plusmn; 0.0330</td><td>0.561 &plusmn; 0.061</td>"
                              "<td>1.084 &plusmn; 0.139</td>"));
  EXPECT_THAT(html, HasSubstr("<td>70</td><td>2.95 &plusmn; 0.30</td><td>99</td>"
                              "<td>3.98 &plusmn; 0.55</td>"));
  EXPECT_THAT(html, HasSubstr("<td>1.20</td><td>0.59</td><td>1.99 &plusmn; 2.23</td>"));
  EXPECT_THAT(html, HasSubstr("<td>3.19</td><td>3.19</td><td>3.66</td><td>3.82</td>"));
  // This experiment's values in the same tables.
  EXPECT_THAT(html, HasSubstr("<td>0.533 &plusmn; 0.041</td>"));                            // 4.5
  EXPECT_THAT(html, HasSubstr("<td>1.23</td><td>0.61</td><td>2.100 &plusmn; 1.500</td>"));  // 4.7
  EXPECT_THAT(html,
              HasSubstr("<td>3.19</td><td>3.20</td><td>&ndash;</td><td>&ndash;</td>"));  // 4.8

  // Self-contained and offline.
  EXPECT_THAT(html, Not(HasSubstr("http://")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
  EXPECT_THAT(html, Not(HasSubstr("<img")));
  // gnuplot's ids are made unique per inlined plot.
  EXPECT_EQ(Count(html, "id='p0-gpPt0'"), 1u);
  EXPECT_EQ(Count(html, "id='p7-gpPt0'"), 1u);
  EXPECT_EQ(Count(html, "id='gpPt0'"), 0u);
}

TEST(WriteReport, MissingOptionalSectionsAreOmittedWithANote) {
  testing::TempDir dir;
  const Status status = WriteReport(MinimalSummary(), dir.path().string());
  ASSERT_TRUE(status.ok()) << status.ToString();
  const std::string html = ReadReport(dir);
  EXPECT_EQ(Count(html, "<svg"), 2u);  // Fig 4.10 only
  EXPECT_THAT(html, HasSubstr("no per-joint errors"));
  EXPECT_THAT(html, HasSubstr("no dynamic ATE per run"));
  EXPECT_THAT(html, HasSubstr("no drift experiment"));
  EXPECT_THAT(html, HasSubstr("no static baseline"));
  EXPECT_THAT(html, HasSubstr("no execution times"));
  // Table 4.6 and the per-trial table are always there.
  EXPECT_THAT(html, HasSubstr("<td>70</td><td>2.95 &plusmn; 0.30</td>"));
  EXPECT_THAT(html, HasSubstr("<td>0.412 &plusmn; 0.020</td>"));
}

void ExpectRejected(const PlainJson& summary, const std::string& field) {
  testing::TempDir dir;
  const Status status = WriteReport(summary, dir.path().string());
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr(field));
  EXPECT_FALSE(std::filesystem::exists(dir / "report.html"));
  EXPECT_FALSE(std::filesystem::exists(dir / "plots"));
}

// A real cell has no truth: the page shows the estimates and dashes for
// the true figures.
TEST(WriteReport, ASummaryWithoutTruthIsAPageWithoutTrueCurves) {
  testing::TempDir dir;
  nlohmann::json summary = FullSummary();
  for (auto& trial : summary["trials"]) {
    trial.erase("final_ate_true");
    for (auto& run : trial["runs"]) {
      run.erase("ate_true");
    }
  }
  const Status status = WriteReport(summary, dir.path().string());
  ASSERT_TRUE(status.ok()) << status.ToString();
  const std::string html = ReadReport(dir);
  EXPECT_NE(html.find("Fig. 4.10"), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
}

TEST(WriteReport, BadInputNamesTheField) {
  PlainJson summary = FullSummary();
  summary.erase("trials");
  ExpectRejected(summary, "trials: missing");

  summary = FullSummary();
  summary["trials"][0]["runs"][2].erase("ate_estimated");
  ExpectRejected(summary, "trials[0].runs[2].ate_estimated: missing");

  summary = FullSummary();
  summary["trials"][1]["runs"][0]["ate_estimated"]["position_m"] =
      std::numeric_limits<double>::quiet_NaN();
  ExpectRejected(summary, "trials[1].runs[0].ate_estimated.position_m: not a finite number");

  summary = FullSummary();
  summary["trials"][0]["final_ate_true"]["rotation_rad"] = nullptr;  // what NaN becomes in a file
  ExpectRejected(summary, "trials[0].final_ate_true.rotation_rad: expected a number, got null");

  summary = FullSummary();
  summary["trials"][0]["runs"][0]["joint_error_mean_estimated"] = {0.1, 0.2};
  ExpectRejected(summary, "trials[0].runs[0].joint_error_mean_estimated: expected 6");

  summary = FullSummary();
  summary["drift"]["runs"][3]["run"] = 2;
  ExpectRejected(summary, "drift.runs[3].run: 2 does not follow run 3");

  summary = FullSummary();
  summary["schema"] = "vilc-summary/2";
  ExpectRejected(summary, "schema: expected \"vilc-summary/1\"");

  summary = FullSummary();
  summary["trials"][0]["speed"] = 40;
  ExpectRejected(summary, "trials[0].speed: must be in (0, 1]");

  summary = FullSummary();
  summary["trials"] = PlainJson::array();
  summary.erase("static_baseline");
  summary.erase("drift");
  ExpectRejected(summary, "trials: empty");

  summary = FullSummary();
  summary["pending_trials"] = {"learning_thesis_10", 3};
  ExpectRejected(summary, "pending_trials[1]: expected a string, got number");
}

// A demo with trials still to run: the page shows what has finished, even
// only trials without learning, and names the rest.
TEST(WriteReport, AnUnfinishedDemoShowsItsFinishedTrialsAndNamesTheRest) {
  testing::TempDir dir;
  PlainJson summary = FullSummary();
  summary["trials"] = PlainJson::array();
  summary["pending_trials"] = {"learning_thesis_10", "learning_norm-optimal_10"};
  const Status status = WriteReport(summary, dir.path().string());
  ASSERT_TRUE(status.ok()) << status.ToString();
  const std::string html = ReadReport(dir);
  EXPECT_THAT(html, HasSubstr("Not finished: 2 trial(s) still to run (learning_thesis_10, "
                              "learning_norm-optimal_10)"));
  EXPECT_THAT(html, HasSubstr("Fig. 4.9"));
}

TEST(WriteReport, MissingOrFailingGnuplotWritesNothing) {
  testing::TempDir dir;
  ReportOptions options;
  options.gnuplot = (dir.path() / "no-such-gnuplot").string();
  Status status = WriteReport(FullSummary(), dir.path().string(), options);
  EXPECT_EQ(status.code(), StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr("gnuplot: cannot run '"));
  EXPECT_THAT(status.message(), HasSubstr("no-such-gnuplot"));

  options.gnuplot = "false";  // starts, exits with 1
  status = WriteReport(FullSummary(), dir.path().string(), options);
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(), HasSubstr("exit code 1"));

  EXPECT_FALSE(std::filesystem::exists(dir / "report.html"));
  EXPECT_FALSE(std::filesystem::exists(dir / "plots"));
}

TEST(WriteReport, SecondCallOverwritesAtomically) {
  testing::TempDir dir;
  ASSERT_TRUE(WriteReport(FullSummary(), dir.path().string()).ok());
  EXPECT_THAT(ReadReport(dir), HasSubstr("812.3 s"));

  PlainJson second = MinimalSummary();
  second["wall_time_s"] = 95.25;
  ReportOptions options;
  options.title = "second <run>";
  ASSERT_TRUE(WriteReport(second, dir.path().string(), options).ok());
  const std::string html = ReadReport(dir);
  EXPECT_THAT(html, HasSubstr("95.2 s"));
  EXPECT_THAT(html, Not(HasSubstr("812.3 s")));
  EXPECT_THAT(html, HasSubstr("<h1>second &lt;run&gt;</h1>"));
  // Only the new figures remain; no temporary file is left behind.
  EXPECT_EQ(CountSvgFiles(dir.path() / "plots"), 2u);
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().filename().string(), Not(HasSubstr(".tmp"))) << entry.path();
  }
}

// The example in docs/report.md is a valid summary and renders.
TEST(WriteReport, DocumentedExampleIsValid) {
  const StatusOr<std::string> doc = ReadTextFile(std::string(VILC_SOURCE_DIR) + "/docs/report.md");
  ASSERT_TRUE(doc.ok()) << doc.status().ToString();
  const size_t start = doc->find("```json\n");
  ASSERT_NE(start, std::string::npos);
  const size_t end = doc->find("```", start + 8);
  const PlainJson example = PlainJson::parse(doc->substr(start + 8, end - start - 8));
  const StatusOr<Summary> summary = ParseSummary(example);
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->trials.at(0).converged_run.position, 7);
  EXPECT_FALSE(summary->trials.at(0).converged_run_true->rotation.has_value());
  testing::TempDir dir;
  const Status status = WriteReport(example, dir.path().string());
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_THAT(ReadReport(dir), HasSubstr("<td>0.412 &plusmn; 0.020</td>"));
}

TEST(WriteReportFromFile, ReadsTheFileAndNamesItOnError) {
  testing::TempDir dir;
  const std::string good = dir.Write("summary.json", FullSummary().dump());
  ASSERT_TRUE(WriteReportFromFile(good, (dir / "out")).ok());
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "out" / "report.html"));

  const std::string truncated = dir.Write("truncated.json", FullSummary().dump().substr(0, 500));
  Status status = WriteReportFromFile(truncated, (dir / "out2"));
  EXPECT_EQ(status.code(), StatusCode::kParseError);
  EXPECT_THAT(status.message(), HasSubstr("truncated.json"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out2"));

  PlainJson no_trials = FullSummary();
  no_trials.erase("trials");
  const std::string bad = dir.Write("bad.json", no_trials.dump());
  status = WriteReportFromFile(bad, (dir / "out3"));
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("trials: missing"));
  EXPECT_THAT(status.message(), HasSubstr("bad.json"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out3"));

  EXPECT_EQ(WriteReportFromFile(dir / "none.json", (dir / "out4")).code(), StatusCode::kNotFound);

  // A count beyond int is refused, not cut to another value (2^32 + 2 was 2).
  PlainJson huge = FullSummary();
  huge["trials"][0]["counts"]["clamps"] = 4294967298LL;
  status = WriteReportFromFile(dir.Write("huge.json", huge.dump()), (dir / "out5"));
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(),
              HasSubstr("trials[0].counts.clamps: expected an integer >= 0, got 4294967298"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out5"));
}

TEST(GnuplotFiles, ScriptAndDataCarryThePlottedValues) {
  Plot plot{"a.svg",
            "it's a title",
            "run",
            "ATE position [mm]",
            true,
            {{"trial", {{1, 250.0}, {2, -1.0}, {3, 0.5}}, 0, false, false}},
            {{3.0, "3 mm"}},
            {{"true", true}}};
  const auto files = GnuplotFiles({plot});
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].first, "d0.dat");
  EXPECT_EQ(files[0].second, "1 250\n3 0.5\n");  // y <= 0 dropped on the log axis
  EXPECT_EQ(files[1].first, "plots.gp");
  EXPECT_THAT(files[1].second, HasSubstr("set terminal svg"));
  EXPECT_THAT(files[1].second, HasSubstr("set title 'it''s a title'"));
  EXPECT_THAT(files[1].second, HasSubstr("set logscale y"));
  EXPECT_THAT(files[1].second, HasSubstr("set xrange [1:3]\nset xtics 1\n"));
  EXPECT_THAT(files[1].second, HasSubstr("'d0.dat' using 1:2 with linespoints"));  // 2 points
  EXPECT_THAT(files[1].second, HasSubstr("3 with lines"));
}

}  // namespace
}  // namespace vilc::report
