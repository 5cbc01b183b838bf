// Runs an example's scenario as `soydem run --quiet` would, for the example tests.
#pragma once

#include "soydem/runner.hpp"

#include <fmt/core.h>

#include <filesystem>
#include <string>

#include <unistd.h>

namespace soydem::testing {

// A folder for one example test's outputs under the system temporary folder, named after the
// example and the process, emptied.
inline std::filesystem::path fresh_example_dir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("soydem_example_{}_{}", name, ::getpid());
  std::filesystem::remove_all(dir);
  return dir;
}

// The whole run into `dir`, quietly, `observe` called after every step.
inline RunReport run_quietly(Scenario& sc, const std::filesystem::path& dir, const StepObserver& observe) {
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.quiet = true;
  Runner runner(sc, ro);
  return runner.run({}, observe);
}

}  // namespace soydem::testing
