#include "rigs/rig_support.hpp"

#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

namespace soydem::rigs::detail {

namespace fs = std::filesystem;

std::string num(double v) { return fmt::format("{}", v); }  // shortest text that reads back exactly
std::string vec(const Vec3& v) { return fmt::format("[{}, {}, {}]", num(v.x()), num(v.y()), num(v.z())); }

std::string yaml_header(const RigCommon& c, double duration, double time_step_safety) {
  // Validate the names early so the error names the option, not the generated text.
  const std::string variety = find_variety(c.variety).name;
  const std::string model = canonical_model_name(c.model);
  parse_normal_law(c.contact, "--contact");
  parse_multi_contact(c.multi_contact, "--multi-contact");
  parse_rolling_law(c.rolling, "--rolling");
  std::string s;
  s += "simulation:\n";
  s += fmt::format("  duration: {}\n", num(duration));
  s += fmt::format("  seed: {}\n", c.seed);
  if (c.threads > 0) s += fmt::format("  threads: {}\n", c.threads);
  if (time_step_safety > 0) s += fmt::format("  time_step_safety: {}\n", num(time_step_safety));
  s += "contact:\n";
  s += fmt::format("  law: {}\n  rolling: {}\n  multi_contact: {}\n", c.contact, c.rolling, c.multi_contact);
  s += fmt::format("presets: [{}]\n", variety);
  s += "templates:\n  seed:\n    material: soybean\n";
  s += fmt::format("    model: {}\n    variety: {}\n", model, variety);
  return s;
}

std::string yaml_fill_factory(const RigCommon& c, std::size_t count, const Aabb& region, double size_sd) {
  std::string s = "factories:\n  - name: fill\n    template: seed\n";
  s += fmt::format("    count: {}\n    method: lattice\n    gap: {}\n    seed: {}\n", count, num(kFillGap), c.seed);
  s += fmt::format("    region: {{lo: {}, hi: {}}}\n", vec(region.lo), vec(region.hi));
  if (size_sd > 0) s += fmt::format("    size_distribution: {{relative_sd: {}, truncation_sd: 2.5}}\n", num(size_sd));
  else s += "    # no size_distribution: size-sd 0, every seed the variety's mean size\n";
  return s;
}

double size_sd(const RigParams& p) {
  const double sd = p.get("size-sd");
  if (!(sd >= 0 && sd <= kMaxRelativeSd))
    throw Error(fmt::format("--size-sd: the relative standard deviation of the seed sizes L, W, T must lie in "
                            "[0, {:g}] (0: every seed the mean size), got {:g}",
                            kMaxRelativeSd, sd));
  return sd;
}

double max_bounding_radius(const RigCommon& c, double size_sd) {
  const VarietyPreset& v = find_variety(c.variety);
  const ParticleModel m = build_model(c.model, v.size, v.name);
  const BodyTemplate t = make_body_template(m, v.soybean.density, 0, MassConvention::Union, MassOptions::fast());
  return t.bounding_radius * (1 + 2.5 * size_sd) * 1.02;
}

FillRegion fill_region(double length, double width, double height, double incline_deg, std::size_t count, double r,
                       const std::string& what) {
  const double th = incline_deg * kPi / 180, cs = std::cos(th), sn = std::sin(th);
  const double m = 0.1 * r;  // clearance from the walls
  const double spacing = 2 * r * (1 + kFillGap);
  auto sites = [&](double size) { return size < 2 * r ? 0L : static_cast<long>(std::floor((size - 2 * r) / spacing + 1e-9)) + 1; };
  const long ny = sites(width - 2 * m);
  if (ny < 1) throw Error(fmt::format("{}: the box is narrower than one seed", what));
  double h = 2 * r + 1e-9;
  for (int iter = 0; iter < 100000; ++iter) {
    // World box [xa, xb] x [za, za + h] whose corners stay inside the tilted box.
    const double w = (length - 2 * m - h * sn) / cs;
    const long nx = sites(w);
    const long per_layer = nx * ny;
    if (per_layer < 1) break;
    const long layers = static_cast<long>((count + per_layer - 1) / per_layer);
    const double h_needed = (layers - 1) * spacing + 2 * r + 1e-9;
    if (h_needed <= h + 1e-12) {
      const double za = m * (cs - sn) - h * sn * sn + 1e-9;
      const double xa = (m + (za + h) * sn) / cs;
      const double xb = xa + w;
      const double top = xb * sn + (za + h) * cs;  // local height of the highest corner
      FillRegion f;
      f.region.lo = Vec3(xa, -width / 2 + m, za);
      f.region.hi = Vec3(xb, width / 2 - m, za + h);
      // Like a virtual insertion box on top of the real one (EDEM, LIGGGHTS): the real
      // height stays the user's, the walls only go up as far as the lattice needs.
      f.wall_height = std::max(height, top + m);
      return f;
    }
    h = h_needed;
  }
  throw Error(fmt::format("{}: the box is too short along the incline to hold a lattice of {} seeds "
                          "(lengthen the box, lower the incline or place fewer seeds)",
                          what, count));
}

bool at_rest(const Simulation& sim, double v_rest, const std::function<bool(const Simulation&, std::size_t)>& counts) {
  double mass = 0, ke = 0;
  for (std::size_t i = 0; i < sim.bodies().size(); ++i) {
    if (counts && !counts(sim, i)) continue;
    mass += sim.bodies().mass[i];
    ke += sim.kinetic_energy(i);
  }
  return mass == 0 || ke < 0.5 * mass * v_rest * v_rest;
}

WorkDir::WorkDir(const std::string& requested) {
  if (!requested.empty()) {
    path_ = requested;
    std::error_code ec;
    fs::create_directories(path_, ec);
    if (ec) throw Error(fmt::format("cannot create the output folder '{}': {}", path_, ec.message()));
    return;
  }
  std::random_device rd;
  for (int i = 0; i < 100 && path_.empty(); ++i) {
    const fs::path p = fs::temp_directory_path() / fmt::format("soydem-rig-{:08x}", rd());
    std::error_code ec;
    if (fs::create_directory(p, ec)) path_ = p.string();
  }
  if (path_.empty()) throw Error("cannot create a temporary folder for the rig run");
  temporary_ = true;
}

WorkDir::~WorkDir() {
  if (!temporary_) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

Scenario load_rig(const std::string& yaml, const std::string& name) {
  Scenario sc = load_scenario_text(yaml, name);
  for (const std::string& w : sc.warnings) fmt::print(stderr, "warning: {}\n", w);  // a rig's fill should have none
  return sc;
}

ProcedureOutcome run_procedure(Scenario& sc, const RigCommon& c, const WorkDir& dir, const Procedure& p) {
  Simulation& sim = *sc.sim;
  int plug = -1;
  for (std::size_t g = 0; g < sim.wall_groups().size(); ++g)
    if (sim.wall_groups()[g].name == p.plug_group) plug = static_cast<int>(g);
  if (plug < 0) throw Error(fmt::format("rig: no wall group '{}'", p.plug_group));
  if (dir.temporary() || !c.vtk) sc.outputs.vtk_interval = 0;
  RunOptions ro = rig_run_options(c, dir);
  // The Runner's default blow-up check (every 100 steps) with its copy of the state for
  // last_good_state.ckpt: the copy reuses one buffer and costs about 0.3 % of a run.
  Runner runner(sc, ro);

  ProcedureOutcome out;
  bool flowing = false, mid_written = false;
  double open_time = p.settle_limit;
  const double open_duration = p.plug_distance / p.plug_velocity.norm();
  const bool pictures = c.pictures && !dir.temporary();
  const fs::path d(dir.path());
  std::string end_reason;
  auto open_now = [&](double t, const std::string& why) {
    if (p.on_open) p.on_open(sim);
    flowing = true;
    open_time = t;
    out.settle_ended_by = why;
    sim.wall_groups()[plug].motion = Motion::translate_by(t, p.plug_velocity, p.plug_distance);
    if (pictures) runner.write_snapshot((d / "snapshot_settled.png").string());
  };
  auto observe = [&](const Simulation&) {
    if (sim.step_count() % p.check_every != 0) return;
    const double t = sim.time();
    if (p.per_check) p.per_check(sim);
    if (!flowing) {
      if (t >= p.settle_min && at_rest(sim, p.v_rest)) open_now(t, "at rest");
      else if (t + 0.5 * sim.dt() >= p.settle_limit) open_now(t, "settle time limit");
      return;
    }
    if (!mid_written && t >= open_time + p.mid_snapshot_after) {
      mid_written = true;
      if (pictures) runner.write_snapshot((d / "snapshot_mid.png").string());
    }
    if (p.done) {
      const std::string why = p.done(sim);
      if (!why.empty()) {
        end_reason = why;
        return;
      }
    }
    if (t >= open_time + open_duration + p.flow_min && at_rest(sim, p.v_rest, p.rest_counts)) end_reason = "at rest";
    else if (t >= open_time + p.run_limit) end_reason = "time limit";
  };
  auto stop = [&](const Simulation&) { return end_reason; };
  out.report = runner.run(stop, observe);
  if (const int sig = out.report.signal; sig != 0) {
    // Stopped by SIGINT/SIGTERM: no result, but the run's summary says how far it got.
    if (!dir.temporary()) {
      RunReport rep = out.report;
      rep.results = {{"interrupted", true}, {"phase", flowing ? "flow" : "settling"}};
      runner.write_summary(rep);
    }
    throw StoppedBySignal(
        fmt::format("{} stopped by {} at t = {:.4g} s (step {}, {}), before its result{}", sc.source,
                    stop_signal_name(sig), sim.time(), sim.step_count(),
                    flowing ? fmt::format("{:.4g} s after the plugboard opened", sim.time() - open_time) : "settling",
                    dir.temporary() ? "" : fmt::format("; the run's summary.json is in '{}'", dir.path())),
        sig);
  }
  if (out.report.ended_by == "duration") out.report.ended_by = "time limit";
  if (!flowing) out.settle_ended_by = "settle time limit (never opened)";
  out.open_time = open_time;
  if (pictures) runner.write_snapshot((d / "snapshot_end.png").string());
  return out;
}

Procedure make_procedure(const RigParams& p, const Vec3& plug_velocity, double plug_distance) {
  Procedure proc;
  proc.plug_group = "plugboard";
  proc.plug_velocity = plug_velocity;
  proc.plug_distance = plug_distance;
  proc.settle_limit = p.get("settle-time");
  proc.run_limit = p.get("run-time");
  proc.v_rest = p.get("rest-speed");
  return proc;
}

void fill_run_info(RigRunInfo& info, const ProcedureOutcome& o, const Simulation& sim) {
  info.simulated_time_s = o.report.simulated_time;
  info.wall_time_s = o.report.wall_time;
  info.settle_time_s = o.open_time;
  info.ended_by = o.report.ended_by;
  info.settle_ended_by = o.settle_ended_by;
  info.steps = o.report.steps;
  info.time_step_s = sim.dt();
}

void add_common_json(nlohmann::json& j, const std::string& rig, const RigCommon& c) {
  j["rig"] = rig;
  j["variety"] = find_variety(c.variety).name;
  j["model"] = model_label(canonical_model_name(c.model));
  j["contact"] = c.contact;
  j["multi_contact"] = c.multi_contact;
  j["rolling"] = c.rolling;
  j["seed"] = c.seed;
}

void write_rig_summary(Scenario& sc, const WorkDir& dir, const RunReport& report, nlohmann::json results,
                       const RigParams& p) {
  if (dir.temporary()) return;
  RunReport rep = report;
  rep.results = std::move(results);
  rep.results["params"] = p.to_json();
  RunOptions opts;
  opts.out_dir = dir.path();
  opts.quiet = true;
  Runner(sc, opts).write_summary(rep);
}

RunOptions rig_run_options(const RigCommon& c, const WorkDir& dir) {
  RunOptions ro;
  ro.out_dir = dir.path();
  ro.quiet = c.quiet;
  ro.handle_signals = c.handle_signals;
  ro.checkpoint_on_signal = false;  // a rig's run is not resumed from a checkpoint: it is run again
  return ro;
}

RunOptions quiet_run_options(Scenario& sc, const RigCommon& c, const WorkDir& dir) {
  sc.outputs.vtk_interval = 0;
  sc.outputs.trajectory_interval = 0;
  sc.outputs.contact_interval = 0;
  sc.outputs.snapshot_times.clear();
  sc.outputs.directory = dir.path();
  return rig_run_options(c, dir);
}

std::string deck_pose_yaml(double incline_deg) {
  return fmt::format("pose: {{rotation: {{axis: [0, 1, 0], angle_deg: {}}}}}", num(incline_deg));
}

std::string deck_walls_yaml(const RigParams& p, double wall_height) {
  const double D = p.get("aperture"), W = p.get("box-width"), Lb = p.get("box-length"),
               Lp = p.get("perforated-length");
  const std::string pose = deck_pose_yaml(p.get("incline"));
  std::string s;
  s += "  - name: deck\n    type: perforated_plate\n    material: galvanized-steel\n";
  s += fmt::format("    length: {}\n    width: {}\n    thickness: {}\n    hole_diameter: {}\n    pitch: {}\n",
                   num(Lb + Lp), num(W), num(p.get("deck-thickness")), num(D), num(D * p.get("pitch-factor")));
  s += fmt::format("    lattice: staggered\n    perforated_x0: {}\n    perforated_x1: {}\n", num(Lb), num(Lb + Lp));
  s += "    " + pose + "\n";
  s += "  - name: side-walls\n    type: box\n    material: organic-glass\n";
  s += fmt::format("    lo: {}\n    hi: {}\n    faces: [x-, y-, y+]\n", vec(Vec3(0, -W / 2, 0)),
                   vec(Vec3(Lb + Lp, W / 2, wall_height)));
  s += "    " + pose + "\n";
  return s;
}

}  // namespace soydem::rigs::detail

namespace soydem::rigs {

void RigRunInfo::add_to_json(nlohmann::json& j) const {
  j["simulated_time_s"] = simulated_time_s;
  j["wall_time_s"] = wall_time_s;
  j["settle_time_s"] = settle_time_s;
  j["ended_by"] = ended_by;
  j["settle_ended_by"] = settle_ended_by;
  j["steps"] = steps;
  j["time_step_s"] = time_step_s;
}

}  // namespace soydem::rigs
