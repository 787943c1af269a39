#pragma once

// The simulated cell (sim/simulated_cell.h) as a robot and a camera driver.
//
// Both drivers of one cell share a SimulatedStage: the robot driver executes
// the run on the robot truth model and, when the simulated camera is
// attached, renders its images in the same pass (motion blur from the true
// motion during the exposure); the camera driver hands them out. A
// simulated camera paired with another robot driver (e.g. a controller
// stand-in of `vilc sim serve` that runs the same scenario) executes the
// same command on its own copy of the deterministic cell and renders what
// that cell's camera sees.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vilc/drivers/driver.h"
#include "vilc/sim/scenario.h"
#include "vilc/sim/simulated_cell.h"

namespace vilc {

// The simulated cell shared by a SimRobotDriver and a SimCameraDriver.
class SimulatedStage {
 public:
  static StatusOr<std::shared_ptr<SimulatedStage>> Create(const Scenario& scenario);

  const SimulatedCell& cell() const { return *cell_; }

  // Executes run `run`, rendering its images when `images`; they are kept
  // for TakeImages().
  StatusOr<SimulatedRun> Execute(const std::vector<JointVector>& commanded, int run, bool images);
  // The images rendered with run `run`, handed out once; empty if none.
  std::vector<cv::Mat> TakeImages(int run);
  // The image of waypoint `waypoint` of the last executed run, empty if none
  // was rendered.
  cv::Mat View(int waypoint) const;

  bool camera_attached = false;  // a SimCameraDriver uses this stage

 private:
  explicit SimulatedStage(std::unique_ptr<SimulatedCell> cell) : cell_(std::move(cell)) {}

  std::unique_ptr<SimulatedCell> cell_;
  std::vector<cv::Mat> images_;
  int images_run_ = -1;
};

// What the simulated camera sees at a waypoint, shown to a camera stand-in
// (e.g. a GigE Vision camera simulator serving the simulated views).
using ViewSink = std::function<void(int waypoint, const cv::Mat& view)>;

// Reports each waypoint as reached in order after the run has been simulated
// (the simulation is not paced in real time), showing its rendered view to
// the view sink first when there is one.
class SimRobotDriver : public RobotDriver {
 public:
  explicit SimRobotDriver(std::shared_ptr<SimulatedStage> stage) : stage_(std::move(stage)) {}

  std::string name() const override { return "sim"; }
  DriverState State() const override { return DriverState::Ready(); }
  StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) override;
  bool ReportsWaypoints() const override { return true; }
  // Renders the views of every run and shows each at its waypoint.
  void SetViewSink(ViewSink sink) { view_sink_ = std::move(sink); }

 private:
  std::shared_ptr<SimulatedStage> stage_;
  ViewSink view_sink_;
};

class SimCameraDriver : public CameraDriver {
 public:
  // Attaches itself to `stage`.
  explicit SimCameraDriver(std::shared_ptr<SimulatedStage> stage);

  std::string name() const override { return "sim"; }
  DriverState State() const override { return DriverState::Ready(); }
  StatusOr<std::optional<std::vector<cv::Mat>>> Collect(const RunPlan& plan,
                                                        const RobotMotion& motion) override;
  // The true camera poses of run `run` when this camera executed it on its
  // own copy of the cell (another robot driver ran the command).
  std::vector<StampedPose> TrueCameraPoses(int run) const override;

 private:
  std::shared_ptr<SimulatedStage> stage_;
  int truth_run_ = -1;
  std::vector<StampedPose> truth_;
};

// The motion the simulated robot reports for an executed run: the measured
// joints at each waypoint with their times, and the true camera poses.
RobotMotion MotionOf(const SimulatedRun& run);

}  // namespace vilc
