// Options shared by the rig commands (screening, piling, sweep, contacts-on-deck): the
// common ones, and one --NAME VALUE option per rig parameter, applied after parsing because
// the defaults depend on --variety and --quick.
#pragma once

#include "cli/commands.hpp"
#include "cli/out_dir.hpp"
#include "soydem/rigs.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

namespace soydem::cli {

struct RigCliArgs {
  rigs::RigCommon common;
  bool json = false;
  bool verbose = false;
  bool no_vtk = false, no_pictures = false;
  std::string export_config;
  std::map<std::string, std::string> values;  // parameter name -> option text
};

// `out_help` describes --out (what the command writes there).
inline void add_rig_common_options(CLI::App* cmd, RigCliArgs& a, const char* default_out,
                                   const char* out_help = "Output folder (VTK, PNG, summary.json)") {
  a.common.out_dir = default_out;
  cmd->add_option("--variety", a.common.variety, "Variety preset: S-42, J-17, Z-39")->capture_default_str();
  std::string models;  // every name build_model takes (the ellipsoid too), as soydem model --list
  for (const auto& n : model_names()) models += (models.empty() ? "" : ", ") + n;
  cmd->add_option("--model", a.common.model, "Particle model: " + models)->capture_default_str();
  cmd->add_option("--contact", a.common.contact, "Contact law: hertz | linear")->capture_default_str();
  cmd->add_option("--multi-contact", a.common.multi_contact, "Multiple sub-sphere contacts: sum | restitution")
      ->capture_default_str();
  cmd->add_option("--rolling", a.common.rolling, "Rolling friction: none | cdt | epsd")->capture_default_str();
  cmd->add_option("--seed", a.common.seed, "Random seed (placement, sizes): an integer 0 .. 2^62")
      ->check(seed_number())
      ->capture_default_str();
  cmd->add_option("--threads", a.common.threads, "OpenMP threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--out", a.common.out_dir, out_help)->check(non_empty_path())->capture_default_str();
  cmd->add_flag("--quick", a.common.quick, "Reduced scale: fewer seeds and a smaller rig (tests, demos)");
  cmd->add_flag("--json", a.json, "Print the result as one JSON object");
  cmd->add_flag("--verbose", a.verbose, "Progress lines on standard error");
  cmd->add_flag("--no-vtk", a.no_vtk, "Do not write the VTK series");
  cmd->add_flag("--no-pictures", a.no_pictures, "Do not write PNG snapshots and images");
  cmd->add_option("--export-config", a.export_config,
                  "Write the rig's scenario (YAML, runnable with 'soydem run') to FILE and exit")
      ->check(non_empty_path());
}

// One option per parameter of `table` (names from the J-17 full-scale table).
inline void add_rig_param_options(CLI::App* cmd, RigCliArgs& a, const rigs::RigParams& table,
                                  const std::vector<std::string>& skip = {}) {
  for (const auto& p : table.all()) {
    if (std::find(skip.begin(), skip.end(), p.name) != skip.end()) continue;
    const std::string unit = p.unit == "1" ? "" : fmt::format(" [{}]", p.unit == "deg" ? "deg" : p.unit);
    cmd->add_option_function<std::string>(
        "--" + p.name, [&a, name = p.name](const std::string& v) { a.values[name] = v; },
        fmt::format("{}{}{}; default {}{}", p.help, unit, p.assumed ? " (assumed)" : "",
                    rigs::format_param_value(p.value, p.unit),
                    p.name == "incline" || p.name == "aperture" ? " for J-17 (variety default)" : ""));
  }
}

inline void apply_rig_values(RigCliArgs& a, rigs::RigParams& params) {
  for (const auto& [k, v] : a.values) params.set(k, v);
  a.common.quiet = !a.verbose;
  a.common.vtk = !a.no_vtk;
  a.common.pictures = !a.no_pictures;
  a.common.handle_signals = true;  // SIGINT/SIGTERM stop a rig's run cleanly (docs/running.md)
}

// The rig's output folder (--out), checked and created before the rig runs.
inline void prepare_rig_out_dir(const RigCliArgs& a) {
  if (!a.common.out_dir.empty()) prepare_out_dir(a.common.out_dir, "--out");
}

// After a rig command's results: SIGINT/SIGTERM that came after its run (while the result was
// measured or written) did not stop it, and the results are complete; the exit status is still
// 128 + signal, as for a stopped run.
inline void exit_for_late_stop_signal(const char* command) {
  if (const int sig = stop_signal(); sig != 0) {
    std::fflush(stdout);
    fmt::print(stderr, "soydem {}: {} came after the run had ended; the results above are complete\n", command,
               stop_signal_name(sig));
    throw CLI::RuntimeError(128 + sig);
  }
}

// The last line of a rig's table: where its files are, naming those of `files` that the run
// wrote (a snapshot that came after the end of the run is not there; --no-pictures, --no-vtk).
inline std::string rig_output_line(const rigs::RigCommon& c, const std::vector<std::string>& files) {
  if (c.out_dir.empty()) return "";
  std::string what;
  for (const auto& f : files)
    if (std::filesystem::exists(std::filesystem::path(c.out_dir) / f))
      what += (what.empty() ? "" : ", ") + f + (f == "series.pvd" ? " (ParaView)" : "");
  return fmt::format("  output: {}/ ({})\n", c.out_dir, what);
}

inline void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw Error(fmt::format("--export-config: cannot write '{}'", path));
  f << text;
  if (!f) throw Error(fmt::format("--export-config: error writing '{}'", path));
}

}  // namespace soydem::cli
