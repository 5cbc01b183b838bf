// Running a scenario the way a user expects: outputs at intervals (CSV, VTK series, PNG
// snapshots), progress on the terminal, blow-up detection, and summary.json at the end.
#pragma once

#include "soydem/config.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace soydem {

struct RunOptions {
  std::string out_dir;              // empty: the scenario's outputs.directory
  bool quiet = false;
  double progress_every_s = 2.0;    // wall-clock seconds between progress lines
  int blowup_check_every = 100;     // steps between NaN / runaway checks
  double max_speed = 100.0;         // m/s; a body faster than this is a blow-up
  // Added for checkpoints, blow-ups and pictures (docs/running.md). Unset values fall back
  // to the scenario's outputs section, then to the defaults named here.
  double checkpoint_every = 0;      // simulated seconds between checkpoints (0: outputs.checkpoint, else none)
  bool handle_signals = false;      // SIGINT/SIGTERM: checkpoint at the end of the step and stop
  bool checkpoint_on_signal = true; // with handle_signals: false stops without a checkpoint (a rig's
                                    // run, which no --resume continues: RunReport::signal says so)
  std::optional<bool> allow_initial_overlap;  // unset: simulation.allow_initial_overlap (false)
  double max_initial_overlap = 0.05;  // of the smaller sphere radius, at the start of a run
  double max_overlap_fraction = 0.5;  // blow-up: a contact overlap beyond this share of the radius
  std::string snapshot_view;        // front | side | top (unset: outputs.snapshot_view, front)
  std::string color_by;             // velocity | body | material (unset: outputs.color_by, velocity)
  bool keep_last_good_state = true; // keep the state of the last passed blow-up check in memory
};

struct RunReport {
  double simulated_time = 0;
  double wall_time = 0;
  std::int64_t steps = 0;
  double steps_per_s = 0;
  double particle_steps_per_s = 0;
  double sphere_steps_per_s = 0;
  std::int64_t neighbour_rebuilds = 0;  // neighbour list rebuilds during this run (not the loader's first build)
  std::string ended_by;             // "duration", what the stop predicate said, or "signal SIGINT"
  int signal = 0;                   // the signal that interrupted the run (SIGINT, SIGTERM), else 0
  std::string checkpoint;           // path of the last checkpoint written, if any
  bool resumed = false;
  // Filled by rigs; a run with sinks or regions puts the particles each sink removed
  // ("sinks": {name: count}) and the final count in each region ("regions") here.
  nlohmann::json results = nlohmann::json::object();
  // What the run warned about on standard error (summary.json "warnings"): overlaps allowed at
  // the start, a run with no particles, a factory that found no room...
  std::vector<std::string> warnings;
};

// SIGINT (Ctrl-C) and SIGTERM as a request to stop (docs/running.md). While a StopSignals lives,
// either signal only sets a flag, which stop_signal() reads; the handler is installed with
// SA_RESETHAND, so a second signal ends the program at once. Runner::run holds one when
// RunOptions::handle_signals is set. A program that makes several runs in a row (a sweep) holds
// one around all of them: a StopSignals made while another lives does nothing, so a signal that
// came between two runs is not cleared by the next one, which stops after its first step.
// For the main thread (the runs' loops); the handlers before the first are restored by its end.
class StopSignals {
 public:
  explicit StopSignals(bool active = true);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  bool active_;
};
// The signal that asked to stop (SIGINT, SIGTERM) while a StopSignals lives; 0: none (or none lives).
int stop_signal();
// "SIGINT (Ctrl-C)", "SIGTERM", "signal N".
std::string stop_signal_name(int signal);

// A run stopped by SIGINT/SIGTERM before its result (a rig's run: it cannot be resumed). The
// message says where it stopped; the program's exit status is 128 + signal.
class StoppedBySignal : public Error {
 public:
  StoppedBySignal(const std::string& message, int signal) : Error(message), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// A stop predicate returns a non-empty reason to end the run early (e.g. "at rest").
using StopPredicate = std::function<std::string(const Simulation&)>;
// Called after every step; rigs use it to sample (e.g. contact counting).
using StepObserver = std::function<void(const Simulation&)>;

// A run stopped by a blow-up: the message names the body, its position, the step and the
// probable cause; last_good_state.ckpt / last_good_state.vtu are in the output folder.
struct BlowUpError : Error {
  using Error::Error;
};

// The contents of a checkpoint file, verified (magic, version, checksum, config hash).
struct CheckpointFile {
  std::string path;
  std::string source;          // the scenario file the run was started from
  std::string config_text;     // the resolved config (YAML)
  std::uint64_t config_hash = 0;
  std::string sim_state;       // Simulation::save_state()
  std::string runner_state;    // output schedule, CSV positions, .pvd entries
  std::vector<InputFile> input_files;  // STL meshes, sphere tables with their hashes (none in version 1)
};

// For programs that run simulations (the CLI, the benchmarks), once at start: memory freed by a
// run goes back to the system instead of being kept by the allocator. glibc otherwise raises
// its mmap threshold after the first large free, and later large blocks then come from a heap
// it does not trim: 10 % more peak memory on a bed of single spheres (2.12 instead of
// 1.89 KiB a sphere), no change in speed (bench/RESULTS.md, 2026-12-16 night).
void return_freed_memory_promptly();

// For the same programs, before anything else runs: memory for large arrays in 2 MB pages (Linux
// transparent huge pages, through glibc's tunable glibc.malloc.hugetlb=1). glibc reads its
// tunables only when a program starts, so the program starts itself again (execve of
// /proc/self/exe, same arguments and environment) with the tunable added to GLIBC_TUNABLES. Nothing happens when
// the tunable is set already, when SOYDEM_HUGE_PAGES=0, when the kernel has huge pages disabled
// ("never"), off Linux/glibc, or when the restart fails (the program then goes on as it is).
// Speed only, results unchanged: a 16 000-clump bed +3 to +8 %, 4000 clumps no change
// (bench/RESULTS.md, 2026-12-24 third session).
// Called through SOYDEM_START_WITH_HUGE_PAGES, from the program's .preinit_array: that runs before
// any shared library's initialiser, and OpenMP's binds the process to its first place when
// OMP_PROC_BIND is set, a binding that a restart from main() inherited (two threads on one CPU).
void use_huge_pages_for_large_arrays(char** argv, char** envp);
#define SOYDEM_START_WITH_HUGE_PAGES()                                                                \
  [[gnu::used, gnu::section(".preinit_array")]] static void (*const soydem_start_with_huge_pages)( \
      int, char**, char**) = [](int, char** argv, char** envp) { soydem::use_huge_pages_for_large_arrays(argv, envp); }
// The GLIBC_TUNABLES value with the tunable added ("" when `current` has it already).
std::string tunables_with_huge_pages(const std::string& current);

// Reads a checkpoint: `path` is the file or a run folder holding checkpoint.bin. Throws
// Error naming the file when it is missing, truncated, corrupt or of another version.
CheckpointFile read_checkpoint(const std::string& path);
// The resolved config as YAML text (what checkpoints store and hash).
std::string resolved_config_text(const Scenario& scenario);
std::uint64_t config_hash(const std::string& config_text);

class Runner {
 public:
  Runner(Scenario& scenario, RunOptions options);
  // Runs to the scenario's duration (or until `stop` says so, or a signal when
  // handle_signals). Throws BlowUpError when the state blows up.
  RunReport run(const StopPredicate& stop = {}, const StepObserver& observe = {});
  // Restores the simulation and the output schedule from a checkpoint (file or folder)
  // of the same config; the next run() continues where the checkpointed run was.
  // Error (naming the file) when it is corrupt or was written for another config.
  void resume(const std::string& checkpoint_path);
  // Writes a checkpoint of the current state atomically (default: out_dir/checkpoint.bin).
  std::string write_checkpoint(const std::string& path = "") const;
  std::string checkpoint_path() const;
  const std::string& out_dir() const { return out_dir_; }
  // Particles removed by each sink of the scenario so far (in the order of `sinks:`).
  const std::vector<std::uint64_t>& sink_counts() const;
  // Writes summary.json (resolved config, version, threads, time step, timings, results).
  void write_summary(const RunReport& report) const;

  // Output helpers, also used by the rigs.
  void write_vtk_frame();
  void write_snapshot(const std::string& png_path) const;

 private:
  void check_state() const;
  std::string find_blowup(bool check_overlaps) const;  // empty when the state is sane
  [[noreturn]] void stop_on_blowup(const std::string& message);
  void check_initial_overlaps() const;
  void check_coincident_centres() const;  // part of check_initial_overlaps
  void check_initial_speeds() const;      // part of check_initial_overlaps
  // Prints "warning: ..." on standard error (never throws) and keeps it for summary.json.
  void warn(const std::string& message) const;
  std::string checkpoint_bytes(std::string_view sim_state, std::string_view runner) const;
  void runner_state(std::string& out) const;  // into `out`, its capacity reused
  Scenario& sc_;
  RunOptions opt_;
  std::string out_dir_;
  int vtk_frame_ = 0;
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// The YAML tree as JSON (numbers where a scalar parses as one).
nlohmann::json yaml_to_json(const YAML::Node& node);

}  // namespace soydem
