#pragma once

// Line plots drawn by gnuplot into SVG. The plots are described as data
// here; DrawPlots writes one gnuplot script and its data files into a fresh
// temporary directory, runs gnuplot there (`set terminal svg`) and returns
// the SVG documents. No plotting is done in this code.

#include <string>
#include <utility>
#include <vector>

#include "vilc/util/status.h"

namespace vilc::report {

struct Series {
  std::string title;                              // legend entry; empty for none
  std::vector<std::pair<double, double>> points;  // (x, y); non-finite y are dropped
  int color = 0;                                  // index into the report palette
  bool dashed = false;
  bool points_marked = false;  // draw a marker at each point as well
};

// A horizontal reference line (a threshold), drawn dotted in dark red.
struct HorizontalLine {
  double y = 0.0;
  std::string title;
};

struct Plot {
  std::string file;  // output name, e.g. "fig4_10_position.svg"
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_y = false;  // points with y <= 0 are dropped on a log axis
  std::vector<Series> series;
  std::vector<HorizontalLine> lines;
  // Legend-only entries explaining the line styles, e.g. {"estimated", false}, {"true", true}.
  std::vector<std::pair<std::string, bool>> style_keys;
};

struct DrawnPlot {
  std::string file;
  std::string svg;  // the complete SVG document written by gnuplot
};

// Runs `gnuplot` (an executable name looked up in PATH, or a path). Fails with
// a clear message if gnuplot is missing, exits with an error or writes no
// output; the temporary directory is removed in every case.
StatusOr<std::vector<DrawnPlot>> DrawPlots(const std::vector<Plot>& plots,
                                           const std::string& gnuplot);

// The gnuplot script and data files DrawPlots would run (file name -> contents);
// the script is "plots.gp". Exposed for tests.
std::vector<std::pair<std::string, std::string>> GnuplotFiles(const std::vector<Plot>& plots);

}  // namespace vilc::report
