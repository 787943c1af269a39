#pragma once

// Test helper: runs one `vilc` command line in-process and captures its exit
// code, standard output and standard error.

#include <sstream>
#include <string>
#include <vector>

#include "vilc/app/cli.h"

namespace vilc::testing {

struct CommandRun {
  int code = -1;
  std::string out;
  std::string err;
};

// `args` without the program name, e.g. {"robot", "fk", "--q", "0,0,0,0,0,0"}.
inline CommandRun Vilc(std::vector<std::string> args) {
  args.insert(args.begin(), "vilc");
  std::vector<const char*> argv;
  argv.reserve(args.size());
  for (const std::string& a : args) {
    argv.push_back(a.c_str());
  }
  std::ostringstream out;
  std::ostringstream err;
  CommandRun run;
  run.code = RunVilc(static_cast<int>(argv.size()), argv.data(), out, err);
  run.out = out.str();
  run.err = err.str();
  return run;
}

}  // namespace vilc::testing
