// The study's two lab tests as scenarios (docs/rig-screening.md, docs/rig-piling.md,
// docs/sweeps.md): a rig writes its scenario as YAML text that the ordinary loader parses
// (so `--export-config` gives a file `soydem run` runs), then drives the procedure through
// the Runner: fill, settle until at rest (or a time limit), open the plugboard (a wall group
// given a Motion::translate_by), run until at rest / off the deck (or a time limit), measure.
#pragma once

#include "soydem/angle.hpp"
#include "soydem/runner.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace soydem::rigs {

// One named numeric parameter of a rig: every assumed dimension is one of these.
struct RigParam {
  std::string name;     // option name without "--": "deck-width"
  double value = 0;     // SI (m, m/s, s) or degrees for angles, or a count
  std::string unit;     // "m", "deg", "m/s", "s", "1" (a number/count)
  std::string help;
  bool assumed = true;  // not given by the paper
};

// An ordered set of parameters; `set` parses "7.8mm", "0.0078", "11deg", "0.1m/s", "2s".
class RigParams {
 public:
  void add(RigParam p);
  bool has(const std::string& name) const;
  double get(const std::string& name) const;
  // Throws Error naming the parameter for an unknown name or an unreadable value.
  void set(const std::string& name, const std::string& text);
  void set_value(const std::string& name, double value);
  const std::vector<RigParam>& all() const { return params_; }
  nlohmann::json to_json() const;

 private:
  std::vector<RigParam> params_;
  RigParam& find(const std::string& name);
  const RigParam& find(const std::string& name) const;
};

// Parses a value with an optional unit for a parameter of unit `unit`; `what` names it in errors.
double parse_param_value(const std::string& text, const std::string& unit, const std::string& what);
// A value of a parameter of unit `unit` as the options take it: lengths in mm ("7.4 mm"),
// anything else as it is ("9", "1000").
std::string format_param_value(double value, const std::string& unit);
// How a sweep shows a parameter of `unit`: lengths in mm (scale 1e3), a plain number ("1")
// without a unit label, anything else as it is.
struct ShownUnit {
  double scale;
  std::string label;
};
ShownUnit shown_unit(const std::string& unit);

// A rig run that ended without its result, e.g. the piling rig when no angle can be measured
// (after writing the run's summary.json). what() is the full message; brief() one short line
// for where many runs are listed (a sweep's progress line), the full one going into the sweep's
// CSV and JSON.
class RigRunError : public Error {
 public:
  RigRunError(const std::string& message, std::string brief) : Error(message), brief_(std::move(brief)) {}
  const std::string& brief() const { return brief_; }

 private:
  std::string brief_;
};

// What every rig run shares.
struct RigCommon {
  std::string variety = "J-17";
  std::string model = "yan-13";
  std::string contact = "hertz";        // hertz | linear
  std::string multi_contact = "sum";    // sum | restitution
  std::string rolling = "cdt";          // none | cdt | epsd
  std::uint64_t seed = 1;
  bool quick = false;
  int threads = 0;                      // 0: OpenMP default
  std::string out_dir;                  // empty: no files except what the caller asks for
  bool quiet = true;                    // no progress lines
  bool vtk = true;                      // VTK series in out_dir
  bool pictures = true;                 // PNG snapshots (and images) in out_dir
  // SIGINT/SIGTERM stop the run at the end of a step (RunOptions::handle_signals, no checkpoint):
  // the rig writes the run's summary.json (ended_by "signal ...") and throws StoppedBySignal.
  // The CLI sets it; a sweep with it holds a StopSignals around all of its points.
  bool handle_signals = false;
};

// How a settle -> open -> flow run went; every rig result carries these.
struct RigRunInfo {
  double simulated_time_s = 0, wall_time_s = 0;
  double settle_time_s = 0;               // when the plugboard started to open
  std::string ended_by;                   // of the flow / draining phase
  std::string settle_ended_by;
  std::int64_t steps = 0;
  double time_step_s = 0;
  void add_to_json(nlohmann::json& j) const;
};

// ---------------------------------------------------------------------------------------
// Self-flow screening (docs/rig-screening.md).

// The parameters with their defaults for the variety (incline/aperture) and scale.
RigParams screening_params(const std::string& variety, bool quick);

// One seed that passed through the holes: where its centre crossed the deck's bottom face
// (along the deck, deck frame) and where it landed on the receiving box floor (world x).
struct PassedSeed {
  std::int64_t id = 0;
  double crossed_x = 0;        // deck frame x at the crossing
  double crossed_world_x = 0;  // world x at the crossing
  double landed_world_x = 0;   // world x on the floor
  int zone = 0;                // 1..4
  bool extrapolated = false;   // still falling at the end: landing point from free flight
};

struct ScreeningResult : RigRunInfo {
  std::vector<std::size_t> zones_count;   // 5 entries: zones 1-4 (passed), 5 (not passed)
  std::vector<double> zones_percent;      // of `particles`
  double passing_percent = 0;
  std::size_t particles = 0;
  std::vector<PassedSeed> passed;         // every seed counted in zones 1-4
  nlohmann::json to_json(const RigCommon& c) const;
};

// Zone (1..4) of a seed landing at world x on the receiving box floor, whose partitions are
// vertical planes at the world x of `boundaries` (5 increasing values: the upstream end,
// the three partitions, the downstream end). A seed beyond an end lands against that
// end's wall: zone 1 or 4.
int landing_zone(double world_x, const std::vector<double>& boundaries);

// Where a body in free flight from (x, z) with velocity (vx, vz) under gravity g (> 0,
// along -z) reaches the height z_floor: its x there. Throws Error if it never does.
double free_flight_landing_x(double x, double z, double vx, double vz, double g, double z_floor);

// The scenario as YAML text (the plugboard opens at the settle time limit in this text; the
// rig opens it earlier when the charge is at rest).
std::string screening_config(const RigCommon& c, const RigParams& p);
ScreeningResult run_screening(const RigCommon& c, const RigParams& p);

// ---------------------------------------------------------------------------------------
// Piling angle (docs/rig-piling.md).

RigParams piling_params(const std::string& variety, bool quick);

struct PilingResult : RigRunInfo {
  double angle_left_deg = 0, angle_right_deg = 0, angle_mean_deg = 0;
  AngleResult fit;
  // Whether the angles are a piling angle: both slopes measured and each fit's R^2 at least
  // `min_r2` (the rule of `soydem angle --min-r2`). `warnings` says why not.
  bool measured = true;  // false: no angle (run_piling writes summary.json, then throws Error)
  bool reliable = true;
  double min_r2 = 0.5;
  std::vector<std::string> warnings;
  std::size_t particles = 0;             // created
  std::size_t particles_left = 0;        // in the box at the end
  std::string front_view_png, fit_png;   // written when out_dir was given
  nlohmann::json to_json(const RigCommon& c) const;
};

std::string piling_config(const RigCommon& c, const RigParams& p);
PilingResult run_piling(const RigCommon& c, const RigParams& p);

// The front view of the bodies in `sim` (sub-spheres of clumps, true ellipsoids as
// ellipsoids) in `window`: material 255 on 0, as render_front_view.
cv::Mat render_bodies_front_view(const Simulation& sim, const FrontViewWindow& window, double pixels_per_metre);

// ---------------------------------------------------------------------------------------
// Multiple-contact analysis: single particles released on the inclined screening deck.

struct DeckContactResult {
  // histogram[k] = collisions whose largest number of simultaneously touching sub-spheres is k
  // (index 0 unused).
  std::vector<std::size_t> histogram;
  std::size_t collisions = 0;
  std::size_t particles = 0;
  std::vector<std::size_t> collisions_per_particle;
  double simulated_time_s = 0, wall_time_s = 0;
  // SIGINT/SIGTERM (with c.handle_signals, or a StopSignals the caller holds) stop the seed then
  // running; the result is over the seeds that had finished (particles of requested).
  int signal = 0;
  std::size_t requested = 0;
  nlohmann::json to_json(const RigCommon& c) const;
};

RigParams deck_contact_params(const std::string& variety, bool quick);
std::string deck_contact_config(const RigCommon& c, const RigParams& p, int particle_index);
DeckContactResult run_deck_contacts(const RigCommon& c, const RigParams& p, int particles);

// Collision bookkeeping for one body against one wall group, fed once per step with the
// number of its sub-spheres touching: a collision is a continuous run of steps with >= 1.
class CollisionCounter {
 public:
  void observe(int touching_spheres);
  void finish();                                   // closes an open collision
  const std::vector<int>& collisions() const { return peaks_; }  // peak per collision

 private:
  bool in_contact_ = false;
  int peak_ = 0;
  std::vector<int> peaks_;
};

// ---------------------------------------------------------------------------------------
// Sweeps.

struct SweepPoint {
  double value = 0;
  double result = 0;       // the rig's metric; meaningless when failed()
  nlohmann::json details;  // the rig's JSON result (null when failed())
  std::string error;       // why the point's run failed (its soydem::Error); empty: it ran
  std::string error_brief; // the same in one short line (RigRunError::brief, else the error)
  // Stopped by SIGINT/SIGTERM before its result (error says where; not counted as failed).
  bool interrupted = false;
  // The result is what the rig measures (piling: both slopes straight lines, PilingResult::
  // reliable; screening: always). An unreliable result is kept and shown, but it is no point
  // of "stable from": neither its reference (the last result) nor a stable value.
  bool reliable = true;
  bool has_result() const { return error.empty() && !interrupted; }
  bool failed() const { return !error.empty() && !interrupted; }
  bool counts_for_stability() const { return has_result() && reliable; }
};

struct SweepResult {
  std::string rig, param, unit, metric;
  std::vector<SweepPoint> points;  // every value, failed ones included, in the order given
  double tolerance = 0;
  std::optional<double> stable_from;  // first value from which every result is within
                                      // tolerance of the last one (over the points that ran
                                      // with a reliable result: counts_for_stability())
  std::size_t failed() const;         // how many points failed
  std::size_t unreliable() const;     // how many ran with an unreliable result
  // A sweep stopped by SIGINT/SIGTERM: the signal (0: it ran to the end) and the values it did
  // not start. `points` ends with the interrupted one (interrupted()) when the signal came
  // during a point's run, with the last finished one when it came between two.
  int signal = 0;
  std::vector<double> not_run;  // the values not started (a stop by a signal or out of memory)
  // A sweep stopped because memory ran out (OutOfMemoryError from a point's run): its message,
  // naming the point, which is kept as failed; empty when memory sufficed.
  std::string out_of_memory;
  nlohmann::json to_json() const;
};

// One point's run: the rig run with `params`, giving the point's result and details (run_sweep
// sets its value). Throws Error when the run fails.
using SweepPointRun = std::function<SweepPoint(const RigCommon& common, const RigParams& params)>;

// Index of the first point from which every result lies within `tolerance` of the last.
std::size_t stable_from_index(const std::vector<double>& results, double tolerance);

// Runs the rig once per value ("incline", "aperture", "box-length", "box-width",
// "particles" or any rig parameter name). `rig` is "screening" or "piling".
// Throws Error before any run for a bad argument (an unknown rig or parameter, no values, a
// bad tolerance) or a value the rig's config refuses. A point whose run throws Error is kept
// as failed (SweepPoint::error; its brief form is printed on standard error) and the sweep goes on;
// SIGINT/SIGTERM (with c.handle_signals, or within a StopSignals the caller holds) stop it:
// the point whose run they stopped (StoppedBySignal) is kept as interrupted, the later values
// are not run (SweepResult::signal, not_run), and the result is returned as usual; out of
// memory (OutOfMemoryError) stops it too, the point kept as failed and the later values not run
// (SweepResult::out_of_memory, not_run; the next point would run out as well), and a raw
// std::bad_alloc is thrown on. `run_point` replaces the rig run (tests); empty: the rig.
SweepResult run_sweep(const std::string& rig, const RigCommon& c, const RigParams& base, const std::string& param,
                      const std::vector<double>& values, double tolerance, const SweepPointRun& run_point = {});
// Columns: the value, the metric, `error` (empty for a point that ran; a failed point's
// metric cell is empty; an interrupted point's says "interrupted: ...") and `reliable`
// (true / false; empty for a point without a result).
void write_sweep_csv(const SweepResult& r, const std::string& path);
// The points that ran as a curve (an unreliable one as a hollow orange circle, off the curve);
// failed values as red crosses on the x axis.
void write_sweep_plot(const SweepResult& r, const std::string& path);
// The plot's note under its title: the failed points, the unreliable ones, a stop by a signal
// ("" when there is nothing to say).
std::string sweep_plot_note(const SweepResult& r);

}  // namespace soydem::rigs
