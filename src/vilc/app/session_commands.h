#pragma once

// The product commands over sessions (docs/session.md):
//
//   vilc run --config experiment.yaml --out SESSION [--quiet]
//   vilc resume SESSION [--quiet]
//   vilc ros [--config experiment.yaml] --session SESSION [--paused] [--quiet]
//   vilc report SESSION [--out DIR]
//   vilc session next SESSION       (files driver: write the next command)
//   vilc session update SESSION     (files driver: estimate the dropped run, write the next
//   command) vilc demo [--out DIR] [--full] [--camera FILE] [--quiet]
//
// Progress (run, step, current ATE, time left) goes to stderr unless --quiet.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

void RegisterSessionCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
