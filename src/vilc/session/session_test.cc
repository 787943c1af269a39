#include "vilc/session/session.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "vilc/geometry/so3.h"
#include "vilc/robot/rig.h"
#include "vilc/session/session_inputs.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

ExperimentConfig SimConfig() {
  ExperimentConfig config;
  config.scenario = "thesis";
  config.speed = 0.3;
  config.ilc.law = LearningLawKind::kNormOptimal;
  config.stop.max_runs = 7;
  return config;
}

TEST(ExperimentConfig, FormatReadsBackTheSameConfiguration) {
  ExperimentConfig config = SimConfig();
  config.ilc.laws.thesis.kp = 0.1234567890123;
  config.ilc.safety.max_step = 0.02;
  config.stop.position_ate = 1.5e-4;
  config.learning = false;
  config.ilc.laws.predictive.rate_noise_std = 3.25e-4;
  config.ilc.laws.predictive.min_measurement_std = 1.5e-3;
  config.ilc.laws.predictive.covariance_scale = 7.0;
  config.sift_double_image = false;
  config.creep = false;
  // Unknown (0), the payload mass writes nothing, as in older sessions.
  EXPECT_EQ(FormatExperimentConfig(config).find("payload_mass"), std::string::npos);
  config.payload_mass = 0.45;
  StatusOr<ExperimentConfig> back = ParseExperimentConfig(FormatExperimentConfig(config), "t", "");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->ilc.law, LearningLawKind::kNormOptimal);
  EXPECT_EQ(back->ilc.laws.thesis.kp, 0.1234567890123);
  EXPECT_EQ(back->ilc.safety.max_step, 0.02);
  EXPECT_EQ(back->stop.position_ate, 1.5e-4);
  EXPECT_EQ(back->stop.max_runs, 7);
  EXPECT_EQ(back->speed, 0.3);
  EXPECT_FALSE(back->learning);
  EXPECT_EQ(back->ilc.laws.predictive.rate_noise_std, 3.25e-4);
  EXPECT_EQ(back->ilc.laws.predictive.min_measurement_std, 1.5e-3);
  EXPECT_EQ(back->ilc.laws.predictive.covariance_scale, 7.0);
  EXPECT_FALSE(back->sift_double_image);
  EXPECT_FALSE(back->creep);
  EXPECT_EQ(back->payload_mass, 0.45);
  // Off, the drift prediction writes nothing (a session from before it reads
  // back the same); on, its options come back.
  EXPECT_EQ(FormatExperimentConfig(config).find("drift_prediction"), std::string::npos);
  EXPECT_FALSE(back->drift_prediction.enabled());
  config.drift_prediction = {0.75, 0.5, 3.25};
  StatusOr<ExperimentConfig> drift = ParseExperimentConfig(FormatExperimentConfig(config), "t", "");
  ASSERT_TRUE(drift.ok()) << drift.status().ToString();
  EXPECT_EQ(drift->drift_prediction.gain, 0.75);
  EXPECT_EQ(drift->drift_prediction.run_smoothing, 0.5);
  EXPECT_EQ(drift->drift_prediction.waypoint_sigma, 3.25);
  // The Q-filter (M50) likewise: off and absent unless given.
  EXPECT_EQ(FormatExperimentConfig(config).find("q_filter"), std::string::npos);
  EXPECT_FALSE(drift->ilc.q_filter.enabled);
  config.ilc.q_filter = {true, 1.75, 4};
  StatusOr<ExperimentConfig> filtered =
      ParseExperimentConfig(FormatExperimentConfig(config), "t", "");
  ASSERT_TRUE(filtered.ok()) << filtered.status().ToString();
  EXPECT_TRUE(filtered->ilc.q_filter.enabled);
  EXPECT_EQ(filtered->ilc.q_filter.sigma, 1.75);
  EXPECT_EQ(filtered->ilc.q_filter.radius, 4);
  StatusOr<ExperimentConfig> given = ParseExperimentConfig("q_filter: {sigma: 2}\n", "e.yaml", "");
  ASSERT_TRUE(given.ok()) << given.status().ToString();
  EXPECT_TRUE(given->ilc.q_filter.enabled);
  EXPECT_EQ(given->ilc.q_filter.sigma, 2.0);
  EXPECT_EQ(given->ilc.q_filter.radius, 0);
  config.ilc.q_filter = {};
  // Likewise the originals of a session's copies: absent unless there are copies.
  EXPECT_EQ(FormatExperimentConfig(config).find("copied_from"), std::string::npos);
  config.camera = "inputs/camera.yaml";
  config.copied_from.camera = "/cell/cam.yaml";
  StatusOr<ExperimentConfig> copied =
      ParseExperimentConfig(FormatExperimentConfig(config), "t", "/s");
  ASSERT_TRUE(copied.ok()) << copied.status().ToString();
  EXPECT_EQ(copied->camera, "/s/inputs/camera.yaml");
  EXPECT_EQ(copied->copied_from.camera, "/cell/cam.yaml");
  EXPECT_TRUE(copied->copied_from.rig.empty());
  EXPECT_EQ(ConfigAsGiven(*copied).camera, "/cell/cam.yaml");
}

// The message of the error that parsing `text` gives; nullopt when it parses.
std::optional<std::string> ParseErrorOf(const std::string& text) {
  StatusOr<ExperimentConfig> config = ParseExperimentConfig(text, "e.yaml", "");
  if (config.ok()) {
    return std::nullopt;
  }
  return std::string(config.status().message());
}

TEST(ExperimentConfig, UnknownKeysAndOutOfRangeGainsAreErrorsNamingThem) {
  // Each text is an error whose message holds the string beside it.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"law: thesis\nspeeed: 0.4\n", "e.yaml"},
      {"law: thesis\nspeeed: 0.4\n", "speeed"},
      {"gains: {kp: 0.2, kpp: 1}\n", "kpp"},
      {"gains: {kp: 3.0}\n", "e.yaml:1: gains.kp must be in (0, 1], got 3"},
      {"payload_mass: -0.5\n", "payload_mass must be in [0, 2500] kg, got -0.5"},
      {"law: predictive\npredictive: {covariance_scale: -1}\n", "covariance_scale"},
      {"drift_prediction: {gain: 1, run_smoothing: 0}\n", "run_smoothing must be in (0, 1], got 0"},
      {"drift_prediction: {gain: 1, sigma: 2}\n", "unknown key 'sigma'"},
      {"q_filter: {sigma: 0}\n", "q_filter.sigma must be in (0, 1000] waypoints, got 0"},
      {"q_filter: {sigma: 1, width: 3}\n", "unknown key 'width'"},
      {"q_filter: 1.5\n", "'q_filter' must be a map"},
      {"driver: files\n", "camera"},
      // A repeated key would silently keep its first value.
      {"law: thesis\nlaw: norm-optimal\n", "e.yaml:2: key 'law' is given twice"},
      {"robot: {driver: abb, host: a, host: b}\n", "key 'robot.host' is given twice"},
      // Names outside their sets.
      {"map: {method: best}\n", "e.yaml: map.method 'best' is unknown (strong | thesis)"},
      {"odometry: {residuals: l2}\n", "e.yaml: odometry.residuals 'l2' is unknown (ml | demo)"},
      {"error_model: wrist\n", "e.yaml: joint error model 'wrist' is unknown (thesis | flange)"},
      {"robot: {driver: kuka}\n", "robot driver 'kuka' is unknown"},
      {"camera: {driver: usb}\n", "camera driver 'usb' is unknown"}};
  for (const auto& [text, expected] : cases) {
    const std::optional<std::string> error = ParseErrorOf(text);
    ASSERT_TRUE(error.has_value()) << text;
    EXPECT_THAT(*error, HasSubstr(expected)) << text;
  }
  for (const char* text : {"gains: {alpha: -1}\n", "law: pid\n"}) {
    EXPECT_TRUE(ParseErrorOf(text).has_value()) << text;
  }
}

// Every number has a range with physical sense; a value outside is an error
// naming the file, the line, the key, the value and the range (the issue's
// cases first: learning silently frozen or without a bound on the step).
TEST(ExperimentConfig, EveryNumberOutsideItsRangeIsAnErrorNamingFileLineKeyValueAndRange) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"law: thesis\nsafety: {max_step: 1e300}\n",
       "e.yaml:2: safety.max_step must be in (0, 1] rad per run, got 1e+300"},
      {"law: thesis\nsafety:\n  max_step: 0.05\n  limit_margin: 2147483647\n",
       "e.yaml:4: safety.limit_margin must be in [0, 0.5] rad, got 2147483647"},
      {"safety: {max_step: .nan}\n",
       "e.yaml:1: safety.max_step must be in (0, 1] rad per run, got nan"},
      {"stop: {position_ate: 5}\n", "e.yaml:1: stop.position_ate must be in [0, 1] m, got 5"},
      {"stop: {rotation_ate: -1}\n", "stop.rotation_ate must be in [0, 1] rad, got -1"},
      {"stop: {max_runs: 2147483647}\n",
       "stop.max_runs must be in [1, 10000] runs, got 2147483647"},
      {"stop: {max_runs: 1e300}\n",
       "e.yaml: stop: 'max_runs' (line 1) is '1e300', not a whole number"},
      {"gains: {kd: 0.5}\n", "gains.kd must be in [0, 0.1] s, got 0.5"},
      {"gains: {alpha: .inf}\n", "gains.alpha must be in (0, 1], got inf"},
      {"norm_optimal: {change_weight: 1e9}\n",
       "norm_optimal.change_weight must be in [0, 1000], got 1000000000"},
      {"norm_optimal: {correction_weight: -1}\n", "norm_optimal.correction_weight must be in"},
      {"predictive: {rate_noise_std: 3}\n",
       "predictive.rate_noise_std must be in [0, 0.1] rad per run, got 3"},
      {"predictive: {measurement_std: 0}\n",
       "predictive.measurement_std must be in (0, 0.1] rad, got 0"},
      {"predictive: {initial_rate_std: 1e5}\n", "predictive.initial_rate_std must be in (0, 0.1]"},
      {"predictive: {covariance_scale: 1e308}\n",
       "predictive.covariance_scale must be in (0, 1000], got 1e+308"},
      {"drift_prediction: {gain: 50}\n", "drift_prediction.gain must be in [0, 2], got 50"},
      {"drift_prediction: {gain: 1, waypoint_sigma: 1e6}\n",
       "drift_prediction.waypoint_sigma must be in (0, 1000] waypoints, got 1000000"},
      {"q_filter: {sigma: 1, radius: 100000}\n",
       "q_filter.radius must be in [0, 10000] waypoints, got 100000"},
      {"map: {max_features: 2000000000}\n",
       "map.max_features must be in [0, 1000000] features per image, got 2000000000"},
      {"odometry: {pixel_sigma: 1e4}\n", "e.yaml:1: odometry.pixel_sigma must be in (0, 100] px"},
      {"payload_mass: 1e9\n", "e.yaml:1: payload_mass must be in [0, 2500] kg, got 1000000000"},
      {"speed: 1.5\n", "e.yaml: speed must be 0 (the scenario's) or in (0, 1], got 1.5"},
      {"speed: fast\n", "e.yaml: 'speed' (line 1) is 'fast', not a number"},
  };
  for (const auto& [text, expected] : cases) {
    const std::optional<std::string> error = ParseErrorOf(text);
    ASSERT_TRUE(error.has_value()) << text;
    EXPECT_THAT(*error, HasSubstr(expected)) << text;
  }
  // The edges of the ranges are in them.
  for (const char* text :
       {"safety: {max_step: 1, limit_margin: 0.5}\nstop: {max_runs: 10000, position_ate: 0}\n",
        "drift_prediction: {gain: 2, run_smoothing: 1}\nq_filter: {sigma: 1000, radius: 10000}\n",
        "payload_mass: 2500\nodometry: {pixel_sigma: 100}\nmap: {max_features: 1000000}\n"}) {
    EXPECT_FALSE(ParseErrorOf(text).has_value()) << text << ": " << ParseErrorOf(text).value_or("");
  }
  // A configuration made in code is checked with the same ranges.
  ExperimentConfig config = SimConfig();
  config.ilc.safety.max_step = 1e300;
  EXPECT_EQ(config.Validate().message(),
            "safety.max_step must be in (0, 1] rad per run, got 1e+300");
}

TEST(ExperimentConfig, RelativePathsResolveAgainstTheFile) {
  StatusOr<ExperimentConfig> config = ParseExperimentConfig(
      "driver: files\ncamera: cam.yaml\nrig: ../rigs/r.yaml\ntrajectory: /abs/t.csv\n", "e.yaml",
      "/data/cell");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->camera, "/data/cell/cam.yaml");
  EXPECT_EQ(config->rig, "/data/rigs/r.yaml");
  EXPECT_EQ(config->trajectory, "/abs/t.csv");
}

TEST(Session, CreateOpenAndStepStatus) {
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  std::string id;
  std::optional<Session> reader;
  {
    StatusOr<Session> created = Session::Create(dir, SimConfig());
    ASSERT_TRUE(created.ok()) << created.status().ToString();
    id = created->id();
    EXPECT_EQ(id.size(), 32U);
    // One writer at a time: the new session holds the lock.
    StatusOr<Session> second = Session::Open(dir);
    ASSERT_FALSE(second.ok());
    EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_THAT(second.status().message(), HasSubstr("is in use by another vilc process"));
    // Reading needs no lock and cannot write.
    StatusOr<Session> read = Session::Open(dir, SessionAccess::kRead);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    EXPECT_EQ(read->id(), id);
    EXPECT_THROW((void)read->MarkComplete(1, RunStep::kCommanded), ContractViolation);
    EXPECT_FALSE(std::filesystem::exists(dir + "/iter_0001"));
    reader.emplace(std::move(read).value());
  }  // the writer and its lock are gone
  StatusOr<Session> opened = Session::Open(dir);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  EXPECT_EQ(opened->id(), id);
  EXPECT_EQ(opened->config().ilc.law, LearningLawKind::kNormOptimal);
  EXPECT_EQ(opened->RunDir(3), dir + "/iter_0003");

  ASSERT_TRUE(opened->WriteCommand(1, {JointVector::Constant(6, 0.1)}).ok());
  ASSERT_TRUE(opened->MarkComplete(1, RunStep::kCommanded).ok());
  ASSERT_TRUE(opened->MarkComplete(1, RunStep::kExecuted).ok());
  ASSERT_TRUE(opened->MarkComplete(1, RunStep::kEstimated).ok());
  StatusOr<RunStatus> status = reader->ReadStatus(1);
  ASSERT_TRUE(status.ok());
  EXPECT_TRUE(status->Has(RunStep::kExecuted));
  EXPECT_FALSE(status->Has(RunStep::kUpdated));
  ASSERT_TRUE(opened->ResetFrom(1, RunStep::kExecuted).ok());
  status = reader->ReadStatus(1);
  EXPECT_TRUE(status->Has(RunStep::kCommanded));
  EXPECT_FALSE(status->Has(RunStep::kEstimated));
  EXPECT_EQ(opened->ExistingRuns(), std::vector<int>{1});
  // The command reads back bit-identical, and the robot program has it in degrees.
  StatusOr<std::vector<JointVector>> command = opened->ReadCommand(1, 6);
  ASSERT_TRUE(command.ok());
  EXPECT_EQ((*command)[0][3], 0.1);
  StatusOr<std::string> rapid = ReadTextFile(dir + "/iter_0001/commanded.mod");
  ASSERT_TRUE(rapid.ok());
  EXPECT_THAT(*rapid, HasSubstr("[[5.729578,5.729578,5.729578,5.729578,5.729578,5.729578]"));
  // Only the command as written passes the check: no row more, no edit of either file.
  const std::vector<JointVector> written = *command;
  EXPECT_TRUE(opened->CheckCommand(1, written).ok());
  const std::string csv = *ReadTextFile(dir + "/iter_0001/commanded.csv");
  ASSERT_TRUE(WriteFileAtomic(dir + "/iter_0001/commanded.csv", csv + "1,0,0,0,0,0,0\n").ok());
  Status extra = opened->CheckCommand(1, written);
  EXPECT_THAT(extra.message(), HasSubstr("iter_0001/commanded.csv differs"));
  EXPECT_THAT(extra.message(), HasSubstr("waypoints, not"));
  ASSERT_TRUE(WriteFileAtomic(dir + "/iter_0001/commanded.csv", csv).ok());
  ASSERT_TRUE(WriteFileAtomic(dir + "/iter_0001/commanded.mod", *rapid + "! edited\n").ok());
  EXPECT_THAT(opened->CheckCommand(1, written).message(),
              HasSubstr("iter_0001/commanded.mod differs"));
  // A robot that is not 6-axis gets no RAPID module, and the CSV is checked alone.
  const std::vector<JointVector> seven(2, JointVector::Constant(7, 0.25));
  ASSERT_TRUE(opened->WriteCommand(2, seven).ok());
  EXPECT_FALSE(fs::exists(dir + "/iter_0002/commanded.mod"));
  EXPECT_TRUE(opened->CheckCommand(2, seven).ok());
}

TEST(Session, ExistingDirectoryIsNotOverwritten) {
  testing::TempDir tmp;
  tmp.Write("keep.txt", "data");
  StatusOr<Session> s = Session::Create(tmp.path().string(), SimConfig());
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("not empty"));
  EXPECT_TRUE(std::filesystem::exists(tmp / "keep.txt"));
  EXPECT_FALSE(std::filesystem::exists(tmp / "session.yaml"));
}

TEST(Session, RunDirectoryFromAnotherSessionIsRefused) {
  testing::TempDir tmp;
  StatusOr<Session> a = Session::Create(tmp / "a", SimConfig());
  StatusOr<Session> b = Session::Create(tmp / "b", SimConfig());
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE(a->WriteCommand(1, {JointVector::Zero(6)}).ok());
  ASSERT_TRUE(a->MarkComplete(1, RunStep::kCommanded).ok());
  std::filesystem::copy(tmp / "a/iter_0001", tmp / "b/iter_0001",
                        std::filesystem::copy_options::recursive);
  StatusOr<RunStatus> status = b->ReadStatus(1);
  ASSERT_FALSE(status.ok());
  EXPECT_THAT(status.status().message(), HasSubstr("iter_0001/status.yaml"));
  EXPECT_THAT(status.status().message(), HasSubstr("another session"));
}

// deviations.csv keeps t, theta = Log(R) and the covariance to the last bit:
// read back, R is Exp of the written theta, and the statuses are parsed.
TEST(Session, DeviationsReadBackBitIdentical) {
  testing::TempDir tmp;
  StatusOr<Session> s = Session::Create(tmp / "s", SimConfig());
  ASSERT_TRUE(s.ok());
  const Eigen::Vector3d theta(0.1, -0.2, 1.0 / 3.0);
  const Eigen::Vector3d t(0.01, 2e-5, -0.3);
  CameraDeviation d;
  d.status = DeviationStatus::kOk;
  d.odometry_status = OdometryStatus::kOk;
  d.matches = 812;
  d.inliers = 790;
  d.current_from_reference = MakePose(ExpSO3(theta), t);
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      d.covariance(a, b) = 1e-8 * (1 + a + b) + (a == b ? 1e-6 : 0.0);
    }
  }
  CameraDeviation fallback = d;
  fallback.status = DeviationStatus::kFallback;
  fallback.odometry_status = OdometryStatus::kDegenerate;
  CameraDeviation failed;
  failed.odometry_status = OdometryStatus::kTooFewMatches;
  ASSERT_TRUE(s->WriteCommand(1, {JointVector::Zero(6)}).ok());
  ASSERT_TRUE(s->WriteDeviations(1, {d, fallback, failed}).ok());
  const std::string text = ReadTextFile(s->RunDir(1) + "/deviations.csv").value();
  EXPECT_THAT(text,
              HasSubstr("\n0,ok,1,0,812,790,0.01,2.0000000000000002e-05,-0.29999999999999999,"));
  EXPECT_THAT(text, HasSubstr("\n1,degenerate,1,1,812,790,"));
  EXPECT_THAT(text, HasSubstr("\n2,too_few_matches,0,0,0,0,0,0,0,0,0,0,0,"));
  StatusOr<std::vector<CameraDeviation>> back = s->ReadDeviations(1, 3);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ((*back)[0].status, DeviationStatus::kOk);
  EXPECT_EQ((*back)[0].odometry_status, OdometryStatus::kOk);
  EXPECT_EQ((*back)[0].matches, 812);
  EXPECT_EQ((*back)[0].inliers, 790);
  EXPECT_EQ((*back)[0].covariance, d.covariance);
  EXPECT_EQ((*back)[0].current_from_reference.translation(), t);
  EXPECT_EQ((*back)[0].current_from_reference.linear(),
            ExpSO3(LogSO3(d.current_from_reference.linear())));
  EXPECT_EQ((*back)[1].status, DeviationStatus::kFallback);
  EXPECT_EQ((*back)[1].odometry_status, OdometryStatus::kDegenerate);
  EXPECT_FALSE((*back)[2].usable());
  EXPECT_EQ((*back)[2].odometry_status, OdometryStatus::kTooFewMatches);
  EXPECT_FALSE((*back)[2].has_covariance());
  EXPECT_FALSE(s->ReadDeviations(1, 4).ok());
}

// A status that is not an odometry status, and usable/fallback flags that
// no estimate has, are errors naming the file and row.
TEST(Session, DeviationsWithUnknownStatusesAreErrorsNamingTheRow) {
  testing::TempDir tmp;
  StatusOr<Session> s = Session::Create(tmp / "s", SimConfig());
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(s->WriteCommand(1, {JointVector::Zero(6)}).ok());
  ASSERT_TRUE(s->WriteDeviations(1, {CameraDeviation{}}).ok());
  const std::string path = s->RunDir(1) + "/deviations.csv";
  const std::string good = ReadTextFile(path).value();
  const std::string row = "0,invalid_input,0,0,";
  ASSERT_THAT(good, HasSubstr(row));
  for (const auto& [replacement, expected] : std::vector<std::pair<std::string, std::string>>{
           {"0,lost,0,0,",
            "row 1: unknown odometry status 'lost' (ok, invalid_input, too_few_matches, "
            "scale_unobservable, degenerate, no_convergence)"},
           {"0,ok,0,1,", "row 1: a fallback must be usable"},
           {"0,ok,yes,0,", "row 1: usable 'yes' and fallback '0' must be 0 or 1"}}) {
    std::string text = good;
    text.replace(text.find(row), row.size(), replacement);
    ASSERT_TRUE(WriteFileAtomic(path, text).ok());
    StatusOr<std::vector<CameraDeviation>> back = s->ReadDeviations(1, 1);
    ASSERT_FALSE(back.ok()) << replacement;
    EXPECT_THAT(back.status().message(), HasSubstr("iter_0001/deviations.csv: " + expected));
  }
}

// A row's numbers must be those of an estimate: whole feature counts, a
// deviation a camera on a robot can have and a covariance that is one
// (positive semi-definite, variances of at most 1 m^2 / 1 rad^2). The
// issue's case: a covariance of 1e308, which moved the next command.
TEST(Session, DeviationsWithImplausibleNumbersAreErrorsNamingTheRow) {
  testing::TempDir tmp;
  StatusOr<Session> s = Session::Create(tmp / "s", SimConfig());
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(s->WriteCommand(1, {JointVector::Zero(6)}).ok());
  CameraDeviation d;
  d.status = DeviationStatus::kOk;
  d.odometry_status = OdometryStatus::kOk;
  d.matches = 100;
  d.inliers = 90;
  d.current_from_reference =
      MakePose(ExpSO3(Eigen::Vector3d(0.01, 0.0, 0.0)), Eigen::Vector3d(0.002, 0.0, 0.0));
  d.covariance = Matrix6d::Identity() * 1e-6;
  ASSERT_TRUE(s->WriteDeviations(1, {d}).ok());
  ASSERT_TRUE(s->ReadDeviations(1, 1).ok());
  const std::string path = s->RunDir(1) + "/deviations.csv";
  const std::string good = ReadTextFile(path).value();
  // The fields of the row: 0 waypoint .. 5 inliers, 6-11 t and theta, then
  // the covariance's upper triangle: 12 = (0,0), 13 = (0,1), ..., 27 = (3,3).
  const auto with_field = [&good](int index, const std::string& value) {
    const size_t row = good.find("\n0,") + 1;
    size_t begin = row;
    for (int i = 0; i < index; ++i) {
      begin = good.find(',', begin) + 1;
    }
    const size_t end = good.find_first_of(",\n", begin);
    std::string text = good;
    text.replace(begin, end - begin, value);
    return text;
  };
  for (const auto& [field, value, expected] :
       std::vector<std::tuple<int, std::string, std::string>>{
           {12, "1e308", "covariance: the variance of tx must be in [0, 1] m^2, got 1e+308"},
           {27, "-1e-6", "covariance: the variance of rx must be in [0, 1] rad^2, got -1e-06"},
           {13, "1e308", "the covariance is not positive semi-definite (eigenvalues from -"},
           {13, "2e-6", "the covariance is not positive semi-definite"},
           {4, "1e300", "matches must be a whole number in [0, 10000000] features, got 1e+300"},
           {5, "2.5", "inliers must be a whole number in [0, 10000000] features, got 2.5"},
           {6, "100", "the deviation |t| = 100 m, |theta| = "},
           {9, "1e300",
            "the deviation |t| = 0.002 m, |theta| = 1e+300 rad is not one of a camera on a "
            "robot"}}) {
    ASSERT_TRUE(WriteFileAtomic(path, with_field(field, value)).ok());
    StatusOr<std::vector<CameraDeviation>> back = s->ReadDeviations(1, 1);
    ASSERT_FALSE(back.ok()) << field << " = " << value;
    EXPECT_EQ(back.status().code(), StatusCode::kParseError);
    EXPECT_THAT(back.status().message(), HasSubstr("iter_0001/deviations.csv: row 1: " + expected))
        << field << " = " << value;
  }
  // A row of another width, or of another waypoint.
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {with_field(27, "1,2"), "row 1: 34 fields, expected 33"},
           {with_field(0, "3"), "row 1: waypoint '3', expected 0"}}) {
    ASSERT_TRUE(WriteFileAtomic(path, text).ok());
    EXPECT_THAT(s->ReadDeviations(1, 1).status().message(),
                HasSubstr("iter_0001/deviations.csv: " + expected));
  }
  // A correlation below one is a covariance: read back as written.
  ASSERT_TRUE(WriteFileAtomic(path, with_field(13, "5e-7")).ok());
  StatusOr<std::vector<CameraDeviation>> correlated = s->ReadDeviations(1, 1);
  ASSERT_TRUE(correlated.ok()) << correlated.status().ToString();
  EXPECT_EQ((*correlated)[0].covariance(1, 0), 5e-7);
}

// status.yaml and session.yaml: every value is checked, and yaml-cpp's own
// errors never reach the user without the file, the key and the line.
TEST(Session, StatusAndSessionFilesWithBadValuesAreErrorsNamingFileAndKey) {
  testing::TempDir tmp;
  const std::string dir = tmp / "s";
  std::string id;
  {
    StatusOr<Session> s = Session::Create(dir, SimConfig());
    ASSERT_TRUE(s.ok());
    id = s->id();
    ASSERT_TRUE(s->WriteCommand(1, {JointVector::Zero(6)}).ok());
    ASSERT_TRUE(s->MarkComplete(1, RunStep::kCommanded).ok());
  }
  StatusOr<Session> s = Session::Open(dir, SessionAccess::kRead);
  ASSERT_TRUE(s.ok());
  const std::string status_path = dir + "/iter_0001/status.yaml";
  const std::string head = "session: " + id + "\n";
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {head + "run: one\n", "status.yaml: 'run' (line 2) is 'one', not a whole number"},
           {head + "run: 1\nstopped: maybe\n",
            "status.yaml: 'stopped' (line 3) is 'maybe', not true or false"},
           {head + "run: 1\ncompleted: [commanded, mapped]\n",
            "status.yaml:3: completed: step 'mapped' is not a step of run 1"},
           {head + "run: 1\ncompleted: [commanded, commanded]\n",
            "status.yaml:3: completed: step 'commanded' is given twice for run 1"},
           {head + "run: 1\ncompleted: [flown]\n",
            "status.yaml:3: completed: unknown step 'flown'"},
           {head + "run: 1\ncompleted: commanded\n",
            "status.yaml:3: 'completed' must be a list of steps"},
           {head + "run: 1\ncompleted: [[a]]\n", "completed: a step must be a name"},
           {head + "run: 1\nstop_reason: bored\n",
            "status.yaml: stop_reason 'bored' is unknown (converged | max_runs)"},
           {head + "run: 1\nfailure: [a, b]\n",
            "status.yaml: 'failure' (line 3) is 'a list or a map', not a single value"},
           {"run: 1\n", "status.yaml belongs to session (none), not to this session"},
           {head + "run: [\n", "status.yaml:3:1: not valid YAML: end of sequence flow not found"},
           {"- a\n- b\n", "status.yaml: a run status must be a YAML map"}}) {
    ASSERT_TRUE(WriteFileAtomic(status_path, text).ok());
    StatusOr<RunStatus> status = s->ReadStatus(1);
    ASSERT_FALSE(status.ok()) << text;
    EXPECT_THAT(status.status().message(), HasSubstr(expected)) << text;
    EXPECT_THAT(status.status().message(), Not(HasSubstr("yaml-cpp"))) << text;
  }
  const std::string session_path = dir + "/session.yaml";
  const std::string session_text = ReadTextFile(session_path).value();
  for (const auto& [from, to, expected] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"session: {id: " + id + "}", "session: {id: " + id + ", user: me}",
            "session.yaml: session: unknown key 'user' (allowed: id)"},
           {"session: {id: " + id + "}", "session: {id: xyz}",
            "session.yaml: session id 'xyz' is not 32 lowercase hex digits"},
           {"session: {id: " + id + "}", "session: {id: [1, 2]}",
            "session.yaml: session: 'id' (line 2) is 'a list or a map', not a single value"},
           {"session: {id: " + id + "}", "session: 7", "session.yaml: no session id"}}) {
    std::string text = session_text;
    ASSERT_NE(text.find(from), std::string::npos);
    text.replace(text.find(from), from.size(), to);
    ASSERT_TRUE(WriteFileAtomic(session_path, text).ok());
    StatusOr<Session> opened = Session::Open(dir, SessionAccess::kRead);
    ASSERT_FALSE(opened.ok()) << to;
    EXPECT_THAT(opened.status().message(), HasSubstr(expected)) << to;
  }
}

TEST(Session, MissingImageAndTruncatedJointLogAreErrorsNamingTheFile) {
  testing::TempDir tmp;
  StatusOr<Session> s = Session::Create(tmp / "s", SimConfig());
  ASSERT_TRUE(s.ok());
  RunRecord record;
  for (int i = 0; i < 3; ++i) {
    record.joints.joints.push_back(JointVector::Constant(6, 0.01 * i));
    record.joints.times.push_back(0.5 * i);
    record.images.push_back(cv::Mat(8, 8, CV_8UC1, cv::Scalar(40 * i)));
  }
  ASSERT_TRUE(s->WriteCommand(2, record.joints.joints).ok());
  ASSERT_TRUE(s->WriteRecord(2, record).ok());
  StatusOr<RunRecord> back = s->ReadRecord(2, 3, 6);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->images[2].at<uint8_t>(4, 4), 80);
  EXPECT_EQ(back->joints.times[2], 1.0);

  std::filesystem::remove(tmp / "s/iter_0002/images/0001.png");
  StatusOr<RunRecord> missing = s->ReadRecord(2, 3, 6);
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(), HasSubstr("iter_0002/images/0001.png is missing"));

  // A joint log cut off in the middle of its last row.
  StatusOr<std::string> log = ReadTextFile(tmp / "s/iter_0002/joints.csv");
  ASSERT_TRUE(log.ok());
  tmp.Write("s/iter_0002/joints.csv", log->substr(0, log->size() - 30));
  StatusOr<RunRecord> truncated = s->ReadRecord(2, 3, 6);
  ASSERT_FALSE(truncated.ok());
  EXPECT_THAT(truncated.status().message(), HasSubstr("joints.csv"));
  // A log with a row missing.
  record.joints.joints.pop_back();
  record.joints.times.pop_back();
  ASSERT_TRUE(WriteJointTable(tmp / "s/iter_0002/joints.csv", record.joints).ok());
  StatusOr<RunRecord> short_log = s->ReadRecord(2, 3, 6);
  ASSERT_FALSE(short_log.ok());
  EXPECT_THAT(short_log.status().message(), HasSubstr("has 2 waypoints, the command has 3"));
}

// A cell's files: camera, a rig naming a URDF and a hand-eye file, a task.
struct CellFiles {
  explicit CellFiles(const testing::TempDir& tmp) : dir(tmp / "cell") {
    fs::create_directories(dir + "/calib");
    camera = tmp.Write("cell/cam.yaml", "image_width: 64\nimage_height: 32\n");
    fs::copy_file(std::string(VILC_SOURCE_DIR) + "/configs/robots/irb120.urdf",
                  dir + "/calib/arm.urdf");
    tmp.Write("cell/calib/he.yaml",
              "flange_from_camera:\n  translation: [0.01, -0.02, 0.03]\n"
              "  rotation_vector: [0.1, -0.2, 0.3]\n");
    rig = tmp.Write("cell/rig.yaml",
                    "# the cell\nrobot: calib/arm.urdf\ntip_link: tool0\nhand_eye: calib/he.yaml\n"
                    "camera: cam.yaml\n");
    trajectory = tmp.Write("cell/task.csv", "waypoint,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0.5,0\n");
  }
  ExperimentConfig Config() const {
    StatusOr<ExperimentConfig> config = ParseExperimentConfig(
        "driver: files\ncamera: cam.yaml\nrig: rig.yaml\ntrajectory: task.csv\n", "cell.yaml", dir);
    EXPECT_TRUE(config.ok()) << config.status().ToString();
    return *config;
  }
  std::string dir, camera, rig, trajectory;
};

TEST(SessionInputs, TheSessionKeepsItsOwnCopiesAndCanBeMoved) {
  testing::TempDir tmp;
  const CellFiles cell(tmp);
  const ExperimentConfig config = cell.Config();
  StatusOr<Rig> original = LoadRig(cell.rig);
  ASSERT_TRUE(original.ok()) << original.status().ToString();
  const std::string dir = tmp / "s";
  ASSERT_TRUE(Session::Create(dir, config).ok());
  // session.yaml names the copies relative to itself and says where they came from.
  const std::string yaml = *ReadTextFile(dir + "/session.yaml");
  EXPECT_THAT(yaml, HasSubstr("camera: inputs/camera.yaml\n"));
  EXPECT_THAT(yaml, HasSubstr("rig: inputs/rig.yaml\n"));
  EXPECT_THAT(yaml, HasSubstr("trajectory: inputs/trajectory.csv\n"));
  EXPECT_THAT(yaml, HasSubstr("  camera: " + cell.camera + "\n"));
  // Copies byte for byte; the rig names its own copies and no camera.
  EXPECT_EQ(*ReadTextFile(dir + "/inputs/camera.yaml"), *ReadTextFile(cell.camera));
  EXPECT_EQ(*ReadTextFile(dir + "/inputs/trajectory.csv"), *ReadTextFile(cell.trajectory));
  EXPECT_EQ(*ReadTextFile(dir + "/inputs/robot.urdf"), *ReadTextFile(cell.dir + "/calib/arm.urdf"));
  EXPECT_EQ(*ReadTextFile(dir + "/inputs/hand_eye.yaml"),
            *ReadTextFile(cell.dir + "/calib/he.yaml"));

  // The user's files go away and the session moves: it reads the same rig.
  fs::remove_all(cell.dir);
  const std::string moved = tmp / "archive/s";
  fs::create_directories(tmp / "archive");
  fs::rename(dir, moved);
  StatusOr<Session> opened = Session::Open(moved, SessionAccess::kRead);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  EXPECT_EQ(opened->config().camera, moved + "/inputs/camera.yaml");
  EXPECT_EQ(opened->config().trajectory, moved + "/inputs/trajectory.csv");
  StatusOr<Rig> copy = LoadRig(opened->config().rig);
  ASSERT_TRUE(copy.ok()) << copy.status().ToString();
  EXPECT_TRUE(copy->camera_file.empty());
  EXPECT_EQ(copy->flange_from_camera.matrix(), original->flange_from_camera.matrix());
  const JointVector q = (JointVector(6) << 0.1, -0.4, 0.3, 1.2, -0.7, 2.0).finished();
  EXPECT_EQ(copy->WorldFromCamera(q).matrix(), original->WorldFromCamera(q).matrix());
  // As given, it is the configuration it was created from.
  EXPECT_EQ(FormatExperimentConfig(ConfigAsGiven(opened->config())),
            FormatExperimentConfig(config));
}

TEST(SessionInputs, ABuiltInRobotWithAnInlineHandEyeIsCopiedAsItIs) {
  testing::TempDir tmp;
  const CellFiles cell(tmp);
  fs::copy_file(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml", cell.rig,
                fs::copy_options::overwrite_existing);
  ExperimentConfig config = cell.Config();
  config.copied_from.rig = "/stale/rig.yaml";  // from an experiment file: not a copy
  ASSERT_TRUE(Session::Create(tmp / "s", config).ok());
  EXPECT_FALSE(fs::exists(tmp / "s/inputs/robot.urdf"));
  EXPECT_FALSE(fs::exists(tmp / "s/inputs/hand_eye.yaml"));
  StatusOr<Rig> original = LoadRig(cell.rig);
  StatusOr<Rig> copy = LoadRig(tmp / "s/inputs/rig.yaml");
  ASSERT_TRUE(original.ok() && copy.ok()) << copy.status().ToString();
  EXPECT_EQ(copy->robot.name(), original->robot.name());
  EXPECT_EQ(copy->flange_from_camera.matrix(), original->flange_from_camera.matrix());
  StatusOr<Session> opened = Session::Open(tmp / "s", SessionAccess::kRead);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  EXPECT_EQ(opened->config().copied_from.rig, cell.rig);
  // Nothing named, nothing copied; the sim driver's rig is its scenario's.
  ExperimentConfig sim = SimConfig();
  sim.rig = cell.rig;
  ASSERT_TRUE(Session::Create(tmp / "t", sim).ok());
  EXPECT_FALSE(fs::exists(tmp / "t/inputs"));
  // The staging directories are gone.
  for (const fs::directory_entry& entry : fs::directory_iterator(tmp.path())) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
}

TEST(SessionInputs, ASessionWithoutCopiesReadsBackAsItWas) {
  // session.yaml as sessions from before inputs/ have it: absolute paths.
  testing::TempDir tmp;
  ExperimentConfig config = SimConfig();
  config.camera = "/cell/cams/cam.yaml";
  config.trajectory = "/cell/task.csv";
  tmp.Write("session.yaml",
            "session: {id: 0123456789abcdef0123456789abcdef}\n" + FormatExperimentConfig(config));
  StatusOr<Session> opened = Session::Open(tmp.path().string(), SessionAccess::kRead);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  EXPECT_EQ(opened->config().camera, "/cell/cams/cam.yaml");
  EXPECT_TRUE(opened->config().copied_from.empty());
  EXPECT_EQ(FormatExperimentConfig(ConfigAsGiven(opened->config())),
            FormatExperimentConfig(config));
}

TEST(SessionInputs, AMissingFileIsAnErrorNamingItAndNoSessionIsMade) {
  testing::TempDir tmp;
  const CellFiles cell(tmp);
  fs::remove(cell.dir + "/calib/he.yaml");
  StatusOr<Session> s = Session::Create(tmp / "s", cell.Config());
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr(cell.dir + "/calib/he.yaml"));
  fs::remove(cell.camera);
  s = Session::Create(tmp / "s", cell.Config());
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr(cell.camera));
  EXPECT_FALSE(fs::exists(tmp / "s"));
}

}  // namespace
}  // namespace vilc
