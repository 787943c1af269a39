#include "vilc/drivers/ros_bag_import.h"

#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/ros_bag_io.h"
#include "vilc/drivers/ros_messages.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/rig.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
namespace io = rosbag_io;

constexpr double kSecondsPerNano = 1e-9;
// A true pose belongs to an image stamped within this of it.
constexpr int64_t kTruePoseMatchNs = 1000000;  // 1 ms
// Joints this close to their nearest approach to a waypoint are at rest there.
constexpr double kRestEpsilon = 1e-6;

double Seconds(int64_t ns) { return static_cast<double>(ns) * kSecondsPerNano; }
int64_t NanosOf(double s) { return std::llround(s * 1e9); }

std::string TopicList(const io::BagContents& bag) {
  std::vector<std::string> names;
  for (const io::TopicInfo& t : bag.topics) {
    names.push_back(fmt::format("{} ({}, {})", t.topic, t.type, t.count));
  }
  return names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "));
}

bool HasTopic(const io::BagContents& bag, const std::string& topic) {
  return std::any_of(bag.topics.begin(), bag.topics.end(),
                     [&](const io::TopicInfo& t) { return t.topic == topic; });
}

Status MissingTopic(const std::string& bag_path, const io::BagContents& bag,
                    const std::string& topic, const std::string& what) {
  return InvalidArgument("{}: no {} topic {}; the bag has: {}", bag_path, what, topic,
                         TopicList(bag));
}

// The failure of ReadBag as a message naming the bag.
Status ReadError(const std::string& path, const io::ReadResult& r) {
  switch (r.failure) {
    case io::ReadFailure::kUnindexed:
      return ParseError(
          "{} is not indexed (a truncated bag, or its recorder did not close it): `rosbag "
          "reindex {}` rebuilds the index ({})",
          path, path, r.message);
    case io::ReadFailure::kTruncated:
      return ParseError(
          "{} is truncated ({}: a copy cut short, or its recorder killed while closing it): "
          "`rosbag reindex {}` rebuilds the index of the messages it holds",
          path, r.message, path);
    case io::ReadFailure::kWrongType:
      return InvalidArgument("{}: {}", path, r.message);
    case io::ReadFailure::kOpen:
      return ParseError("cannot read bag {}: {}", path, r.message);
    case io::ReadFailure::kCorrupt:
      return ParseError("{} is damaged: {} (a truncated bag: `rosbag reindex {}` may repair it)",
                        path, r.message, path);
    case io::ReadFailure::kNone:
      break;
  }
  return Status::Ok();
}

StatusOr<io::BagContents> ReadContents(const std::string& path, const BagImportOptions& options) {
  if (!fs::exists(path)) {
    return NotFound("no bag file {}", path);
  }
  io::ReadRequest request;
  request.image_topic = options.image_topic;
  request.camera_info_topic = options.camera_info_topic;
  request.joint_topic = options.joint_topic;
  request.trajectory_topic = options.commanded_topic;
  request.pose_topic = options.true_pose_topic;
  request.text_topics = {kBagRigTopic, kBagRobotDescriptionTopic, kBagConfigTopic};
  io::BagContents contents;
  const io::ReadResult r = io::ReadBag(path, request, &contents);
  if (r.failure != io::ReadFailure::kNone) {
    return ReadError(path, r);
  }
  const std::pair<std::string, const char*> required[] = {
      {options.image_topic, "image"},
      {options.joint_topic, "joint state"},
      {options.camera_info_topic, "camera_info"}};
  for (const auto& [topic, what] : required) {
    if (!HasTopic(contents, topic)) {
      return MissingTopic(path, contents, topic, what);
    }
  }
  if (contents.camera_infos.empty() || contents.images.empty() || contents.joint_states.empty()) {
    return InvalidArgument("{}: {}, {} or {} has no message", path, options.image_topic,
                           options.joint_topic, options.camera_info_topic);
  }
  return contents;
}

// ---- images ----

// ---- joints and runs ----

struct JointSample {
  int64_t stamp_ns = 0;
  JointVector q;
};

// Where each of the rig's joints is in the joint messages: by name, or in
// order when the names differ and the count matches (a warning).
StatusOr<std::vector<int>> JointOrder(const std::vector<std::string>& rig_names,
                                      const std::vector<std::string>& names,
                                      const std::string& topic,
                                      std::vector<std::string>* warnings) {
  std::vector<int> order;
  for (const std::string& name : rig_names) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      break;
    }
    order.push_back(static_cast<int>(it - names.begin()));
  }
  if (order.size() == rig_names.size()) {
    return order;
  }
  if (names.size() != rig_names.size()) {
    return InvalidArgument("{}: joints [{}] are not the rig's [{}]", topic, fmt::join(names, ", "),
                           fmt::join(rig_names, ", "));
  }
  warnings->push_back(fmt::format("{}: joints [{}] taken in order as the rig's [{}]", topic,
                                  fmt::join(names, ", "), fmt::join(rig_names, ", ")));
  order.resize(rig_names.size());
  for (size_t i = 0; i < order.size(); ++i) {
    order[i] = static_cast<int>(i);
  }
  return order;
}

StatusOr<std::vector<JointSample>> JointSamples(const io::BagContents& bag,
                                                const std::vector<std::string>& rig_names,
                                                const std::string& topic,
                                                std::vector<std::string>* warnings) {
  std::vector<JointSample> samples;
  std::optional<std::vector<int>> order;
  int skipped = 0;
  for (const io::JointStateMessage& m : bag.joint_states) {
    if (!order) {
      StatusOr<std::vector<int>> o = JointOrder(rig_names, m.names, topic, warnings);
      if (!o.ok()) {
        return o.status();
      }
      order = std::move(o).value();
    }
    if (m.positions.size() != m.names.size() || m.positions.size() < order->size()) {
      ++skipped;
      continue;
    }
    JointSample s{m.stamp_ns, JointVector(static_cast<int>(order->size()))};
    for (size_t i = 0; i < order->size(); ++i) {
      s.q[static_cast<int>(i)] = m.positions[static_cast<size_t>((*order)[i])];
    }
    samples.push_back(s);
  }
  if (skipped > 0) {
    warnings->push_back(
        fmt::format("{}: {} messages without a position per joint skipped", topic, skipped));
  }
  std::stable_sort(samples.begin(), samples.end(), [](const JointSample& a, const JointSample& b) {
    return a.stamp_ns < b.stamp_ns;
  });
  return samples;
}

// A run: its joint samples [begin, end), its start and its waypoints.
struct RunWindow {
  size_t begin = 0;
  size_t end = 0;
  int64_t start_ns = 0;
  std::vector<JointVector> waypoints;
};

double Distance(const JointVector& a, const JointVector& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// The waypoints of a commanded trajectory in the rig's joint order (by
// name; in order when the message names none).
StatusOr<std::vector<JointVector>> TrajectoryWaypoints(const io::JointTrajectoryMessage& traj,
                                                       const std::vector<std::string>& rig_names,
                                                       const std::string& topic,
                                                       std::vector<std::string>* warnings) {
  std::vector<int> order(rig_names.size());
  for (size_t i = 0; i < order.size(); ++i) {
    order[i] = static_cast<int>(i);
  }
  if (!traj.names.empty()) {
    StatusOr<std::vector<int>> o = JointOrder(rig_names, traj.names, topic, warnings);
    if (!o.ok()) {
      return o.status();
    }
    order = std::move(o).value();
  }
  std::vector<JointVector> waypoints;
  for (const io::TrajectoryPoint& p : traj.points) {
    if (p.positions.size() < order.size() ||
        (!traj.names.empty() && p.positions.size() != traj.names.size())) {
      return InvalidArgument("{}: a point of {} positions for the rig's {} joints", topic,
                             p.positions.size(), rig_names.size());
    }
    JointVector q(static_cast<int>(order.size()));
    for (size_t i = 0; i < order.size(); ++i) {
      q[static_cast<int>(i)] = p.positions[static_cast<size_t>(order[i])];
    }
    waypoints.push_back(q);
  }
  return waypoints;
}

// Runs from the commanded trajectories.
StatusOr<std::vector<RunWindow>> RunsFromTrajectories(
    const io::BagContents& bag, const std::vector<JointSample>& samples,
    const std::vector<JointVector>& file_waypoints, const std::vector<std::string>& rig_names,
    const std::string& topic, std::vector<std::string>* warnings) {
  const std::vector<io::JointTrajectoryMessage>& trajs = bag.trajectories;
  const auto at = [&](int64_t t) {
    return static_cast<size_t>(
        std::lower_bound(samples.begin(), samples.end(), t,
                         [](const JointSample& s, int64_t v) { return s.stamp_ns < v; }) -
        samples.begin());
  };
  std::vector<RunWindow> runs;
  for (size_t r = 0; r < trajs.size(); ++r) {
    RunWindow w;
    w.start_ns = trajs[r].stamp_ns;
    w.begin = at(w.start_ns);
    w.end = r + 1 < trajs.size() ? at(trajs[r + 1].stamp_ns) : samples.size();
    StatusOr<std::vector<JointVector>> waypoints =
        TrajectoryWaypoints(trajs[r], rig_names, topic, warnings);
    if (!waypoints.ok()) {
      return waypoints.status();
    }
    w.waypoints = std::move(waypoints).value();
    if (w.waypoints.empty() ||
        (!file_waypoints.empty() && w.waypoints.size() != file_waypoints.size())) {
      w.waypoints = file_waypoints;
    }
    runs.push_back(std::move(w));
  }
  return runs;
}

// Runs separated by pauses of run_gap_s: no sample, or the joints within
// `tolerance` of the pause's first sample.
std::vector<RunWindow> RunsFromPauses(const std::vector<JointSample>& samples,
                                      const std::vector<JointVector>& waypoints,
                                      const BagImportOptions& options) {
  const int64_t gap = NanosOf(options.run_gap_s);
  std::vector<RunWindow> runs;
  RunWindow w{0, 0, samples.empty() ? 0 : samples.front().stamp_ns, waypoints};
  size_t still_from = 0;
  for (size_t i = 1; i <= samples.size(); ++i) {
    bool split = i == samples.size();
    if (!split) {
      if (Distance(samples[i].q, samples[still_from].q) > options.tolerance) {
        still_from = i;
      }
      split = samples[i].stamp_ns - samples[i - 1].stamp_ns >= gap ||
              (still_from < i && samples[i].stamp_ns - samples[still_from].stamp_ns >= gap &&
               samples[i - 1].stamp_ns - samples[still_from].stamp_ns < gap);
    }
    if (split) {
      w.end = i;
      runs.push_back(w);
      w = RunWindow{i, i, i < samples.size() ? samples[i].stamp_ns : 0, waypoints};
    }
  }
  // Windows in which the robot only stands still are pauses, not runs.
  std::vector<RunWindow> kept;
  for (const RunWindow& run : runs) {
    for (size_t i = run.begin; i < run.end; ++i) {
      if (Distance(samples[i].q, samples[run.begin].q) > options.tolerance) {
        kept.push_back(run);
        break;
      }
    }
  }
  return kept;
}

// Within the stretch of samples from `begin` that are within `tolerance` of
// `w`: the nearest approach, and where the robot rests there (samples within
// kRestEpsilon of the nearest distance, in a row), the middle of the rest.
size_t NearestInStretch(const std::vector<JointSample>& samples, const JointVector& w, size_t begin,
                        size_t end, double tolerance) {
  size_t best = begin;
  size_t i = begin;
  for (; i < end && Distance(samples[i].q, w) <= tolerance; ++i) {
    if (Distance(samples[i].q, w) < Distance(samples[best].q, w)) {
      best = i;
    }
  }
  const double nearest = Distance(samples[best].q, w);
  size_t last = best;
  while (last + 1 < i && Distance(samples[last + 1].q, w) <= nearest + kRestEpsilon) {
    ++last;
  }
  return best + (last - best) / 2;
}

// The sample at which each waypoint of `run` is reached (above); -1 when not.
std::vector<long> MatchWaypoints(const RunWindow& run, const std::vector<JointSample>& samples,
                                 double tolerance) {
  std::vector<long> matched;
  size_t from = run.begin;
  for (const JointVector& w : run.waypoints) {
    size_t i = from;
    while (i < run.end && Distance(samples[i].q, w) > tolerance) {
      ++i;
    }
    if (i == run.end) {
      matched.push_back(-1);
      continue;
    }
    const size_t best = NearestInStretch(samples, w, i, run.end, tolerance);
    matched.push_back(static_cast<long>(best));
    from = best + 1;
  }
  return matched;
}

// The image nearest in time to `stamp`, at most max_offset away.
std::optional<size_t> NearestImage(const std::vector<io::ImageMessage>& images, int64_t stamp,
                                   int64_t max_offset) {
  const auto it =
      std::lower_bound(images.begin(), images.end(), stamp,
                       [](const io::ImageMessage& m, int64_t t) { return m.stamp_ns < t; });
  std::optional<size_t> best;
  int64_t best_offset = max_offset + 1;
  for (auto c : {it, it == images.begin() ? it : it - 1}) {
    if (c != images.end() && std::llabs(c->stamp_ns - stamp) < best_offset) {
      best_offset = std::llabs(c->stamp_ns - stamp);
      best = static_cast<size_t>(c - images.begin());
    }
  }
  return best;
}

// What a run's recording comes from: per waypoint the joint sample and the image.
struct RunMatch {
  RunWindow window;
  std::vector<size_t> samples;
  std::vector<size_t> images;
};

StatusOr<std::vector<RunMatch>> MatchRuns(const std::vector<RunWindow>& windows,
                                          const std::vector<JointSample>& samples,
                                          const io::BagContents& bag,
                                          const BagImportOptions& options) {
  std::vector<RunMatch> out;
  std::vector<std::string> missing;
  for (size_t r = 0; r < windows.size(); ++r) {
    RunMatch match{windows[r], {}, {}};
    const std::vector<long> matched = MatchWaypoints(windows[r], samples, options.tolerance);
    for (size_t k = 0; k < matched.size(); ++k) {
      if (matched[k] < 0) {
        missing.push_back(
            fmt::format("run {} waypoint {}: not reached within {} rad", r, k, options.tolerance));
        continue;
      }
      const int64_t t = samples[static_cast<size_t>(matched[k])].stamp_ns;
      const std::optional<size_t> image =
          NearestImage(bag.images, t, NanosOf(options.max_image_offset_s));
      if (!image) {
        missing.push_back(fmt::format("run {} waypoint {}: no image within {} s of {:.9f}", r, k,
                                      options.max_image_offset_s, Seconds(t)));
        continue;
      }
      match.samples.push_back(static_cast<size_t>(matched[k]));
      match.images.push_back(*image);
    }
    out.push_back(std::move(match));
  }
  if (!missing.empty()) {
    return InvalidArgument("{} waypoints without a recording: {}", missing.size(),
                           fmt::join(missing, "; "));
  }
  return out;
}

// ---- the session ----

std::string TextOf(const io::BagContents& bag, const std::string& topic) {
  for (const auto& [t, m] : bag.texts) {
    if (t == topic) {
      return m.text;
    }
  }
  return "";
}

StatusOr<std::vector<JointVector>> FileWaypoints(const BagImportOptions& options, int joints) {
  if (options.waypoints.empty()) {
    return std::vector<JointVector>();
  }
  StatusOr<JointTable> table = ReadJointTable(options.waypoints, joints);
  if (!table.ok()) {
    return table.status();
  }
  return table->joints;
}

// The rig file: the option's, or the bag's /vilc/rig (and /robot_description)
// written into `dir`.
StatusOr<std::string> WriteRigFiles(const std::string& bag_path, const io::BagContents& bag,
                                    const BagImportOptions& options, const std::string& dir) {
  if (!options.rig.empty()) {
    return options.rig;
  }
  const std::string rig = TextOf(bag, kBagRigTopic);
  if (rig.empty()) {
    return InvalidArgument("{}: no rig ({} is missing): give the rig file (--rig)", bag_path,
                           kBagRigTopic);
  }
  const std::string path = dir + "/rig.yaml";
  if (Status s = WriteFileAtomic(path, rig); !s.ok()) {
    return s;
  }
  const std::string urdf = TextOf(bag, kBagRobotDescriptionTopic);
  if (!urdf.empty()) {
    if (Status s = WriteFileAtomic(dir + "/robot.urdf", urdf); !s.ok()) {
      return s;
    }
  }
  return path;
}

StatusOr<ExperimentConfig> BaseConfig(const std::string& bag_path, const io::BagContents& bag,
                                      const std::string& dir) {
  const std::string text = TextOf(bag, kBagConfigTopic);
  ExperimentConfig config;
  if (!text.empty()) {
    StatusOr<ExperimentConfig> parsed =
        ParseExperimentConfig(text, bag_path + ":" + kBagConfigTopic, dir);
    if (!parsed.ok()) {
      return parsed.status();
    }
    config = std::move(parsed).value();
  }
  config.robot = DriverConfig{"files", {}};
  config.camera_driver = DriverConfig{"files", {}};
  config.copied_from = {};
  return config;
}

// The session's camera.yaml and trajectory.csv written into `dir`, and the
// configuration naming them and the rig.
StatusOr<ExperimentConfig> WriteInputs(const std::string& bag_path, const io::BagContents& bag,
                                       const BagImportOptions& options,
                                       const std::vector<JointVector>& task,
                                       const std::string& rig_file, const std::string& dir) {
  StatusOr<ExperimentConfig> config = BaseConfig(bag_path, bag, dir);
  if (!config.ok()) {
    return config.status();
  }
  StatusOr<CameraInfo> camera =
      RosCameraInfoOf(bag.camera_infos.front(), bag_path + ":" + options.camera_info_topic);
  if (!camera.ok()) {
    return camera.status();
  }
  config->camera = dir + "/camera.yaml";
  config->trajectory = dir + "/trajectory.csv";
  if (Status s = WriteRosCameraInfo(config->camera, *camera); !s.ok()) {
    return s;
  }
  if (Status s = WriteJointTable(config->trajectory, {task, {}}); !s.ok()) {
    return s;
  }
  config->rig = rig_file;
  return config;
}

// The true camera pose stamped with `stamp` (within kTruePoseMatchNs).
std::optional<Pose> TruePoseAt(const std::vector<io::PoseMessage>& poses, int64_t stamp) {
  for (const io::PoseMessage& p : poses) {
    if (std::llabs(p.stamp_ns - stamp) <= kTruePoseMatchNs) {
      const auto& o = p.pose.orientation_xyzw;
      Pose pose = Pose::Identity();
      pose.linear() = Eigen::Quaterniond(o[3], o[0], o[1], o[2]).normalized().toRotationMatrix();
      pose.translation() =
          Eigen::Vector3d(p.pose.position[0], p.pose.position[1], p.pose.position[2]);
      return pose;
    }
  }
  return std::nullopt;
}

StatusOr<RunRecord> RecordOf(const RunMatch& match, const std::vector<JointSample>& samples,
                             const io::BagContents& bag, const BagImportOptions& options,
                             RosConversionCounts* counts) {
  RunRecord record;
  bool truth = !bag.poses.empty();
  for (size_t k = 0; k < match.samples.size(); ++k) {
    const JointSample& s = samples[match.samples[k]];
    const io::ImageMessage& image = bag.images[match.images[k]];
    const double t = Seconds(s.stamp_ns - match.window.start_ns);
    record.joints.joints.push_back(s.q);
    record.joints.times.push_back(t);
    const std::string where =
        fmt::format("{} message at {:.9f}", options.image_topic, Seconds(image.stamp_ns));
    StatusOr<cv::Mat> grey = RosImageToGrey(image, where, counts);
    if (!grey.ok()) {
      return grey.status();
    }
    const io::CameraInfoMessage& info = bag.camera_infos.front();
    if (grey->cols != static_cast<int>(info.width) || grey->rows != static_cast<int>(info.height)) {
      return InvalidArgument("{}: a {}x{} image, but {} is {}x{}", where, grey->cols, grey->rows,
                             options.camera_info_topic, info.width, info.height);
    }
    record.images.push_back(std::move(grey).value());
    const std::optional<Pose> pose = truth ? TruePoseAt(bag.poses, image.stamp_ns) : std::nullopt;
    truth = truth && pose.has_value();
    if (pose) {
      record.true_camera_poses.push_back({t, *pose});
    }
  }
  if (!truth) {
    record.true_camera_poses.clear();
  }
  return record;
}

// A hidden empty directory next to `target`.
StatusOr<std::string> StagingDirFor(const std::string& target) {
  const fs::path t = fs::absolute(target);
  std::string pattern =
      (t.parent_path() / ("." + t.filename().string() + ".import.XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    return IoError("cannot create a directory next to '{}'", target);
  }
  return pattern;
}

Status CheckTarget(const std::string& out) {
  std::error_code ec;
  if (fs::exists(out, ec) && !(fs::is_directory(out, ec) && fs::is_empty(out, ec))) {
    return InvalidArgument("'{}' exists and is not an empty directory", out);
  }
  return Status::Ok();
}

struct Matched {
  std::vector<JointSample> samples;
  std::vector<RunMatch> runs;
  std::vector<JointVector> task;
};

StatusOr<Matched> MatchBag(const std::string& bag_path, const io::BagContents& bag,
                           const BagImportOptions& options, const std::vector<std::string>& names,
                           std::vector<std::string>* warnings) {
  StatusOr<std::vector<JointVector>> file_waypoints =
      FileWaypoints(options, static_cast<int>(names.size()));
  if (!file_waypoints.ok()) {
    return file_waypoints.status();
  }
  StatusOr<std::vector<JointSample>> samples =
      JointSamples(bag, names, options.joint_topic, warnings);
  if (!samples.ok()) {
    return samples.status();
  }
  Matched m;
  m.samples = std::move(samples).value();
  std::vector<RunWindow> windows;
  if (!bag.trajectories.empty()) {
    StatusOr<std::vector<RunWindow>> from_trajectories = RunsFromTrajectories(
        bag, m.samples, *file_waypoints, names, options.commanded_topic, warnings);
    if (!from_trajectories.ok()) {
      return from_trajectories.status();
    }
    windows = std::move(from_trajectories).value();
  } else if (file_waypoints->empty()) {
    return InvalidArgument(
        "{}: no commanded trajectory on {}: give the task's waypoints (--waypoints)", bag_path,
        options.commanded_topic);
  } else {
    windows = RunsFromPauses(m.samples, *file_waypoints, options);
  }
  if (windows.empty()) {
    return InvalidArgument("{}: no run: the robot never moves by more than {} rad", bag_path,
                           options.tolerance);
  }
  m.task = file_waypoints->empty() ? windows.front().waypoints : *file_waypoints;
  for (size_t r = 0; r < windows.size(); ++r) {
    if (windows[r].waypoints.empty() || windows[r].waypoints.size() != m.task.size()) {
      return InvalidArgument("{}: run {} has {} waypoints, the task {}", bag_path, r,
                             windows[r].waypoints.size(), m.task.size());
    }
  }
  StatusOr<std::vector<RunMatch>> runs = MatchRuns(windows, m.samples, bag, options);
  if (!runs.ok()) {
    return runs.status();
  }
  m.runs = std::move(runs).value();
  return m;
}

Status WriteRecords(const Session& session, const Matched& matched, const io::BagContents& bag,
                    const BagImportOptions& options, BagImportSummary* summary) {
  RosConversionCounts counts;
  for (size_t r = 0; r < matched.runs.size(); ++r) {
    StatusOr<RunRecord> record = RecordOf(matched.runs[r], matched.samples, bag, options, &counts);
    if (!record.ok()) {
      return record.status();
    }
    const int run = static_cast<int>(r);
    std::error_code ec;
    fs::create_directories(session.RunDir(run), ec);
    if (Status s = session.WriteRecord(run, *record); !s.ok()) {
      return s;
    }
  }
  for (std::string& w : RosConversionWarnings(counts)) {
    summary->warnings.push_back(std::move(w));
  }
  summary->runs = static_cast<int>(matched.runs.size());
  summary->waypoints = static_cast<int>(matched.task.size());
  return Status::Ok();
}

// session.yaml's `copied_from` names the staged input files, which go once
// the session holds its copies: it names the bag instead (BAG:camera.yaml).
Status NameTheBagAsOrigin(const std::string& dir, const std::string& inputs,
                          const std::string& bag_path) {
  const std::string yaml = dir + "/session.yaml";
  StatusOr<std::string> text = ReadTextFile(yaml);
  if (!text.ok()) {
    return text.status();
  }
  const std::string staged = inputs + "/";
  const std::string origin = fs::absolute(bag_path).string() + ":";
  std::string& t = *text;
  for (size_t at = t.find(staged); at != std::string::npos; at = t.find(staged, at)) {
    t.replace(at, staged.size(), origin);
    at += origin.size();
  }
  return WriteFileAtomic(yaml, t);
}

// The session in `dir`, its input files staged in `inputs`.
Status BuildSession(const std::string& bag_path, const io::BagContents& bag,
                    const BagImportOptions& options, const std::string& dir,
                    const std::string& inputs, BagImportSummary* summary) {
  std::error_code ec;
  fs::create_directories(inputs, ec);
  // The rig first: the joint names are its.
  StatusOr<std::string> rig_file = WriteRigFiles(bag_path, bag, options, inputs);
  if (!rig_file.ok()) {
    return rig_file.status();
  }
  StatusOr<Rig> rig = LoadRig(*rig_file);
  if (!rig.ok()) {
    return rig.status();
  }
  std::vector<std::string> names;
  for (const Joint& j : rig->robot.joints()) {
    names.push_back(j.name);
  }
  StatusOr<Matched> matched = MatchBag(bag_path, bag, options, names, &summary->warnings);
  if (!matched.ok()) {
    return matched.status();
  }
  StatusOr<ExperimentConfig> config =
      WriteInputs(bag_path, bag, options, matched->task, *rig_file, inputs);
  if (!config.ok()) {
    return config.status();
  }
  StatusOr<Session> session = CreateSession(dir, *config);
  if (!session.ok()) {
    return session.status();
  }
  if (Status s = NameTheBagAsOrigin(dir, inputs, bag_path); !s.ok()) {
    return s;
  }
  return WriteRecords(*session, *matched, bag, options, summary);
}

}  // namespace

Status BagImportOptions::Validate() const {
  if (!(tolerance > 0.0) || !(run_gap_s > 0.0) || !(max_image_offset_s >= 0.0)) {
    return InvalidArgument(
        "the waypoint tolerance and the run gap must be positive, the image offset not negative "
        "(got {}, {}, {})",
        tolerance, run_gap_s, max_image_offset_s);
  }
  return Status::Ok();
}

StatusOr<BagImportSummary> ImportBagSession(const std::string& bag_path,
                                            const BagImportOptions& options,
                                            const std::string& out_session_dir) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = CheckTarget(out_session_dir); !s.ok()) {
    return s;
  }
  StatusOr<io::BagContents> bag = ReadContents(bag_path, options);
  if (!bag.ok()) {
    return bag.status();
  }
  StatusOr<std::string> staging = StagingDirFor(out_session_dir);
  if (!staging.ok()) {
    return staging.status();
  }
  const std::string inputs = *staging + ".inputs";
  BagImportSummary summary;
  Status done = BuildSession(bag_path, *bag, options, *staging, inputs, &summary);
  // Each warning once (the joint names of every trajectory, say).
  std::vector<std::string> warnings;
  for (std::string& w : summary.warnings) {
    if (std::find(warnings.begin(), warnings.end(), w) == warnings.end()) {
      warnings.push_back(std::move(w));
    }
  }
  summary.warnings = std::move(warnings);
  if (done.ok()) {
    std::error_code ec;
    fs::remove(out_session_dir, ec);
    fs::rename(*staging, out_session_dir, ec);
    if (ec) {
      done = IoError("cannot rename '{}' to '{}': {}", *staging, out_session_dir, ec.message());
    }
  }
  std::error_code ec;
  fs::remove_all(inputs, ec);
  if (!done.ok()) {
    fs::remove_all(*staging, ec);
    return done;
  }
  return summary;
}

}  // namespace vilc
