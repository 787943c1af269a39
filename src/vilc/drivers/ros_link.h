#pragma once

// vilc's link to a ROS 1 graph (roscpp): the topics and services of the ROS
// drivers (ros_driver.h), the node (ros_node.h) and the simulated cell on
// topics (ros_standin.h). As ros_bag_io.h, this header uses standard types
// only and its .cc is the C++17 library vilc_ros_io: the rest of vilc never
// sees a ROS header.
//
// roscpp allows one node per process, initialised once: the first Connect()
// names it and fixes the master; later calls get the same link (and fail if
// they ask for another master). Callbacks run on the link's spinner threads
// (ros::AsyncSpinner); a handle (Subscription, Publisher, Service) ends its
// subscription or advertisement when destroyed. Stamps are ns since the Unix
// epoch; `received_ns` is the host clock (CLOCK_REALTIME) when a message
// arrived. Names may be relative or private ("~state"); a name ROS refuses
// gives a null handle, and LastError() says why.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "vilc/drivers/ros_bag_io.h"

namespace vilc::ros_io {

using rosbag_io::CameraInfoMessage;
using rosbag_io::ImageMessage;
using rosbag_io::JointStateMessage;
using rosbag_io::JointTrajectoryMessage;
using rosbag_io::PoseMessage;

struct LinkOptions {
  std::string node_name = "vilc";
  // http://HOST:PORT/; empty: the environment's ROS_MASTER_URI.
  std::string master_uri;
  // The address other nodes reach this one at (ROS_IP); empty: ROS_IP or
  // ROS_HOSTNAME from the environment, else the host name.
  std::string ip;
  double master_timeout_s = 5.0;  // how long Connect() waits for the master
};

// The kinds of message vilc publishes and subscribes to.
enum class MessageKind {
  kImage,       // sensor_msgs/Image
  kCameraInfo,  // sensor_msgs/CameraInfo
  kJointState,  // sensor_msgs/JointState
  kTrajectory,  // trajectory_msgs/JointTrajectory
  kPose,        // geometry_msgs/PoseStamped
  kTf,          // tf2_msgs/TFMessage (one transform per message)
  kText,        // std_msgs/String
};

class Subscription {
 public:
  virtual ~Subscription() = default;
  virtual int NumPublishers() const = 0;
};

class Publisher {
 public:
  virtual ~Publisher() = default;
  virtual MessageKind kind() const = 0;
  virtual int NumSubscribers() const = 0;
  // Each fails (false) when the message is not of the publisher's kind.
  virtual bool Publish(const ImageMessage& m) = 0;
  virtual bool Publish(const CameraInfoMessage& m) = 0;
  virtual bool Publish(const JointStateMessage& m) = 0;
  virtual bool Publish(const JointTrajectoryMessage& m) = 0;
  virtual bool Publish(const PoseMessage& m) = 0;  // kPose or kTf
  virtual bool Publish(const std::string& text) = 0;
};

class Service {
 public:
  virtual ~Service() = default;
};

// A std_srvs/Trigger answer.
struct TriggerAnswer {
  bool success = false;
  std::string message;
};

class Link {
 public:
  virtual ~Link() = default;

  // The process' link (see the top). Null with `error` set when the master
  // cannot be reached within the timeout or ROS refuses the options.
  static std::shared_ptr<Link> Connect(const LinkOptions& options, std::string* error);

  virtual std::string node_name() const = 0;  // fully resolved, e.g. /vilc
  virtual std::string master_uri() const = 0;
  virtual bool MasterReachable() const = 0;
  // A name resolved in the node's namespace ("~state" -> /vilc/state).
  virtual std::string Resolve(const std::string& name) const = 0;
  // Why the last Subscribe/Advertise gave null.
  virtual std::string LastError() const = 0;

  virtual std::unique_ptr<Subscription> SubscribeImages(
      const std::string& topic,
      std::function<void(ImageMessage, int64_t received_ns)> callback) = 0;
  virtual std::unique_ptr<Subscription> SubscribeCameraInfo(
      const std::string& topic,
      std::function<void(CameraInfoMessage, int64_t received_ns)> callback) = 0;
  virtual std::unique_ptr<Subscription> SubscribeJointStates(
      const std::string& topic,
      std::function<void(JointStateMessage, int64_t received_ns)> callback) = 0;
  virtual std::unique_ptr<Subscription> SubscribeTrajectories(
      const std::string& topic,
      std::function<void(JointTrajectoryMessage, int64_t received_ns)> callback) = 0;
  virtual std::unique_ptr<Subscription> SubscribePoses(
      const std::string& topic, std::function<void(PoseMessage, int64_t received_ns)> callback) = 0;
  virtual std::unique_ptr<Subscription> SubscribeText(
      const std::string& topic, std::function<void(std::string, int64_t received_ns)> callback) = 0;

  // `latch`: the last message goes to every later subscriber too.
  virtual std::unique_ptr<Publisher> Advertise(MessageKind kind, const std::string& topic,
                                               int queue_size, bool latch) = 0;

  // A std_srvs/Trigger service; the handler runs on a spinner thread.
  virtual std::unique_ptr<Service> AdvertiseTrigger(const std::string& name,
                                                    std::function<TriggerAnswer()> handler) = 0;
  // Calls a std_srvs/Trigger service; `error` set (and false returned) when
  // it does not exist within `timeout_s` or the call fails.
  virtual bool CallTrigger(const std::string& name, double timeout_s, TriggerAnswer* answer,
                           std::string* error) = 0;
};

}  // namespace vilc::ros_io
