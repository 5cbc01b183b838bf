// soydem run SCENARIO.yaml: run a user's scenario config; soydem run --resume DIR continues
// a checkpointed run. Exit statuses (docs/running.md): 0 done, 2 user error, 4 blow-up,
// 130 / 143 stopped by SIGINT / SIGTERM (checkpoint written).
#include "cli/commands.hpp"
#include "cli/out_dir.hpp"
#include "cli/run_common.hpp"
#include "soydem/runner.hpp"

#include <fmt/core.h>
#include <omp.h>

#include <algorithm>
#include <filesystem>

namespace soydem::cli {
namespace {

struct RunArgs {
  std::string file;
  std::string out;
  std::string resume;
  std::vector<std::string> sets;
  std::vector<double> snapshots;
  std::string view, color_by;
  double checkpoint_every = 0;
  double progress_every = 2.0;
  bool allow_overlap = false;
  bool quiet = false;
  bool json = false;
  int threads = 0;
};

std::vector<std::pair<std::string, std::string>> parse_sets(const std::vector<std::string>& sets) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error(fmt::format("--set '{}': expected KEY=VALUE, e.g. --set simulation.duration=0.5", s));
    out.emplace_back(s.substr(0, eq), s.substr(eq + 1));
  }
  return out;
}

void print_report(const Scenario& sc, const RunReport& r, const std::string& out_dir) {
  const Simulation& sim = *sc.sim;
  fmt::print("soydem run: {}{}\n", sc.source, r.resumed ? " (resumed)" : "");
  fmt::print("  particles          {} ({} spheres)\n", sim.bodies().size(), sim.spheres().size());
  fmt::print("  time step          {:.4g} s  ({})\n", sim.dt(), sim.time_step_info().method);
  fmt::print("  simulated          {:.6g} s in {} steps, ended by: {}\n", r.simulated_time, r.steps, r.ended_by);
  fmt::print("  wall time          {:.3f} s  ({:.0f} steps/s, {:.3g} particle-steps/s, {:.3g} sphere-steps/s)\n",
             r.wall_time, r.steps_per_s, r.particle_steps_per_s, r.sphere_steps_per_s);
  fmt::print("  neighbour lists    {} rebuilds, skin {:.3g} mm{}\n", r.neighbour_rebuilds, sim.skin() * 1e3,
             r.neighbour_rebuilds > 0
                 ? fmt::format(" (one every {:.0f} steps)",
                               static_cast<double>(r.steps) / static_cast<double>(r.neighbour_rebuilds))
                 : std::string());
  fmt::print("  threads            {}\n", omp_get_max_threads());
  if (!r.checkpoint.empty()) fmt::print("  checkpoint         {}\n", r.checkpoint);
  fmt::print("  output             {}/summary.json\n", out_dir);
}

void run_command(const RunArgs& a) {
  const auto sets = parse_sets(a.sets);
  Scenario sc;
  std::string out = a.out;
  std::string checkpoint;
  if (!a.resume.empty()) {
    // A checkpoint continues the run of its own config: a changed value would not continue it
    // (the config hash check refused it, saying "use --resume alone" to a user who had).
    if (!sets.empty())
      throw Error(fmt::format("--set {}={}: --set cannot be combined with --resume: a run continues with the config "
                              "stored in its checkpoint; drop --set, or start a new run with it",
                              sets.front().first, sets.front().second));
    const CheckpointFile f = read_checkpoint(a.resume);
    checkpoint = f.path;
    // The config comes from the checkpoint unless a scenario is named (then it must match). Its
    // errors name the checkpoint: their line numbers count in the stored text, not in the scenario
    // file, which may have been edited since.
    if (a.file.empty()) {
      try {
        sc = load_scenario_text(f.config_text, f.path + " (stored config)", sets);
      } catch (const Error& e) {
        throw Error(fmt::format("{} (the checkpoint holds the resolved config of '{}' as the run began; line numbers "
                                "count in that stored text)",
                                e.what(), f.source));
      }
      sc.source = f.source;
    } else {
      sc = load_scenario_file(a.file, sets);
    }
    if (out.empty()) out = std::filesystem::path(f.path).parent_path().string();
    if (out.empty()) out = ".";
  } else {
    if (a.file.empty()) throw Error("soydem run: name a scenario file, or --resume DIR to continue a run");
    sc = load_scenario_file(a.file, sets);
  }
  for (const std::string& w : sc.warnings) fmt::print(stderr, "warning: {}\n", w);
  // Threads do not change the results (fixed summation order), so they are not part of the
  // config a checkpoint must match.
  if (a.threads > 0) omp_set_num_threads(a.threads);
  for (double t : a.snapshots) {
    if (!(t >= 0) || t > sc.duration)
      throw Error(fmt::format("--snapshot {}: a snapshot time must lie in [0, {}] s (the duration)", t, sc.duration));
    sc.outputs.snapshot_times.push_back(t);
  }
  std::sort(sc.outputs.snapshot_times.begin(), sc.outputs.snapshot_times.end());
  RunOptions opt;
  // The output folder, checked (and created) before anything runs.
  if (!a.out.empty()) prepare_out_dir(out, "--out");
  else if (!out.empty()) prepare_out_dir(out, "--resume (the checkpoint's folder)");
  else prepare_out_dir(sc.outputs.directory, fmt::format("outputs.directory of {}", sc.source));
  opt.out_dir = out;
  opt.quiet = a.quiet;
  opt.progress_every_s = a.progress_every;
  opt.checkpoint_every = a.checkpoint_every;
  opt.handle_signals = true;
  if (a.allow_overlap) opt.allow_initial_overlap = true;
  opt.snapshot_view = a.view;
  opt.color_by = a.color_by;
  Runner runner(sc, opt);
  if (!checkpoint.empty()) runner.resume(checkpoint);
  const RunReport r = run_to_end(runner, sc, "run");
  if (a.json) {
    std::FILE* f = std::fopen((runner.out_dir() + "/summary.json").c_str(), "r");
    if (f) {
      char buf[65536];
      std::size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) std::fwrite(buf, 1, n, stdout);
      std::fclose(f);
    }
  } else {
    print_report(sc, r, runner.out_dir());
  }
}

CommandRegistrar reg("20-run", [](CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a scenario config (YAML): materials, particles, walls, outputs");
  cmd->add_option("scenario", args->file, "Scenario file (see docs/config.md and examples/)");
  cmd->add_option("--resume", args->resume,
                  "Continue the run whose checkpoint is in DIR (or the checkpoint file itself); the config comes "
                  "from the checkpoint");
  cmd->add_option("--out", args->out, "Output folder (default: the config's outputs.directory; with --resume: DIR)")
      ->check(non_empty_path());
  cmd->add_option("--set", args->sets, "Override a config value: KEY=VALUE (dotted key, YAML value); repeatable");
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: simulation.threads of the config, whose default 0 is all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--checkpoint-every", args->checkpoint_every,
                  "Write a checkpoint every SECONDS of simulated time (default: outputs.checkpoint, else only on "
                  "Ctrl-C / SIGTERM)")
      ->check(positive_number());
  cmd->add_option("--snapshot", args->snapshots, "PNG snapshots at these simulated times, e.g. 0.1,0.2,0.5")
      ->delimiter(',');
  cmd->add_option("--view", args->view, "Snapshot view (default: outputs.snapshot_view, else front)")
      ->check(CLI::IsMember({"front", "side", "top"}));
  cmd->add_option("--color-by", args->color_by, "Snapshot colouring (default: outputs.color_by, else velocity)")
      ->check(CLI::IsMember({"velocity", "body", "material"}));
  cmd->add_option("--progress-every", args->progress_every, "Wall-clock seconds between progress lines")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_flag("--allow-overlap", args->allow_overlap,
                "Run even when particles overlap by more than 5 % of a radius at the start");
  cmd->add_flag("--quiet", args->quiet, "No progress lines");
  cmd->add_flag("--json", args->json, "Print summary.json to standard output at the end");
  cmd->callback([args]() { run_command(*args); });
});

}  // namespace
}  // namespace soydem::cli
