#include "vilc/drivers/ros_driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <map>
#include <optional>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "vilc/drivers/ros_link.h"
#include "vilc/drivers/ros_messages.h"
#include "vilc/util/file_io.h"
#include "vilc/util/json_check.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

constexpr double kNanosPerSecond = 1e9;
// The cubic between two points at rest, q(s) = q0 + dq (3 s^2 - 2 s^3),
// s = t / T, moves fastest at s = 1/2: |q'| = 1.5 |dq| / T.
constexpr double kCubicPeakFactor = 1.5;
// Moves are made this much (relative) longer than the limit allows, so that
// rounding never puts a peak a hair above it.
constexpr double kSpeedRoundingMargin = 1e-9;
// Frames kept while waiting for the one after a waypoint is reached.
constexpr size_t kFramesKept = 16;

int64_t Nanos(double seconds) { return std::llround(seconds * kNanosPerSecond); }
double Seconds(int64_t ns) { return static_cast<double>(ns) / kNanosPerSecond; }

StatusOr<double> PositiveSetting(const std::string& section, const std::string& key,
                                 const std::string& value) {
  StatusOr<double> number = ParseDouble(value);
  if (!number.ok() || *number < 0.0) {
    return InvalidArgument("{}: '{}' must be a number >= 0, not '{}'", section, key, value);
  }
  return *number;
}

// A node setting (master_uri, node_name, connect_timeout_s); false when
// `key` is none of them.
StatusOr<bool> NodeSetting(const std::string& section, const std::string& key,
                           const std::string& value, RosNodeOptions* node) {
  if (key == "master_uri") {
    node->master_uri = value;
  } else if (key == "node_name") {
    node->node_name = value;
  } else if (key == "connect_timeout_s") {
    StatusOr<double> t = PositiveSetting(section, key, value);
    if (!t.ok()) {
      return t.status();
    }
    node->connect_timeout_s = *t;
  } else {
    return false;
  }
  return true;
}

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> names;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    names.emplace_back(Trim(std::string_view(text).substr(start, comma - start)));
    start = comma + 1;
  }
  return names;
}

double MaxAbs(const JointVector& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

// The joint of the largest difference, for messages.
std::string LargestDifference(const JointVector& a, const JointVector& b,
                              const std::vector<std::string>& names) {
  Eigen::Index k = 0;
  const double d = (a - b).cwiseAbs().maxCoeff(&k);
  return fmt::format("{:.3g} rad on {}", d, names[static_cast<size_t>(k)]);
}

Status CheckTopic(const std::string& section, const std::string& key, const std::string& topic) {
  if (topic.empty()) {
    return InvalidArgument("{}: '{}' must name a topic", section, key);
  }
  return Status::Ok();
}

}  // namespace

StatusOr<std::shared_ptr<ros_io::Link>> ConnectRos(const RosNodeOptions& options) {
  ros_io::LinkOptions link_options;
  link_options.node_name = options.node_name;
  link_options.master_uri = options.master_uri;
  link_options.master_timeout_s = options.connect_timeout_s;
  std::string error;
  std::shared_ptr<ros_io::Link> link = ros_io::Link::Connect(link_options, &error);
  if (!link) {
    return IoError("ROS: {}", error);
  }
  return link;
}

// ---------------------------------------------------------------- options

Status RosRobotOptions::Validate() const {
  for (const auto& [key, topic] : {std::pair{"trajectory_topic", trajectory_topic},
                                   std::pair{"joint_states_topic", joint_states_topic}}) {
    if (Status s = CheckTopic("robot", key, topic); !s.ok()) {
      return s;
    }
  }
  if (!(dwell_s > 0.0 && min_move_s > 0.0 && reach_tolerance > 0.0 && settle_velocity > 0.0 &&
        timeout_s > 0.0)) {
    return InvalidArgument(
        "robot: dwell_s, min_move_s, reach_tolerance, settle_velocity and timeout_s must be > 0");
  }
  if (!(speed_cap > 0.0 && speed_cap <= 1.0) || limit_margin < 0.0) {
    return InvalidArgument("robot: speed_cap must be in (0, 1] and limit_margin >= 0");
  }
  return Status::Ok();
}

Status RosCameraOptions::Validate() const {
  for (const auto& [key, topic] :
       {std::pair{"image_topic", image_topic}, std::pair{"camera_info_topic", camera_info_topic}}) {
    if (Status s = CheckTopic("camera", key, topic); !s.ok()) {
      return s;
    }
  }
  if (!(timeout_s > 0.0)) {
    return InvalidArgument("camera: timeout_s must be > 0");
  }
  return Status::Ok();
}

StatusOr<RosRobotOptions> RosRobotOptionsFromSettings(const DriverConfig& config) {
  RosRobotOptions o;
  const std::map<std::string, double*> numbers = {{"dwell_s", &o.dwell_s},
                                                  {"min_move_s", &o.min_move_s},
                                                  {"reach_tolerance", &o.reach_tolerance},
                                                  {"settle_velocity", &o.settle_velocity},
                                                  {"speed_cap", &o.speed_cap},
                                                  {"limit_margin", &o.limit_margin},
                                                  {"timeout_s", &o.timeout_s}};
  for (const auto& [key, value] : config.settings) {
    StatusOr<bool> node = NodeSetting("robot", key, value, &o.node);
    if (!node.ok()) {
      return node.status();
    }
    if (*node) {
      continue;
    }
    if (key == "trajectory_topic" || key == "joint_states_topic") {
      (key == "trajectory_topic" ? o.trajectory_topic : o.joint_states_topic) = value;
    } else if (key == "joint_names") {
      o.joint_names = SplitNames(value);
    } else if (numbers.count(key) > 0) {
      StatusOr<double> number = PositiveSetting("robot", key, value);
      if (!number.ok()) {
        return number.status();
      }
      *numbers.at(key) = *number;
    } else {
      return InvalidArgument(
          "robot: the ros driver has no setting '{}' (trajectory_topic, joint_states_topic, "
          "joint_names, dwell_s, min_move_s, reach_tolerance, settle_velocity, speed_cap, "
          "limit_margin, timeout_s, master_uri, node_name, connect_timeout_s)",
          key);
    }
  }
  if (Status s = o.Validate(); !s.ok()) {
    return s;
  }
  return o;
}

StatusOr<RosCameraOptions> RosCameraOptionsFromSettings(const DriverConfig& config) {
  RosCameraOptions o;
  for (const auto& [key, value] : config.settings) {
    StatusOr<bool> node = NodeSetting("camera", key, value, &o.node);
    if (!node.ok()) {
      return node.status();
    }
    if (*node) {
      continue;
    }
    if (key == "image_topic" || key == "camera_info_topic" || key == "true_pose_topic") {
      (key == "image_topic"         ? o.image_topic
       : key == "camera_info_topic" ? o.camera_info_topic
                                    : o.true_pose_topic) = value;
    } else if (key == "timeout_s") {
      StatusOr<double> t = PositiveSetting("camera", key, value);
      if (!t.ok()) {
        return t.status();
      }
      o.timeout_s = *t;
    } else {
      return InvalidArgument(
          "camera: the ros driver has no setting '{}' (image_topic, camera_info_topic, "
          "true_pose_topic, timeout_s, master_uri, node_name, connect_timeout_s)",
          key);
    }
  }
  if (Status s = o.Validate(); !s.ok()) {
    return s;
  }
  return o;
}

// ---------------------------------------------------------------- trajectory

RosRunTrajectory PlanRosTrajectory(const JointVector& start,
                                   const std::vector<JointVector>& commanded,
                                   const std::vector<std::string>& joint_names,
                                   const JointVector& max_velocity, double speed,
                                   const RosRobotOptions& options) {
  RosRunTrajectory out;
  out.message.names = joint_names;
  out.peak_speed = JointVector::Zero(start.size());
  const std::vector<double> rest(static_cast<size_t>(start.size()), 0.0);
  double t = 0.0;
  JointVector from = start;
  for (const JointVector& u : commanded) {
    // T_k: the slowest joint at the speed override sets the time of the move.
    const JointVector du = (u - from).cwiseAbs();
    const double needed = kCubicPeakFactor * (1.0 + kSpeedRoundingMargin) *
                          (du.array() / (speed * max_velocity.array())).maxCoeff();
    const double move = std::max(options.min_move_s, needed);
    out.peak_speed = out.peak_speed.cwiseMax(kCubicPeakFactor * du / move);
    t += move;
    out.arrival_s.push_back(t);
    const std::vector<double> q(u.data(), u.data() + u.size());
    out.message.points.push_back({q, Nanos(t), rest});
    t += options.dwell_s;
    out.dwell_end_s.push_back(t);
    out.message.points.push_back({q, Nanos(t), rest});
    from = u;
  }
  return out;
}

// ---------------------------------------------------------------- joint states

// The robot's joint states as they come in (spinner thread), in the rig's
// joint order, and waiting for one that satisfies a condition.
class RosRobotDriver::Watch {
 public:
  struct Sample {
    JointVector q;
    JointVector v;  // empty when the message has no velocities
    int64_t stamp_ns = 0;
    int64_t received_ns = 0;
    uint64_t seq = 0;
  };
  using Condition = std::function<bool(const Sample& now, const Sample& previous)>;

  explicit Watch(std::vector<std::string> names) : names_(std::move(names)) {}

  void OnMessage(const rosbag_io::JointStateMessage& m, int64_t received_ns) {
    Sample s;
    s.q = JointVector::Zero(static_cast<Eigen::Index>(names_.size()));
    const bool with_velocity = m.velocities.size() == m.positions.size();
    s.v = with_velocity ? s.q : JointVector();
    for (size_t i = 0; i < names_.size(); ++i) {
      const auto it = std::find(m.names.begin(), m.names.end(), names_[i]);
      const auto at = static_cast<size_t>(it - m.names.begin());
      if (it == m.names.end() || at >= m.positions.size()) {
        const std::lock_guard<std::mutex> lock(mutex_);
        problem_ = fmt::format("joint states without joint {} (they name {})", names_[i],
                               fmt::join(m.names, ", "));
        return;
      }
      s.q[static_cast<Eigen::Index>(i)] = m.positions[at];
      if (with_velocity) {
        s.v[static_cast<Eigen::Index>(i)] = m.velocities[at];
      }
    }
    s.stamp_ns = m.stamp_ns;
    s.received_ns = received_ns;
    const std::lock_guard<std::mutex> lock(mutex_);
    s.seq = ++count_;
    previous_ = latest_;
    latest_ = std::move(s);
    changed_.notify_all();
  }

  // The first message after `after_seq` (and its predecessor) for which
  // `condition` holds, waiting until `deadline_ns` (host time).
  std::optional<Sample> WaitFor(const Condition& condition, uint64_t after_seq,
                                int64_t deadline_ns) {
    std::unique_lock<std::mutex> lock(mutex_);
    uint64_t seen = after_seq;
    while (true) {
      if (latest_ && latest_->seq > seen) {
        seen = latest_->seq;
        if (condition(*latest_, previous_ ? *previous_ : *latest_)) {
          return latest_;
        }
      }
      const int64_t left = deadline_ns - HostNowNs();
      if (left <= 0) {
        return std::nullopt;
      }
      changed_.wait_for(lock, std::chrono::nanoseconds(left));
    }
  }

  std::optional<Sample> Latest() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return latest_;
  }
  std::string Problem() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return problem_;
  }

  std::shared_ptr<ros_io::Link> link;
  std::unique_ptr<ros_io::Subscription> subscription;
  std::unique_ptr<ros_io::Publisher> command;

 private:
  std::vector<std::string> names_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::optional<Sample> latest_;
  std::optional<Sample> previous_;
  uint64_t count_ = 0;
  std::string problem_;
};

// ---------------------------------------------------------------- robot

StatusOr<std::unique_ptr<RosRobotDriver>> RosRobotDriver::Create(RosRobotOptions options,
                                                                 const KinematicModel& robot,
                                                                 double speed) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  StatusOr<CommandGuard> guard =
      CommandGuard::Create(robot, options.speed_cap, options.limit_margin);
  if (!guard.ok()) {
    return guard.status();
  }
  if (options.joint_names.empty()) {
    options.joint_names = guard->limits().joint_names;
  }
  if (options.joint_names.size() != static_cast<size_t>(robot.num_joints())) {
    return InvalidArgument("robot: joint_names lists {} joints, the robot has {}",
                           options.joint_names.size(), robot.num_joints());
  }
  return std::unique_ptr<RosRobotDriver>(
      new RosRobotDriver(std::move(options), std::move(guard).value(), robot, speed));
}

RosRobotDriver::RosRobotDriver(RosRobotOptions options, CommandGuard guard,
                               const KinematicModel& robot, double speed)
    : options_(std::move(options)),
      guard_(std::move(guard)),
      max_velocity_(robot.max_velocities()),
      speed_(speed) {}

RosRobotDriver::~RosRobotDriver() = default;

DriverState RosRobotDriver::State() const {
  const std::lock_guard<std::mutex> lock(state_mutex_);
  return state_;
}

Status RosRobotDriver::Fail(const Status& cause) {
  if (watch_ && watch_->command) {
    // An empty trajectory stops a joint_trajectory_controller where it is.
    watch_->command->Publish(
        rosbag_io::JointTrajectoryMessage{HostNowNs(), options_.joint_names, {}});
  }
  const std::lock_guard<std::mutex> lock(state_mutex_);
  state_ = {DriverHealth::kFault, cause.message()};
  return cause;
}

Status RosRobotDriver::Connect() {
  if (watch_) {
    return Status::Ok();
  }
  StatusOr<std::shared_ptr<ros_io::Link>> link = ConnectRos(options_.node);
  if (!link.ok()) {
    return link.status();
  }
  auto watch = std::make_shared<Watch>(options_.joint_names);
  watch->link = *link;
  std::weak_ptr<Watch> weak = watch;
  watch->subscription = (*link)->SubscribeJointStates(
      options_.joint_states_topic, [weak](const rosbag_io::JointStateMessage& m, int64_t received) {
        if (const std::shared_ptr<Watch> w = weak.lock()) {
          w->OnMessage(m, received);
        }
      });
  watch->command =
      (*link)->Advertise(ros_io::MessageKind::kTrajectory, options_.trajectory_topic, 1, false);
  if (!watch->subscription || !watch->command) {
    return InvalidArgument("ros driver: ROS refused a topic: {}", (*link)->LastError());
  }
  watch_ = std::move(watch);
  return Status::Ok();
}

StatusOr<RosRunTrajectory> RosRobotDriver::Checked(
    const JointVector& start, const std::vector<JointVector>& commanded) const {
  if (Status s = guard_.CheckCommand(commanded, speed_); !s.ok()) {
    return s;
  }
  RosRunTrajectory trajectory =
      PlanRosTrajectory(start, commanded, options_.joint_names, max_velocity_, speed_, options_);
  if (Status s = guard_.CheckJointSpeeds(trajectory.peak_speed); !s.ok()) {
    return s;
  }
  return trajectory;
}

Status RosRobotDriver::DryRun(const RunPlan& plan) const {
  if (plan.commanded.empty()) {
    return InvalidArgument("ros driver: a run without waypoints");
  }
  nlohmann::json out;
  StatusOr<RosRunTrajectory> t = Checked(plan.commanded.front(), plan.commanded);
  out["checks"] = {{"passed", t.ok()}, {"message", t.ok() ? "ok" : t.status().message()}};
  out["topic"] = options_.trajectory_topic;
  if (t.ok()) {
    out["joint_names"] = t->message.names;
    for (const rosbag_io::TrajectoryPoint& p : t->message.points) {
      out["points"].push_back(
          {{"positions", p.positions}, {"time_from_start", Seconds(p.time_from_start_ns)}});
    }
  }
  const std::string path = plan.run_dir + "/trajectory.json";
  StatusOr<std::string> text = DumpFinite(out, path, 2);
  if (!text.ok()) {
    return text.status();
  }
  if (Status s = WriteFileAtomic(path, *text + "\n"); !s.ok()) {
    return s;
  }
  return t.status();
}

StatusOr<std::optional<RobotMotion>> RosRobotDriver::Execute(const RunPlan& plan) {
  // The waypoints are refused before anything connects; the moves' speeds
  // once the robot's position is known.
  if (Status s = guard_.CheckCommand(plan.commanded, speed_); !s.ok()) {
    return Fail(s);
  }
  if (Status s = Connect(); !s.ok()) {
    return Fail(s);
  }
  const std::string& topic = options_.joint_states_topic;
  const int64_t wait_until = HostNowNs() + Nanos(options_.timeout_s);
  const auto any = [](const Watch::Sample&, const Watch::Sample&) { return true; };
  const std::optional<Watch::Sample> start = watch_->WaitFor(any, 0, wait_until);
  if (!start) {
    const std::string problem = watch_->Problem();
    return Fail(IoError("ros driver: no joint states on {} within {} s{}", topic,
                        options_.timeout_s, problem.empty() ? "" : ": " + problem));
  }
  while (watch_->command->NumSubscribers() == 0 && HostNowNs() < wait_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (watch_->command->NumSubscribers() == 0) {
    return Fail(IoError("ros driver: no trajectory controller subscribes to {} within {} s",
                        options_.trajectory_topic, options_.timeout_s));
  }
  StatusOr<RosRunTrajectory> trajectory = Checked(start->q, plan.commanded);
  if (!trajectory.ok()) {
    return Fail(trajectory.status());
  }
  trajectory->message.stamp_ns = 0;  // start now
  const int64_t start_ns = HostNowNs();
  watch_->command->Publish(trajectory->message);
  StatusOr<RobotMotion> motion = Follow(plan, *trajectory, start_ns, start->seq);
  if (!motion.ok()) {
    return Fail(motion.status());
  }
  const std::lock_guard<std::mutex> lock(state_mutex_);
  state_ = DriverState::Ready();
  return std::optional<RobotMotion>(std::move(motion).value());
}

StatusOr<RobotMotion> RosRobotDriver::Follow(const RunPlan& plan,
                                             const RosRunTrajectory& trajectory, int64_t start_ns,
                                             uint64_t after_seq) {
  RobotMotion motion;
  uint64_t seen = after_seq;
  for (size_t k = 0; k < plan.commanded.size(); ++k) {
    const JointVector& u = plan.commanded[k];
    // A trajectory controller follows the points' times: the robot is at u_k
    // from a_k on, never before (a robot already there counts from a_k).
    const int64_t arrival = start_ns + Nanos(trajectory.arrival_s[k]);
    const Watch::Condition reached = [&](const Watch::Sample& now, const Watch::Sample& before) {
      if (now.received_ns < arrival || MaxAbs(now.q - u) >= options_.reach_tolerance) {
        return false;
      }
      if (now.v.size() > 0) {
        return MaxAbs(now.v) < options_.settle_velocity;
      }
      const double dt = std::max(Seconds(now.stamp_ns - before.stamp_ns), 1e-3);
      return MaxAbs(now.q - before.q) < options_.settle_velocity * dt;
    };
    const int64_t deadline = start_ns + Nanos(trajectory.arrival_s[k] + options_.timeout_s);
    const std::optional<Watch::Sample> at = watch_->WaitFor(reached, seen, deadline);
    if (!at) {
      const std::optional<Watch::Sample> last = watch_->Latest();
      return IoError(
          "ros driver: waypoint {} not reached within {} s of its planned arrival ({:.2f} s): "
          "the joints are {} off",
          k, options_.timeout_s, trajectory.arrival_s[k],
          last ? LargestDifference(last->q, u, options_.joint_names) : "unknown");
    }
    if (Status s = NotifyWaypointReached(static_cast<int>(k), at->received_ns); !s.ok()) {
      return s;
    }
    const std::optional<Watch::Sample> now = watch_->Latest();
    if (MaxAbs(now->q - at->q) >= options_.reach_tolerance) {
      return FailedPrecondition(
          "ros driver: the robot left waypoint {} before its image was taken ({} since it "
          "arrived; dwell_s {} is too short for the camera)",
          k, LargestDifference(now->q, at->q, options_.joint_names), options_.dwell_s);
    }
    motion.measured.joints.push_back(now->q);
    motion.measured.times.push_back(Seconds(at->received_ns - start_ns));
    seen = now->seq;
  }
  return motion;
}

// ---------------------------------------------------------------- camera

// The frames, camera_info and (simulation) true poses as they come in.
class RosCameraDriver::Frames {
 public:
  struct Frame {
    rosbag_io::ImageMessage image;
    int64_t received_ns = 0;
  };

  void OnImage(rosbag_io::ImageMessage m, int64_t received_ns) {
    const std::lock_guard<std::mutex> lock(mutex_);
    frames_.push_back({std::move(m), received_ns});
    if (frames_.size() > kFramesKept) {
      frames_.pop_front();
    }
    changed_.notify_all();
  }
  void OnInfo(rosbag_io::CameraInfoMessage m) {
    const std::lock_guard<std::mutex> lock(mutex_);
    info_ = std::move(m);
  }
  void OnTruePose(const rosbag_io::PoseMessage& m) {
    const std::lock_guard<std::mutex> lock(mutex_);
    true_poses_[m.stamp_ns] = PoseOfRosValues(m.pose);
    while (true_poses_.size() > kFramesKept * 64) {
      true_poses_.erase(true_poses_.begin());
    }
  }

  // The first frame stamped at or after `after_ns`, waiting until `deadline_ns`.
  std::optional<Frame> FirstAfter(int64_t after_ns, int64_t deadline_ns) {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      for (const Frame& f : frames_) {
        if (f.image.stamp_ns >= after_ns) {
          return f;
        }
      }
      const int64_t left = deadline_ns - HostNowNs();
      if (left <= 0) {
        return std::nullopt;
      }
      changed_.wait_for(lock, std::chrono::nanoseconds(left));
    }
  }
  std::optional<rosbag_io::CameraInfoMessage> Info() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return info_;
  }
  std::optional<Pose> TruePoseAt(int64_t stamp_ns) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = true_poses_.find(stamp_ns);
    return it == true_poses_.end() ? std::nullopt : std::optional<Pose>(it->second);
  }

  std::shared_ptr<ros_io::Link> link;
  std::vector<std::unique_ptr<ros_io::Subscription>> subscriptions;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Frame> frames_;
  std::optional<rosbag_io::CameraInfoMessage> info_;
  std::map<int64_t, Pose> true_poses_;
};

RosCameraDriver::RosCameraDriver(RosCameraOptions options, int width, int height)
    : options_(std::move(options)), width_(width), height_(height) {}

RosCameraDriver::~RosCameraDriver() = default;

DriverState RosCameraDriver::State() const {
  if (!frames_) {
    return {DriverHealth::kDisconnected, "not connected yet"};
  }
  return frames_->Info()
             ? DriverState::Ready()
             : DriverState{DriverHealth::kFault, "no camera_info on " + options_.camera_info_topic};
}

Status RosCameraDriver::Connect() {
  if (frames_) {
    return Status::Ok();
  }
  StatusOr<std::shared_ptr<ros_io::Link>> link = ConnectRos(options_.node);
  if (!link.ok()) {
    return link.status();
  }
  auto frames = std::make_shared<Frames>();
  frames->link = *link;
  std::weak_ptr<Frames> weak = frames;
  frames->subscriptions.push_back((*link)->SubscribeImages(
      options_.image_topic, [weak](rosbag_io::ImageMessage m, int64_t received) {
        if (const std::shared_ptr<Frames> f = weak.lock()) {
          f->OnImage(std::move(m), received);
        }
      }));
  frames->subscriptions.push_back((*link)->SubscribeCameraInfo(
      options_.camera_info_topic, [weak](rosbag_io::CameraInfoMessage m, int64_t) {
        if (const std::shared_ptr<Frames> f = weak.lock()) {
          f->OnInfo(std::move(m));
        }
      }));
  if (!options_.true_pose_topic.empty()) {
    frames->subscriptions.push_back((*link)->SubscribePoses(
        options_.true_pose_topic, [weak](const rosbag_io::PoseMessage& m, int64_t) {
          if (const std::shared_ptr<Frames> f = weak.lock()) {
            f->OnTruePose(m);
          }
        }));
  }
  for (const auto& subscription : frames->subscriptions) {
    if (!subscription) {
      return InvalidArgument("ros camera: ROS refused a topic: {}", (*link)->LastError());
    }
  }
  frames_ = std::move(frames);
  return Status::Ok();
}

Status RosCameraDriver::Arm(const RunPlan& plan) {
  if (Status s = Connect(); !s.ok()) {
    return s;
  }
  const int64_t deadline = HostNowNs() + Nanos(options_.timeout_s);
  while (!frames_->Info() && HostNowNs() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::optional<rosbag_io::CameraInfoMessage> info = frames_->Info();
  if (!info) {
    return IoError("ros camera: no camera_info on {} within {} s", options_.camera_info_topic,
                   options_.timeout_s);
  }
  if (static_cast<int>(info->width) != width_ || static_cast<int>(info->height) != height_) {
    return InvalidArgument("ros camera: {} says {}x{}, the session's camera is {}x{}",
                           options_.camera_info_topic, info->width, info->height, width_, height_);
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  run_ = plan.run;
  // A run executed again (after a failure) keeps the timing of this attempt only.
  timings_.erase(std::remove_if(timings_.begin(), timings_.end(),
                                [&plan](const RosWaypointTiming& t) { return t.run == plan.run; }),
                 timings_.end());
  images_.assign(plan.commanded.size(), cv::Mat());
  frame_stamps_.assign(plan.commanded.size(), 0);
  true_poses_.clear();
  return Status::Ok();
}

Status RosCameraDriver::OnWaypointReached(int waypoint, int64_t reached_ns) {
  if (!frames_ || waypoint < 0 || static_cast<size_t>(waypoint) >= images_.size()) {
    return FailedPrecondition("ros camera: waypoint {} of a run it was not armed for", waypoint);
  }
  const std::optional<Frames::Frame> frame =
      frames_->FirstAfter(reached_ns, HostNowNs() + Nanos(options_.timeout_s));
  if (!frame) {
    return IoError("ros camera: no frame on {} within {} s of waypoint {}", options_.image_topic,
                   options_.timeout_s, waypoint);
  }
  const std::string where = fmt::format("{} at waypoint {}", options_.image_topic, waypoint);
  StatusOr<cv::Mat> grey = RosImageToGrey(frame->image, where, nullptr);
  if (!grey.ok()) {
    return grey.status();
  }
  if (grey->cols != width_ || grey->rows != height_) {
    return InvalidArgument("{}: a {}x{} frame, the camera is {}x{}", where, grey->cols, grey->rows,
                           width_, height_);
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto k = static_cast<size_t>(waypoint);
  images_[k] = std::move(grey).value();
  frame_stamps_[k] = frame->image.stamp_ns;
  timings_.push_back({run_, waypoint, reached_ns, frame->image.stamp_ns, frame->received_ns});
  return Status::Ok();
}

StatusOr<std::optional<std::vector<cv::Mat>>> RosCameraDriver::Collect(
    const RunPlan& plan, const RobotMotion& /*motion*/) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (plan.run != run_) {
    return FailedPrecondition("ros camera: run {} was not armed", plan.run);
  }
  for (size_t k = 0; k < images_.size(); ++k) {
    if (images_[k].empty()) {
      return FailedPrecondition("ros camera: no image of waypoint {} (was it reached?)", k);
    }
  }
  if (!options_.true_pose_topic.empty()) {
    CollectTruth();
  }
  return std::optional<std::vector<cv::Mat>>(images_);
}

// The truth published with each frame taken (it may come a moment after
// the frame): all of the run's, or none.
void RosCameraDriver::CollectTruth() {
  const int64_t deadline = HostNowNs() + Nanos(options_.timeout_s);
  std::vector<StampedPose> poses;
  for (const int64_t stamp : frame_stamps_) {
    std::optional<Pose> truth = frames_->TruePoseAt(stamp);
    while (!truth && HostNowNs() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      truth = frames_->TruePoseAt(stamp);
    }
    if (!truth) {
      return;
    }
    poses.push_back({Seconds(stamp), *truth});
  }
  true_poses_ = std::move(poses);
}

std::vector<StampedPose> RosCameraDriver::TrueCameraPoses(int run) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return run == run_ ? true_poses_ : std::vector<StampedPose>{};
}

std::vector<RosWaypointTiming> RosCameraDriver::Timings() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return timings_;
}

}  // namespace vilc
