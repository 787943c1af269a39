#include "vilc/drivers/ros_bag.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/cell.h"
#include "vilc/drivers/ros_bag_io.h"
#include "vilc/drivers/ros_messages.h"
#include "vilc/geometry/pose_yaml.h"
#include "vilc/util/file_io.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
namespace io = rosbag_io;

constexpr double kNanosPerSecond = 1e9;

int64_t Nanos(double seconds) { return std::llround(seconds * kNanosPerSecond); }

std::vector<double> ToVector(const JointVector& q) { return {q.data(), q.data() + q.size()}; }

// One run as the session holds it.
struct RunData {
  int run = 0;
  std::vector<JointVector> command;
  RunRecord record;
  std::vector<CameraDeviation> deviations;  // empty before `estimated`
  std::string ate_json;                     // empty without result.json
};

// The waypoint times of a run: the recorded ones, else the index in seconds.
std::vector<double> WaypointTimes(const RunData& run) {
  if (run.record.joints.has_times()) {
    return run.record.joints.times;
  }
  std::vector<double> times(run.command.size());
  for (size_t k = 0; k < times.size(); ++k) {
    times[k] = static_cast<double>(k);
  }
  return times;
}

// {"run": r, "ate_estimated": ..., "ate_true": ...} of RUN_DIR/result.json.
StatusOr<std::string> RunAteJson(const Session& session, int run) {
  const std::string path = session.RunDir(run) + "/result.json";
  if (!fs::exists(path)) {
    return std::string();
  }
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  const nlohmann::json result = nlohmann::json::parse(*text, nullptr, false);
  if (result.is_discarded() || !result.is_object()) {
    return ParseError("{}: not a JSON object", path);
  }
  nlohmann::ordered_json ate;
  ate["run"] = run;
  for (const char* key : {"ate_estimated", "ate_true"}) {
    if (result.contains(key)) {
      ate[key] = result[key];
    }
  }
  return DumpFinite(ate, path);
}

StatusOr<RunData> ReadRun(const Session& session, int run, int joints) {
  RunData data;
  data.run = run;
  StatusOr<std::vector<JointVector>> command = session.ReadCommand(run, joints);
  if (!command.ok()) {
    return command.status();
  }
  data.command = std::move(command).value();
  const int waypoints = static_cast<int>(data.command.size());
  StatusOr<RunRecord> record = session.ReadRecord(run, waypoints, joints);
  if (!record.ok()) {
    return record.status();
  }
  data.record = std::move(record).value();
  StatusOr<RunStatus> status = session.ReadStatus(run);
  if (!status.ok()) {
    return status.status();
  }
  if (run > 0 && status->Has(RunStep::kEstimated)) {
    StatusOr<std::vector<CameraDeviation>> deviations = session.ReadDeviations(run, waypoints);
    if (!deviations.ok()) {
      return deviations.status();
    }
    data.deviations = std::move(deviations).value();
  }
  StatusOr<std::string> ate = RunAteJson(session, run);
  if (!ate.ok()) {
    return ate.status();
  }
  data.ate_json = std::move(ate).value();
  return data;
}

// The runs whose recording is complete, in order.
StatusOr<std::vector<RunData>> ReadRuns(const Session& session, int joints) {
  std::vector<int> runs = {0};
  for (int run : session.ExistingRuns()) {
    runs.push_back(run);
  }
  std::vector<RunData> out;
  for (int run : runs) {
    StatusOr<RunStatus> status = session.ReadStatus(run);
    if (!status.ok()) {
      return status.status();
    }
    if (!status->Has(RunStep::kExecuted)) {
      continue;
    }
    StatusOr<RunData> data = ReadRun(session, run, joints);
    if (!data.ok()) {
      return data.status();
    }
    out.push_back(std::move(data).value());
  }
  if (out.empty()) {
    return FailedPrecondition("session {} has no executed run to export", session.dir());
  }
  return out;
}

// The rig file the session's loop uses: the scenario's with a simulated
// driver, else the session's copy.
StatusOr<std::string> RigFileOf(const ExperimentConfig& config) {
  if (!config.Simulated()) {
    return config.rig;
  }
  StatusOr<Scenario> scenario = ScenarioOf(config);
  if (!scenario.ok()) {
    return scenario.status();
  }
  return scenario->rig_file;
}

// The rig as one self-contained YAML: robot irb120 (built-in) or
// robot.urdf (with the URDF's text for /robot_description), and the
// hand-eye transform inline.
struct RigText {
  std::string yaml;
  std::string urdf;  // empty for the built-in robot
};

StatusOr<RigText> RigTextOf(const ExperimentConfig& config, const Rig& rig) {
  StatusOr<std::string> file = RigFileOf(config);
  if (!file.ok()) {
    return file.status();
  }
  YAML::Node in;
  try {
    in = YAML::LoadFile(*file);
  } catch (const YAML::Exception& e) {
    return ParseError("{}: {}", *file, e.what());
  }
  RigText text;
  YAML::Node out;
  const std::string robot = in["robot"] ? in["robot"].as<std::string>() : "";
  if (robot == "irb120") {
    out["robot"] = robot;
  } else {
    const fs::path urdf = fs::path(*file).parent_path() / robot;
    StatusOr<std::string> urdf_text = ReadTextFile(urdf.string());
    if (!urdf_text.ok()) {
      return urdf_text.status();
    }
    text.urdf = std::move(urdf_text).value();
    out["robot"] = "robot.urdf";
    for (const char* key : {"base_link", "tip_link"}) {
      if (in[key]) {
        out[key] = in[key];
      }
    }
  }
  // An inline transform as written (its numbers read back to the same
  // pose bit for bit); the one of a hand-eye file at full precision.
  out["flange_from_camera"] =
      in["flange_from_camera"] ? in["flange_from_camera"] : PoseToYaml(rig.flange_from_camera);
  YAML::Emitter emitter;
  emitter << out;
  text.yaml = std::string(emitter.c_str()) + "\n";
  return text;
}

template <int Rows, int Cols>
using RowMajorMap = Eigen::Map<Eigen::Matrix<double, Rows, Cols, Eigen::RowMajor>>;

io::CameraInfoMessage CameraInfoMessageOf(const CameraModel& camera) {
  const CameraInfo info = MakeCameraInfo(camera, "vilc");
  io::CameraInfoMessage m;
  m.frame_id = kCameraFrame;
  m.width = static_cast<uint32_t>(camera.width);
  m.height = static_cast<uint32_t>(camera.height);
  m.distortion_model = "plumb_bob";
  const auto d = camera.distortion.AsVector();
  m.d.assign(d.data(), d.data() + d.size());
  // ROS stores the matrices row-major.
  RowMajorMap<3, 3>(m.k.data()) = camera.CameraMatrix();
  RowMajorMap<3, 3>(m.r.data()) = info.rectification;
  RowMajorMap<3, 4>(m.p.data()) = info.projection;
  return m;
}

io::ImageMessage ImageMessageOf(const cv::Mat& image, int64_t stamp) {
  io::ImageMessage m;
  m.stamp_ns = stamp;
  m.frame_id = kCameraFrame;
  m.width = static_cast<uint32_t>(image.cols);
  m.height = static_cast<uint32_t>(image.rows);
  m.step = static_cast<uint32_t>(image.cols);
  m.encoding = "mono8";
  m.data.resize(static_cast<size_t>(image.cols) * static_cast<size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) {
    const uint8_t* row = image.ptr<uint8_t>(r);
    std::copy(row, row + image.cols, m.data.begin() + static_cast<ptrdiff_t>(r) * image.cols);
  }
  return m;
}

// What every run shares.
struct ExportContext {
  io::BagWriter* writer = nullptr;
  std::vector<std::string> joint_names;
  io::CameraInfoMessage camera_info;
  BagExportSummary* summary = nullptr;
};

void WriteCommand(const ExportContext& ctx, const RunData& run, int64_t base,
                  const std::vector<double>& times) {
  io::JointTrajectoryMessage trajectory;
  trajectory.stamp_ns = base;
  trajectory.names = ctx.joint_names;
  for (size_t k = 0; k < run.command.size(); ++k) {
    trajectory.points.push_back({ToVector(run.command[k]), Nanos(times[k]), {}});
  }
  ctx.writer->WriteJointTrajectory(kBagCommandedTopic, trajectory);
}

void WriteDeviation(const ExportContext& ctx, const CameraDeviation& d, int64_t stamp) {
  if (!d.usable()) {
    ++ctx.summary->failed_deviations;
    return;
  }
  const io::PoseValues pose = RosPoseValues(d.current_from_reference);
  ctx.writer->WritePose(kBagDeviationTopic, {stamp, kCameraFrame, "", pose});
  ctx.writer->WriteTf(kBagTfTopic, {stamp, kCameraFrame, kReferenceCameraFrame, pose});
  ++ctx.summary->deviations;
}

void WriteWaypoint(const ExportContext& ctx, const RunData& run, size_t k, int64_t stamp) {
  ctx.writer->WriteImage(kBagImageTopic, ImageMessageOf(run.record.images[k], stamp));
  io::CameraInfoMessage info = ctx.camera_info;
  info.stamp_ns = stamp;
  ctx.writer->WriteCameraInfo(kBagCameraInfoTopic, info);
  ctx.writer->WriteJointState(kBagJointTopic,
                              {stamp, ctx.joint_names, ToVector(run.record.joints.joints[k]), {}});
  if (!run.record.true_camera_poses.empty()) {
    const io::PoseValues pose = RosPoseValues(run.record.true_camera_poses[k].pose);
    ctx.writer->WritePose(kBagTruePoseTopic, {stamp, kWorldFrame, "", pose});
    ctx.writer->WriteTf(kBagTfTopic, {stamp, kWorldFrame, kCameraFrame, pose});
  }
  if (!run.deviations.empty()) {
    WriteDeviation(ctx, run.deviations[k], stamp);
  }
  ++ctx.summary->images;
}

void WriteRun(const ExportContext& ctx, const RunData& run, int64_t base) {
  const std::vector<double> times = WaypointTimes(run);
  WriteCommand(ctx, run, base, times);
  for (size_t k = 0; k < run.command.size(); ++k) {
    WriteWaypoint(ctx, run, k, base + Nanos(times[k]));
  }
  if (!run.ate_json.empty()) {
    ctx.writer->WriteText(kBagRunAteTopic, {base + Nanos(times.back()), run.ate_json});
  }
  ++ctx.summary->runs;
}

io::Compression IoCompression(BagCompression c) {
  switch (c) {
    case BagCompression::kLz4:
      return io::Compression::kLz4;
    case BagCompression::kBz2:
      return io::Compression::kBz2;
    case BagCompression::kNone:
      break;
  }
  return io::Compression::kNone;
}

// A hidden name next to `path` that no file has. The bag is created there
// by rosbag_storage itself, so it gets the mode of any new file (0666 less
// the umask), not mkstemp's 0600.
StatusOr<std::string> TemporaryNameFor(const std::string& path) {
  const fs::path target(path);
  std::random_device random;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path name =
        target.parent_path() /
        fmt::format(".{}.tmp.{}.{:08x}", target.filename().string(), ::getpid(), random());
    std::error_code ec;
    if (!fs::exists(name, ec) && !ec) {
      return name.string();
    }
  }
  return IoError("cannot find a temporary name next to '{}'", path);
}

// Writes the whole bag into `tmp`.
Status WriteBag(const Session& session, const std::vector<RunData>& runs, const CellModel& model,
                const RigText& rig, const std::string& tmp, const BagExportOptions& options,
                BagExportSummary* summary) {
  io::BagWriter writer;
  if (std::string e = writer.Open(tmp, IoCompression(options.compression)); !e.empty()) {
    return IoError("cannot write '{}': {}", tmp, e);
  }
  ExportContext ctx{&writer, {}, CameraInfoMessageOf(model.camera), summary};
  for (const Joint& joint : model.rig.robot.joints()) {
    ctx.joint_names.push_back(joint.name);
  }
  writer.WriteText(kBagRigTopic, {kBagEpochNs, rig.yaml});
  if (!rig.urdf.empty()) {
    writer.WriteText(kBagRobotDescriptionTopic, {kBagEpochNs, rig.urdf});
  }
  writer.WriteText(kBagConfigTopic, {kBagEpochNs, FormatExperimentConfig(session.config())});
  std::vector<double> last_times;
  last_times.reserve(runs.size());
  for (const RunData& run : runs) {
    last_times.push_back(WaypointTimes(run).back());
  }
  const std::vector<int64_t> bases = BagRunBases(last_times);
  for (size_t i = 0; i < runs.size(); ++i) {
    WriteRun(ctx, runs[i], bases[i]);
  }
  if (std::string e = writer.Close(); !e.empty()) {
    return IoError("cannot write '{}': {}", tmp, e);
  }
  return Status::Ok();
}

}  // namespace

StatusOr<BagCompression> ParseBagCompression(const std::string& name) {
  if (name == "none") {
    return BagCompression::kNone;
  }
  if (name == "lz4") {
    return BagCompression::kLz4;
  }
  if (name == "bz2") {
    return BagCompression::kBz2;
  }
  return InvalidArgument("unknown bag compression '{}': use none, lz4 or bz2", name);
}

std::vector<int64_t> BagRunBases(const std::vector<double>& last_times) {
  std::vector<int64_t> bases;
  int64_t base = kBagEpochNs;
  for (double last : last_times) {
    bases.push_back(base);
    base += Nanos(last) + kBagRunGapNs;
  }
  return bases;
}

StatusOr<BagExportSummary> ExportSessionBag(const Session& session, const std::string& out_bag,
                                            const BagExportOptions& options) {
  StatusOr<CellModel> model = ReadCellModel(session.config());
  if (!model.ok()) {
    return model.status();
  }
  StatusOr<RigText> rig = RigTextOf(session.config(), model->rig);
  if (!rig.ok()) {
    return rig.status();
  }
  StatusOr<std::vector<RunData>> runs = ReadRuns(session, model->rig.robot.num_joints());
  if (!runs.ok()) {
    return runs.status();
  }
  StatusOr<std::string> tmp = TemporaryNameFor(out_bag);
  if (!tmp.ok()) {
    return tmp.status();
  }
  BagExportSummary summary;
  Status written = WriteBag(session, *runs, *model, *rig, *tmp, options, &summary);
  std::error_code ec;
  if (written.ok()) {
    fs::rename(*tmp, out_bag, ec);
    if (ec) {
      written = IoError("cannot rename '{}' to '{}': {}", *tmp, out_bag, ec.message());
    }
  }
  if (!written.ok()) {
    fs::remove(*tmp, ec);
    return written;
  }
  return summary;
}

}  // namespace vilc
