#pragma once

// The learning loop over an on-disk session as a small explicit state
// machine (thesis Fig. 3.7, docs/session.md):
//
//   reference: command -> execute and record -> build the map
//   run j >= 1: command u_j -> execute and record -> estimate every waypoint
//               (parallel) -> joint errors, update u_{j+1} (safety projection)
//               and metrics -> check the stop criteria
//
// Each step ends by marking itself complete in the run's status.yaml, after
// its files are written atomically. Step() does the first incomplete step;
// after an interruption at any moment, a new Experiment on the same session
// continues with the step that was running. The controller's memory is
// rebuilt by replaying the stored deviations of the completed runs through
// the same (deterministic) joint-error estimation and update, and every step
// uses what it reads back from disk, so a resumed session ends with exactly
// the files of an uninterrupted one.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "vilc/drivers/cell.h"
#include "vilc/drivers/driver.h"
#include "vilc/geometry/deviation.h"
#include "vilc/ilc/controller.h"
#include "vilc/ilc/drift_prediction.h"
#include "vilc/ilc/joint_error.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/odometry/image_pipeline.h"
#include "vilc/report/run_result.h"
#include "vilc/session/session.h"
#include "vilc/util/status.h"

namespace vilc {

enum class StepOutcome {
  kDone,         // learning has stopped (criteria met or run limit): nothing left
  kProgress,     // a step was completed
  kWaitingData,  // files driver: the run's images and joint log are not there yet
};

// One line of progress per completed step.
// What a progress line reports: a completed step of a run (the names of
// RunStep), or that the loop waits for a recording.
enum class ProgressStep { kCommanded, kExecuted, kMapped, kEstimated, kUpdated, kWaiting };
const char* ProgressStepName(ProgressStep step);  // "commanded", ..., "waiting"

struct Progress {
  int run = 0;
  int max_runs = 0;
  ProgressStep step = ProgressStep::kCommanded;
  std::string message;
};

class Experiment {
 public:
  // The drivers must outlive the object.
  static StatusOr<std::unique_ptr<Experiment>> Open(Session session, CellModel cell,
                                                    RobotDriver* robot, CameraDriver* camera);

  const Session& session() const { return session_; }
  const CellModel& cell() const { return cell_; }

  // The first incomplete step (see the top).
  StatusOr<StepOutcome> Step();
  // Steps until done (or until the data of a files-driven run is missing;
  // without `process_data`, files-driven steps stop before reading a run).
  StatusOr<StepOutcome> RunToEnd(const std::function<void(const Progress&)>& progress = {},
                                 bool process_data = true);

  // The run the next step belongs to (0 until the map exists).
  int next_run() const { return prepared_ ? next_run_ : 0; }
  // What the last completed step did.
  const Progress& last_progress() const { return last_progress_; }
  // The run the next step belongs to, preparing the learning (map,
  // controller, replay) first when the map exists: what next_run() says
  // once a step of that run has been made.
  StatusOr<int> UpcomingRun();

 private:
  Experiment(Session session, CellModel cell, RobotDriver* robot, CameraDriver* camera)
      : session_(std::move(session)), cell_(std::move(cell)), robot_(robot), camera_(camera) {}

  StatusOr<StepOutcome> StepReference(const RunStatus& status);
  StatusOr<StepOutcome> BuildMap();
  StatusOr<StepOutcome> Mark(int run, RunStep step, const std::string& stop_reason = "");
  // The drivers execute `command` (checked, and equal to the stored one) and
  // what they deliver is recorded; what the files drivers find in the run's
  // directory is checked instead.
  StatusOr<StepOutcome> ExecuteOrWait(int run, const std::vector<JointVector>& command);
  StatusOr<StepOutcome> ReadDroppedRecording(int run);
  StatusOr<StepOutcome> ExecuteAndRecord(int run, const std::vector<JointVector>& command);
  Status CheckImageSizes(int run, const std::vector<cv::Mat>& images) const;
  Status Prepare();  // map, reference views, controller, replay of completed runs
  StatusOr<StepOutcome> StepRun(int run, const RunStatus& status);
  std::vector<JointVector> Command() const;  // u_run
  Status Estimate(int run);
  // Joint errors from the stored deviations of `run` and the controller update.
  StatusOr<IlcUpdate> Learn(int run);
  StatusOr<StepOutcome> UpdateAndCheck(int run);
  StatusOr<report::RunResult> RunMetrics(int run, const IlcUpdate& update);
  Status EstimatedMetrics(int run, report::RunResult* result) const;
  Status TruthMetrics(int run, report::RunResult* result);
  // The acceleration above which a reference waypoint counts for the
  // dynamic ATE (thesis Table 4.7).
  double HighAcceleration() const;
  void Report(int run, ProgressStep step, const std::string& message);

  Session session_;
  CellModel cell_;
  RobotDriver* robot_;
  CameraDriver* camera_;
  // Prepared once the map exists.
  bool prepared_ = false;
  std::optional<FeatureMap> map_;
  std::vector<ReferenceView> views_;
  std::vector<JointVector> reference_joints_;  // q_gt: joints of the reference run
  std::vector<Pose> reference_cameras_;        // FK(q_gt) * T_F_C
  std::vector<Pose> reference_truth_;          // simulation: true reference camera poses
  std::vector<double> acceleration_;           // camera |a| per reference waypoint (m/s^2)
  std::optional<JointErrorEstimator> estimator_;
  std::optional<IlcController> controller_;
  std::optional<DriftPredictor> predictor_;  // with drift_prediction on
  bool stopped_ = false;
  int next_run_ = 1;
  bool process_data_ = true;
  std::vector<CameraDeviation> deviations_;  // of the last Learn()
  JointErrors errors_;                       // of the last Learn()
  std::vector<JointVector> run_joints_;      // joints reached in the last Learn()'s run
  Progress last_progress_;
};

}  // namespace vilc
