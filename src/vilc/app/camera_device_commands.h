#pragma once

// `vilc camera list | grab`: GenICam / GigE Vision cameras through aravis
// (drivers/aravis_camera.h): the cameras found, and N frames grabbed to PNG
// files with their ids, timestamps and the stream's figures.

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

#include "vilc/drivers/camera_grab.h"
#include "vilc/util/status.h"

namespace vilc {

// What `vilc camera grab --json` prints: the camera, the format, every frame
// and the stream's figures, 2-space indented; an error naming the figure
// when one is not a finite number (JSON has none).
StatusOr<std::string> GrabReportJson(const GrabReport& report);

// Adds `list` and `grab` to the `camera` command RegisterCameraCommands made.
void RegisterCameraDeviceCommands(CLI::App& app, std::ostream& out, std::ostream& err,
                                  int* exit_code);

}  // namespace vilc
