#pragma once

// The session's own copies of the files an experiment reads: the camera, the
// rig (with the URDF and the hand-eye file it names) and the trajectory go to
// SESSION/inputs/ when the session is created. The reference map is made with
// that calibration, so a file edited later (a new hand-eye calibration, say)
// does not change a running session, and a session directory can be moved or
// archived as a whole:
//
//   SESSION/inputs/camera.yaml      the camera file, as it was
//   SESSION/inputs/rig.yaml         the rig, naming the copies below
//   SESSION/inputs/robot.urdf       the rig's URDF (not for a built-in robot)
//   SESSION/inputs/hand_eye.yaml    the rig's hand-eye file, when it names one
//   SESSION/inputs/trajectory.csv   the task's waypoints (the file's own extension)
//
// The sim driver's scenario is not copied, nor the files it names (its rig
// among them: the sim driver ignores `rig`); the presets are shipped with vilc.

#include <string>
#include <utility>
#include <vector>

#include "vilc/session/experiment_config.h"
#include "vilc/util/status.h"

namespace vilc {

struct SessionInputs {
  // The configuration to store: camera, rig and trajectory name the copies
  // relative to the session directory, and copied_from the originals.
  ExperimentConfig config;
  // The copies: name in SESSION/inputs/ and contents.
  std::vector<std::pair<std::string, std::string>> files;
};

// Reads the files `config` names. Nothing is written: a missing or
// unreadable file is an error naming it before any session exists.
StatusOr<SessionInputs> ReadSessionInputs(const ExperimentConfig& config);

// Writes the copies into DIR/inputs/ (Session::Create stages DIR and renames
// it onto the session directory).
Status WriteSessionInputs(const SessionInputs& inputs, const std::string& dir);

}  // namespace vilc
