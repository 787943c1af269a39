#include "vilc/report/plots.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "vilc/util/file_io.h"
#include "vilc/util/process.h"

namespace vilc::report {
namespace {

// Colour-blind-safe palette (Okabe-Ito), then a few more distinct colours.
constexpr std::array<const char*, 10> kPalette = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                  "#E69F00", "#56B4E9", "#000000", "#8C564B",
                                                  "#7F7F7F", "#BCBD22"};

// A gnuplot single-quoted string: '' stands for ', no other escapes; control characters become
// spaces. Titles are drawn `noenhanced`, so ^ _ @ { } are taken literally.
std::string Quote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string Color(int index) { return kPalette[static_cast<size_t>(index) % kPalette.size()]; }

// Series with at most this many points get a marker at each point (a line alone hides a single
// run and makes short trials hard to read).
constexpr int kMarkedUpTo = 30;

// A tick step of 1, 2 or 5 times a power of ten giving at most about 10 ticks over `range`;
// at least 1, since x is a run number.
double NiceStep(double range) {
  for (double power = 1.0;; power *= 10.0) {
    for (const double mantissa : {1.0, 2.0, 5.0}) {
      if (range / (mantissa * power) <= 10.0) {
        return mantissa * power;
      }
    }
  }
}

bool Keep(const Plot& plot, double y) { return std::isfinite(y) && (!plot.log_y || y > 0.0); }

// A fresh directory under the system temp dir, removed with its contents on destruction.
class ScratchDir {
 public:
  static StatusOr<std::unique_ptr<ScratchDir>> Create() {
    std::string path = (std::filesystem::temp_directory_path() / "vilc_report.XXXXXX").string();
    if (::mkdtemp(path.data()) == nullptr) {
      return IoError("cannot create a temporary directory for gnuplot: {}", std::strerror(errno));
    }
    return std::make_unique<ScratchDir>(path);
  }
  explicit ScratchDir(std::string path) : path_(std::move(path)) {}
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The last lines of gnuplot's output, for the error message.
std::string Tail(const std::string& text, size_t max_chars = 600) {
  return text.size() <= max_chars ? text : "..." + text.substr(text.size() - max_chars);
}

}  // namespace

std::vector<std::pair<std::string, std::string>> GnuplotFiles(const std::vector<Plot>& plots) {
  std::vector<std::pair<std::string, std::string>> files;
  std::ostringstream script;
  script << "# vilc report plots\n"
            "set terminal svg size 640,400 dynamic noenhanced font 'sans,12' linewidth 1.3\n"
            "set encoding utf8\n"
            "set grid lc rgb '#d0d0d0'\n"
            "set key outside right top Left reverse samplen 2.5 spacing 1.1 noenhanced\n"
            "set tics nomirror\n"
            "set border 3\n";
  int block = 0;
  for (const Plot& plot : plots) {
    script << fmt::format("\nset output {}\n", Quote(plot.file));
    script << fmt::format("set title {} noenhanced\n", Quote(plot.title));
    script << fmt::format("set xlabel {} noenhanced\nset ylabel {} noenhanced\n",
                          Quote(plot.x_label), Quote(plot.y_label));
    script << (plot.log_y ? "set logscale y\nset format y '%g'\n"
                          : "unset logscale y\nset format y '%g'\n");
    double x_min = INFINITY;
    double x_max = -INFINITY;
    std::vector<std::string> clauses;
    for (const Series& series : plot.series) {
      std::string rows;
      int kept = 0;
      for (const auto& [x, y] : series.points) {
        if (std::isfinite(x) && Keep(plot, y)) {
          ++kept;
          rows += fmt::format("{:.9g} {:.9g}\n", x, y);
          x_min = std::min(x_min, x);
          x_max = std::max(x_max, x);
        }
      }
      if (rows.empty()) {
        continue;
      }
      const std::string data = fmt::format("d{}.dat", block++);
      files.emplace_back(data, rows);
      clauses.push_back(fmt::format(
          "{} using 1:2 with {} lc rgb '{}' dt {} lw 1.5 {}", Quote(data),
          series.points_marked || kept <= kMarkedUpTo ? "linespoints pt 7 ps 0.5" : "lines",
          Color(series.color), series.dashed ? "(6,4)" : "1",
          series.title.empty() ? "notitle" : "title " + Quote(series.title)));
    }
    for (const HorizontalLine& line : plot.lines) {
      clauses.push_back(fmt::format("{:.9g} with lines lc rgb '#8B0000' dt (2,3) lw 1.5 title {}",
                                    line.y, Quote(line.title)));
    }
    for (const auto& [title, dashed] : plot.style_keys) {
      clauses.push_back(fmt::format("keyentry with lines lc rgb '#404040' dt {} lw 1.5 title {}",
                                    dashed ? "(6,4)" : "1", Quote(title)));
    }
    if (x_min < x_max) {
      script << fmt::format("set xrange [{:.9g}:{:.9g}]\nset xtics {:.9g}\n", x_min, x_max,
                            NiceStep(x_max - x_min));
    } else if (x_min == x_max) {  // a single run
      script << fmt::format("set xrange [{:.9g}:{:.9g}]\nset xtics 1\n", x_min - 0.5, x_max + 0.5);
    } else {
      script << "set xrange [0:1]\nset xtics autofreq\n";
    }
    if (clauses.empty()) {
      clauses.push_back("keyentry title 'no data'");
    }
    script << "plot ";
    for (size_t i = 0; i < clauses.size(); ++i) {
      script << (i == 0 ? "" : ", \\\n     ") << clauses[i];
    }
    script << "\nunset output\n";
  }
  files.emplace_back("plots.gp", script.str());
  return files;
}

StatusOr<std::vector<DrawnPlot>> DrawPlots(const std::vector<Plot>& plots,
                                           const std::string& gnuplot) {
  const StatusOr<std::unique_ptr<ScratchDir>> scratch = ScratchDir::Create();
  if (!scratch.ok()) {
    return scratch.status();
  }
  const std::string& dir = (*scratch)->path();
  for (const auto& [name, contents] : GnuplotFiles(plots)) {
    Status written = WriteFileAtomic(fmt::format("{}/{}", dir, name), contents);
    if (!written.ok()) {
      return written;
    }
  }
  const StatusOr<int> exit_code = RunProgram(gnuplot, {"plots.gp"}, dir, dir + "/gnuplot.log");
  if (!exit_code.ok()) {
    return Status(exit_code.status().code(),
                  fmt::format("gnuplot: {} (install gnuplot-nox, see scripts/install-deps, or set "
                              "ReportOptions::gnuplot)",
                              exit_code.status().message()));
  }
  const StatusOr<std::string> log = ReadTextFile(dir + "/gnuplot.log");
  if (*exit_code != 0) {
    return IoError("gnuplot '{}' failed (exit code {}): {}", gnuplot, *exit_code,
                   Tail(log.ok() ? *log : std::string("(no output)")));
  }
  std::vector<DrawnPlot> drawn;
  for (const Plot& plot : plots) {
    StatusOr<std::string> svg = ReadTextFile(fmt::format("{}/{}", dir, plot.file));
    if (!svg.ok() || svg->find("<svg") == std::string::npos) {
      return IoError("gnuplot '{}' wrote no SVG '{}': {}", gnuplot, plot.file,
                     Tail(log.ok() ? *log : std::string("(no output)")));
    }
    drawn.push_back({plot.file, std::move(svg).value()});
  }
  return drawn;
}

}  // namespace vilc::report
