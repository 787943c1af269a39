#include "vilc/report/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "vilc/report/plots.h"
#include "vilc/report/summary.h"
#include "vilc/report/thesis_reference.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"

namespace vilc::report {
namespace {

// Thresholds of the thesis' convergence analysis (Table 4.6, Fig. 4.10).
constexpr double kPositionThresholdMm = 3.0;
constexpr double kRotationThresholdMrad = 4.0;
// Half width of the thesis' sliding convergence window (Table 4.6: +-5 iterations).
constexpr int kConvergenceHalfWindow = 5;
constexpr const char* kMissing = "&ndash;";

// ---- formatting -------------------------------------------------------------------------------

std::string Fixed(double value, int digits) { return fmt::format("{:.{}f}", value, digits); }
std::string Mm(double meters) { return Fixed(1e3 * meters, 3); }
std::string Mrad(double radians) { return Fixed(1e3 * radians, 3); }
std::string Pm(const std::string& mean, const std::string& std) {
  return fmt::format("{} &plusmn; {}", mean, std);
}
std::string Pm(const thesis::PlusMinus& value, int digits) {
  return Pm(Fixed(value.mean, digits), Fixed(value.std, digits));
}
std::string OrMissing(const std::optional<double>& value, int digits) {
  return value ? Fixed(*value, digits) : kMissing;
}
std::string RunOrMissing(const std::optional<int>& run) {
  return run ? std::to_string(*run) : std::string("not reached");
}
std::string Percent(double speed) { return fmt::format("{:.0f}%", 100.0 * speed); }

// ---- HTML building blocks ---------------------------------------------------------------------

class Table {
 public:
  // `header` cells are HTML (already escaped); `group` is an optional first header row of
  // (label, column span) pairs.
  explicit Table(std::vector<std::string> header,
                 std::vector<std::pair<std::string, int>> group = {}, int text_columns = 1)
      : header_(std::move(header)), group_(std::move(group)), text_columns_(text_columns) {}
  void Row(std::vector<std::string> cells, const std::string& css_class = "") {
    rows_.emplace_back(std::move(cells), css_class);
  }
  std::string Html(const std::string& caption) const {
    std::ostringstream out;
    out << "<div class=\"scroll\"><table>\n<caption>" << caption << "</caption>\n<thead>\n";
    if (!group_.empty()) {
      out << "<tr>";
      for (const auto& [label, span] : group_) {
        out << fmt::format("<th colspan=\"{}\">{}</th>", span, label);
      }
      out << "</tr>\n";
    }
    out << "<tr>";
    for (const std::string& cell : header_) {
      out << "<th>" << cell << "</th>";
    }
    out << "</tr>\n</thead>\n<tbody>\n";
    for (const auto& [cells, css_class] : rows_) {
      out << (css_class.empty() ? "<tr>" : fmt::format("<tr class=\"{}\">", css_class));
      for (size_t i = 0; i < cells.size(); ++i) {
        // Text columns (trial, law) are left-aligned, numbers right-aligned.
        out << (static_cast<int>(i) < text_columns_ ? "<td class=\"text\">" : "<td>") << cells[i]
            << "</td>";
      }
      out << "</tr>\n";
    }
    out << "</tbody>\n</table></div>\n";
    return out.str();
  }

 private:
  std::vector<std::string> header_;
  std::vector<std::pair<std::string, int>> group_;
  std::vector<std::pair<std::vector<std::string>, std::string>> rows_;
  int text_columns_;
};

std::string Note(const std::string& html) { return "<p class=\"note\">" + html + "</p>\n"; }

// gnuplot's standalone SVG made fit for inlining in HTML: no XML prolog, no namespace
// declarations (HTML needs none, and the page keeps no URL), and ids prefixed per plot so that
// the gnuplot-internal ids (gpPt0, gnuplot_canvas, ...) of different plots do not collide.
std::string InlineSvg(const std::string& svg, const std::string& prefix) {
  const size_t start = svg.find("<svg");
  std::string out = svg.substr(start == std::string::npos ? 0 : start);
  // Drop xmlns="..." and xmlns:xlink="..." from the start tag (gnuplot writes them with double
  // quotes, one per line).
  size_t tag_end = out.find('>');
  for (size_t pos = out.find("xmlns"); pos != std::string::npos && pos < tag_end;
       pos = out.find("xmlns", pos)) {
    const size_t open_quote = out.find('"', pos);
    const size_t close_quote =
        open_quote == std::string::npos ? open_quote : out.find('"', open_quote + 1);
    if (close_quote == std::string::npos || close_quote > tag_end) {
      break;
    }
    out.erase(pos, close_quote + 1 - pos);
    tag_end = out.find('>');
  }
  const std::vector<std::pair<std::string, std::string>> replacements = {
      {"id='", "id='" + prefix},
      {"id=\"", "id=\"" + prefix},
      {"href='#", "href='#" + prefix},
      {"href=\"#", "href=\"#" + prefix},
      {"url(#", "url(#" + prefix}};
  for (const auto& [from, to] : replacements) {
    for (size_t pos = out.find(from); pos != std::string::npos;
         pos = out.find(from, pos + to.size())) {
      out.replace(pos, from.size(), to);
    }
  }
  return out;
}

// ---- the page's sections ----------------------------------------------------------------------

struct Figure {
  std::string id;
  std::string heading;
  std::string intro;         // HTML
  std::vector<Plot> plots;   // drawn side by side
  std::string missing_note;  // HTML shown instead when `plots` is empty
};

std::vector<std::pair<double, double>> Points(
    const Trial& trial, const std::function<std::optional<double>(const Run&)>& value) {
  std::vector<std::pair<double, double>> points;
  for (const Run& run : trial.runs) {
    if (const std::optional<double> y = value(run)) {
      points.emplace_back(run.run, *y);
    }
  }
  return points;
}

const std::vector<std::pair<std::string, bool>> kEstimatedTrueKeys = {{"estimated", false},
                                                                      {"true", true}};

// Fig. 4.10: ATE against run, every trial; estimated solid, true dashed; log y.
Figure AteFigure(const Summary& summary) {
  Figure figure{"ate",
                "ATE against run (thesis Fig. 4.10)",
                "Absolute trajectory error of each run's camera poses against the reference run: "
                "estimated by visual odometry (solid) and from the simulation truth (dashed), one "
                "colour per trial. Dotted: the thesis' convergence thresholds 3 mm / 4 mrad.",
                {},
                ""};
  for (const bool position : {true, false}) {
    Plot plot{
        position ? "fig4_10_position.svg" : "fig4_10_rotation.svg",
        position ? "Position ATE" : "Rotation ATE",
        "run",
        position ? "ATE position [mm]" : "ATE rotation [mrad]",
        true,
        {},
        {{position ? kPositionThresholdMm : kRotationThresholdMrad, position ? "3 mm" : "4 mrad"}},
        kEstimatedTrueKeys};
    for (size_t i = 0; i < summary.trials.size(); ++i) {
      const Trial& trial = summary.trials[i];
      for (const bool truth : {false, true}) {
        plot.series.push_back({truth ? "" : trial.name,
                               Points(trial,
                                      [&](const Run& run) -> std::optional<double> {
                                        if (truth && !run.ate_true) {
                                          return std::nullopt;
                                        }
                                        const Ate& ate = truth ? *run.ate_true : run.ate_estimated;
                                        return 1e3 * (position ? ate.position_m : ate.rotation_rad);
                                      }),
                               static_cast<int>(i), truth, false});
      }
    }
    figure.plots.push_back(std::move(plot));
  }
  return figure;
}

// The trials shown in Fig. 4.11: all if there are at most four, else per law the slowest and the
// fastest (the thesis shows 10 % and 40 %).
std::vector<size_t> JointTrials(const Summary& summary) {
  std::vector<size_t> chosen;
  if (summary.trials.size() <= 4) {
    for (size_t i = 0; i < summary.trials.size(); ++i) {
      chosen.push_back(i);
    }
    return chosen;
  }
  std::map<std::string, std::pair<size_t, size_t>> by_law;  // law -> (slowest, fastest)
  for (size_t i = 0; i < summary.trials.size(); ++i) {
    const Trial& trial = summary.trials[i];
    auto [it, inserted] = by_law.emplace(trial.law, std::make_pair(i, i));
    if (!inserted) {
      if (trial.speed < summary.trials[it->second.first].speed) {
        it->second.first = i;
      }
      if (trial.speed > summary.trials[it->second.second].speed) {
        it->second.second = i;
      }
    }
  }
  std::set<size_t> unique;
  for (const auto& [law, pair] : by_law) {
    unique.insert(pair.first);
    unique.insert(pair.second);
  }
  return {unique.begin(), unique.end()};
}

// Fig. 4.11: signed mean joint error over the waypoints, per run, six joints.
Figure JointFigure(const Summary& summary) {
  Figure figure{
      "joints",
      "Per-joint mean error against run (thesis Fig. 4.11)",
      "Signed mean over the waypoints of the joint error e = q&#770; &minus; q<sub>gt</sub> "
      "that the update uses, in mrad: estimated (solid) and, where recorded, from the "
      "simulation truth (dashed); one colour per joint.",
      {},
      "The summary has no per-joint errors (joint_error_mean_estimated)."};
  for (const size_t index : JointTrials(summary)) {
    const Trial& trial = summary.trials[index];
    Plot plot{fmt::format("fig4_11_joints_trial{}.svg", index + 1),
              "Mean joint error, " + trial.name,
              "run",
              "mean joint error [mrad]",
              false,
              {},
              {},
              {}};
    bool any_truth = false;
    for (int joint = 0; joint < 6; ++joint) {
      for (const bool truth : {false, true}) {
        Series series{truth ? "" : fmt::format("joint {}", joint + 1),
                      Points(trial,
                             [&](const Run& run) -> std::optional<double> {
                               const auto& errors = truth ? run.joint_error_mean_true
                                                          : run.joint_error_mean_estimated;
                               if (!errors) {
                                 return std::nullopt;
                               }
                               return 1e3 * (*errors)[static_cast<size_t>(joint)];
                             }),
                      joint, truth, false};
        any_truth = any_truth || (truth && !series.points.empty());
        plot.series.push_back(std::move(series));
      }
    }
    const bool any = std::any_of(plot.series.begin(), plot.series.end(),
                                 [](const Series& s) { return !s.points.empty(); });
    if (!any) {
      continue;
    }
    if (any_truth) {
      plot.style_keys = kEstimatedTrueKeys;
    }
    figure.plots.push_back(std::move(plot));
  }
  return figure;
}

// Fig. 4.12: dynamic ATE (high-acceleration waypoints) against run, if recorded.
Figure DynamicFigure(const Summary& summary) {
  Figure figure{
      "dynamic",
      "Dynamic ATE against run (thesis Fig. 4.12)",
      "ATE over the high-acceleration waypoints only: estimated (solid) and true "
      "(dashed), one colour per trial.",
      {},
      "The summary has no dynamic ATE per run (dynamic_ate_estimated / dynamic_ate_true)."};
  for (const bool position : {true, false}) {
    Plot plot{position ? "fig4_12_position.svg" : "fig4_12_rotation.svg",
              position ? "Dynamic position ATE" : "Dynamic rotation ATE",
              "run",
              position ? "dynamic ATE position [mm]" : "dynamic ATE rotation [mrad]",
              true,
              {},
              {},
              kEstimatedTrueKeys};
    bool any = false;
    for (size_t i = 0; i < summary.trials.size(); ++i) {
      const Trial& trial = summary.trials[i];
      for (const bool truth : {false, true}) {
        Series series{truth ? "" : trial.name,
                      Points(trial,
                             [&](const Run& run) -> std::optional<double> {
                               const auto& ate =
                                   truth ? run.dynamic_ate_true : run.dynamic_ate_estimated;
                               if (!ate) {
                                 return std::nullopt;
                               }
                               return 1e3 * (position ? ate->position_m : ate->rotation_rad);
                             }),
                      static_cast<int>(i), truth, false};
        any = any || !series.points.empty();
        plot.series.push_back(std::move(series));
      }
    }
    if (any) {
      figure.plots.push_back(std::move(plot));
    }
  }
  return figure;
}

// Fig. 4.9: drift without learning, flexible and (if present) rigid mount.
Figure DriftFigure(const Summary& summary) {
  Figure figure{"drift",
                "Drift without learning (thesis Fig. 4.9)",
                "",
                {},
                "The summary has no drift experiment (run the full experiment for Fig. 4.9)."};
  if (!summary.drift) {
    return figure;
  }
  const Drift& drift = *summary.drift;
  figure.intro = fmt::format(
      "ATE of run j against run 1 with no learning{}: flexible mount{}; estimated (solid), true "
      "(dashed).",
      drift.speed ? " at " + Percent(*drift.speed) + " speed" : "",
      drift.rigid.empty() ? " (no rigid-mount runs in the summary)" : " and rigid reference mount");
  for (const bool position : {true, false}) {
    Plot plot{position ? "fig4_9_position.svg" : "fig4_9_rotation.svg",
              position ? "Drift, position ATE" : "Drift, rotation ATE",
              "run",
              position ? "ATE position [mm]" : "ATE rotation [mrad]",
              false,
              {},
              {},
              kEstimatedTrueKeys};
    const std::vector<std::pair<const std::vector<DriftRun>*, std::string>> mounts = {
        {&drift.runs, "flexible"}, {&drift.rigid, "rigid"}};
    for (size_t m = 0; m < mounts.size(); ++m) {
      for (const bool truth : {false, true}) {
        Series series{truth ? "" : mounts[m].second, {}, static_cast<int>(m), truth, false};
        for (const DriftRun& run : *mounts[m].first) {
          const Ate& ate = truth ? run.ate_true : run.ate_estimated;
          series.points.emplace_back(run.run, 1e3 * (position ? ate.position_m : ate.rotation_rad));
        }
        if (!series.points.empty()) {
          plot.series.push_back(std::move(series));
        }
      }
    }
    figure.plots.push_back(std::move(plot));
  }
  return figure;
}

// Mean and (population) std of the estimated ATE over the runs n-5 .. n+5: the ATE the thesis
// reports next to the convergence iteration in Table 4.6.
std::optional<thesis::PlusMinus> WindowAte(const Trial& trial, std::optional<int> center,
                                           bool position) {
  if (!center) {
    return std::nullopt;
  }
  std::vector<double> values;
  for (const Run& run : trial.runs) {
    if (std::abs(run.run - *center) <= kConvergenceHalfWindow) {
      values.push_back(1e3 *
                       (position ? run.ate_estimated.position_m : run.ate_estimated.rotation_rad));
    }
  }
  if (values.empty()) {
    return std::nullopt;
  }
  double mean = 0.0;
  for (const double v : values) {
    mean += v;
  }
  mean /= static_cast<double>(values.size());
  double variance = 0.0;
  for (const double v : values) {
    variance += (v - mean) * (v - mean);
  }
  return thesis::PlusMinus{mean, std::sqrt(variance / static_cast<double>(values.size()))};
}

std::string Table45(const Summary& summary) {
  const std::string heading =
      "<h3>Table 4.5: ATE without induced deviations (static baseline)</h3>\n";
  if (summary.static_baseline.empty()) {
    return heading + Note(
                         "The summary has no static baseline (static_baseline; run the full "
                         "experiment for Table 4.5).");
  }
  Table table({"Trial", "Runs", "TCP velocity (m/s)", "ATE position (mm)", "ATE rotation (mrad)",
               "true ATE position (mm)", "true ATE rotation (mrad)", "TCP velocity (m/s)",
               "ATE position (mm)", "ATE rotation (mrad)"},
              {{"", 2},
               {"this experiment (estimated by VO, then simulation truth)", 5},
               {"thesis Table 4.5", 3}});
  for (const StaticBaseline& row : summary.static_baseline) {
    const thesis::Table45Row* ref = thesis::FindRow(thesis::kTable45, row.speed);
    std::vector<std::string> cells = {
        Percent(row.speed),
        row.runs ? std::to_string(*row.runs) : kMissing,
        row.tcp_velocity_mps
            ? Pm(Fixed(row.tcp_velocity_mps->mean, 4), Fixed(row.tcp_velocity_mps->std, 4))
            : kMissing,
        Pm(Mm(row.ate_estimated.position_m), Mm(row.ate_estimated.position_std_m)),
        Pm(Mrad(row.ate_estimated.rotation_rad), Mrad(row.ate_estimated.rotation_std_rad)),
        Pm(Mm(row.ate_true.position_m), Mm(row.ate_true.position_std_m)),
        Pm(Mrad(row.ate_true.rotation_rad), Mrad(row.ate_true.rotation_std_rad))};
    if (ref != nullptr) {
      cells.insert(cells.end(), {Pm(ref->tcp_velocity_mps, 4), Pm(ref->ate_position_mm, 3),
                                 Pm(ref->ate_rotation_mrad, 3)});
    } else {
      cells.insert(cells.end(), {kMissing, kMissing, kMissing});
    }
    table.Row(std::move(cells));
  }
  return heading + table.Html("Mean &plusmn; std over the runs; units as in the thesis.");
}

// The speeds of the trials, in increasing order.
std::vector<double> Speeds(const Summary& summary) {
  std::vector<double> speeds;
  for (const Trial& trial : summary.trials) {
    if (std::none_of(speeds.begin(), speeds.end(),
                     [&](double s) { return std::abs(s - trial.speed) < 1e-6; })) {
      speeds.push_back(trial.speed);
    }
  }
  std::sort(speeds.begin(), speeds.end());
  return speeds;
}

std::string Table46(const Summary& summary) {
  Table table(
      {"Trial", "Position run", "ATE (mm)", "Rotation run", "ATE (mrad)", "Position iteration",
       "ATE (mm)", "Rotation iteration", "ATE (mrad)", "Other laws: position / rotation run"},
      {{"", 1}, {"this experiment, thesis law", 4}, {"thesis Table 4.6", 4}, {"", 1}});
  for (const double speed : Speeds(summary)) {
    std::vector<std::string> ours = {kMissing, kMissing, kMissing, kMissing};
    std::string others;
    for (const Trial& trial : summary.trials) {
      if (std::abs(trial.speed - speed) >= 1e-6) {
        continue;
      }
      if (trial.law == "thesis") {
        const auto position = WindowAte(trial, trial.converged_run.position, true);
        const auto rotation = WindowAte(trial, trial.converged_run.rotation, false);
        ours = {RunOrMissing(trial.converged_run.position), position ? Pm(*position, 3) : kMissing,
                RunOrMissing(trial.converged_run.rotation), rotation ? Pm(*rotation, 3) : kMissing};
      } else {
        others += fmt::format("{}{}: {} / {}", others.empty() ? "" : "<br>", EscapeHtml(trial.law),
                              RunOrMissing(trial.converged_run.position),
                              RunOrMissing(trial.converged_run.rotation));
      }
    }
    std::vector<std::string> cells = {Percent(speed)};
    cells.insert(cells.end(), ours.begin(), ours.end());
    if (const thesis::Table46Row* ref = thesis::FindRow(thesis::kTable46, speed)) {
      cells.insert(cells.end(),
                   {std::to_string(ref->position_iteration), Pm(ref->position_mm, 2),
                    std::to_string(ref->rotation_iteration), Pm(ref->rotation_mrad, 2)});
    } else {
      cells.insert(cells.end(), {kMissing, kMissing, kMissing, kMissing});
    }
    cells.push_back(others.empty() ? kMissing : others);
    table.Row(std::move(cells));
  }
  return "<h3>Table 4.6: ILC convergence</h3>\n" +
         table.Html(
             "First run whose &plusmn;5-run window has a mean estimated ATE below 3 mm / 4 mrad "
             "(thesis method); ATE: mean &plusmn; std of the estimated ATE over that window.");
}

std::string Table47(const Summary& summary) {
  const std::string heading = "<h3>Table 4.7: Dynamic ATE against TCP acceleration</h3>\n";
  Table table({"Trial", "Law", "TCP acceleration (m/s&sup2;)", "Inertia (N)", "ATE position (mm)",
               "ATE rotation (mrad)", "TCP acceleration (m/s&sup2;)", "Inertia (N)",
               "ATE position (mm)", "ATE rotation (mrad)"},
              {{"", 2}, {"this experiment", 4}, {"thesis Table 4.7", 4}}, 2);
  bool any = false;
  for (const Trial& trial : summary.trials) {
    if (!trial.dynamic_ate) {
      continue;
    }
    any = true;
    const DynamicAte& dyn = *trial.dynamic_ate;
    std::vector<std::string> cells = {
        EscapeHtml(trial.name),
        EscapeHtml(trial.law),
        OrMissing(dyn.tcp_acceleration_mps2, 2),
        OrMissing(dyn.inertia_n, 2),
        Pm(Mm(dyn.ate.position_m), Mm(dyn.ate.position_std_m)),
        Pm(Mrad(dyn.ate.rotation_rad), Mrad(dyn.ate.rotation_std_rad))};
    if (const thesis::Table47Row* ref = thesis::FindRow(thesis::kTable47, trial.speed)) {
      cells.insert(cells.end(), {Fixed(ref->tcp_acceleration_mps2, 2), Fixed(ref->inertia_n, 2),
                                 Pm(ref->position_mm, 2), Pm(ref->rotation_mrad, 2)});
    } else {
      cells.insert(cells.end(), {kMissing, kMissing, kMissing, kMissing});
    }
    table.Row(std::move(cells));
  }
  if (!any) {
    return heading + Note("The summary has no dynamic ATE (trials[].dynamic_ate).");
  }
  return heading + table.Html("Over the trial's runs; mean &plusmn; std.");
}

std::string Table48(const Summary& summary) {
  const std::string heading = "<h3>Table 4.8: Trajectory execution times (s)</h3>\n";
  Table table({"Trial", "Law", "Initial", "Run 1", "Run 50", "Run 100", "Initial", "Iteration 1",
               "Iteration 50", "Iteration 100"},
              {{"", 2}, {"this experiment", 4}, {"thesis Table 4.8", 4}}, 2);
  bool any = false;
  for (const Trial& trial : summary.trials) {
    if (!trial.execution_time_s) {
      continue;
    }
    any = true;
    const ExecutionTimes& t = *trial.execution_time_s;
    std::vector<std::string> cells = {EscapeHtml(trial.name),  EscapeHtml(trial.law),
                                      OrMissing(t.initial, 2), OrMissing(t.run_1, 2),
                                      OrMissing(t.run_50, 2),  OrMissing(t.run_100, 2)};
    if (const thesis::Table48Row* ref = thesis::FindRow(thesis::kTable48, trial.speed)) {
      cells.insert(cells.end(), {Fixed(ref->initial, 2), Fixed(ref->iteration_1, 2),
                                 Fixed(ref->iteration_50, 2), Fixed(ref->iteration_100, 2)});
    } else {
      cells.insert(cells.end(), {kMissing, kMissing, kMissing, kMissing});
    }
    table.Row(std::move(cells));
  }
  if (!any) {
    return heading + Note("The summary has no execution times (trials[].execution_time_s).");
  }
  return heading + table.Html("Run 50 / run 100: &ndash; when the trial is shorter.");
}

// "configuration_changed 3, ik_failed 1" (waypoints of all runs), or "none".
std::string WaypointStatusCell(const std::map<std::string, int>& statuses) {
  std::vector<std::string> parts;
  for (const auto& [name, n] : statuses) {
    if (n > 0) {
      parts.push_back(fmt::format("{} {}", EscapeHtml(name), n));
    }
  }
  return parts.empty() ? std::string("none") : fmt::format("{}", fmt::join(parts, ", "));
}

std::string TrialTable(const Summary& summary) {
  Table table(
      {"Trial", "Law", "Speed", "Initial ATE (mm / mrad)", "Position est / true",
       "Rotation est / true", "Estimated position (mm)", "Estimated rotation (mrad)",
       "True position (mm)", "True rotation (mrad)", "Clamps / rollbacks / fallbacks",
       "Waypoints not ok"},
      {{"", 4}, {"converged run (3 mm / 4 mrad)", 2}, {"final ATE (last 5 runs)", 4}, {"", 2}}, 2);
  for (const Trial& trial : summary.trials) {
    const ConvergedRun& est = trial.converged_run;
    const std::optional<ConvergedRun>& truth = trial.converged_run_true;
    auto true_run = [&](bool position) -> std::string {
      return truth ? RunOrMissing(position ? truth->position : truth->rotation) : kMissing;
    };
    table.Row(
        {EscapeHtml(trial.name), EscapeHtml(trial.law), Percent(trial.speed),
         fmt::format("{} / {}", Mm(trial.initial_ate.position_m),
                     Mrad(trial.initial_ate.rotation_rad)),
         fmt::format("{} / {}", RunOrMissing(est.position), true_run(true)),
         fmt::format("{} / {}", RunOrMissing(est.rotation), true_run(false)),
         Pm(Mm(trial.final_ate_estimated.position_m), Mm(trial.final_ate_estimated.position_std_m)),
         Pm(Mrad(trial.final_ate_estimated.rotation_rad),
            Mrad(trial.final_ate_estimated.rotation_std_rad)),
         trial.final_ate_true
             ? Pm(Mm(trial.final_ate_true->position_m), Mm(trial.final_ate_true->position_std_m))
             : kMissing,
         trial.final_ate_true ? Pm(Mrad(trial.final_ate_true->rotation_rad),
                                   Mrad(trial.final_ate_true->rotation_std_rad))
                              : kMissing,
         trial.counts ? fmt::format("{} / {} / {}", trial.counts->clamps, trial.counts->rollbacks,
                                    trial.counts->fallbacks)
                      : kMissing,
         trial.counts ? WaypointStatusCell(trial.counts->waypoint_status) : kMissing});
  }
  return "<h2 id=\"trials\">Per-trial summary</h2>\n" +
         table.Html(fmt::format("{} trial(s); initial ATE: true ATE of run 1 (nominal command); "
                                "final: mean &plusmn; std.",
                                summary.trials.size()));
}

std::string Duration(double seconds) {
  const long total = std::lround(seconds);
  if (total < 60) {
    return fmt::format("{:.1f} s", seconds);
  }
  return fmt::format("{:.1f} s ({} h {:02} min {:02} s)", seconds, total / 3600, (total / 60) % 60,
                     total % 60);
}

std::string Header(const Summary& summary, const std::string& title) {
  std::ostringstream out;
  out << "<h1>" << EscapeHtml(title) << "</h1>\n";
  Table facts({"Wall time", "Mode", "Trials", "Schema"});
  facts.Row({Duration(summary.wall_time_s), EscapeHtml(summary.mode),
             std::to_string(summary.trials.size()), EscapeHtml(summary.schema)});
  out << facts.Html("Experiment");
  if (!summary.pending_trials.empty()) {
    out << Note(
        fmt::format("Not finished: {} trial(s) still to run ({}); the tables and plots "
                    "show the finished ones.",
                    summary.pending_trials.size(),
                    EscapeHtml(fmt::format("{}", fmt::join(summary.pending_trials, ", ")))));
  }
  const auto& rows = summary.config;
  if (rows.empty()) {
    out << Note("The configuration is empty.");
  } else {
    Table config({"Setting", "Value"}, {}, 2);
    for (const auto& [key, value] : rows) {
      config.Row({"<code>" + EscapeHtml(key) + "</code>", EscapeHtml(value)});
    }
    out << "<details open>\n<summary>Configuration</summary>\n"
        << config.Html("Configuration used") << "</details>\n";
  }
  return out.str();
}

constexpr const char* kStyle = R"(
body { font-family: sans-serif; font-size: 14px; color: #222; margin: 24px auto; max-width: 1240px;
       padding: 0 16px; line-height: 1.4; }
h1 { font-size: 24px; margin-bottom: 8px; }
h2 { font-size: 19px; border-bottom: 1px solid #ccc; padding-bottom: 4px; margin-top: 32px; }
h3 { font-size: 16px; margin-top: 22px; }
p.note { color: #666; font-style: italic; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 13px; }
caption { caption-side: bottom; text-align: left; color: #666; font-size: 12px; padding-top: 4px; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; vertical-align: top; }
td { white-space: nowrap; font-variant-numeric: tabular-nums; }
div.scroll { overflow-x: auto; }
th { background: #f0f0f0; text-align: center; }
td.text { text-align: left; }
tbody tr:nth-child(even) { background: #fafafa; }
.plots { display: flex; flex-wrap: wrap; gap: 12px; }
.plot { flex: 1 1 600px; max-width: 620px; }
.plot svg { width: 100%; height: auto; display: block; border: 1px solid #eee; }
details summary { cursor: pointer; font-weight: bold; margin: 8px 0; }
nav a { margin-right: 12px; }
)";

}  // namespace

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

// OUT_DIR/plots/*.svg; figures of an earlier report that this one does not
// have (e.g. more trials) are removed.
Status WritePlots(const std::string& out_dir, const std::vector<DrawnPlot>& drawn,
                  const std::map<std::string, const DrawnPlot*>& svg_by_file) {
  namespace fs = std::filesystem;
  const fs::path plots_dir = fs::path(out_dir) / "plots";
  std::error_code ec;
  fs::create_directories(plots_dir, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", plots_dir.string(), ec.message());
  }
  for (const DrawnPlot& plot : drawn) {
    Status written = WriteFileAtomic((plots_dir / plot.file).string(), plot.svg);
    if (!written.ok()) {
      return written;
    }
  }
  for (const auto& entry : fs::directory_iterator(plots_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("fig4_", 0) == 0 && entry.path().extension() == ".svg" &&
        svg_by_file.find(name) == svg_by_file.end()) {
      fs::remove(entry.path(), ec);
    }
  }
  return Status::Ok();
}

}  // namespace

Status WriteReport(const nlohmann::json& summary_json, const std::string& out_dir,
                   const ReportOptions& options) {
  const StatusOr<Summary> parsed = ParseSummary(summary_json);
  if (!parsed.ok()) {
    return parsed.status();
  }
  const Summary& summary = *parsed;
  const std::vector<Figure> figures = {AteFigure(summary), JointFigure(summary),
                                       DynamicFigure(summary), DriftFigure(summary)};
  std::vector<Plot> plots;
  for (const Figure& figure : figures) {
    plots.insert(plots.end(), figure.plots.begin(), figure.plots.end());
  }
  const StatusOr<std::vector<DrawnPlot>> drawn = DrawPlots(plots, options.gnuplot);
  if (!drawn.ok()) {
    return drawn.status();
  }
  std::map<std::string, const DrawnPlot*> svg_by_file;
  for (const DrawnPlot& plot : *drawn) {
    svg_by_file[plot.file] = &plot;
  }

  std::ostringstream page;
  page << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
       << EscapeHtml(options.title) << "</title>\n<style>" << kStyle
       << "</style>\n</head>\n<body>\n";
  page << Header(summary, options.title);
  page << "<nav>";
  for (const Figure& figure : figures) {
    page << fmt::format("<a href=\"#{}\">{}</a>", figure.id,
                        figure.heading.substr(0, figure.heading.find(" (")));
  }
  page << "<a href=\"#tables\">Tables 4.5&ndash;4.8</a><a href=\"#trials\">Per-trial "
          "summary</a></nav>\n";
  int plot_index = 0;
  for (const Figure& figure : figures) {
    page << fmt::format("<h2 id=\"{}\">{}</h2>\n", figure.id, figure.heading);
    if (figure.plots.empty()) {
      page << Note(figure.missing_note);
      continue;
    }
    if (!figure.intro.empty()) {
      page << "<p>" << figure.intro << "</p>\n";
    }
    page << "<div class=\"plots\">\n";
    for (const Plot& plot : figure.plots) {
      page << "<div class=\"plot\">\n"
           << InlineSvg(svg_by_file.at(plot.file)->svg, fmt::format("p{}-", plot_index++))
           << "</div>\n";
    }
    page << "</div>\n";
  }
  page << "<h2 id=\"tables\">Thesis tables 4.5&ndash;4.8 next to this experiment</h2>\n"
       << "<p>Thesis values: the real-robot experiment of thesis section 4.2.2; rows are matched "
          "by speed override.</p>\n"
       << Table45(summary) << Table46(summary) << Table47(summary) << Table48(summary);
  page << TrialTable(summary);
  page << "<p class=\"note\">Written by vilc from summary.json (" << EscapeHtml(summary.schema)
       << "); plots drawn by gnuplot, also in plots/.</p>\n</body>\n</html>\n";

  // Plots first, the page last: a page on disk always has its plots.
  if (Status written = WritePlots(out_dir, *drawn, svg_by_file); !written.ok()) {
    return written;
  }
  namespace fs = std::filesystem;
  return WriteFileAtomic((fs::path(out_dir) / "report.html").string(), page.str());
}

Status WriteReportFromFile(const std::string& summary_path, const std::string& out_dir,
                           const ReportOptions& options) {
  const StatusOr<std::string> text = ReadBoundedTextFile(summary_path);
  if (!text.ok()) {
    return text.status();
  }
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(*text);
  } catch (const nlohmann::json::parse_error& error) {
    return ParseError("'{}' is not valid JSON: {}", summary_path, error.what());
  }
  Status status = WriteReport(summary, out_dir, options);
  if (!status.ok()) {
    return {status.code(), fmt::format("{} ({})", status.message(), summary_path)};
  }
  return status;
}

}  // namespace vilc::report
