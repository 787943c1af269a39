// Compiled as C++17, in the library vilc_ros_io (ros_link.h says why).
#include "vilc/drivers/ros_link.h"

#include <ros/ros.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include "vilc/drivers/ros_msg_convert.h"

namespace vilc::ros_io {
namespace {

using rosbag_io::convert::FromRos;
using rosbag_io::convert::ToRos;

std::string SecondsText(double s) {
  std::ostringstream text;
  text << s;
  return text.str();
}

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class RosSubscription final : public Subscription {
 public:
  explicit RosSubscription(const ros::Subscriber& sub) : sub_(sub) {}
  ~RosSubscription() override { sub_.shutdown(); }
  int NumPublishers() const override { return static_cast<int>(sub_.getNumPublishers()); }

 private:
  ros::Subscriber sub_;
};

class RosPublisher final : public Publisher {
 public:
  RosPublisher(const ros::Publisher& pub, MessageKind kind) : pub_(pub), kind_(kind) {}
  ~RosPublisher() override { pub_.shutdown(); }
  MessageKind kind() const override { return kind_; }
  int NumSubscribers() const override { return static_cast<int>(pub_.getNumSubscribers()); }

  bool Publish(const ImageMessage& m) override { return Send(MessageKind::kImage, ToRos(m)); }
  bool Publish(const CameraInfoMessage& m) override {
    return Send(MessageKind::kCameraInfo, ToRos(m));
  }
  bool Publish(const JointStateMessage& m) override {
    return Send(MessageKind::kJointState, ToRos(m));
  }
  bool Publish(const JointTrajectoryMessage& m) override {
    return Send(MessageKind::kTrajectory, ToRos(m));
  }
  bool Publish(const PoseMessage& m) override {
    if (kind_ == MessageKind::kTf) {
      tf2_msgs::TFMessage msg;
      msg.transforms.push_back(rosbag_io::convert::TransformOf(m));
      return Send(MessageKind::kTf, msg);
    }
    return Send(MessageKind::kPose, ToRos(m));
  }
  bool Publish(const std::string& text) override {
    std_msgs::String msg;
    msg.data = text;
    return Send(MessageKind::kText, msg);
  }

 private:
  template <typename M>
  bool Send(MessageKind kind, const M& msg) {
    if (kind != kind_) {
      return false;
    }
    pub_.publish(msg);
    return true;
  }

  ros::Publisher pub_;
  MessageKind kind_;
};

class RosService final : public Service {
 public:
  explicit RosService(const ros::ServiceServer& server) : server_(server) {}
  ~RosService() override { server_.shutdown(); }

 private:
  ros::ServiceServer server_;
};

class RosLink final : public Link {
 public:
  RosLink() : spinner_(2) { spinner_.start(); }

  // Stops the spinner threads, then the node: run at exit before roscpp's
  // own exit handler, which would otherwise tear the node down under
  // running spinner threads (boost::lock_error, now and then).
  void Shutdown() {
    spinner_.stop();
    ros::shutdown();
  }

  std::string node_name() const override { return ros::this_node::getName(); }
  std::string master_uri() const override { return ros::master::getURI(); }
  bool MasterReachable() const override { return ros::master::check(); }
  std::string Resolve(const std::string& name) const override { return ros::names::resolve(name); }

  std::unique_ptr<Subscription> SubscribeImages(
      const std::string& topic,
      std::function<void(ImageMessage, int64_t received_ns)> callback) override {
    return Subscribe<sensor_msgs::Image>(topic, 8, std::move(callback));
  }
  std::unique_ptr<Subscription> SubscribeCameraInfo(
      const std::string& topic,
      std::function<void(CameraInfoMessage, int64_t received_ns)> callback) override {
    return Subscribe<sensor_msgs::CameraInfo>(topic, 4, std::move(callback));
  }
  std::unique_ptr<Subscription> SubscribeJointStates(
      const std::string& topic,
      std::function<void(JointStateMessage, int64_t received_ns)> callback) override {
    return Subscribe<sensor_msgs::JointState>(topic, 100, std::move(callback));
  }
  std::unique_ptr<Subscription> SubscribeTrajectories(
      const std::string& topic,
      std::function<void(JointTrajectoryMessage, int64_t received_ns)> callback) override {
    return Subscribe<trajectory_msgs::JointTrajectory>(topic, 4, std::move(callback));
  }
  std::unique_ptr<Subscription> SubscribePoses(
      const std::string& topic,
      std::function<void(PoseMessage, int64_t received_ns)> callback) override {
    return Subscribe<geometry_msgs::PoseStamped>(topic, 100, std::move(callback));
  }
  std::unique_ptr<Subscription> SubscribeText(
      const std::string& topic,
      std::function<void(std::string, int64_t received_ns)> callback) override {
    return Guard<Subscription>([&] {
      ros::Subscriber sub = nh_.subscribe<std_msgs::String>(
          ros::names::resolve(topic), 10,
          [callback](const std_msgs::String::ConstPtr& msg) { callback(msg->data, NowNs()); },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      return std::make_unique<RosSubscription>(sub);
    });
  }

  std::unique_ptr<Publisher> Advertise(MessageKind kind, const std::string& topic, int queue_size,
                                       bool latch) override {
    return Guard<Publisher>([&] {
      return std::make_unique<RosPublisher>(
          AdvertiseKind(kind, ros::names::resolve(topic), static_cast<uint32_t>(queue_size), latch),
          kind);
    });
  }

  std::unique_ptr<Service> AdvertiseTrigger(const std::string& name,
                                            std::function<TriggerAnswer()> handler) override {
    return Guard<Service>([&] {
      ros::ServiceServer server =
          nh_.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
              ros::names::resolve(name),
              [handler](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
                const TriggerAnswer answer = handler();
                res.success = answer.success;
                res.message = answer.message;
                return true;
              });
      return std::make_unique<RosService>(server);
    });
  }

  bool CallTrigger(const std::string& name, double timeout_s, TriggerAnswer* answer,
                   std::string* error) override {
    if (!ros::service::waitForService(Resolve(name), ros::Duration(timeout_s))) {
      *error = "service " + name + " is not offered (waited " + SecondsText(timeout_s) + " s)";
      return false;
    }
    std_srvs::Trigger srv;
    if (!ros::service::call(Resolve(name), srv)) {
      *error = "the call of service " + name + " failed";
      return false;
    }
    answer->success = srv.response.success;
    answer->message = srv.response.message;
    return true;
  }

 private:
  template <typename M, typename Out>
  std::unique_ptr<Subscription> Subscribe(const std::string& topic, uint32_t queue,
                                          std::function<void(Out, int64_t)> callback) {
    return Guard<Subscription>([&] {
      ros::Subscriber sub = nh_.subscribe<M>(
          ros::names::resolve(topic), queue,
          [callback](const typename M::ConstPtr& msg) {
            const int64_t received = NowNs();
            callback(FromRos(*msg), received);
          },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      return std::make_unique<RosSubscription>(sub);
    });
  }

  ros::Publisher AdvertiseKind(MessageKind kind, const std::string& topic, uint32_t q, bool latch) {
    switch (kind) {
      case MessageKind::kImage:
        return nh_.advertise<sensor_msgs::Image>(topic, q, latch);
      case MessageKind::kCameraInfo:
        return nh_.advertise<sensor_msgs::CameraInfo>(topic, q, latch);
      case MessageKind::kJointState:
        return nh_.advertise<sensor_msgs::JointState>(topic, q, latch);
      case MessageKind::kTrajectory:
        return nh_.advertise<trajectory_msgs::JointTrajectory>(topic, q, latch);
      case MessageKind::kPose:
        return nh_.advertise<geometry_msgs::PoseStamped>(topic, q, latch);
      case MessageKind::kTf:
        return nh_.advertise<tf2_msgs::TFMessage>(topic, q, latch);
      case MessageKind::kText:
        break;
    }
    return nh_.advertise<std_msgs::String>(topic, q, latch);
  }

  // `make()`, or null with LastError() set when ROS refuses (a bad name).
  template <typename T, typename F>
  std::unique_ptr<T> Guard(F&& make) {
    try {
      return make();
    } catch (const ros::Exception& e) {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = e.what();
      return nullptr;
    }
  }

  std::string LastError() const override {
    const std::lock_guard<std::mutex> lock(error_mutex_);
    return error_;
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_;
  mutable std::mutex error_mutex_;
  std::string error_;
};

// Waits for the master for up to `timeout_s`.
bool WaitForMaster(double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ros::master::check()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

}  // namespace

std::shared_ptr<Link> Link::Connect(const LinkOptions& options, std::string* error) {
  // The process' one node; never destroyed: roscpp shuts itself down at exit.
  static std::mutex mutex;
  static std::shared_ptr<Link>* link = nullptr;
  static std::string connected_master;
  const std::lock_guard<std::mutex> lock(mutex);
  if (link != nullptr) {
    if (!options.master_uri.empty() && options.master_uri != connected_master) {
      *error = "this process is a ROS node of master " + connected_master + " already, not of " +
               options.master_uri;
      return nullptr;
    }
    return *link;
  }
  std::map<std::string, std::string> remappings;
  if (!options.master_uri.empty()) {
    remappings["__master"] = options.master_uri;
  }
  if (!options.ip.empty()) {
    remappings["__ip"] = options.ip;
  }
  try {
    ros::init(remappings, options.node_name, ros::init_options::NoSigintHandler);
  } catch (const std::exception& e) {
    *error = std::string("ROS refused the node: ") + e.what();
    return nullptr;
  }
  ros::master::setRetryTimeout(ros::WallDuration(options.master_timeout_s));
  if (!WaitForMaster(options.master_timeout_s)) {
    *error = "no ROS master answers at " + ros::master::getURI() + " (waited " +
             SecondsText(options.master_timeout_s) + " s; is roscore running, and is " +
             "ROS_MASTER_URI right?)";
    return nullptr;
  }
  connected_master = ros::master::getURI();
  link = new std::shared_ptr<Link>(std::make_shared<RosLink>());
  // Registered after roscpp's exit handler (ros::start, in the link's node
  // handle), so it runs first.
  std::atexit([] { static_cast<RosLink*>(link->get())->Shutdown(); });
  return *link;
}

}  // namespace vilc::ros_io
