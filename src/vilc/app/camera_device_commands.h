#pragma once

// `vilc camera list | grab`: GenICam / GigE Vision cameras through aravis
// (drivers/aravis_camera.h): the cameras found, and N frames grabbed to PNG
// files with their ids, timestamps and the stream's figures.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

// Adds `list` and `grab` to the `camera` command RegisterCameraCommands made.
void RegisterCameraDeviceCommands(CLI::App& app, std::ostream& out, std::ostream& err,
                                  int* exit_code);

}  // namespace vilc
