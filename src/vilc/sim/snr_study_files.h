#pragma once

// The SNR study of thesis 4.1.4 (snr_study.h) run into a directory (`vilc
// snr-study`): snr_study.csv, summary.txt (with the wall time) and plots.gp,
// a gnuplot script that draws the figures next to them.

#include <cstdint>
#include <string>

#include "vilc/util/status.h"

namespace vilc {

struct SnrStudyRequest {
  std::string preset = "quick";  // MakeStudyPreset: thesis, quick or efficiency
  std::string out;               // the directory, created when missing
  std::string camera;            // camera file
  uint64_t seed = 1;
};

// Runs the study, writes the three files and returns the summary.
StatusOr<std::string> RunSnrStudyFiles(const SnrStudyRequest& request);

// Runs gnuplot on plots.gp in `dir` (scripts/install-deps installs it);
// false when it failed or is not installed.
bool PlotSnrStudy(const std::string& dir);

}  // namespace vilc
