#pragma once

// The on-disk session of one task (docs/design.md "The on-disk session",
// docs/session.md; thesis 3.3, where rosbags play this part):
//
//   SESSION/
//     session.yaml      the experiment configuration, resolved, and the session id
//     inputs/           the session's copies of camera, rig and trajectory
//                       (session_inputs.h)
//     reference/        run 0: commanded.csv, images/NNNN.png, joints.csv,
//                       camera_poses.tum, map/map.vmap, status.yaml
//     iter_0001/        run 1: commanded.csv (+ commanded.mod), images/, joints.csv,
//                       deviations.csv, update.csv, result.json, status.yaml
//     ...
//     report/           summary.json, report.html
//
// Every file is written to a temporary name and renamed (util/file_io.h),
// and a run's status.yaml lists the steps that are complete, so an
// interruption at any moment leaves complete files only and `vilc resume`
// knows where to continue. Each status.yaml carries the session id: a run
// directory copied from another session is refused.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vilc/geometry/deviation.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/session/experiment_config.h"
#include "vilc/util/file_io.h"
#include "vilc/util/status.h"

namespace vilc {

// The steps of a run, in order (thesis Fig. 3.7). Run 0, the reference run,
// has kCommanded, kExecuted and kMapped; runs >= 1 have the others.
enum class RunStep { kCommanded, kExecuted, kMapped, kEstimated, kUpdated };
const char* RunStepName(RunStep step);

struct RunStatus {
  std::string session_id;
  int run = 0;
  std::vector<RunStep> completed;
  bool stopped = false;     // the stop criteria ended learning after this run
  std::string stop_reason;  // "converged", "max_runs"
  // Why the last attempt to execute the run failed (a controller fault, a
  // lost link, a refused command); cleared when a step of it completes.
  std::string failure;

  bool Has(RunStep step) const;
};

// What a run recorded: per waypoint the measured joints, the time the
// waypoint was reached (the image time) and the image. The simulator also
// knows the true camera poses (for metrics only).
struct RunRecord {
  JointTable joints;  // with times
  std::vector<cv::Mat> images;
  std::vector<StampedPose> true_camera_poses;  // empty for a real cell
};

// How a session is opened: to work on it (one process at a time, holding
// SESSION/.vilc.lock), or to read it, e.g. for a report while it runs.
enum class SessionAccess { kWrite, kRead };

class Session {
 public:
  // A new session in `dir` (which must not exist or be empty): copies the
  // files the configuration names into inputs/ and writes session.yaml with
  // a new id, both staged and renamed onto `dir`. Invalid configurations,
  // files that cannot be read and rigs that do not load are refused before
  // anything is written (whether a camera or trajectory file parses is the
  // caller's check).
  static StatusOr<Session> Create(const std::string& dir, const ExperimentConfig& config);
  // An existing session: reads and validates session.yaml. kWrite takes the
  // session's lock (an error while another process works on it) and removes
  // what an interrupted writer left behind (the hidden temporary files and
  // staging directories of util/file_io.h). kRead leaves the directory as it
  // is; its write methods are a broken contract (they throw).
  static StatusOr<Session> Open(const std::string& dir,
                                SessionAccess access = SessionAccess::kWrite);

  const std::string& dir() const { return dir_; }
  const std::string& id() const { return id_; }
  const ExperimentConfig& config() const { return config_; }

  // SESSION/reference for run 0, SESSION/iter_NNNN for run >= 1.
  std::string RunDir(int run) const;
  std::string MapPath() const;  // SESSION/reference/map/map.vmap
  std::string ReportDir() const;
  // Runs >= 1 whose directory exists, in order.
  std::vector<int> ExistingRuns() const;

  // The status of a run: an empty status when the run has none yet; an error
  // when status.yaml is malformed or belongs to another session (naming it).
  StatusOr<RunStatus> ReadStatus(int run) const;
  // Marks `step` complete (atomically rewrites status.yaml).
  Status MarkComplete(int run, RunStep step, const std::string& stop_reason = "") const;
  // Records why executing run `run` failed (RunStatus::failure); its
  // completed steps are kept, so the run is executed again on resume.
  Status MarkFailed(int run, const std::string& reason) const;
  // Forgets the steps of `run` from `step` on (a step is being redone).
  Status ResetFrom(int run, RunStep step) const;

  // commanded.csv, and commanded.mod for the robot program (ABB RAPID; for
  // 6-joint robots only, since a jointtarget has six robot axes).
  Status WriteCommand(int run, const std::vector<JointVector>& command) const;
  StatusOr<std::vector<JointVector>> ReadCommand(int run, int joints) const;
  // Whether the command files of `run` hold `command`, the one computed and
  // checked against the limits: commanded.csv row for row and bit for bit
  // (17 digits), commanded.mod as WriteCommand writes it. An error names
  // the file that differs (edited, or from another session). What a robot
  // executes is the checked command, never a second read of the file.
  Status CheckCommand(int run, const std::vector<JointVector>& command) const;

  // images/ (written as a whole), joints.csv and, when known,
  // truth/camera_poses.tum: WriteImages, then WriteMotion.
  Status WriteRecord(int run, const RunRecord& record) const;
  // images/NNNN.png, replacing the directory as a whole.
  Status WriteImages(int run, const std::vector<cv::Mat>& images) const;
  // truth/camera_poses.tum (when known), then joints.csv.
  Status WriteMotion(int run, const JointTable& joints,
                     const std::vector<StampedPose>& true_camera_poses) const;
  // Reads what a run recorded and checks it against the command: one image
  // per waypoint (images/NNNN.png, any size check is the caller's), a
  // joints.csv with times and one row per waypoint. Errors name the file.
  StatusOr<RunRecord> ReadRecord(int run, int waypoints, int joints) const;

  // deviations.csv, one row per waypoint: the odometry status (the reason
  // for a fallback or a failure), usable, fallback, matches, inliers, t,
  // theta = Log(R) and the upper triangle of the [t; theta] covariance, 17
  // digits. Reading parses the statuses and gives R = Exp(theta): what the
  // ILC uses; errors name the file and row.
  Status WriteDeviations(int run, const std::vector<CameraDeviation>& deviations) const;
  StatusOr<std::vector<CameraDeviation>> ReadDeviations(int run, int waypoints) const;

 private:
  Session(std::string dir, std::string id, ExperimentConfig config,
          std::shared_ptr<DirectoryLock> lock)
      : dir_(std::move(dir)),
        id_(std::move(id)),
        config_(std::move(config)),
        lock_(std::move(lock)) {}
  std::string StatusPath(int run) const;
  void CheckWritable() const;
  Status WriteStatus(const RunStatus& status) const;

  std::string dir_;
  std::string id_;
  ExperimentConfig config_;
  std::shared_ptr<DirectoryLock> lock_;  // null when opened to read
};

// The parts of a run directory's recording (Session::ReadRecord): the joint
// log RUN_DIR/joints.csv with times and one row per waypoint, and the true
// camera poses when the simulator recorded them; the images
// RUN_DIR/images/NNNN.png as 8-bit grey. Errors name the file.
StatusOr<RunRecord> ReadRunMotion(const std::string& run_dir, int waypoints, int joints);
StatusOr<std::vector<cv::Mat>> ReadRunImages(const std::string& run_dir, int waypoints);

// ABB RAPID module with the waypoints as jointtargets (degrees), for a robot
// program that runs them with MoveAbsJ. Only for 6 joints (HasRapidModule).
bool HasRapidModule(const std::vector<JointVector>& command);
std::string FormatRapidModule(const std::vector<JointVector>& command, const std::string& name);

}  // namespace vilc
