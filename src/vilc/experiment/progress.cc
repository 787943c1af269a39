#include "vilc/experiment/progress.h"

#include <algorithm>

#include <fmt/format.h>

namespace vilc {

ProgressPrinter::ProgressPrinter(std::ostream& err, std::string label, bool quiet)
    : err_(err), label_(std::move(label)), quiet_(quiet), start_(Clock::now()) {}

void ProgressPrinter::operator()(const Progress& p) {
  if (quiet_) {
    return;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  if (first_run_ == 0) {
    first_run_ = std::max(p.run, 1);
  }
  std::string left;
  if (p.step == ProgressStep::kUpdated && p.run >= 1) {
    const double per_run = elapsed / (p.run - first_run_ + 1);
    left = fmt::format(" [{:.0f} s, about {:.0f} s left at most]", elapsed,
                       per_run * std::max(0, p.max_runs - p.run));
  }
  if (p.step == ProgressStep::kUpdated || p.run == 0 || p.step == ProgressStep::kWaiting) {
    err_ << fmt::format("{}run {}/{} {}: {}{}\n", label_, p.run, p.max_runs,
                        ProgressStepName(p.step), p.message, left);
  }
}

}  // namespace vilc
