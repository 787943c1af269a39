#include "vilc/drivers/ros_standin.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/drivers/controller_standin.h"
#include "vilc/drivers/ros_messages.h"

namespace vilc {
namespace {

// Consecutive trajectory points this close (every joint) are one waypoint;
// the node writes the arrival and the dwell point with the same numbers.
constexpr double kSamePositionRad = 1e-12;
// The blur of a frame while moving: a box along image rows over this
// fraction of the image width, and at least this many pixels.
constexpr int kMovingBlurWidthDivisor = 16;
constexpr int kMinMovingBlurPixels = 9;
constexpr int kPublisherQueue = 10;
constexpr int kImageQueue = 4;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double MaxAbs(const JointVector& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

// For each rig joint, its index among the message's names.
StatusOr<std::vector<size_t>> NameOrder(const std::vector<std::string>& names,
                                        const std::vector<std::string>& joint_names) {
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < names.size(); ++i) {
    if (std::find(joint_names.begin(), joint_names.end(), names[i]) == joint_names.end()) {
      return InvalidArgument("joint name '{}' is not a joint of the rig [{}]", names[i],
                             fmt::join(joint_names, ", "));
    }
    if (!index.emplace(names[i], i).second) {
      return InvalidArgument("joint name '{}' given twice", names[i]);
    }
  }
  std::vector<size_t> order;
  for (const std::string& name : joint_names) {
    const auto found = index.find(name);
    if (found == index.end()) {
      return InvalidArgument("joint '{}' of the rig is missing from the joint names [{}]", name,
                             fmt::join(names, ", "));
    }
    order.push_back(found->second);
  }
  return order;
}

// Point `i`'s positions in the rig's order, checked.
StatusOr<JointVector> PointPositions(const ros_io::JointTrajectoryMessage& m, size_t i,
                                     const std::vector<size_t>& order) {
  const rosbag_io::TrajectoryPoint& p = m.points[i];
  if (p.positions.size() != m.names.size()) {
    return InvalidArgument("point {}: {} positions for {} joint names", i, p.positions.size(),
                           m.names.size());
  }
  if (!p.velocities.empty() && p.velocities.size() != m.names.size()) {
    return InvalidArgument("point {}: {} velocities for {} joint names", i, p.velocities.size(),
                           m.names.size());
  }
  for (size_t j = 0; j < m.names.size(); ++j) {
    if (!std::isfinite(p.positions[j]) ||
        (!p.velocities.empty() && !std::isfinite(p.velocities[j]))) {
      return InvalidArgument("point {}, joint {}: position {}, velocity {}: not finite", i,
                             m.names[j], p.positions[j],
                             p.velocities.empty() ? 0.0 : p.velocities[j]);
    }
  }
  JointVector q(static_cast<Eigen::Index>(order.size()));
  for (size_t j = 0; j < order.size(); ++j) {
    q[static_cast<Eigen::Index>(j)] = p.positions[order[j]];
  }
  return q;
}

// The cubic Hermite step from rest to rest, h(s) = 3 s^2 - 2 s^3 on [0, 1],
// and its derivative h'(s) = 6 s (1 - s).
double HermiteStep(double s) { return s * s * (3.0 - 2.0 * s); }
double HermiteStepRate(double s) { return 6.0 * s * (1.0 - s); }

ros_io::ImageMessage ImageMessageOf(const cv::Mat& image) {
  ros_io::ImageMessage m;
  m.frame_id = "camera";
  m.width = static_cast<uint32_t>(image.cols);
  m.height = static_cast<uint32_t>(image.rows);
  m.step = static_cast<uint32_t>(image.cols);
  m.encoding = "mono8";
  m.data.resize(image.total());
  for (int r = 0; r < image.rows; ++r) {
    const uint8_t* row = image.ptr<uint8_t>(r);
    std::copy(row, row + image.cols, m.data.begin() + static_cast<ptrdiff_t>(r) * image.cols);
  }
  return m;
}

// sensor_msgs/CameraInfo of the camera model: plumb_bob, R = I, P = K | 0
// (row-major, as ROS stores them).
ros_io::CameraInfoMessage CameraInfoOf(const CameraModel& camera) {
  ros_io::CameraInfoMessage m;
  m.frame_id = "camera";
  m.width = static_cast<uint32_t>(camera.width);
  m.height = static_cast<uint32_t>(camera.height);
  m.distortion_model = "plumb_bob";
  const Distortion::Vector d = camera.distortion.AsVector();
  m.d.assign(d.data(), d.data() + d.size());
  const Eigen::Matrix3d K = camera.CameraMatrix();
  m.r = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) {
      const double value = K(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
      m.k[3 * r + c] = value;
      m.p[4 * r + c] = value;
    }
  }
  return m;
}

// A frame while moving (see the header): blurred along image rows.
cv::Mat MovingBlur(const cv::Mat& image) {
  const int length = std::max(kMinMovingBlurPixels, image.cols / kMovingBlurWidthDivisor) | 1;
  cv::Mat out;
  cv::blur(image, out, cv::Size(length, 1), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  return out;
}

// What the joints and the camera play: one motion and its views. Immutable
// once made, shared by the publishing threads.
struct Playback {
  PlayedMotion motion;
  cv::Mat start_view;
  cv::Mat start_blurred;
  std::vector<cv::Mat> images;          // waypoint k's image
  std::vector<cv::Mat> blurred;         // MovingBlur(images[k]), k < n - 1
  std::vector<Pose> world_from_camera;  // the truth at waypoint k
};

// The image a frame exposed at `t_ns` shows (see the header).
const cv::Mat& FrameAt(const Playback& p, int64_t t_ns, const RosStandInOptions& options) {
  const PlayedMotion::State s = p.motion.At(t_ns);
  if (s.waypoint < 0) {
    return p.start_view;
  }
  const size_t k = static_cast<size_t>(s.waypoint);
  const bool settled =
      MaxAbs(s.position - p.motion.reported(s.waypoint)) < options.settle_position &&
      MaxAbs(s.velocity) < options.settle_velocity;
  if (!s.moving || settled) {
    return p.images[k];
  }
  return k == 0 ? p.start_blurred : p.blurred[k - 1];
}

struct PendingTrajectory {
  std::vector<CommandedWaypoint> commanded;
  int run = 0;
  int64_t stamp_ns = 0;
  int64_t received_ns = 0;
};

}  // namespace

Status RosStandInOptions::Validate() const {
  for (const auto& [name, value] : {std::pair<const char*, double>{"joint_rate_hz", joint_rate_hz},
                                    {"camera_fps", camera_fps},
                                    {"settle_position", settle_position},
                                    {"settle_velocity", settle_velocity}}) {
    if (!std::isfinite(value) || value <= 0.0) {
      return InvalidArgument("ROS stand-in: {} = {} is not a positive number", name, value);
    }
  }
  for (const auto& [name, topic] :
       {std::pair<const char*, const std::string*>{"trajectory_topic", &trajectory_topic},
        {"joint_states_topic", &joint_states_topic},
        {"image_topic", &image_topic},
        {"camera_info_topic", &camera_info_topic},
        {"state_topic", &state_topic}}) {
    if (topic->empty()) {
      return InvalidArgument("ROS stand-in: {} is empty", name);
    }
  }
  return Status::Ok();
}

StatusOr<std::vector<CommandedWaypoint>> WaypointsOfTrajectory(
    const ros_io::JointTrajectoryMessage& trajectory, const std::vector<std::string>& joint_names) {
  StatusOr<std::vector<size_t>> order = NameOrder(trajectory.names, joint_names);
  if (!order.ok()) {
    return order.status();
  }
  if (trajectory.points.empty()) {
    return InvalidArgument("the trajectory has no points");
  }
  std::vector<CommandedWaypoint> waypoints;
  int64_t previous_ns = -1;
  for (size_t i = 0; i < trajectory.points.size(); ++i) {
    const int64_t t_ns = trajectory.points[i].time_from_start_ns;
    if (t_ns <= previous_ns) {
      return InvalidArgument(
          "point {}: time_from_start {} s is not after the previous point's {} s", i, 1e-9 * t_ns,
          previous_ns < 0 ? 0.0 : 1e-9 * previous_ns);
    }
    previous_ns = t_ns;
    StatusOr<JointVector> q = PointPositions(trajectory, i, *order);
    if (!q.ok()) {
      return q.status();
    }
    const double t = 1e-9 * static_cast<double>(t_ns);
    if (!waypoints.empty() && MaxAbs(*q - waypoints.back().positions) <= kSamePositionRad) {
      waypoints.back().dwell_end = t;
    } else {
      waypoints.push_back({*q, t, t});
    }
  }
  return waypoints;
}

// ---------------------------------------------------------------- PlayedMotion

PlayedMotion::PlayedMotion(JointVector position) : start_(std::move(position)) {}

PlayedMotion::PlayedMotion(JointVector start, int64_t start_ns,
                           const std::vector<CommandedWaypoint>& commanded,
                           std::vector<JointVector> reported)
    : start_(std::move(start)), start_ns_(start_ns), reported_(std::move(reported)) {
  VILC_CHECK(!commanded.empty() && reported_.size() == commanded.size(),
             "{} reported joint vectors for {} waypoints", reported_.size(), commanded.size());
  for (const CommandedWaypoint& w : commanded) {
    arrival_.push_back(w.arrival);
    dwell_end_.push_back(w.dwell_end);
  }
  for (const JointVector& q : reported_) {
    VILC_CHECK(q.size() == start_.size(), "{} joints reported, {} at the start", q.size(),
               start_.size());
  }
}

int64_t PlayedMotion::end_ns() const {
  return dwell_end_.empty() ? start_ns_ : start_ns_ + std::llround(dwell_end_.back() * 1e9);
}

PlayedMotion::State PlayedMotion::At(int64_t t_ns) const {
  State s;
  s.velocity = JointVector::Zero(start_.size());
  if (reported_.empty() || t_ns < start_ns_) {
    s.position = start_;
    return s;
  }
  const double t = 1e-9 * static_cast<double>(t_ns - start_ns_);
  for (size_t k = 0; k < reported_.size(); ++k) {
    s.waypoint = static_cast<int>(k);
    if (t < arrival_[k]) {
      // q(t) = q_from + (q_to - q_from) h(s), s = (t - d_{k-1}) / T,
      // T = a_k - d_{k-1}: zero velocity at both ends.
      const JointVector& from = k == 0 ? start_ : reported_[k - 1];
      const double begin = k == 0 ? 0.0 : dwell_end_[k - 1];
      const double duration = arrival_[k] - begin;
      const double u = std::clamp((t - begin) / duration, 0.0, 1.0);
      s.position = from + (reported_[k] - from) * HermiteStep(u);
      s.velocity = (reported_[k] - from) * (HermiteStepRate(u) / duration);
      s.moving = true;
      return s;
    }
    if (t <= dwell_end_[k]) {
      s.position = reported_[k];
      return s;
    }
  }
  s.position = reported_.back();
  return s;
}

// ---------------------------------------------------------------- the stand-in

struct RosCellStandIn::Impl {
  Impl(std::shared_ptr<ros_io::Link> l, RosStandInOptions o)
      : options(std::move(o)), link(std::move(l)), cells(options.scenario, /*render=*/true) {}

  Status Init();
  Status RenderStartView(const JointVector& q, cv::Mat* view) const;
  Status Advertise();
  void OnTrajectory(const ros_io::JointTrajectoryMessage& m, int64_t received_ns);
  void OnState(const std::string& text);
  void SimulationLoop();
  // Simulates and plays `pending` unless a stop came after `started` (generation).
  void Play(const PendingTrajectory& pending, uint64_t started);
  void StopMotion();
  // While a run is simulated, time stands still for the node: no joint
  // states and no frames (true when a run is pending or being simulated).
  bool Simulating() const {
    std::lock_guard lock(mutex);
    return simulating || !pending.empty();
  }
  // Calls `tick` at `rate_hz` (steady clock) until stopping.
  void Every(double rate_hz, const std::function<void()>& tick);
  void PublishJoints();
  void PublishFrame();
  // The truth of a frame that is a waypoint's image, stamped `t`.
  void PublishTruth(const Playback& p, const cv::Mat& frame, int64_t t);
  std::shared_ptr<const Playback> Current() const {
    std::lock_guard lock(mutex);
    return playback;
  }
  void Stop();
  // Counts and logs a trajectory ignored (the caller holds `mutex`).
  void Reject(const std::string& why);

  RosStandInOptions options;
  std::shared_ptr<ros_io::Link> link;
  StandInCells cells;
  const SimulatedCell* cell = nullptr;
  std::vector<std::string> joint_names;
  ros_io::CameraInfoMessage camera_info;
  std::unique_ptr<ros_io::Publisher> joints_out;
  std::unique_ptr<ros_io::Publisher> image_out;
  std::unique_ptr<ros_io::Publisher> info_out;
  std::unique_ptr<ros_io::Publisher> truth_out;  // null without a true_pose_topic
  std::unique_ptr<ros_io::Subscription> trajectory_in;
  std::unique_ptr<ros_io::Subscription> state_in;
  // The camera thread's last frame and its message (the frame is kept so
  // that its pixels, and so its address, stay the same).
  cv::Mat sent_frame;
  ros_io::ImageMessage sent_message;

  mutable std::mutex mutex;
  std::condition_variable wake;
  std::shared_ptr<const Playback> playback;
  std::deque<PendingTrajectory> pending;
  std::optional<RosStandInRun> last_run;
  std::optional<int> state_run;  // "run" of the last state received
  int accepted = 0;
  int received = 0;
  int rejected = 0;
  int played = 0;
  std::string last_rejection;
  bool stopping = false;
  bool simulating = false;
  uint64_t generation = 0;  // + 1 at every stop

  std::mutex stop_mutex;
  bool stopped = false;
  std::thread joints_thread;
  std::thread camera_thread;
  std::thread simulation_thread;
};

Status RosCellStandIn::Impl::RenderStartView(const JointVector& q, cv::Mat* view) const {
  StatusOr<const Renderer*> renderer = cell->GetRenderer();
  if (!renderer.ok()) {
    return renderer.status();
  }
  // The reference run's truth, at rest; the noise of a run index no run has.
  const RobotTruth& truth = cell->truth(0);
  const Pose world_from_camera =
      truth.WorldFromCamera(truth.TrueFlangePose(q), Eigen::Vector3d::Zero(), 0);
  SensorOptions sensor;
  sensor.noise_sigma = options.scenario.sensor.noise_sigma;
  sensor.noise_seed = ImageNoiseSeed(options.scenario.seed, -1, 0);
  RenderResult start = (*renderer)->Render(world_from_camera, sensor);
  if (!start.status.ok()) {
    return Status(start.status.code(), "the start view: " + start.status.message());
  }
  *view = start.image;
  return Status::Ok();
}

Status RosCellStandIn::Impl::Init() {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  StatusOr<const SimulatedCell*> made = cells.For(options.scenario.timing.speed_override, false);
  if (!made.ok()) {
    return made.status();
  }
  cell = *made;
  for (const Joint& joint : cell->rig().robot.joints()) {
    joint_names.push_back(joint.name);
  }
  camera_info = CameraInfoOf(cell->camera());
  const JointVector& start = cell->nominal_waypoints().front();
  auto standing = std::make_shared<Playback>(Playback{PlayedMotion(start), {}, {}, {}, {}, {}});
  if (Status s = RenderStartView(start, &standing->start_view); !s.ok()) {
    return s;
  }
  standing->start_blurred = MovingBlur(standing->start_view);
  playback = std::move(standing);
  return Status::Ok();
}

Status RosCellStandIn::Impl::Advertise() {
  joints_out = link->Advertise(ros_io::MessageKind::kJointState, options.joint_states_topic,
                               kPublisherQueue, false);
  image_out = link->Advertise(ros_io::MessageKind::kImage, options.image_topic, kImageQueue, false);
  info_out = link->Advertise(ros_io::MessageKind::kCameraInfo, options.camera_info_topic,
                             kPublisherQueue, false);
  if (!options.true_pose_topic.empty()) {
    truth_out = link->Advertise(ros_io::MessageKind::kPose, options.true_pose_topic,
                                kPublisherQueue, false);
  }
  if (!joints_out || !image_out || !info_out || (!options.true_pose_topic.empty() && !truth_out)) {
    return InvalidArgument("ROS stand-in: ROS refused a topic: {}", link->LastError());
  }
  joints_thread =
      std::thread([this] { Every(options.joint_rate_hz, [this] { PublishJoints(); }); });
  camera_thread = std::thread([this] { Every(options.camera_fps, [this] { PublishFrame(); }); });
  simulation_thread = std::thread([this] { SimulationLoop(); });
  trajectory_in = link->SubscribeTrajectories(
      options.trajectory_topic,
      [this](const ros_io::JointTrajectoryMessage& m, int64_t t) { OnTrajectory(m, t); });
  state_in = link->SubscribeText(options.state_topic,
                                 [this](const std::string& text, int64_t) { OnState(text); });
  if (!trajectory_in || !state_in) {
    return InvalidArgument("ROS stand-in: ROS refused a topic: {}", link->LastError());
  }
  return Status::Ok();
}

void RosCellStandIn::Impl::OnTrajectory(const ros_io::JointTrajectoryMessage& m,
                                        int64_t received_ns) {
  if (m.points.empty()) {
    StopMotion();
    return;
  }
  StatusOr<std::vector<CommandedWaypoint>> commanded = WaypointsOfTrajectory(m, joint_names);
  std::lock_guard lock(mutex);
  ++received;
  if (!commanded.ok()) {
    Reject(fmt::format("trajectory on {} ignored: {}", options.trajectory_topic,
                       commanded.status().message()));
    return;
  }
  const int run = state_run.value_or(accepted);
  ++accepted;
  pending.push_back({std::move(commanded).value(), run, m.stamp_ns, received_ns});
  wake.notify_all();
}

// An empty trajectory (joint_trajectory_controller's stop): the robot stands
// where it is now; runs pending or being simulated are dropped.
void RosCellStandIn::Impl::StopMotion() {
  const int64_t t = NowNs();
  const std::shared_ptr<const Playback> now = Current();
  const cv::Mat view = FrameAt(*now, t, options);
  auto standing = std::make_shared<Playback>(
      Playback{PlayedMotion(now->motion.At(t).position), view, MovingBlur(view), {}, {}, {}});
  std::lock_guard lock(mutex);
  ++received;
  ++generation;
  pending.clear();
  playback = std::move(standing);
  fmt::print(stderr, "vilc_cell: stopped (an empty trajectory on {})\n", options.trajectory_topic);
}

void RosCellStandIn::Impl::Reject(const std::string& why) {
  ++rejected;
  last_rejection = why;
  fmt::print(stderr, "vilc_cell: error: {}\n", why);
}

void RosCellStandIn::Impl::OnState(const std::string& text) {
  const nlohmann::json state = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!state.is_object() || !state.contains("run") || !state["run"].is_number_integer() ||
      state["run"].get<int64_t>() < 0) {
    fmt::print(stderr, "vilc_cell: error: state on {} without a run index >= 0 ignored: {}\n",
               options.state_topic, text);
    return;
  }
  std::lock_guard lock(mutex);
  state_run = static_cast<int>(state["run"].get<int64_t>());
}

void RosCellStandIn::Impl::SimulationLoop() {
  std::unique_lock lock(mutex);
  while (true) {
    wake.wait(lock, [this] { return stopping || !pending.empty(); });
    if (stopping) {
      return;
    }
    const PendingTrajectory next = std::move(pending.front());
    pending.pop_front();
    simulating = true;
    const uint64_t started = generation;
    lock.unlock();
    Play(next, started);
    lock.lock();
    simulating = false;
  }
}

// Simulates the run, then starts its motion from where the robot is then.
void RosCellStandIn::Impl::Play(const PendingTrajectory& pending_run, uint64_t started) {
  const auto begin = std::chrono::steady_clock::now();
  std::vector<JointVector> targets;
  for (const CommandedWaypoint& w : pending_run.commanded) {
    targets.push_back(w.positions);
  }
  StatusOr<SimulatedRun> simulated =
      cell->Execute(targets, pending_run.run, RunRequest{.images = true});
  if (!simulated.ok()) {
    std::lock_guard lock(mutex);
    Reject(fmt::format("trajectory of run {} ignored: {}", pending_run.run,
                       simulated.status().message()));
    return;
  }
  std::vector<JointVector> reported;
  std::vector<cv::Mat> blurred;
  for (size_t k = 0; k < simulated->waypoints.size(); ++k) {
    reported.push_back(simulated->waypoints[k].measured_joints);
    if (k + 1 < simulated->waypoints.size()) {
      blurred.push_back(MovingBlur(simulated->images[k]));
    }
  }
  const std::shared_ptr<const Playback> before = Current();
  const int64_t t0 = std::max(NowNs(), pending_run.stamp_ns);
  const cv::Mat start_view = FrameAt(*before, t0, options);
  auto next = std::make_shared<Playback>(Playback{
      PlayedMotion(before->motion.At(t0).position, t0, pending_run.commanded, std::move(reported)),
      start_view,
      MovingBlur(start_view),
      simulated->images,
      std::move(blurred),
      {}});
  for (const SimulatedWaypoint& w : simulated->waypoints) {
    next->world_from_camera.push_back(w.world_from_camera);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  const double motion_s = 1e-9 * static_cast<double>(next->motion.end_ns() - t0);
  std::lock_guard lock(mutex);
  if (generation != started) {
    fmt::print(stderr, "vilc_cell: run {} dropped: stopped while it was simulated\n",
               pending_run.run);
    return;
  }
  playback = std::move(next);
  last_run = RosStandInRun{pending_run.run, pending_run.received_ns, t0,
                           seconds,         pending_run.commanded,   std::move(simulated).value()};
  ++played;
  fmt::print(stderr,
             "vilc_cell: run {}: {} waypoints simulated in {:.2f} s, the motion takes {:.2f} s\n",
             pending_run.run, pending_run.commanded.size(), seconds, motion_s);
}

void RosCellStandIn::Impl::Every(double rate_hz, const std::function<void()>& tick) {
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  auto next = Clock::now();
  std::unique_lock lock(mutex);
  while (!stopping) {
    lock.unlock();
    tick();
    lock.lock();
    next += period;
    const auto now = Clock::now();
    if (next < now) {  // behind: the next slot from now on, none made up
      next += period * ((now - next) / period + 1);
    }
    wake.wait_until(lock, next, [this] { return stopping; });
  }
}

void RosCellStandIn::Impl::PublishJoints() {
  if (Simulating()) {
    return;
  }
  const int64_t t = NowNs();
  const PlayedMotion::State s = Current()->motion.At(t);
  ros_io::JointStateMessage m;
  m.stamp_ns = t;
  m.names = joint_names;
  m.positions.assign(s.position.data(), s.position.data() + s.position.size());
  m.velocities.assign(s.velocity.data(), s.velocity.data() + s.velocity.size());
  joints_out->Publish(m);
}

void RosCellStandIn::Impl::PublishFrame() {
  if (Simulating()) {
    return;
  }
  const int64_t t = NowNs();
  const std::shared_ptr<const Playback> p = Current();
  const cv::Mat& frame = FrameAt(*p, t, options);
  if (frame.data != sent_frame.data) {
    sent_frame = frame;
    sent_message = ImageMessageOf(frame);
  }
  sent_message.stamp_ns = t;
  image_out->Publish(sent_message);
  ros_io::CameraInfoMessage info = camera_info;
  info.stamp_ns = t;
  info_out->Publish(info);
  PublishTruth(*p, frame, t);
}

void RosCellStandIn::Impl::PublishTruth(const Playback& p, const cv::Mat& frame, int64_t t) {
  for (size_t k = 0; truth_out && k < p.images.size(); ++k) {
    if (p.images[k].data == frame.data) {
      ros_io::PoseMessage m;
      m.stamp_ns = t;
      m.frame_id = "world";
      m.pose = RosPoseValues(p.world_from_camera[k]);
      truth_out->Publish(m);
      return;
    }
  }
}

void RosCellStandIn::Impl::Stop() {
  std::lock_guard stop_lock(stop_mutex);
  if (stopped) {
    return;
  }
  stopped = true;
  // No callback runs once the subscriptions are gone.
  trajectory_in.reset();
  state_in.reset();
  {
    std::lock_guard lock(mutex);
    stopping = true;
  }
  wake.notify_all();
  for (std::thread* t : {&joints_thread, &camera_thread, &simulation_thread}) {
    if (t->joinable()) {
      t->join();
    }
  }
  joints_out.reset();
  image_out.reset();
  info_out.reset();
}

// ---------------------------------------------------------------- RosCellStandIn

StatusOr<std::unique_ptr<RosCellStandIn>> RosCellStandIn::Start(std::shared_ptr<ros_io::Link> link,
                                                                RosStandInOptions options) {
  if (link == nullptr) {
    return FailedPrecondition("ROS stand-in: no ROS link");
  }
  auto impl = std::make_unique<Impl>(std::move(link), std::move(options));
  if (Status s = impl->Init(); !s.ok()) {
    return s;
  }
  // The threads started are ended by the destructor (Stop) on failure too.
  auto standin = std::unique_ptr<RosCellStandIn>(new RosCellStandIn(std::move(impl)));
  if (Status s = standin->impl_->Advertise(); !s.ok()) {
    return s;
  }
  return standin;
}

RosCellStandIn::RosCellStandIn(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

RosCellStandIn::~RosCellStandIn() { Stop(); }

void RosCellStandIn::Stop() { impl_->Stop(); }

int RosCellStandIn::trajectories_received() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->received;
}

int RosCellStandIn::trajectories_rejected() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->rejected;
}

int RosCellStandIn::runs_played() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->played;
}

std::optional<RosStandInRun> RosCellStandIn::last_run() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_run;
}

std::optional<int> RosCellStandIn::state_run() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->state_run;
}

std::string RosCellStandIn::last_rejection() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_rejection;
}

const std::vector<std::string>& RosCellStandIn::joint_names() const { return impl_->joint_names; }

const RosStandInOptions& RosCellStandIn::options() const { return impl_->options; }

}  // namespace vilc
