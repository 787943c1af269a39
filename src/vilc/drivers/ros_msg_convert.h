#pragma once

// Conversions between the standard-typed messages of ros_bag_io.h and the
// generated ROS 1 message classes, for the two C++17 files that include ROS
// headers (ros_bag_io.cc: bags; ros_link.cc: topics and services). Nothing
// else includes this header.

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Header.h>
#include <trajectory_msgs/JointTrajectory.h>

#include <algorithm>
#include <cstdint>
#include <string>

#include "vilc/drivers/ros_bag_io.h"

namespace vilc::rosbag_io::convert {

inline ros::Time TimeOf(int64_t stamp_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(stamp_ns));
  return t;
}

inline int64_t NanosOf(const ros::Time& t) { return static_cast<int64_t>(t.toNSec()); }

inline ros::Duration DurationOf(int64_t ns) {
  ros::Duration d;
  d.fromNSec(ns);
  return d;
}

inline std_msgs::Header HeaderOf(int64_t stamp_ns, const std::string& frame_id) {
  std_msgs::Header header;
  header.stamp = TimeOf(stamp_ns);
  header.frame_id = frame_id;
  return header;
}

inline geometry_msgs::Pose PoseOf(const PoseValues& v) {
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

inline PoseValues ValuesOf(const geometry_msgs::Pose& p) {
  PoseValues v;
  v.position = {p.position.x, p.position.y, p.position.z};
  v.orientation_xyzw = {p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w};
  return v;
}

// ------------------------------------------------------------------ to ROS

inline sensor_msgs::Image ToRos(const ImageMessage& m) {
  sensor_msgs::Image msg;
  msg.header = HeaderOf(m.stamp_ns, m.frame_id);
  msg.width = m.width;
  msg.height = m.height;
  msg.step = m.step;
  msg.encoding = m.encoding;
  msg.is_bigendian = m.big_endian ? 1 : 0;
  msg.data = m.data;
  return msg;
}

inline sensor_msgs::CameraInfo ToRos(const CameraInfoMessage& m) {
  sensor_msgs::CameraInfo msg;
  msg.header = HeaderOf(m.stamp_ns, m.frame_id);
  msg.width = m.width;
  msg.height = m.height;
  msg.distortion_model = m.distortion_model;
  msg.D = m.d;
  std::copy(m.k.begin(), m.k.end(), msg.K.begin());
  std::copy(m.r.begin(), m.r.end(), msg.R.begin());
  std::copy(m.p.begin(), m.p.end(), msg.P.begin());
  return msg;
}

inline sensor_msgs::JointState ToRos(const JointStateMessage& m) {
  sensor_msgs::JointState msg;
  msg.header = HeaderOf(m.stamp_ns, "");
  msg.name = m.names;
  msg.position = m.positions;
  msg.velocity = m.velocities;
  return msg;
}

inline trajectory_msgs::JointTrajectory ToRos(const JointTrajectoryMessage& m) {
  trajectory_msgs::JointTrajectory msg;
  msg.header = HeaderOf(m.stamp_ns, "");
  msg.joint_names = m.names;
  for (const TrajectoryPoint& p : m.points) {
    trajectory_msgs::JointTrajectoryPoint point;
    point.positions = p.positions;
    point.velocities = p.velocities;
    point.time_from_start = DurationOf(p.time_from_start_ns);
    msg.points.push_back(point);
  }
  return msg;
}

inline geometry_msgs::PoseStamped ToRos(const PoseMessage& m) {
  geometry_msgs::PoseStamped msg;
  msg.header = HeaderOf(m.stamp_ns, m.frame_id);
  msg.pose = PoseOf(m.pose);
  return msg;
}

// One transform of /tf: frame_id the parent, child_frame_id the child.
inline geometry_msgs::TransformStamped TransformOf(const PoseMessage& m) {
  geometry_msgs::TransformStamped t;
  t.header = HeaderOf(m.stamp_ns, m.frame_id);
  t.child_frame_id = m.child_frame_id;
  const geometry_msgs::Pose p = PoseOf(m.pose);
  t.transform.translation.x = p.position.x;
  t.transform.translation.y = p.position.y;
  t.transform.translation.z = p.position.z;
  t.transform.rotation = p.orientation;
  return t;
}

// ---------------------------------------------------------------- from ROS

inline ImageMessage FromRos(const sensor_msgs::Image& msg) {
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

inline CameraInfoMessage FromRos(const sensor_msgs::CameraInfo& msg) {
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

inline JointStateMessage FromRos(const sensor_msgs::JointState& msg) {
  JointStateMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.names = msg.name;
  m.positions = msg.position;
  m.velocities = msg.velocity;
  return m;
}

inline JointTrajectoryMessage FromRos(const trajectory_msgs::JointTrajectory& msg) {
  JointTrajectoryMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.names = msg.joint_names;
  for (const trajectory_msgs::JointTrajectoryPoint& p : msg.points) {
    m.points.push_back(
        {p.positions, static_cast<int64_t>(p.time_from_start.toNSec()), p.velocities});
  }
  return m;
}

inline PoseMessage FromRos(const geometry_msgs::PoseStamped& msg) {
  PoseMessage m;
  m.stamp_ns = NanosOf(msg.header.stamp);
  m.frame_id = msg.header.frame_id;
  m.pose = ValuesOf(msg.pose);
  return m;
}

}  // namespace vilc::rosbag_io::convert
