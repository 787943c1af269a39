#pragma once

// A real cell driven by files (docs/session.md, "Using vilc with your
// robot"): vilc writes each run's command into the run's directory
// (commanded.csv, and commanded.mod for an ABB controller); a person or a
// cell program runs it and drops the recording there:
//
//   RUN_DIR/joints.csv      waypoint,time,q1..qn: the joints the controller
//                           reported when each waypoint was reached (rad, s)
//   RUN_DIR/images/NNNN.png the image taken at each waypoint
//
// Until the files are there the drivers answer "not yet" and the loop waits
// (`vilc session update` reads them once they are).

#include "vilc/drivers/driver.h"

namespace vilc {

class FilesRobotDriver : public RobotDriver {
 public:
  std::string name() const override { return "files"; }
  DriverState State() const override { return DriverState::Ready(); }
  // The joint log of the run; nullopt while RUN_DIR/joints.csv is missing.
  StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) override;
  bool RecordsInRunDir() const override { return true; }
};

class FilesCameraDriver : public CameraDriver {
 public:
  std::string name() const override { return "files"; }
  DriverState State() const override { return DriverState::Ready(); }
  // The run's images; nullopt while RUN_DIR/images/ is missing.
  StatusOr<std::optional<std::vector<cv::Mat>>> Collect(const RunPlan& plan,
                                                        const RobotMotion& motion) override;
  bool RecordsInRunDir() const override { return true; }
};

}  // namespace vilc
