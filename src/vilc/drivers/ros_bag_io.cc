// Compiled as C++17, a library of its own (ros_bag_io.h says why).
#include "vilc/drivers/ros_bag_io.h"

#include "vilc/drivers/ros_msg_convert.h"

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

using convert::FromRos;
using convert::NanosOf;
using convert::TimeOf;
using convert::ToRos;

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
  impl_->Guard([&] { impl_->bag.write(topic, TimeOf(m.stamp_ns), ToRos(m)); });
}

void BagWriter::WriteCameraInfo(const std::string& topic, const CameraInfoMessage& m) {
  impl_->Guard([&] { impl_->bag.write(topic, TimeOf(m.stamp_ns), ToRos(m)); });
}

void BagWriter::WriteJointState(const std::string& topic, const JointStateMessage& m) {
  impl_->Guard([&] { impl_->bag.write(topic, TimeOf(m.stamp_ns), ToRos(m)); });
}

void BagWriter::WriteJointTrajectory(const std::string& topic, const JointTrajectoryMessage& m) {
  impl_->Guard([&] { impl_->bag.write(topic, TimeOf(m.stamp_ns), ToRos(m)); });
}

void BagWriter::WritePose(const std::string& topic, const PoseMessage& m) {
  impl_->Guard([&] { impl_->bag.write(topic, TimeOf(m.stamp_ns), ToRos(m)); });
}

void BagWriter::WriteTf(const std::string& topic, const PoseMessage& m) {
  impl_->Guard([&] {
    tf2_msgs::TFMessage msg;
    msg.transforms.push_back(convert::TransformOf(m));
    impl_->bag.write(topic, TimeOf(m.stamp_ns), msg);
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
