#pragma once

// The report page of an experiment (docs/report.md): one self-contained HTML
// file with the thesis' figures (4.9-4.12, drawn by gnuplot as inline SVG) and
// tables (4.5-4.8) reproduced from `summary.json` next to the thesis' values.

#include <string>

#include <nlohmann/json.hpp>

#include "vilc/util/status.h"

namespace vilc::report {

struct ReportOptions {
  std::string title = "vilc experiment";
  std::string gnuplot = "gnuplot";  // executable name (PATH) or path
};

// Writes OUT_DIR/report.html (one self-contained file that opens offline:
// plots inlined as SVG, CSS inline, no external URLs) and OUT_DIR/plots/*.svg.
// Validates the summary first (a Status naming the missing or wrong field) and
// draws all plots before writing anything, so bad input or a missing / failing
// gnuplot leaves OUT_DIR untouched. Every file is written atomically; the page
// is written last. Missing optional sections (static_baseline, drift, dynamic
// fields, joint errors) are omitted from the page with a short note.
Status WriteReport(const nlohmann::json& summary, const std::string& out_dir,
                   const ReportOptions& options = {});

// Reads and parses the JSON file `summary_path` (a ParseError naming the file
// if it is not JSON), then WriteReport.
Status WriteReportFromFile(const std::string& summary_path, const std::string& out_dir,
                           const ReportOptions& options = {});

// The page's HTML escaping of text (& < > " ').
std::string EscapeHtml(const std::string& text);

}  // namespace vilc::report
