#include "vilc/drivers/ros_standin.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/ros_testing.h"
#include "vilc/sim/sim_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// Times of the test trajectory: each move takes kMoveS, each dwell kDwellS.
constexpr double kMoveS = 0.3;
constexpr double kDwellS = 0.3;
constexpr int kWaypoints = 3;
constexpr int kRun = 3;  // the run index the node's state announces
// Samples this close to a phase boundary are not classified.
constexpr int64_t kBoundaryNs = 2'000'000;
constexpr double kHermiteTolerance = 1e-12;  // rad: the formula, evaluated twice
// A frame while moving differs from a waypoint image in more than this
// fraction of its pixels (blurred by 1/16 of the width; measured: >= 0.95).
constexpr double kMinDifferentFraction = 0.5;
constexpr double kWaitS = 15.0;

bool WaitFor(const std::function<bool()>& done, double timeout_s = kWaitS) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

rosbag_io::TrajectoryPoint Point(const std::vector<double>& q, double t) {
  rosbag_io::TrajectoryPoint p;
  p.positions = q;
  p.velocities.assign(q.size(), 0.0);
  p.time_from_start_ns = std::llround(t * 1e9);
  return p;
}

std::vector<double> Values(const JointVector& q) { return {q.data(), q.data() + q.size()}; }

// ---------------------------------------------------------------- without ROS

TEST(WaypointsOfTrajectory, MapsJointsByNameAndGroupsEqualPoints) {
  ros_io::JointTrajectoryMessage m;
  m.names = {"j3", "j1", "j2"};
  m.points = {Point({1, 2, 3}, 0.5), Point({1, 2, 3}, 0.8), Point({4, 5, 6}, 1.0),
              Point({7, 8, 9}, 1.5), Point({7, 8, 9}, 1.6), Point({7, 8, 9}, 2.0)};
  StatusOr<std::vector<CommandedWaypoint>> w = WaypointsOfTrajectory(m, {"j1", "j2", "j3"});
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  ASSERT_EQ(w->size(), 3U);
  EXPECT_EQ(Values((*w)[0].positions), (std::vector<double>{2, 3, 1}));
  EXPECT_EQ(Values((*w)[1].positions), (std::vector<double>{5, 6, 4}));
  EXPECT_EQ(Values((*w)[2].positions), (std::vector<double>{8, 9, 7}));
  EXPECT_DOUBLE_EQ((*w)[0].arrival, 0.5);
  EXPECT_DOUBLE_EQ((*w)[0].dwell_end, 0.8);
  EXPECT_DOUBLE_EQ((*w)[1].arrival, 1.0);  // a waypoint without dwell
  EXPECT_DOUBLE_EQ((*w)[1].dwell_end, 1.0);
  EXPECT_DOUBLE_EQ((*w)[2].arrival, 1.5);
  EXPECT_DOUBLE_EQ((*w)[2].dwell_end, 2.0);
}

TEST(WaypointsOfTrajectory, RefusesBadNamesTimesAndValues) {
  const std::vector<std::string> rig = {"j1", "j2"};
  const auto error = [&](std::vector<std::string> names,
                         std::vector<rosbag_io::TrajectoryPoint> p) {
    ros_io::JointTrajectoryMessage m;
    m.names = std::move(names);
    m.points = std::move(p);
    StatusOr<std::vector<CommandedWaypoint>> w = WaypointsOfTrajectory(m, rig);
    return w.ok() ? std::string("accepted") : w.status().message();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(error({"j1", "elbow"}, {Point({1, 2}, 1)}),
              HasSubstr("joint name 'elbow' is not a joint of the rig [j1, j2]"));
  EXPECT_THAT(error({"j2"}, {Point({1}, 1)}),
              HasSubstr("joint 'j1' of the rig is missing from the joint names [j2]"));
  EXPECT_THAT(error({"j1", "j1"}, {Point({1, 2}, 1)}), HasSubstr("joint name 'j1' given twice"));
  EXPECT_THAT(error(rig, {}), HasSubstr("the trajectory has no points"));
  EXPECT_THAT(error(rig, {Point({1, 2}, 1), Point({3, 4}, 1)}),
              HasSubstr("point 1: time_from_start 1 s is not after the previous point's 1 s"));
  EXPECT_THAT(error(rig, {Point({1, 2}, 1), Point({3, 4}, 0.5)}),
              HasSubstr("point 1: time_from_start 0.5 s is not after"));
  EXPECT_THAT(error(rig, {Point({1, nan}, 1)}), HasSubstr("point 0, joint j2: position nan"));
  EXPECT_THAT(error(rig, {Point({1, 2, 3}, 1)}), HasSubstr("point 0: 3 positions for 2 joint"));
}

JointVector Joints(std::initializer_list<double> values) {
  JointVector q(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double v : values) {
    q[i++] = v;
  }
  return q;
}

TEST(PlayedMotion, CubicHermiteBetweenWaypointsAndStillDuringDwells) {
  // Commanded positions do not matter (only their timing); the motion goes
  // through the reported joints.
  const std::vector<CommandedWaypoint> commanded = {{Joints({9, 9}), 1.0, 1.5},
                                                    {Joints({9, 9}), 2.5, 3.0}};
  const int64_t t0 = 1'000'000'000'000;
  const PlayedMotion motion(Joints({0, 0}), t0, commanded, {Joints({1, -2}), Joints({3, 0})});
  const auto at = [&](double t) { return motion.At(t0 + std::llround(t * 1e9)); };
  PlayedMotion::State s = at(-0.1);
  EXPECT_EQ(Values(s.position), (std::vector<double>{0, 0}));
  EXPECT_EQ(s.waypoint, -1);
  EXPECT_FALSE(s.moving);
  // h(s) = 3 s^2 - 2 s^3, h'(s) = 6 s (1 - s): h(1/4) = 5/32, h'(1/4) = 9/8 over T = 1 s.
  s = at(0.25);
  EXPECT_EQ(s.waypoint, 0);
  EXPECT_TRUE(s.moving);
  EXPECT_NEAR(s.position[0], 5.0 / 32.0, kHermiteTolerance);
  EXPECT_NEAR(s.position[1], -10.0 / 32.0, kHermiteTolerance);
  EXPECT_NEAR(s.velocity[0], 9.0 / 8.0, kHermiteTolerance);
  EXPECT_NEAR(s.velocity[1], -18.0 / 8.0, kHermiteTolerance);
  s = at(1.2);
  EXPECT_EQ(Values(s.position), (std::vector<double>{1, -2}));
  EXPECT_EQ(Values(s.velocity), (std::vector<double>{0, 0}));
  EXPECT_FALSE(s.moving);
  // From waypoint 0 at d_0 = 1.5 to waypoint 1 at a_1 = 2.5: halfway h = 1/2, h' = 3/2.
  s = at(2.0);
  EXPECT_EQ(s.waypoint, 1);
  EXPECT_TRUE(s.moving);
  EXPECT_NEAR(s.position[0], 2.0, kHermiteTolerance);
  EXPECT_NEAR(s.position[1], -1.0, kHermiteTolerance);
  EXPECT_NEAR(s.velocity[0], 3.0, kHermiteTolerance);
  EXPECT_NEAR(s.velocity[1], 3.0, kHermiteTolerance);
  s = at(10.0);
  EXPECT_EQ(Values(s.position), (std::vector<double>{3, 0}));
  EXPECT_EQ(s.waypoint, 1);
  EXPECT_FALSE(s.moving);
  EXPECT_EQ(motion.end_ns(), t0 + 3'000'000'000);
}

// ---------------------------------------------------------------- on ROS topics

struct Recorded {
  std::vector<ros_io::JointStateMessage> joints;
  std::vector<std::pair<int64_t, cv::Mat>> frames;
  std::vector<ros_io::CameraInfoMessage> infos;
};

// The process' ROS graph (one node per process): a master of its own, the
// link, the stand-in on the thesis cell seen through a small camera, and
// recorders of its topics. Made on first use; the environment below ends
// its publishers, subscriptions and the stand-in before the process exits,
// the master only goes with the static (ros_testing.h says why).
class RosWorld {
 public:
  ~RosWorld() {
    Quiesce();
    std::filesystem::remove_all(dir_);
  }
  static RosWorld& Get();
  static void End() {
    if (world() != nullptr) {
      world()->Quiesce();
    }
  }
  void Quiesce() {
    subscriptions_.clear();
    standin_.reset();
    trajectory_out_.reset();
    state_out_.reset();
  }

  const Scenario& scenario() const { return scenario_; }
  RosCellStandIn& standin() { return *standin_; }
  // Publishes a trajectory once the stand-in listens.
  void Send(const ros_io::JointTrajectoryMessage& m);
  void AnnounceRun(int run);
  Recorded Snapshot() {
    std::lock_guard lock(mutex_);
    return recorded_;
  }

 private:
  static std::unique_ptr<RosWorld>& world() {
    static std::unique_ptr<RosWorld> w;
    return w;
  }
  void Make();
  void Record();

  std::unique_ptr<testing::RosMasterProcess> master_;
  std::shared_ptr<ros_io::Link> link_;
  std::filesystem::path dir_;
  Scenario scenario_;
  std::unique_ptr<RosCellStandIn> standin_;
  std::unique_ptr<ros_io::Publisher> trajectory_out_;
  std::unique_ptr<ros_io::Publisher> state_out_;
  std::vector<std::unique_ptr<ros_io::Subscription>> subscriptions_;
  std::mutex mutex_;
  Recorded recorded_;
};

class RosWorldEnvironment : public ::testing::Environment {
 public:
  void TearDown() override { RosWorld::End(); }
};
[[maybe_unused]] ::testing::Environment* const kRosEnvironment =
    ::testing::AddGlobalTestEnvironment(new RosWorldEnvironment);

RosWorld& RosWorld::Get() {
  if (world() == nullptr) {
    world().reset(new RosWorld());
    world()->Make();
  }
  return *world();
}

void RosWorld::Make() {
  StatusOr<std::unique_ptr<testing::RosMasterProcess>> master = testing::RosMasterProcess::Start();
  ASSERT_TRUE(master.ok()) << master.status().ToString();
  master_ = std::move(master).value();
  std::string error;
  ros_io::LinkOptions link_options;
  link_options.node_name = "vilc_cell_test";
  link_ = ros_io::Link::Connect(link_options, &error);
  ASSERT_NE(link_, nullptr) << error;
  dir_ = std::filesystem::temp_directory_path() / fmt::format("vilc_ros_standin_{}", ::getpid());
  std::filesystem::create_directories(dir_);
  std::ofstream(dir_ / "small.yaml") << testing::kSmallPhotonfocusCameraInfo;
  StatusOr<Scenario> thesis = LoadScenarioByName("thesis");
  ASSERT_TRUE(thesis.ok()) << thesis.status().ToString();
  scenario_ = *thesis;
  scenario_.camera_file = (dir_ / "small.yaml").string();
  RosStandInOptions options;
  options.scenario = scenario_;
  StatusOr<std::unique_ptr<RosCellStandIn>> started = RosCellStandIn::Start(link_, options);
  ASSERT_TRUE(started.ok()) << started.status().ToString();
  standin_ = std::move(started).value();
  trajectory_out_ = link_->Advertise(ros_io::MessageKind::kTrajectory,
                                     standin().options().trajectory_topic, 4, false);
  state_out_ =
      link_->Advertise(ros_io::MessageKind::kText, standin().options().state_topic, 1, true);
  Record();
}

void RosWorld::Record() {
  const RosStandInOptions& o = standin().options();
  subscriptions_.push_back(link_->SubscribeJointStates(
      o.joint_states_topic, [this](ros_io::JointStateMessage m, int64_t) {
        std::lock_guard lock(mutex_);
        recorded_.joints.push_back(std::move(m));
      }));
  subscriptions_.push_back(
      link_->SubscribeImages(o.image_topic, [this](ros_io::ImageMessage m, int64_t) {
        const cv::Mat image(static_cast<int>(m.height), static_cast<int>(m.width), CV_8UC1,
                            m.data.data(), m.step);
        std::lock_guard lock(mutex_);
        recorded_.frames.emplace_back(m.stamp_ns, image.clone());
      }));
  subscriptions_.push_back(
      link_->SubscribeCameraInfo(o.camera_info_topic, [this](ros_io::CameraInfoMessage m, int64_t) {
        std::lock_guard lock(mutex_);
        recorded_.infos.push_back(std::move(m));
      }));
  ASSERT_TRUE(WaitFor([this] {
    std::lock_guard lock(mutex_);
    return !recorded_.joints.empty() && !recorded_.frames.empty() && !recorded_.infos.empty();
  })) << "no joint states, frames or camera infos from the stand-in";
}

void RosWorld::Send(const ros_io::JointTrajectoryMessage& m) {
  ASSERT_TRUE(WaitFor([this] { return trajectory_out_->NumSubscribers() > 0; }));
  trajectory_out_->Publish(m);
}

void RosWorld::AnnounceRun(int run) {
  state_out_->Publish(fmt::format(R"({{"run": {}, "step": "execute", "max_runs": 10}})", run));
  ASSERT_TRUE(WaitFor([this, run] { return standin().state_run() == run; }));
}

// The node's command of a run: arrival and dwell point per waypoint.
ros_io::JointTrajectoryMessage Command(const std::vector<std::string>& names,
                                       const std::vector<JointVector>& targets) {
  ros_io::JointTrajectoryMessage m;
  m.names = names;
  double t = 0.0;
  for (const JointVector& q : targets) {
    t += kMoveS;
    m.points.push_back(Point(Values(q), t));
    t += kDwellS;
    m.points.push_back(Point(Values(q), t));
  }
  return m;
}

// One run of three thesis waypoints through the stand-in, what its topics
// carried, and the same run executed directly on the cell.
struct PlayedRun {
  RosStandInRun record;
  Recorded topics;
  SimulatedRun direct;
  JointVector start;  // the robot before the run: the first nominal waypoint
  std::vector<double> arrival_s;
  std::vector<double> dwell_end_s;
};

void PlayRun(PlayedRun* out) {
  RosWorld& world = RosWorld::Get();
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  Scenario stop_and_go = world.scenario();
  stop_and_go.timing.profile = TimingProfile::kQuinticStopAndGo;
  StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(stop_and_go);
  ASSERT_TRUE(cell.ok()) << cell.status().ToString();
  const std::vector<JointVector>& nominal = (*cell)->nominal_waypoints();
  const std::vector<JointVector> targets(nominal.begin() + 1, nominal.begin() + 1 + kWaypoints);
  out->start = nominal.front();
  for (int k = 0; k < kWaypoints; ++k) {
    out->arrival_s.push_back((k + 1) * kMoveS + k * kDwellS);
    out->dwell_end_s.push_back((k + 1) * (kMoveS + kDwellS));
  }
  world.AnnounceRun(kRun);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  const int played = world.standin().runs_played();
  world.Send(Command(world.standin().joint_names(), targets));
  ASSERT_TRUE(WaitFor([&] { return world.standin().runs_played() > played; }));
  out->record = *world.standin().last_run();
  // Until a little after the last dwell.
  const int64_t end = out->record.start_ns + std::llround(out->dwell_end_s.back() * 1e9);
  ASSERT_TRUE(WaitFor([&] {
    const Recorded r = world.Snapshot();
    return !r.frames.empty() && r.frames.back().first > end + 100'000'000 &&
           r.joints.back().stamp_ns > end + 100'000'000;
  }));
  out->topics = world.Snapshot();
  StatusOr<SimulatedRun> direct = (*cell)->Execute(targets, kRun, RunRequest{.images = true});
  ASSERT_TRUE(direct.ok()) << direct.status().ToString();
  out->direct = std::move(direct).value();
}

class RosCellStandInRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { PlayRun(&Played()); }
  void SetUp() override {
    ASSERT_FALSE(Played().direct.waypoints.empty()) << "the run was not played";
  }

  // Where a stamp falls: the dwell k (k >= 0), the move towards waypoint k
  // (-(k + 1)), near a boundary or outside the run (nullopt). `fraction`
  // gets the position in a move, 0 to 1.
  static std::optional<int> Phase(int64_t stamp, double* fraction = nullptr) {
    const PlayedRun& p = Played();
    for (int k = 0; k < kWaypoints; ++k) {
      const int64_t begin =
          p.record.start_ns + std::llround((k == 0 ? 0.0 : p.dwell_end_s[k - 1]) * 1e9);
      const int64_t arrive = p.record.start_ns + std::llround(p.arrival_s[k] * 1e9);
      const int64_t leave = p.record.start_ns + std::llround(p.dwell_end_s[k] * 1e9);
      if (stamp > begin + kBoundaryNs && stamp < arrive - kBoundaryNs) {
        if (fraction != nullptr) {
          *fraction = static_cast<double>(stamp - begin) / static_cast<double>(arrive - begin);
        }
        return -(k + 1);
      }
      if (stamp > arrive + kBoundaryNs && stamp < leave - kBoundaryNs) {
        return k;
      }
    }
    return std::nullopt;
  }

  // The run, played once per process.
  static PlayedRun& Played() {
    static PlayedRun played;
    return played;
  }
};

TEST_F(RosCellStandInRun, TakesTheRunFromTheStateAndStartsWhenTheSimulationIsReady) {
  const RosStandInRun& r = Played().record;
  EXPECT_EQ(r.run, kRun);
  EXPECT_EQ(r.commanded.size(), static_cast<size_t>(kWaypoints));
  EXPECT_GE(r.start_ns, r.received_ns);
  // Between the trajectory and t0 the robot stands at the first nominal waypoint.
  int standing = 0;
  for (const ros_io::JointStateMessage& m : Played().topics.joints) {
    if (m.stamp_ns < r.start_ns) {
      ++standing;
      EXPECT_EQ(m.positions, Values(Played().start));
      EXPECT_EQ(m.velocities, std::vector<double>(m.positions.size(), 0.0));
    }
  }
  EXPECT_GT(standing, 0);
}

TEST_F(RosCellStandInRun, JointStatesDuringEachDwellAreTheCellsReportedJoints) {
  const std::vector<std::string>& names = RosWorld::Get().standin().joint_names();
  EXPECT_EQ(names, (std::vector<std::string>{"joint_1", "joint_2", "joint_3", "joint_4", "joint_5",
                                             "joint_6"}));
  std::vector<int> in_dwell(kWaypoints, 0);
  for (const ros_io::JointStateMessage& m : Played().topics.joints) {
    const std::optional<int> phase = Phase(m.stamp_ns);
    if (!phase || *phase < 0) {
      continue;
    }
    ++in_dwell[static_cast<size_t>(*phase)];
    EXPECT_EQ(m.names, names);
    EXPECT_EQ(m.positions,
              Values(Played().direct.waypoints[static_cast<size_t>(*phase)].measured_joints))
        << "dwell " << *phase;
    EXPECT_EQ(m.velocities, std::vector<double>(names.size(), 0.0)) << "dwell " << *phase;
  }
  for (int k = 0; k < kWaypoints; ++k) {
    EXPECT_GE(in_dwell[static_cast<size_t>(k)], 10) << "joint states in dwell " << k;  // 100 Hz
  }
}

TEST_F(RosCellStandInRun, JointStatesBetweenDwellsFollowTheCubicHermite) {
  int moving = 0;
  for (const ros_io::JointStateMessage& m : Played().topics.joints) {
    double s = 0.0;
    const std::optional<int> phase = Phase(m.stamp_ns, &s);
    if (!phase || *phase >= 0) {
      continue;
    }
    ++moving;
    const int k = -*phase - 1;
    const double duration = kMoveS;
    const JointVector& to = Played().direct.waypoints[static_cast<size_t>(k)].measured_joints;
    const JointVector& from =
        k == 0 ? Played().start
               : Played().direct.waypoints[static_cast<size_t>(k - 1)].measured_joints;
    for (Eigen::Index j = 0; j < to.size(); ++j) {
      const double delta = to[j] - from[j];
      EXPECT_NEAR(m.positions[static_cast<size_t>(j)],
                  from[j] + delta * (3 * s * s - 2 * s * s * s), kHermiteTolerance);
      EXPECT_NEAR(m.velocities[static_cast<size_t>(j)], delta * 6 * s * (1 - s) / duration,
                  1e-6);  // s from rounded stamps
    }
  }
  EXPECT_GE(moving, 3 * 10);
}

TEST_F(RosCellStandInRun, FramesDuringEachDwellAreTheRenderedImages) {
  std::vector<int> in_dwell(kWaypoints, 0);
  for (const auto& [stamp, frame] : Played().topics.frames) {
    const std::optional<int> phase = Phase(stamp);
    if (!phase || *phase < 0) {
      continue;
    }
    const cv::Mat& image = Played().direct.images[static_cast<size_t>(*phase)];
    ++in_dwell[static_cast<size_t>(*phase)];
    ASSERT_EQ(frame.size(), image.size());
    EXPECT_EQ(cv::countNonZero(frame != image), 0) << "dwell " << *phase;
  }
  for (int k = 0; k < kWaypoints; ++k) {
    EXPECT_GE(in_dwell[static_cast<size_t>(k)], 3) << "frames in dwell " << k;  // 30 Hz
  }
}

TEST_F(RosCellStandInRun, FramesWhileMovingAreNoWaypointImage) {
  int moving = 0;
  for (const auto& [stamp, frame] : Played().topics.frames) {
    double s = 0.0;
    const std::optional<int> phase = Phase(stamp, &s);
    if (!phase || *phase >= 0 || s < 0.2 || s > 0.8) {
      continue;
    }
    ++moving;
    for (const cv::Mat& image : Played().direct.images) {
      EXPECT_GT(cv::countNonZero(frame != image), kMinDifferentFraction * image.total())
          << "the frame at s = " << s << " of the move towards waypoint " << -*phase - 1;
    }
  }
  EXPECT_GE(moving, 3 * 3);
}

TEST_F(RosCellStandInRun, CameraInfoIsTheCameraModel) {
  StatusOr<CameraModel> camera = ReadCameraModel(RosWorld::Get().scenario().camera_file);
  ASSERT_TRUE(camera.ok());
  const ros_io::CameraInfoMessage& info = Played().topics.infos.back();
  EXPECT_EQ(info.width, 256U);
  EXPECT_EQ(info.height, 136U);
  EXPECT_EQ(info.distortion_model, "plumb_bob");
  EXPECT_EQ(info.d, std::vector<double>(5, 0.0));
  const std::array<double, 9> K = {camera->fx, 0, camera->cx, 0, camera->fy, camera->cy, 0, 0, 1};
  EXPECT_EQ(info.k, K);
  EXPECT_EQ(info.r, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  EXPECT_EQ(info.p, (std::array<double, 12>{camera->fx, 0, camera->cx, 0, 0, camera->fy, camera->cy,
                                            0, 0, 0, 1, 0}));
  // Each frame has its camera_info, with the same stamp (the last ones
  // may not have arrived, nor the first frames while subscribing).
  const Recorded& t = Played().topics;
  for (size_t i = 0; i + 1 < t.infos.size(); ++i) {
    if (t.infos[i].stamp_ns < t.frames.front().first) {
      continue;
    }
    const auto frame = std::find_if(t.frames.begin(), t.frames.end(),
                                    [&](const auto& f) { return f.first == t.infos[i].stamp_ns; });
    EXPECT_NE(frame, t.frames.end()) << "camera_info " << i;
  }
}

// Each bad trajectory: sent, ignored with a message on stderr, the robot
// standing where it was.
TEST(RosCellStandInBadTrajectories, AreIgnoredWithAMessageOnStderr) {
  RosWorld& world = RosWorld::Get();
  ASSERT_FALSE(HasFatalFailure());
  RosCellStandIn& standin = world.standin();
  const std::vector<std::string> names = standin.joint_names();
  const JointVector a = JointVector::Zero(6);
  JointVector b = a;
  b[0] = 0.1;
  JointVector far = a;
  far[0] = 10.0;  // rad, beyond joint 1's limit
  const auto command = [](std::vector<std::string> n, std::vector<rosbag_io::TrajectoryPoint> p) {
    return ros_io::JointTrajectoryMessage{0, std::move(n), std::move(p)};
  };
  std::vector<std::string> renamed = names;
  renamed[0] = "shoulder";
  const std::vector<std::string> five(names.begin(), names.end() - 1);
  const std::vector<double> five_values(5, 0.0);
  const std::vector<std::pair<ros_io::JointTrajectoryMessage, std::string>> cases = {
      {command(renamed, {Point(Values(a), 0.5), Point(Values(b), 1.0)}),
       "joint name 'shoulder' is not a joint of the rig [joint_1,"},
      {command(five, {Point(five_values, 0.5)}),
       "joint 'joint_6' of the rig is missing from the joint names"},
      {command(names, {Point(Values(a), 0.5), Point(Values(b), 0.5)}),
       "point 1: time_from_start 0.5 s is not after the previous point's 0.5 s"},
      {command(names, {Point(Values(a), 0.5), Point(Values(far), 1.0)}), "commanded waypoint 1: "},
      {command(names, {Point(Values(a), 0.5)}), "need at least 2 commanded waypoints, got 1"},
  };
  const int played = standin.runs_played();
  const std::vector<double> standing = world.Snapshot().joints.back().positions;
  for (const auto& [trajectory, expected] : cases) {
    const int received = standin.trajectories_received();
    const int rejected = standin.trajectories_rejected();
    ::testing::internal::CaptureStderr();
    world.Send(trajectory);
    const bool ignored = WaitFor([&] { return standin.trajectories_rejected() > rejected; });
    const std::string err = ::testing::internal::GetCapturedStderr();
    ASSERT_TRUE(ignored) << expected;
    EXPECT_EQ(standin.trajectories_received(), received + 1);
    EXPECT_THAT(standin.last_rejection(), HasSubstr(expected));
    EXPECT_THAT(err, HasSubstr("vilc_cell: error: trajectory"));
    EXPECT_THAT(err, HasSubstr(expected));
  }
  EXPECT_EQ(standin.runs_played(), played);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(world.Snapshot().joints.back().positions, standing);
}

}  // namespace
}  // namespace vilc
