#pragma once

// Sessions as ROS 1 bags (format 2.0, Debian's rosbag_storage; docs/bags.md):
// `vilc bag export` writes a session's runs into one bag that `rosbag info`,
// rqt_bag, Python rosbag and Foxglove read; `vilc bag import`
// (drivers/ros_bag_import.h) makes a files-driver session of a bag.
//
// The timeline: run 0 (the reference) starts at kBagEpochNs, and each run
// after the previous one's last waypoint plus kBagRunGapNs, so the runs lie
// one after another: a message of waypoint k of run r is stamped
// base(r) + t_k, t_k the time the run recorded for the waypoint (joints.csv;
// the waypoint's index in seconds when the run has no times). Per run:
//
//   topic                          type                             stamp, frame
//   /vilc/commanded_trajectory     trajectory_msgs/JointTrajectory  base(r); time_from_start t_k
//   /vilc/camera/image_raw         sensor_msgs/Image (mono8)        base(r) + t_k, camera
//   /vilc/camera/camera_info       sensor_msgs/CameraInfo           base(r) + t_k, camera
//   /joint_states                  sensor_msgs/JointState           base(r) + t_k (positions)
//   /vilc/true_camera_pose         geometry_msgs/PoseStamped        simulation: world_from_camera
//   /tf                            tf2_msgs/TFMessage               world -> camera (simulation)
//                                                                   camera -> camera_reference
//   /vilc/deviation                geometry_msgs/PoseStamped        runs >= 1, usable estimates:
//                                                                   T_Cj_Cgt in frame camera
//   /vilc/run_ate                  std_msgs/String (JSON)           runs >= 1 with result.json,
//                                                                   after the last waypoint
// and once, at kBagEpochNs, std_msgs/String messages with what an import
// needs besides the runs: /vilc/rig (the rig as one YAML, its hand-eye
// transform inline, its robot `irb120` or `robot.urdf`), /robot_description
// (that URDF, for a URDF robot) and /vilc/experiment_config (the session's
// configuration as session.yaml holds it, without the id).

#include <cstdint>
#include <string>

#include "vilc/session/session.h"
#include "vilc/util/status.h"

namespace vilc {

inline constexpr const char* kBagImageTopic = "/vilc/camera/image_raw";
inline constexpr const char* kBagCameraInfoTopic = "/vilc/camera/camera_info";
inline constexpr const char* kBagJointTopic = "/joint_states";
inline constexpr const char* kBagCommandedTopic = "/vilc/commanded_trajectory";
inline constexpr const char* kBagDeviationTopic = "/vilc/deviation";
inline constexpr const char* kBagTruePoseTopic = "/vilc/true_camera_pose";
inline constexpr const char* kBagTfTopic = "/tf";
inline constexpr const char* kBagRunAteTopic = "/vilc/run_ate";
inline constexpr const char* kBagRigTopic = "/vilc/rig";
inline constexpr const char* kBagRobotDescriptionTopic = "/robot_description";
inline constexpr const char* kBagConfigTopic = "/vilc/experiment_config";

inline constexpr const char* kWorldFrame = "world";
inline constexpr const char* kCameraFrame = "camera";
inline constexpr const char* kReferenceCameraFrame = "camera_reference";

// 2020-01-01T00:00:00Z: the start of run 0 on the bag's timeline.
inline constexpr int64_t kBagEpochNs = 1577836800LL * 1000000000LL;
// The pause between two runs on the timeline.
inline constexpr int64_t kBagRunGapNs = 5LL * 1000000000LL;

enum class BagCompression { kNone, kLz4, kBz2 };
// "none", "lz4", "bz2"; anything else is an error naming the valid ones.
StatusOr<BagCompression> ParseBagCompression(const std::string& name);

struct BagExportOptions {
  BagCompression compression = BagCompression::kLz4;
};

// What an export wrote.
struct BagExportSummary {
  int runs = 0;
  int images = 0;
  int deviations = 0;         // usable deviations written
  int failed_deviations = 0;  // failed estimates, not written
};

// The base time of each run on the bag's timeline (above): base(0) =
// kBagEpochNs, base(r + 1) = base(r) + last_time(r) + kBagRunGapNs, with
// `last_times` the last waypoint time of every run in seconds.
std::vector<int64_t> BagRunBases(const std::vector<double>& last_times);

// Every run of `session` whose recording is complete (status `executed`),
// in order, into `out_bag`: written to a temporary name next to it and
// renamed, so `out_bag` is a whole bag or untouched. Errors name the file.
StatusOr<BagExportSummary> ExportSessionBag(const Session& session, const std::string& out_bag,
                                            const BagExportOptions& options = {});

}  // namespace vilc
