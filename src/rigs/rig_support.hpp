// Shared pieces of the rigs: YAML text helpers, the fill region, the at-rest test and the
// settle -> open plugboard -> flow procedure driven through the Runner.
#pragma once

#include "soydem/rigs.hpp"

#include <functional>
#include <string>

namespace soydem::rigs::detail {

std::string num(double v);
std::string vec(const Vec3& v);
// The simulation/contact/presets/templates part of a rig config; the template is "seed".
// time_step_safety > 0 sets simulation.time_step_safety (fraction of the Rayleigh time).
std::string yaml_header(const RigCommon& c, double duration, double time_step_safety = 0);
// The factory entry that fills `region` with `count` seeds of the template "seed".
std::string yaml_fill_factory(const RigCommon& c, std::size_t count, const Aabb& region, double size_sd);

// The rig's `size-sd` (relative standard deviation of L, W, T), checked against the range the
// loader accepts for factories.size_distribution.relative_sd (kMaxRelativeSd): Error
// naming --size-sd otherwise.
double size_sd(const RigParams& p);
// Largest bounding radius a seed of the model can have with sizes up to 2.5 sd above the mean.
double max_bounding_radius(const RigCommon& c, double size_sd);
// Spacing of the factory lattice for that radius (the factory uses gap 0.05).
constexpr double kFillGap = 0.05;

// The initial lattice of a rig: an axis-aligned world box inside the box
// [0, length] x [-width/2, width/2] x [0, wall_height] of a frame rotated by `incline_deg`
// about +y, tall enough to hold `count` lattice sites of bounding radius `r`.
// wall_height is the rig's `box-height`, or more when the lattice needs it: the walls are
// then extended upward just enough to hold it (a loose lattice at bounding-sphere spacing
// fills about a fifth of its volume, the settled bed about three fifths).
// Throws Error naming `what` when the footprint cannot hold one seed.
struct FillRegion {
  Aabb region;
  double wall_height = 0;  // local height of the walls, >= the requested height
};
FillRegion fill_region(double length, double width, double height, double incline_deg, std::size_t count, double r,
                       const std::string& what);

// Mean kinetic energy per body below that of the mean body moving at v_rest, over the bodies
// `counts(sim, slot)` selects (empty: all; none selected: at rest).
bool at_rest(const Simulation& sim, double v_rest,
             const std::function<bool(const Simulation&, std::size_t)>& counts = {});

// A working folder: the user's, or a temporary one removed at the end.
class WorkDir {
 public:
  explicit WorkDir(const std::string& requested);
  ~WorkDir();
  const std::string& path() const { return path_; }
  bool temporary() const { return temporary_; }

 private:
  std::string path_;
  bool temporary_ = false;
};

struct Procedure {
  std::string plug_group;            // wall group name of the plugboard
  Vec3 plug_velocity{Vec3::Zero()};  // world
  double plug_distance = 0;
  double settle_min = 0.05;          // s, before this the charge is not tested for rest
  double settle_limit = 1;           // s, the plugboard opens then at the latest
  double run_limit = 5;              // s after the opening
  double v_rest = 0.01;              // m/s
  double flow_min = 0.1;             // s after the plugboard has finished moving
  double mid_snapshot_after = 0.3;   // s after the opening
  int check_every = 20;              // steps between rest / sink checks
  // Called every check_every steps (sinks, counting); may remove bodies.
  std::function<void(Simulation&)> per_check;
  // Extra end condition of the flow phase ("all particles left the deck"); empty string = go on.
  std::function<std::string(const Simulation&)> done;
  // Called when the plugboard opens (may throw Error: the settled charge does not suit the rig).
  std::function<void(const Simulation&)> on_open;
  // The bodies the flow phase's at-rest test looks at (empty: all), e.g. only those still
  // in the piling box, not those falling from the slot towards the sink.
  std::function<bool(const Simulation&, std::size_t)> rest_counts;
};

struct ProcedureOutcome {
  RunReport report;
  double open_time = 0;
  std::string settle_ended_by;
};

ProcedureOutcome run_procedure(Scenario& sc, const RigCommon& c, const WorkDir& dir, const Procedure& p);

// A procedure with the limits every rig reads from its parameters (settle-time, run-time,
// rest-speed) and the plugboard group "plugboard" moving at `velocity` by `distance`.
Procedure make_procedure(const RigParams& p, const Vec3& plug_velocity, double plug_distance);
// Copies the outcome's times, step counts and end reasons.
void fill_run_info(RigRunInfo& info, const ProcedureOutcome& o, const Simulation& sim);
// The keys every rig's JSON carries: rig name, variety, model, laws, seed.
void add_common_json(nlohmann::json& j, const std::string& rig, const RigCommon& c);
// summary.json in a user's output folder (nothing for a temporary one).
void write_rig_summary(Scenario& sc, const WorkDir& dir, const RunReport& report, nlohmann::json results,
                       const RigParams& p);

// A rig's Runner options: its folder, quiet or not, signals stop it without a checkpoint.
RunOptions rig_run_options(const RigCommon& c, const WorkDir& dir);

// The same with no periodic outputs in `dir` (per-seed runs of contacts-on-deck).
RunOptions quiet_run_options(Scenario& sc, const RigCommon& c, const WorkDir& dir);

// The YAML of the screening deck (`deck`, perforated galvanized steel) and the side walls
// with the back wall (`side-walls`, organic glass, `wall_height` high), in the deck pose.
std::string deck_walls_yaml(const RigParams& p, double wall_height);
std::string deck_pose_yaml(double incline_deg);

// Builds the scenario from text (the rig's own text is always valid; errors name the rig).
Scenario load_rig(const std::string& yaml, const std::string& name);

}  // namespace soydem::rigs::detail
