// Compiled as C++17, a library of its own (ros_bag_io.h says why).
#include "vilc/drivers/ros_bag_io.h"

#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>
#include <trajectory_msgs/JointTrajectory.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <utility>

namespace vilc::rosbag_io {
namespace {

ros::Time TimeOf(int64_t stamp_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(stamp_ns));
  return t;
}

int64_t NanosOf(const ros::Time& t) { return static_cast<int64_t>(t.toNSec()); }

ros::Duration DurationOf(int64_t ns) {
  ros::Duration d;
  d.fromNSec(ns);
  return d;
}

std_msgs::Header HeaderOf(int64_t stamp_ns, const std::string& frame_id) {
  std_msgs::Header header;
  header.stamp = TimeOf(stamp_ns);
  header.frame_id = frame_id;
  return header;
}

geometry_msgs::Pose PoseOf(const PoseValues& v) {
  geometry_msgs::Pose p;
  p.position.x = v.position[0];
  p.position.y = v.position[1];
  p.position.z = v.position[2];
  p.orientation.x = v.orientation_xyzw[0];
  p.orientation.y = v.orientation_xyzw[1];
  p.orientation.z = v.orientation_xyzw[2];
  p.orientation.w = v.orientation_xyzw[3];
  return p;
}

PoseValues ValuesOf(const geometry_msgs::Pose& p) {
  PoseValues v;
  v.position = {p.position.x, p.position.y, p.position.z};
  v.orientation_xyzw = {p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w};
  return v;
}

::rosbag::CompressionType CompressionOf(Compression c) {
  switch (c) {
    case Compression::kLz4:
      return ::rosbag::compression::LZ4;
    case Compression::kBz2:
      return ::rosbag::compression::BZ2;
    case Compression::kNone:
      break;
  }
  return ::rosbag::compression::Uncompressed;
}

}  // namespace

struct BagWriter::Impl {
  ::rosbag::Bag bag;
  std::string error;

  template <typename F>
  void Guard(F&& write) {
    if (!error.empty()) {
      return;
    }
    try {
      write();
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
};

BagWriter::BagWriter() : impl_(std::make_unique<Impl>()) {}
BagWriter::~BagWriter() = default;

std::string BagWriter::Open(const std::string& path, Compression compression) {
  impl_->Guard([&] {
    impl_->bag.open(path, ::rosbag::bagmode::Write);
    impl_->bag.setCompression(CompressionOf(compression));
  });
  return impl_->error;
}

void BagWriter::WriteImage(const std::string& topic, const ImageMessage& m) {
  impl_->Guard([&] {
    sensor_msgs::Image msg;
    msg.header = HeaderOf(m.stamp_ns, m.frame_id);
    msg.width = m.width;
    msg.height = m.height;
    msg.step = m.step;
    msg.encoding = m.encoding;
    msg.is_bigendian = m.big_endian ? 1 : 0;
    msg.data = m.data;
    impl_->bag.write(topic, msg.header.stamp, msg);
  });
}

void BagWriter::WriteCameraInfo(const std::string& topic, const CameraInfoMessage& m) {
  impl_->Guard([&] {
    sensor_msgs::CameraInfo msg;
    msg.header = HeaderOf(m.stamp_ns, m.frame_id);
    msg.width = m.width;
    msg.height = m.height;
    msg.distortion_model = m.distortion_model;
    msg.D = m.d;
    std::copy(m.k.begin(), m.k.end(), msg.K.begin());
    std::copy(m.r.begin(), m.r.end(), msg.R.begin());
    std::copy(m.p.begin(), m.p.end(), msg.P.begin());
    impl_->bag.write(topic, msg.header.stamp, msg);
  });
}

void BagWriter::WriteJointState(const std::string& topic, const JointStateMessage& m) {
  impl_->Guard([&] {
    sensor_msgs::JointState msg;
    msg.header = HeaderOf(m.stamp_ns, "");
    msg.name = m.names;
    msg.position = m.positions;
    impl_->bag.write(topic, msg.header.stamp, msg);
  });
}

void BagWriter::WriteJointTrajectory(const std::string& topic, const JointTrajectoryMessage& m) {
  impl_->Guard([&] {
    trajectory_msgs::JointTrajectory msg;
    msg.header = HeaderOf(m.stamp_ns, "");
    msg.joint_names = m.names;
    for (const TrajectoryPoint& p : m.points) {
      trajectory_msgs::JointTrajectoryPoint point;
      point.positions = p.positions;
      point.time_from_start = DurationOf(p.time_from_start_ns);
      msg.points.push_back(point);
    }
    impl_->bag.write(topic, msg.header.stamp, msg);
  });
}

void BagWriter::WritePose(const std::string& topic, const PoseMessage& m) {
  impl_->Guard([&] {
    geometry_msgs::PoseStamped msg;
    msg.header = HeaderOf(m.stamp_ns, m.frame_id);
    msg.pose = PoseOf(m.pose);
    impl_->bag.write(topic, msg.header.stamp, msg);
  });
}

void BagWriter::WriteTf(const std::string& topic, const PoseMessage& m) {
  impl_->Guard([&] {
    geometry_msgs::TransformStamped t;
    t.header = HeaderOf(m.stamp_ns, m.frame_id);
    t.child_frame_id = m.child_frame_id;
    const geometry_msgs::Pose p = PoseOf(m.pose);
    t.transform.translation.x = p.position.x;
    t.transform.translation.y = p.position.y;
    t.transform.translation.z = p.position.z;
    t.transform.rotation = p.orientation;
    tf2_msgs::TFMessage msg;
    msg.transforms.push_back(t);
    impl_->bag.write(topic, t.header.stamp, msg);
  });
}

void BagWriter::WriteText(const std::string& topic, const TextMessage& m) {
  impl_->Guard([&] {
    std_msgs::String msg;
    msg.data = m.text;
    impl_->bag.write(topic, TimeOf(m.stamp_ns), msg);
  });
}

std::string BagWriter::Close() {
  try {
    impl_->bag.close();
  } catch (const std::exception& e) {
    if (impl_->error.empty()) {
      impl_->error = e.what();
    }
  }
  return impl_->error;
}

namespace {

ImageMessage FromRos(const sensor_msgs::Image& msg) {
  ImageMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.frame_id = msg.header.frame_id;
  m.width = msg.width;
  m.height = msg.height;
  m.step = msg.step;
  m.encoding = msg.encoding;
  m.big_endian = msg.is_bigendian != 0;
  m.data = msg.data;
  return m;
}

CameraInfoMessage FromRos(const sensor_msgs::CameraInfo& msg) {
  CameraInfoMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.frame_id = msg.header.frame_id;
  m.width = msg.width;
  m.height = msg.height;
  m.distortion_model = msg.distortion_model;
  m.d = msg.D;
  std::copy(msg.K.begin(), msg.K.end(), m.k.begin());
  std::copy(msg.R.begin(), msg.R.end(), m.r.begin());
  std::copy(msg.P.begin(), msg.P.end(), m.p.begin());
  return m;
}

JointStateMessage FromRos(const sensor_msgs::JointState& msg) {
  JointStateMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.names = msg.name;
  m.positions = msg.position;
  return m;
}

JointTrajectoryMessage FromRos(const trajectory_msgs::JointTrajectory& msg) {
  JointTrajectoryMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.names = msg.joint_names;
  for (const trajectory_msgs::JointTrajectoryPoint& p : msg.points) {
    m.points.push_back({p.positions, static_cast<int64_t>(p.time_from_start.toNSec())});
  }
  return m;
}

PoseMessage FromRos(const geometry_msgs::PoseStamped& msg) {
  PoseMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.frame_id = msg.header.frame_id;
  m.pose = ValuesOf(msg.pose);
  return m;
}

// The ROS type each kind of topic must have.
template <typename T>
std::string TypeName() {
  return ros::message_traits::DataType<T>::value();
}

// Reads one kind: every message of `topic`, converted; kWrongType when the
// topic has another type.
template <typename Ros, typename Out>
ReadResult ReadKind(const ::rosbag::Bag& bag, const std::string& topic,
                    const std::map<std::string, std::string>& types, std::vector<Out>* out) {
  if (topic.empty() || types.count(topic) == 0) {
    return {};
  }
  if (types.at(topic) != TypeName<Ros>()) {
    return {ReadFailure::kWrongType,
            "topic " + topic + " is " + types.at(topic) + ", not " + TypeName<Ros>()};
  }
  ::rosbag::View view(bag, ::rosbag::TopicQuery(topic));
  for (const ::rosbag::MessageInstance& m : view) {
    if (const auto msg = m.instantiate<Ros>()) {
      out->push_back(FromRos(*msg));
    }
  }
  return {};
}

ReadResult ReadTexts(const ::rosbag::Bag& bag, const std::vector<std::string>& topics,
                     const std::map<std::string, std::string>& types, BagContents* contents) {
  for (const std::string& topic : topics) {
    if (types.count(topic) == 0) {
      continue;
    }
    if (types.at(topic) != TypeName<std_msgs::String>()) {
      return {ReadFailure::kWrongType, "topic " + topic + " is " + types.at(topic) + ", not " +
                                           TypeName<std_msgs::String>()};
    }
    ::rosbag::View view(bag, ::rosbag::TopicQuery(topic));
    for (const ::rosbag::MessageInstance& m : view) {
      if (const auto msg = m.instantiate<std_msgs::String>()) {
        contents->texts.push_back({topic, TextMessage{NanosOf(m.getTime()), msg->data}});
      }
    }
  }
  return {};
}

ReadResult ReadAll(const ::rosbag::Bag& bag, const ReadRequest& request, BagContents* contents) {
  std::map<std::string, std::string> types;
  std::map<std::string, uint32_t> counts;
  ::rosbag::View all(bag);
  for (const ::rosbag::ConnectionInfo* c : all.getConnections()) {
    types[c->topic] = c->datatype;
  }
  for (const auto& [topic, type] : types) {
    ::rosbag::View one(bag, ::rosbag::TopicQuery(topic));
    contents->topics.push_back({topic, type, one.size()});
  }
  const ReadResult results[] = {
      ReadKind<sensor_msgs::Image>(bag, request.image_topic, types, &contents->images),
      ReadKind<sensor_msgs::CameraInfo>(bag, request.camera_info_topic, types,
                                        &contents->camera_infos),
      ReadKind<sensor_msgs::JointState>(bag, request.joint_topic, types, &contents->joint_states),
      ReadKind<trajectory_msgs::JointTrajectory>(bag, request.trajectory_topic, types,
                                                 &contents->trajectories),
      ReadKind<geometry_msgs::PoseStamped>(bag, request.pose_topic, types, &contents->poses),
      ReadTexts(bag, request.text_topics, types, contents),
  };
  for (const ReadResult& r : results) {
    if (r.failure != ReadFailure::kNone) {
      return r;
    }
  }
  return {};
}

// The index position the file header of a format 2.0 bag gives (its
// `index_pos` field, little endian), or -1 when the header cannot be read.
int64_t IndexPosition(const std::string& path) {
  constexpr size_t kHeaderBytes = 4096;  // the file header record is padded to 4096 bytes
  std::ifstream in(path, std::ios::binary);
  std::string head(kHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  const std::string field = "index_pos=";
  const size_t at = head.find(field);
  if (head.rfind("#ROSBAG V2.0\n", 0) != 0 || at == std::string::npos ||
      at + field.size() + sizeof(uint64_t) > head.size()) {
    return -1;
  }
  uint64_t pos = 0;
  for (size_t i = 0; i < sizeof(uint64_t); ++i) {
    pos |= static_cast<uint64_t>(static_cast<uint8_t>(head[at + field.size() + i])) << (8 * i);
  }
  return static_cast<int64_t>(pos);
}

int64_t FileSize(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  return in ? static_cast<int64_t>(in.tellg()) : -1;
}

}  // namespace

ReadResult ReadBag(const std::string& path, const ReadRequest& request, BagContents* contents) {
  ::rosbag::Bag bag;
  try {
    bag.open(path, ::rosbag::bagmode::Read);
  } catch (const ::rosbag::BagUnindexedException& e) {
    return {ReadFailure::kUnindexed, e.what()};
  } catch (const std::exception& e) {
    const int64_t index = IndexPosition(path);
    const int64_t size = FileSize(path);
    if (index > 0 && size >= 0 && index >= size) {
      return {ReadFailure::kTruncated, "its index should start at byte " + std::to_string(index) +
                                           " of " + std::to_string(size)};
    }
    return {ReadFailure::kOpen, e.what()};
  }
  try {
    return ReadAll(bag, request, contents);
  } catch (const std::exception& e) {
    return {ReadFailure::kCorrupt, e.what()};
  }
}

}  // namespace vilc::rosbag_io
