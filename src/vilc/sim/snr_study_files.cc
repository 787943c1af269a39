#include "vilc/sim/snr_study_files.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "vilc/camera/camera_io.h"
#include "vilc/sim/snr_study.h"
#include "vilc/util/file_io.h"
#include "vilc/util/process.h"

namespace vilc {

StatusOr<std::string> RunSnrStudyFiles(const SnrStudyRequest& request) {
  StatusOr<StudyPreset> preset = MakeStudyPreset(request.preset);
  if (!preset.ok()) {
    return preset.status();
  }
  preset.value().seed = request.seed;
  StatusOr<CameraModel> camera = ReadCameraModel(request.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  std::error_code ec;
  std::filesystem::create_directories(request.out, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", request.out, ec.message());
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<StudyResult> results = RunStudy(*preset, *camera);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string summary =
      StudySummary(*preset, results) + fmt::format("\nwall time: {:.1f} s\n", seconds);
  const std::filesystem::path dir(request.out);
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{"snr_study.csv", StudyCsv(results)},
        {"summary.txt", summary},
        {"plots.gp", StudyGnuplotScript(results)}}) {
    if (Status s = WriteFileAtomic((dir / name).string(), text); !s.ok()) {
      return s;
    }
  }
  return summary;
}

bool PlotSnrStudy(const std::string& dir) {
  // No shell: the directory is an argument, never part of a command line.
  const StatusOr<int> exit_code = RunProgram("gnuplot", {"plots.gp"}, dir,
                                             (std::filesystem::path(dir) / "gnuplot.log").string());
  return exit_code.ok() && *exit_code == 0;
}

}  // namespace vilc
