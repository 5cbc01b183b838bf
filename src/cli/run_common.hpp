// What `soydem run` and `soydem demo` share after building their Runner: run it, map a blow-up
// to exit status 4 and a SIGINT/SIGTERM stop to 128 + signal (docs/running.md), write the
// summary either way.
#pragma once

#include "soydem/runner.hpp"

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <cstdio>
#include <string>

namespace soydem::cli {

// `command` names the sub-command in messages ("run", "demo").
inline RunReport run_to_end(Runner& runner, const Scenario& sc, const std::string& command) {
  RunReport r;
  try {
    r = runner.run();
  } catch (const BlowUpError& e) {
    std::fflush(stdout);
    fmt::print(stderr, "error: {}\n", e.what());
    throw CLI::RuntimeError(4);
  }
  runner.write_summary(r);
  if (r.signal != 0) {
    std::fflush(stdout);
    fmt::print(stderr, "soydem {}: stopped by {} at t = {:.6g} s (step {}); checkpoint '{}'.\n"
               "  continue with: soydem run --resume {}\n",
               command, stop_signal_name(r.signal), sc.sim->time(), sc.sim->step_count(),
               r.checkpoint, runner.out_dir());
    throw CLI::RuntimeError(128 + r.signal);
  }
  return r;
}

}  // namespace soydem::cli
