#pragma once

// A files-driver session from a ROS 1 bag (docs/bags.md): `vilc bag import`.
//
// The bag gives per run (iteration) one image and one joint vector per
// waypoint, the camera model and, from a bag of `vilc bag export`, the rig,
// the configuration and the simulation's true camera poses. The runs:
//   - with commanded trajectories (BagImportOptions::commanded_topic), run r
//     is the time from the r-th trajectory's stamp to the next one's, and its
//     waypoints are the trajectory's points (the waypoints file's, when its
//     point count differs);
//   - without, the waypoints file gives every run's waypoints, and a new run
//     starts after a pause of at least run_gap_s: no joint message, or the
//     joints standing still (within `tolerance` of one position).
// Waypoint k of a run is reached at the joint sample nearest to it (in the
// largest joint difference) among the contiguous stretch of samples within
// `tolerance` of it, the first such stretch after waypoint k - 1 (where the
// robot rests at that nearest approach, the middle of the rest); its image
// is the one nearest in time, at most max_image_offset_s away. A waypoint
// that is not reached, or has no image, is an error listing every such
// waypoint: nothing is guessed. Joint names (joint states, trajectories) are
// matched to the rig's, or taken in order with a warning when they differ
// and their count is the rig's.
//
// Images are converted to 8-bit grey, each conversion a warning with its
// count: bayer_* demosaiced (OpenCV), mono16 scaled (v / 256), rgb8, bgr8,
// rgba8 and bgra8 to grey (OpenCV's weights); any other encoding is an error
// naming it.
//
// The session (session/session.h) is made with the files drivers from the
// camera_info (its first message), the rig (BagImportOptions::rig or the
// bag's /vilc/rig), the task (the waypoints file, or run 0's commanded
// trajectory) and, when the bag has one, the configuration's learning
// settings (/vilc/experiment_config); each run's recording is dropped into
// its run directory (images/, joints.csv with the times from the run's
// start, truth/camera_poses.tum when the bag has the true poses), and
// `vilc resume` maps, estimates and learns from them.

#include <string>
#include <vector>

#include "vilc/drivers/ros_bag.h"
#include "vilc/util/status.h"

namespace vilc {

// Joints within this of a waypoint (rad, or m for a prismatic joint) reach it.
inline constexpr double kDefaultWaypointTolerance = 0.01;
// A pause this long separates two runs (without commanded trajectories).
inline constexpr double kDefaultRunGapS = 2.0;
// An image further than this in time from the instant a waypoint was reached
// is not that waypoint's.
inline constexpr double kDefaultMaxImageOffsetS = 0.1;

struct BagImportOptions {
  std::string image_topic = kBagImageTopic;
  std::string joint_topic = kBagJointTopic;
  std::string camera_info_topic = kBagCameraInfoTopic;
  std::string commanded_topic = kBagCommandedTopic;
  std::string true_pose_topic = kBagTruePoseTopic;
  // The task's commanded waypoints (robot/joint_table.h); empty: run 0's
  // commanded trajectory in the bag.
  std::string waypoints;
  // The rig file; empty: the bag's /vilc/rig.
  std::string rig;
  double tolerance = kDefaultWaypointTolerance;
  double run_gap_s = kDefaultRunGapS;
  double max_image_offset_s = kDefaultMaxImageOffsetS;

  Status Validate() const;
};

struct BagImportSummary {
  int runs = 0;
  int waypoints = 0;                  // per run
  std::vector<std::string> warnings;  // conversions and name mappings, with counts
};

// Reads `bag` and writes the session into `out_session_dir` (new, as
// `vilc run --out`). Errors: a bag that does not open or is not indexed
// (truncated, or its recorder killed: `rosbag reindex` repairs it), a
// missing topic (naming it and listing the bag's topics), a topic of the
// wrong type, an unsupported encoding, unreached waypoints; no session is
// made then.
StatusOr<BagImportSummary> ImportBagSession(const std::string& bag, const BagImportOptions& options,
                                            const std::string& out_session_dir);

}  // namespace vilc
