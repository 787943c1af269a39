#pragma once

// The ROS 1 side of vilc's bags (drivers/ros_bag.h): writing and reading the
// few message types vilc uses with Debian's rosbag_storage and the generated
// message headers of ROS 1. Those headers do not compile as C++20 (their
// messages name std::allocator<void>::rebind), so ros_bag_io.cc is a C++17
// library of its own (vilc_rosbag_io), and this header, which C++20 files
// include, uses only standard types: the rest of vilc never sees a ROS header.
//
// Stamps are nanoseconds since the Unix epoch (ros::Time); every message is
// written with its header stamp as the bag time.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vilc::rosbag_io {

// x y z, qx qy qz qw (geometry_msgs/Pose, geometry_msgs/Transform).
struct PoseValues {
  std::array<double, 3> position{};
  std::array<double, 4> orientation_xyzw{0.0, 0.0, 0.0, 1.0};
};

struct ImageMessage {  // sensor_msgs/Image
  int64_t stamp_ns = 0;
  std::string frame_id;
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t step = 0;
  std::string encoding;
  bool big_endian = false;
  std::vector<uint8_t> data;
};

struct CameraInfoMessage {  // sensor_msgs/CameraInfo
  int64_t stamp_ns = 0;
  std::string frame_id;
  uint32_t width = 0;
  uint32_t height = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};
  std::array<double, 9> r{};
  std::array<double, 12> p{};
};

struct JointStateMessage {  // sensor_msgs/JointState (no efforts)
  int64_t stamp_ns = 0;
  std::vector<std::string> names;
  std::vector<double> positions;
  std::vector<double> velocities;  // empty when not reported
};

struct TrajectoryPoint {
  std::vector<double> positions;
  int64_t time_from_start_ns = 0;
  std::vector<double> velocities;  // empty: not given
};

struct JointTrajectoryMessage {  // trajectory_msgs/JointTrajectory
  int64_t stamp_ns = 0;
  std::vector<std::string> names;
  std::vector<TrajectoryPoint> points;
};

// geometry_msgs/PoseStamped (frame_id), or one transform of a
// tf2_msgs/TFMessage (frame_id = parent, child_frame_id = child).
struct PoseMessage {
  int64_t stamp_ns = 0;
  std::string frame_id;
  std::string child_frame_id;
  PoseValues pose;
};

struct TextMessage {  // std_msgs/String, stamped with its bag time
  int64_t stamp_ns = 0;
  std::string text;
};

enum class Compression { kNone, kLz4, kBz2 };

// One bag being written. Every Write records the first error (a rosbag
// exception's text); Close() returns it, empty when the bag is complete.
class BagWriter {
 public:
  BagWriter();
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  // Empty on success, else the reason.
  std::string Open(const std::string& path, Compression compression);
  void WriteImage(const std::string& topic, const ImageMessage& m);
  void WriteCameraInfo(const std::string& topic, const CameraInfoMessage& m);
  void WriteJointState(const std::string& topic, const JointStateMessage& m);
  void WriteJointTrajectory(const std::string& topic, const JointTrajectoryMessage& m);
  void WritePose(const std::string& topic, const PoseMessage& m);
  void WriteTf(const std::string& topic, const PoseMessage& m);
  void WriteText(const std::string& topic, const TextMessage& m);
  std::string Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TopicInfo {
  std::string topic;
  std::string type;  // e.g. sensor_msgs/Image
  uint32_t count = 0;
};

// The topics to read, by kind (an empty name: not read).
struct ReadRequest {
  std::string image_topic;
  std::string camera_info_topic;
  std::string joint_topic;
  std::string trajectory_topic;
  std::string pose_topic;
  std::vector<std::string> text_topics;
};

struct BagContents {
  std::vector<TopicInfo> topics;  // every topic of the bag, sorted by name
  std::vector<ImageMessage> images;
  std::vector<CameraInfoMessage> camera_infos;
  std::vector<JointStateMessage> joint_states;
  std::vector<JointTrajectoryMessage> trajectories;
  std::vector<PoseMessage> poses;
  std::vector<std::pair<std::string, TextMessage>> texts;  // topic, message
};

// The kind of a failure to read, for the caller's message.
// kTruncated: the file ends before the index its header points to.
enum class ReadFailure { kNone, kOpen, kUnindexed, kTruncated, kWrongType, kCorrupt };

struct ReadResult {
  ReadFailure failure = ReadFailure::kNone;
  std::string message;  // rosbag's text, or the topic and its type (kWrongType)
};

// Reads the requested topics, in bag time order. A requested topic with a
// type other than its kind's is kWrongType naming topic and type; a missing
// topic is no error here (the caller names it with the bag's topics).
ReadResult ReadBag(const std::string& path, const ReadRequest& request, BagContents* contents);

}  // namespace vilc::rosbag_io
