#include "vilc/session/session.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <opencv2/imgcodecs.hpp>

#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/pose_yaml.h"
#include "vilc/geometry/so3.h"
#include "vilc/session/session_inputs.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/parse.h"
#include "vilc/util/range_check.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

constexpr std::array<RunStep, 5> kAllSteps = {RunStep::kCommanded, RunStep::kExecuted,
                                              RunStep::kMapped, RunStep::kEstimated,
                                              RunStep::kUpdated};

StatusOr<RunStep> ParseRunStep(const std::string& name) {
  for (RunStep step : kAllSteps) {
    if (name == RunStepName(step)) {
      return step;
    }
  }
  return ParseError("unknown step '{}'", name);
}

// 128 random bits from the OS, as hex: unique enough to tell sessions apart.
std::string NewSessionId() {
  std::random_device device;
  std::string id;
  for (int i = 0; i < 4; ++i) {
    id += fmt::format("{:08x}", device());
  }
  return id;
}

std::string ImageName(int index) { return fmt::format("{:04d}.png", index); }

Status WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buffer;
  if (image.empty() || !cv::imencode(".png", image, buffer)) {
    return IoError("cannot encode '{}' as PNG", path);
  }
  return WriteFileAtomic(path, std::string(buffer.begin(), buffer.end()));
}

// deviations.csv: one row per waypoint.
constexpr const char* kDeviationHeader =
    "waypoint,status,usable,fallback,matches,inliers,tx,ty,tz,rx,ry,rz,cov[21 upper triangle of "
    "[t;theta], row-major]";

std::string FormatDeviation(int index, const CameraDeviation& d) {
  const Eigen::Vector3d t = d.current_from_reference.translation();
  const Eigen::Vector3d r = LogSO3(d.current_from_reference.rotation());
  std::string line = fmt::format("{},{},{},{},{},{}", index, OdometryStatusName(d.odometry_status),
                                 d.usable() ? 1 : 0, d.status == DeviationStatus::kFallback ? 1 : 0,
                                 d.matches, d.inliers);
  for (int k = 0; k < 3; ++k) {
    line += fmt::format(",{:.17g}", t[k]);
  }
  for (int k = 0; k < 3; ++k) {
    line += fmt::format(",{:.17g}", r[k]);
  }
  for (int a = 0; a < 6; ++a) {
    for (int b = a; b < 6; ++b) {
      line += fmt::format(",{:.17g}", d.covariance(a, b));
    }
  }
  return line;
}

// The deviation status from the usable and fallback columns ("0" or "1";
// a fallback is usable).
StatusOr<DeviationStatus> ParseDeviationStatus(const std::string& usable,
                                               const std::string& fallback,
                                               const std::string& where) {
  const auto is_flag = [](const std::string& f) { return f == "0" || f == "1"; };
  if (!is_flag(usable) || !is_flag(fallback)) {
    return ParseError("{}: usable '{}' and fallback '{}' must be 0 or 1", where, usable, fallback);
  }
  if (usable == "0") {
    if (fallback == "1") {
      return ParseError("{}: a fallback must be usable", where);
    }
    return DeviationStatus::kFailed;
  }
  return fallback == "1" ? DeviationStatus::kFallback : DeviationStatus::kOk;
}

// Plausible values of a row (docs/session.md, "deviations.csv"): counts of
// features, a camera deviation within the reach of a robot, and a
// covariance of [t; theta] that is one: symmetric (the file stores one
// triangle), positive semi-definite and of a plausible scale. The odometry
// refuses an estimate whose standard deviation exceeds 0.05 m or 0.05 rad
// (odometry/pose_solver.h); a variance above 1 m^2 or 1 rad^2 is noise.
constexpr ValueRange kFeatureCountRange = ClosedRange(0.0, 1e7, "features");
constexpr double kMaxDeviationTranslation = 10.0;  // m
constexpr double kMaxDeviationAngle = 3.2;         // rad: pi and the rounding of 17 digits
constexpr ValueRange kTranslationVarianceRange = ClosedRange(0.0, 1.0, "m^2");
constexpr ValueRange kRotationVarianceRange = ClosedRange(0.0, 1.0, "rad^2");
// Eigenvalues down to this fraction of the largest below zero are rounding.
constexpr double kCovarianceEigenTolerance = 1e-9;

// `numbers` are the row's fields 5..33: matches, inliers, t, theta, the
// covariance's upper triangle.
Status CheckDeviationValues(const std::vector<double>& numbers, const std::string& where) {
  for (int i = 0; i < 2; ++i) {
    const char* name = i == 0 ? "matches" : "inliers";
    if (Status s = CheckRange(name, numbers[i], kFeatureCountRange);
        !s.ok() || numbers[i] != std::floor(numbers[i])) {
      return ParseError("{}: {} must be a whole number in {}, got {}", where, name,
                        kFeatureCountRange.ToString(), numbers[i]);
    }
  }
  const Eigen::Vector3d t(numbers[2], numbers[3], numbers[4]);
  const Eigen::Vector3d theta(numbers[5], numbers[6], numbers[7]);
  // stableNorm: the norm of 1e300 is 1e300, not an overflow.
  if (!(t.stableNorm() <= kMaxDeviationTranslation) ||
      !(theta.stableNorm() <= kMaxDeviationAngle)) {
    return ParseError(
        "{}: the deviation |t| = {} m, |theta| = {} rad is not one of a camera on a robot (at most "
        "{} m and {} rad)",
        where, t.stableNorm(), theta.stableNorm(), kMaxDeviationTranslation, kMaxDeviationAngle);
  }
  Matrix6d covariance;
  size_t k = 8;
  for (int a = 0; a < 6; ++a) {
    for (int b = a; b < 6; ++b) {
      covariance(a, b) = covariance(b, a) = numbers[k++];
    }
  }
  static constexpr const char* kNames[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (int a = 0; a < 6; ++a) {
    if (Status s = CheckRange(fmt::format("the variance of {}", kNames[a]), covariance(a, a),
                              a < 3 ? kTranslationVarianceRange : kRotationVarianceRange);
        !s.ok()) {
      return ParseError("{}: covariance: {}", where, s.message());
    }
  }
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(covariance, Eigen::EigenvaluesOnly);
  const double largest = eigen.eigenvalues().maxCoeff();
  const double smallest = eigen.eigenvalues().minCoeff();
  if (eigen.info() != Eigen::Success || !(smallest >= -kCovarianceEigenTolerance * largest)) {
    return ParseError(
        "{}: the covariance is not positive semi-definite (eigenvalues from {} to {}): it is "
        "not the covariance of an estimate",
        where, smallest, largest);
  }
  return Status::Ok();
}

StatusOr<CameraDeviation> ParseDeviation(const std::string& line, int expected_index,
                                         const std::string& where) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  for (std::string field; std::getline(stream, field, ',');) {
    fields.push_back(field);
  }
  if (fields.size() != 6 + 6 + 21) {
    return ParseError("{}: {} fields, expected 33", where, fields.size());
  }
  if (fields[0] != std::to_string(expected_index)) {
    return ParseError("{}: waypoint '{}', expected {}", where, fields[0], expected_index);
  }
  CameraDeviation d;
  StatusOr<OdometryStatus> odometry = ParseOdometryStatus(fields[1]);
  if (!odometry.ok()) {
    return ParseError("{}: {}", where, odometry.status().message());
  }
  StatusOr<DeviationStatus> status = ParseDeviationStatus(fields[2], fields[3], where);
  if (!status.ok()) {
    return status.status();
  }
  d.odometry_status = *odometry;
  d.status = *status;
  std::vector<double> numbers;
  for (size_t i = 4; i < fields.size(); ++i) {
    StatusOr<double> value = ParseDouble(fields[i]);
    if (!value.ok()) {
      return ParseError("{}: field {}: {}", where, i + 1, value.status().message());
    }
    numbers.push_back(*value);
  }
  if (Status s = CheckDeviationValues(numbers, where); !s.ok()) {
    return s;
  }
  d.matches = static_cast<int>(numbers[0]);
  d.inliers = static_cast<int>(numbers[1]);
  // T_Cj_Cgt = (Exp(theta), t) (eq. 3.6).
  d.current_from_reference = MakePose(ExpSO3(Eigen::Vector3d(numbers[5], numbers[6], numbers[7])),
                                      Eigen::Vector3d(numbers[2], numbers[3], numbers[4]));
  size_t k = 8;
  for (int a = 0; a < 6; ++a) {
    for (int b = a; b < 6; ++b) {
      d.covariance(a, b) = d.covariance(b, a) = numbers[k++];
    }
  }
  return d;
}

// Lines without comments and blank lines.
std::vector<std::string> DataLines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream stream(text);
  for (std::string line; std::getline(stream, line);) {
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (!line.empty() && line[0] != '#') {
      lines.push_back(line);
    }
  }
  return lines;
}

// The temporary names of WriteFileAtomic and StagedDirectory: ".NAME.tmp.XXXXXX"
// and ".NAME.partial.XXXXXX".
bool IsLeftover(const fs::path& path) {
  const std::string name = path.filename().string();
  return name.size() > 1 && name[0] == '.' &&
         (name.find(".tmp.") != std::string::npos || name.find(".partial.") != std::string::npos);
}

void RemoveLeftovers(const std::string& dir) {
  std::error_code ec;
  std::vector<fs::path> leftovers;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (IsLeftover(it->path())) {
      leftovers.push_back(it->path());
      it.disable_recursion_pending();
    }
  }
  for (const fs::path& p : leftovers) {
    fs::remove_all(p, ec);
  }
}

std::string RapidModuleName(int run) {
  return run == 0 ? "vilc_reference" : fmt::format("vilc_run_{:04d}", run);
}

// "s/" -> "s": the staging directory is named after the last component.
std::string WithoutTrailingSlash(std::string dir) {
  while (dir.size() > 1 && dir.back() == '/') {
    dir.pop_back();
  }
  return dir;
}

// A session id as NewSessionId makes it: 32 lowercase hex digits.
bool IsSessionId(const std::string& id) {
  return id.size() == 32 && std::all_of(id.begin(), id.end(), [](char c) {
           return std::isxdigit(c) && !std::isupper(c);
         });
}

// `session: {id: ...}` of a session.yaml (whose YAML the configuration
// parser has read).
StatusOr<std::string> ReadSessionId(const std::string& text, const std::string& path) {
  const YAML::Node root = YAML::Load(text);
  const YAML::Node session = root["session"];
  if (!session || !session.IsMap() || !session["id"]) {
    return ParseError("{}: no session id ('session: {{id: ...}}')", path);
  }
  if (Status s = CheckYamlKeys(session, {"id"}, path + ": session"); !s.ok()) {
    return s;
  }
  std::string id;
  if (Status s = ReadYamlValue(session, "id", path + ": session", &id); !s.ok()) {
    return s;
  }
  if (!IsSessionId(id)) {
    return ParseError("{}: session id '{}' is not 32 lowercase hex digits", path, id);
  }
  return id;
}

// The steps a run can have: the reference run is mapped, the others are
// estimated and updated.
bool StepOfRun(RunStep step, int run) {
  if (step == RunStep::kCommanded || step == RunStep::kExecuted) {
    return true;
  }
  return run == 0 ? step == RunStep::kMapped : step != RunStep::kMapped;
}

// `completed: [commanded, ...]` of the status of `run`: known steps of that
// run, each once.
Status ReadCompleted(const YAML::Node& root, const std::string& path, int run,
                     std::vector<RunStep>* completed) {
  const YAML::Node list = root["completed"];
  if (!list) {
    return Status::Ok();
  }
  if (!list.IsSequence()) {
    return ParseError("{}:{}: 'completed' must be a list of steps", path, list.Mark().line + 1);
  }
  for (const YAML::Node& item : list) {
    StatusOr<RunStep> step =
        item.IsScalar() ? ParseRunStep(item.Scalar()) : ParseError("a step must be a name");
    if (!step.ok()) {
      return ParseError("{}:{}: completed: {}", path, item.Mark().line + 1,
                        step.status().message());
    }
    if (!StepOfRun(*step, run) ||
        std::find(completed->begin(), completed->end(), *step) != completed->end()) {
      return ParseError("{}:{}: completed: step '{}' {} run {}", path, item.Mark().line + 1,
                        RunStepName(*step),
                        StepOfRun(*step, run) ? "is given twice for" : "is not a step of", run);
    }
    completed->push_back(*step);
  }
  return Status::Ok();
}

// The values of a status.yaml whose keys are known: the session and the run
// it belongs to, the steps, the stop and the failure.
Status ReadStatusValues(const YAML::Node& root, const std::string& path, RunStatus* status) {
  std::string id;
  int run = -1;
  for (const Status& s :
       {ReadYamlValue(root, "session", path, &id), ReadYamlValue(root, "run", path, &run),
        ReadYamlValue(root, "stopped", path, &status->stopped),
        ReadYamlValue(root, "stop_reason", path, &status->stop_reason),
        ReadYamlValue(root, "failure", path, &status->failure)}) {
    if (!s.ok()) {
      return s;
    }
  }
  if (id != status->session_id) {
    return InvalidArgument(
        "{} belongs to session {}, not to this session ({}): a run directory from another "
        "session cannot be used",
        path, id.empty() ? "(none)" : id, status->session_id);
  }
  if (run != status->run) {
    return InvalidArgument("{} is the status of run {}, expected run {}", path, run, status->run);
  }
  if (!status->stop_reason.empty() &&
      status->stop_reason != StopReasonName(StopReason::kConverged) &&
      status->stop_reason != StopReasonName(StopReason::kMaxRuns)) {
    return ParseError("{}: stop_reason '{}' is unknown (converged | max_runs)", path,
                      status->stop_reason);
  }
  return ReadCompleted(root, path, status->run, &status->completed);
}

}  // namespace

const char* RunStepName(RunStep step) {
  switch (step) {
    case RunStep::kCommanded:
      return "commanded";
    case RunStep::kExecuted:
      return "executed";
    case RunStep::kMapped:
      return "mapped";
    case RunStep::kEstimated:
      return "estimated";
    case RunStep::kUpdated:
      return "updated";
  }
  return "unknown";
}

bool RunStatus::Has(RunStep step) const {
  return std::find(completed.begin(), completed.end(), step) != completed.end();
}

StatusOr<Session> Session::Create(const std::string& dir, const ExperimentConfig& config) {
  if (Status s = config.Validate(); !s.ok()) {
    return s;
  }
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    return InvalidArgument("'{}' exists and is not empty: a new session needs a new directory",
                           dir);
  }
  // Everything is read and checked before anything is written.
  StatusOr<SessionInputs> inputs = ReadSessionInputs(config);
  if (!inputs.ok()) {
    return inputs.status();
  }
  const std::string id = NewSessionId();
  const std::string text = fmt::format("# vilc session (docs/session.md)\nsession: {{id: {}}}\n{}",
                                       id, FormatExperimentConfig(inputs->config));
  // What Open will read: the copies' paths resolved against the session.
  StatusOr<ExperimentConfig> stored = ParseExperimentConfig(text, dir + "/session.yaml", dir);
  if (!stored.ok()) {
    return stored.status();
  }
  // The session appears whole or not at all: session.yaml and inputs/ are
  // staged next to it and renamed onto it, so an interrupted Create leaves
  // `dir` as it was (a second Create of the same directory fails there).
  StatusOr<StagedDirectory> staged = StagedDirectory::Create(WithoutTrailingSlash(dir));
  if (!staged.ok()) {
    return staged.status();
  }
  if (Status s = WriteSessionInputs(*inputs, staged->path()); !s.ok()) {
    return s;
  }
  if (Status s = WriteFileAtomic(staged->path() + "/session.yaml", text); !s.ok()) {
    return s;
  }
  if (Status s = staged->Commit(); !s.ok()) {
    return s;
  }
  StatusOr<DirectoryLock> lock = DirectoryLock::Acquire(dir);
  if (!lock.ok()) {
    return lock.status();
  }
  return Session(dir, id, std::move(stored).value(),
                 std::make_shared<DirectoryLock>(std::move(lock).value()));
}

StatusOr<Session> Session::Open(const std::string& dir, SessionAccess access) {
  const std::string path = dir + "/session.yaml";
  if (!fs::exists(path)) {
    return NotFound("'{}' is not a vilc session: it has no session.yaml", dir);
  }
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  // The configuration first: it reports a file that is not YAML, or has a
  // repeated key, with the line.
  StatusOr<ExperimentConfig> config = ParseExperimentConfig(*text, path, dir);
  if (!config.ok()) {
    return config.status();
  }
  StatusOr<std::string> id = ReadSessionId(*text, path);
  if (!id.ok()) {
    return id.status();
  }
  if (access == SessionAccess::kRead) {
    return Session(dir, *id, std::move(config).value(), nullptr);
  }
  // The lock before the clean-up: what looks left behind may be the
  // temporary file of a writer that is still running.
  StatusOr<DirectoryLock> lock = DirectoryLock::Acquire(dir);
  if (!lock.ok()) {
    return lock.status();
  }
  RemoveLeftovers(dir);
  return Session(dir, *id, std::move(config).value(),
                 std::make_shared<DirectoryLock>(std::move(lock).value()));
}

void Session::CheckWritable() const {
  VILC_CHECK(lock_ != nullptr, "session {} was opened to read: it cannot be written", dir_);
}

std::string Session::RunDir(int run) const {
  return run == 0 ? dir_ + "/reference" : fmt::format("{}/iter_{:04d}", dir_, run);
}

std::string Session::MapPath() const { return RunDir(0) + "/map/map.vmap"; }

std::string Session::ReportDir() const { return dir_ + "/report"; }

std::vector<int> Session::ExistingRuns() const {
  std::vector<int> runs;
  for (int run = 1; fs::exists(RunDir(run)); ++run) {
    runs.push_back(run);
  }
  return runs;
}

std::string Session::StatusPath(int run) const { return RunDir(run) + "/status.yaml"; }

StatusOr<RunStatus> Session::ReadStatus(int run) const {
  RunStatus status;
  status.session_id = id_;
  status.run = run;
  const std::string path = StatusPath(run);
  if (!fs::exists(path)) {
    return status;
  }
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  StatusOr<YAML::Node> root = LoadYaml(*text, path);
  if (!root.ok()) {
    return root.status();
  }
  if (!root->IsMap()) {
    return ParseError("{}: a run status must be a YAML map", path);
  }
  if (Status s = CheckYamlKeys(
          *root, {"session", "run", "completed", "stopped", "stop_reason", "failure"}, path);
      !s.ok()) {
    return s;
  }
  if (Status s = ReadStatusValues(*root, path, &status); !s.ok()) {
    return s;
  }
  return status;
}

Status Session::WriteStatus(const RunStatus& status) const {
  CheckWritable();
  YAML::Emitter yaml;
  yaml << YAML::BeginMap;
  yaml << YAML::Key << "session" << YAML::Value << status.session_id;
  yaml << YAML::Key << "run" << YAML::Value << status.run;
  yaml << YAML::Key << "completed" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (RunStep step : status.completed) {
    yaml << RunStepName(step);
  }
  yaml << YAML::EndSeq;
  yaml << YAML::Key << "stopped" << YAML::Value << status.stopped;
  if (!status.stop_reason.empty()) {
    yaml << YAML::Key << "stop_reason" << YAML::Value << status.stop_reason;
  }
  if (!status.failure.empty()) {
    yaml << YAML::Key << "failure" << YAML::Value << status.failure;
  }
  yaml << YAML::EndMap;
  return WriteFileAtomic(StatusPath(status.run), std::string(yaml.c_str()) + "\n");
}

Status Session::MarkComplete(int run, RunStep step, const std::string& stop_reason) const {
  StatusOr<RunStatus> status = ReadStatus(run);
  if (!status.ok()) {
    return status.status();
  }
  if (!status->Has(step)) {
    status->completed.push_back(step);
  }
  status->failure.clear();
  if (!stop_reason.empty()) {
    status->stopped = true;
    status->stop_reason = stop_reason;
  }
  return WriteStatus(*status);
}

Status Session::MarkFailed(int run, const std::string& reason) const {
  StatusOr<RunStatus> status = ReadStatus(run);
  if (!status.ok()) {
    return status.status();
  }
  status->failure = reason;
  return WriteStatus(*status);
}

Status Session::ResetFrom(int run, RunStep step) const {
  StatusOr<RunStatus> status = ReadStatus(run);
  if (!status.ok()) {
    return status.status();
  }
  std::erase_if(status->completed, [step](RunStep s) { return s >= step; });
  status->stopped = false;
  status->stop_reason.clear();
  return WriteStatus(*status);
}

Status Session::WriteCommand(int run, const std::vector<JointVector>& command) const {
  CheckWritable();
  std::error_code ec;
  fs::create_directories(RunDir(run), ec);
  if (ec) {
    return IoError("cannot create '{}': {}", RunDir(run), ec.message());
  }
  if (Status s = WriteJointTable(RunDir(run) + "/commanded.csv", JointTable{command, {}});
      !s.ok()) {
    return s;
  }
  if (!HasRapidModule(command)) {
    return Status::Ok();
  }
  return WriteFileAtomic(RunDir(run) + "/commanded.mod",
                         FormatRapidModule(command, RapidModuleName(run)));
}

Status Session::CheckCommand(int run, const std::vector<JointVector>& command) const {
  const std::string csv = RunDir(run) + "/commanded.csv";
  const int joints = command.empty() ? -1 : static_cast<int>(command.front().size());
  StatusOr<std::vector<JointVector>> stored = ReadCommand(run, joints);
  if (!stored.ok()) {
    return stored.status();
  }
  const auto differs = [&](const std::string& file, const std::string& what) {
    return InvalidArgument(
        "{} differs from the command computed for run {} ({}): it was edited, or the run "
        "directory is not this session's",
        file, run, what);
  };
  if (stored->size() != command.size()) {
    return differs(csv, fmt::format("{} waypoints, not {}", stored->size(), command.size()));
  }
  for (size_t i = 0; i < command.size(); ++i) {
    if ((*stored)[i] != command[i]) {
      return differs(csv, fmt::format("waypoint {}", i));
    }
  }
  if (!HasRapidModule(command)) {
    return Status::Ok();
  }
  const std::string mod = RunDir(run) + "/commanded.mod";
  StatusOr<std::string> rapid = ReadTextFile(mod);
  if (!rapid.ok()) {
    return rapid.status();
  }
  if (*rapid != FormatRapidModule(command, RapidModuleName(run))) {
    return differs(mod, "the RAPID module");
  }
  return Status::Ok();
}

StatusOr<std::vector<JointVector>> Session::ReadCommand(int run, int joints) const {
  StatusOr<JointTable> table = ReadJointTable(RunDir(run) + "/commanded.csv", joints);
  if (!table.ok()) {
    return table.status();
  }
  return table->joints;
}

Status Session::WriteRecord(int run, const RunRecord& record) const {
  if (Status s = WriteImages(run, record.images); !s.ok()) {
    return s;
  }
  return WriteMotion(run, record.joints, record.true_camera_poses);
}

Status Session::WriteImages(int run, const std::vector<cv::Mat>& images) const {
  CheckWritable();
  const std::string dir = RunDir(run);
  std::error_code ec;
  // A directory of images left by an interrupted execute step of this run
  // (the status does not list kExecuted yet) is replaced as a whole.
  fs::remove_all(dir + "/images", ec);
  StatusOr<StagedDirectory> staged = StagedDirectory::Create(dir + "/images");
  if (!staged.ok()) {
    return staged.status();
  }
  for (size_t i = 0; i < images.size(); ++i) {
    if (Status s = WritePng(staged->path() + "/" + ImageName(static_cast<int>(i)), images[i]);
        !s.ok()) {
      return s;
    }
  }
  return staged->Commit();
}

Status Session::WriteMotion(int run, const JointTable& joints,
                            const std::vector<StampedPose>& true_camera_poses) const {
  CheckWritable();
  const std::string dir = RunDir(run);
  if (!true_camera_poses.empty()) {
    std::error_code ec;
    fs::create_directories(dir + "/truth", ec);
    if (Status s = WriteTumTrajectory(dir + "/truth/camera_poses.tum", true_camera_poses);
        !s.ok()) {
      return s;
    }
  }
  return WriteJointTable(dir + "/joints.csv", joints);
}

StatusOr<RunRecord> Session::ReadRecord(int run, int waypoints, int joints) const {
  StatusOr<RunRecord> record = ReadRunMotion(RunDir(run), waypoints, joints);
  if (!record.ok()) {
    return record.status();
  }
  StatusOr<std::vector<cv::Mat>> images = ReadRunImages(RunDir(run), waypoints);
  if (!images.ok()) {
    return images.status();
  }
  record->images = std::move(images).value();
  return record;
}

StatusOr<RunRecord> ReadRunMotion(const std::string& dir, int waypoints, int joints) {
  RunRecord record;
  const std::string joints_path = dir + "/joints.csv";
  if (!fs::exists(joints_path)) {
    return NotFound("{} is missing: the joint log of the run (waypoint,time,q1..q{})", joints_path,
                    joints);
  }
  StatusOr<JointTable> table = ReadJointTable(joints_path, joints);
  if (!table.ok()) {
    return table.status();
  }
  if (static_cast<int>(table->joints.size()) != waypoints) {
    return InvalidArgument("{} has {} waypoints, the command has {} (truncated log?)", joints_path,
                           table->joints.size(), waypoints);
  }
  if (!table->has_times()) {
    return InvalidArgument("{} has no time column: the time each waypoint was reached is needed",
                           joints_path);
  }
  record.joints = std::move(table).value();
  const std::string truth = dir + "/truth/camera_poses.tum";
  if (fs::exists(truth)) {
    StatusOr<std::vector<StampedPose>> poses = ReadTumTrajectory(truth);
    if (!poses.ok()) {
      return poses.status();
    }
    record.true_camera_poses = std::move(poses).value();
  }
  return record;
}

StatusOr<std::vector<cv::Mat>> ReadRunImages(const std::string& dir, int waypoints) {
  std::vector<cv::Mat> images;
  for (int i = 0; i < waypoints; ++i) {
    const std::string path = dir + "/images/" + ImageName(i);
    if (!fs::exists(path)) {
      return NotFound("{} is missing: one image per waypoint is needed", path);
    }
    cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      return ParseError("{} is not a readable image", path);
    }
    images.push_back(std::move(image));
  }
  return images;
}

Status Session::WriteDeviations(int run, const std::vector<CameraDeviation>& deviations) const {
  CheckWritable();
  std::string text = std::string("# ") + kDeviationHeader + "\n";
  for (size_t i = 0; i < deviations.size(); ++i) {
    text += FormatDeviation(static_cast<int>(i), deviations[i]) + "\n";
  }
  return WriteFileAtomic(RunDir(run) + "/deviations.csv", text);
}

StatusOr<std::vector<CameraDeviation>> Session::ReadDeviations(int run, int waypoints) const {
  const std::string path = RunDir(run) + "/deviations.csv";
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  const std::vector<std::string> lines = DataLines(*text);
  if (static_cast<int>(lines.size()) != waypoints) {
    return ParseError("{} has {} rows, expected {}", path, lines.size(), waypoints);
  }
  std::vector<CameraDeviation> out;
  for (int i = 0; i < waypoints; ++i) {
    StatusOr<CameraDeviation> d =
        ParseDeviation(lines[i], i, fmt::format("{}: row {}", path, i + 1));
    if (!d.ok()) {
      return d.status();
    }
    out.push_back(*d);
  }
  return out;
}

bool HasRapidModule(const std::vector<JointVector>& command) {
  return !command.empty() && command.front().size() == 6;
}

std::string FormatRapidModule(const std::vector<JointVector>& command, const std::string& name) {
  VILC_CHECK(HasRapidModule(command), "a RAPID jointtarget has 6 robot axes");
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::string text = fmt::format(
      "MODULE {}\n  ! Commanded waypoints written by vilc (degrees). Run them with MoveAbsJ\n"
      "  ! and record an image and the joint values at each one.\n"
      "  CONST num waypoint_count := {};\n  CONST jointtarget waypoints{{{}}} := [\n",
      name, command.size(), command.size());
  for (size_t i = 0; i < command.size(); ++i) {
    std::string joints;
    for (Eigen::Index k = 0; k < 6; ++k) {
      joints += fmt::format("{}{:.6f}", k == 0 ? "" : ",", command[i][k] * kDeg);
    }
    text += fmt::format("    [[{}],[9E9,9E9,9E9,9E9,9E9,9E9]]{}\n", joints,
                        i + 1 < command.size() ? "," : "");
  }
  return text + "  ];\nENDMODULE\n";
}

}  // namespace vilc
