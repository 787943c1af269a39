#pragma once

// Progress lines of a running experiment: one per completed run (and per
// reference step), with the time left estimated from the mean time per run
// of this invocation (a resumed session counts from the first run it
// reports).

#include <chrono>
#include <ostream>
#include <string>

#include "vilc/experiment/experiment.h"

namespace vilc {

class ProgressPrinter {
 public:
  // Lines go to `err` prefixed with `label`; none when `quiet`.
  ProgressPrinter(std::ostream& err, std::string label, bool quiet);

  void operator()(const Progress& p);

 private:
  using Clock = std::chrono::steady_clock;

  std::ostream& err_;
  std::string label_;
  bool quiet_;
  Clock::time_point start_;
  int first_run_ = 0;  // the first run this invocation reported; 0 before any
};

}  // namespace vilc
