// The self-flow screening rig (docs/rig-screening.md). Deck frame: x down the slope along
// the deck, y across, z normal to the deck (top face z = 0); the deck, its side walls, the
// charging box and the plugboard share the pose "rotate by the incline about +y".
#include "rigs/rig_support.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <cmath>
#include <unordered_map>

namespace soydem::rigs {

using detail::num;
using detail::vec;

namespace {

double variety_incline(const std::string& variety) {
  const std::string v = find_variety(variety).name;
  return v == "Z-39" ? 15.0 : 11.0;  // S-42 not stated in the paper: assumed 11 deg
}
double variety_aperture(const std::string& variety) {
  const std::string v = find_variety(variety).name;
  return v == "Z-39" ? 8.2e-3 : 7.8e-3;  // S-42 assumed 7.8 mm
}

Quat deck_rotation(double incline_deg) { return Quat(Eigen::AngleAxisd(incline_deg * kPi / 180, Vec3::UnitY())); }

}  // namespace

RigParams screening_params(const std::string& variety, bool quick) {
  const std::string v = find_variety(variety).name;
  RigParams p;
  p.add({"particles", quick ? 60.0 : 1000.0, "1", "number of seeds dropped into the charging box", false});
  p.add({"incline", variety_incline(v), "deg", "deck inclination to the horizontal (paper: J-17 11, Z-39 15)",
         v == "S-42"});
  p.add({"aperture", variety_aperture(v), "m", "aperture (hole) diameter (paper: J-17 7.8 mm, Z-39 8.2 mm)",
         v == "S-42"});
  p.add({"pitch-factor", 1.4, "1", "hole centre pitch / aperture (staggered 60 deg lattice)", true});
  p.add({"box-width", quick ? 0.05 : 0.1, "m", "width of the deck and of the charging box between the side walls",
         true});
  p.add({"box-length", quick ? 0.05 : 0.1, "m", "charging box length along the deck (its unperforated section)",
         true});
  p.add({"box-height", quick ? 0.1 : 0.15, "m",
         "height of the charging box, side walls and plugboard (extended if the initial lattice needs it)", true});
  p.add({"perforated-length", quick ? 0.2 : 0.4, "m", "length of the perforated section (4 equal zones below)",
         true});
  p.add({"deck-thickness", 1e-3, "m", "sheet thickness of the deck", true});
  p.add({"plug-speed", quick ? 0.3 : 0.1, "m/s", "plugboard speed, perpendicular to the deck", true});
  p.add({"plug-lift", quick ? 0.03 : 0.04, "m", "plugboard travel", true});
  p.add({"size-sd", 0.04, "1", "relative standard deviation of L, W, T (0: all seeds the mean size)", true});
  p.add({"rest-speed", 0.01, "m/s", "at rest when the mean kinetic energy is that of this speed", true});
  p.add({"settle-time", quick ? 0.4 : 1.0, "s", "longest settling before the plugboard opens", true});
  p.add({"run-time", quick ? 1.5 : 4.0, "s", "longest flow after the plugboard opens", true});
  p.add({"receiver-depth", quick ? 0.03 : 0.05, "m",
         "receiving box floor below the lowest point of the deck; seeds are counted where they land on it", true});
  p.add({"vtk-interval", 0.05, "s", "simulated time between VTK frames", true});
  return p;
}

std::string screening_config(const RigCommon& c, const RigParams& p) {
  const double theta = p.get("incline"), D = p.get("aperture"), W = p.get("box-width"), Lb = p.get("box-length"),
               Hb = p.get("box-height");
  const double n = p.get("particles");
  if (!(theta >= 0 && theta < 60)) throw Error(fmt::format("--incline: expected 0 to 60 deg, got {}", theta));
  for (const char* k : {"aperture", "box-width", "box-length", "box-height", "perforated-length", "deck-thickness",
                        "plug-speed", "plug-lift", "settle-time", "run-time", "receiver-depth", "vtk-interval",
                        "rest-speed"})
    if (!(p.get(k) > 0)) throw Error(fmt::format("--{}: must be greater than zero", k));
  if (!(p.get("pitch-factor") > 1)) throw Error("--pitch-factor: the hole pitch must exceed the aperture (> 1)");
  if (!(n >= 1)) throw Error("--particles: at least one seed");
  if (D * p.get("pitch-factor") > W)
    throw Error(fmt::format("--aperture, --pitch-factor: the holes do not fit across the deck width: their pitch "
                            "(aperture x pitch-factor = {:g} mm) is wider than the deck (--box-width {:g} mm)",
                            D * p.get("pitch-factor") * 1e3, W * 1e3));
  const double sd = detail::size_sd(p);
  const double r = detail::max_bounding_radius(c, sd);
  // fill_region works in a frame rotated like the deck and returns world coordinates of the
  // box placed with its lower corner at the deck origin: exactly the deck pose.
  const detail::FillRegion fill =
      detail::fill_region(Lb, W, Hb, theta, static_cast<std::size_t>(n), r, "screening charging box");
  const Aabb& region = fill.region;
  const double Hw = fill.wall_height;
  const Quat q = deck_rotation(theta);
  const double total = p.get("settle-time") + p.get("run-time");
  const Vec3 plug_v = q * Vec3(0, 0, p.get("plug-speed"));
  std::string s = "# soydem self-flow screening rig (docs/rig-screening.md); lengths in m.\n";
  // {:g} in the comment: the shortest round trip of D * 1e3 said "aperture 8.200000000000001 mm" (Z-39).
  s += fmt::format("# variety {}, model {}, incline {:g} deg, aperture {:g} mm\n", find_variety(c.variety).name,
                   model_label(canonical_model_name(c.model)), theta, D * 1e3);
  s += detail::yaml_header(c, total);
  s += "walls:\n";
  if (Hw > Hb)
    s += fmt::format("# walls extended to {:.1f} mm to hold the initial lattice (box-height {} mm)\n", Hw * 1e3,
                     num(Hb * 1e3));
  s += detail::deck_walls_yaml(p, Hw);
  s += "  - name: plugboard\n    type: rectangle\n    material: organic-glass\n";
  s += fmt::format("    center: {}\n    u: [0, 1, 0]\n    v: [0, 0, 1]\n    half_u: {}\n    half_v: {}\n",
                   vec(Vec3(Lb, 0, Hw / 2)), num(W / 2), num(Hw / 2));
  s += "    " + detail::deck_pose_yaml(theta) + "\n";
  s += fmt::format("    motion: {{start: {}, velocity: {}, distance: {}}}\n", num(p.get("settle-time")), vec(plug_v),
                   num(p.get("plug-lift")));
  s += detail::yaml_fill_factory(c, static_cast<std::size_t>(n), region, sd);
  s += fmt::format("outputs:\n  vtk: {}\n", num(p.get("vtk-interval")));
  return s;
}

int landing_zone(double world_x, const std::vector<double>& b) {
  if (b.size() != 5) throw Error("landing_zone: expected 5 zone boundaries");
  for (int k = 1; k < 4; ++k)
    if (world_x < b[k]) return k;
  return 4;
}

double free_flight_landing_x(double x, double z, double vx, double vz, double g, double z_floor) {
  if (!(g > 0)) throw Error("free_flight_landing_x: gravity must point down (g > 0)");
  if (z <= z_floor) return x;
  // z + vz t - g t^2 / 2 = z_floor, the positive root.
  const double t = (vz + std::sqrt(vz * vz + 2 * g * (z - z_floor))) / g;
  return x + vx * t;
}

nlohmann::json ScreeningResult::to_json(const RigCommon& c) const {
  nlohmann::json j;
  detail::add_common_json(j, "screening", c);
  j["zones_count"] = zones_count;
  j["zones_percent"] = zones_percent;
  j["passing_percent"] = passing_percent;
  j["particles"] = particles;
  add_to_json(j);
  double drift = 0;
  int extrapolated = 0;
  for (const auto& s : passed) {
    drift += s.landed_world_x - s.crossed_world_x;
    extrapolated += s.extrapolated ? 1 : 0;
  }
  j["landing_drift_mean_m"] = passed.empty() ? 0.0 : drift / static_cast<double>(passed.size());
  j["landings_extrapolated"] = extrapolated;
  return j;
}

ScreeningResult run_screening(const RigCommon& c, const RigParams& p) {
  const std::string yaml = screening_config(c, p);
  Scenario sc = detail::load_rig(yaml, "screening rig");
  detail::WorkDir dir(c.out_dir);
  Simulation& sim = *sc.sim;
  const Pose deck{deck_rotation(p.get("incline")), Vec3::Zero()};
  const double Lb = p.get("box-length"), Lp = p.get("perforated-length"), t = p.get("deck-thickness");
  // The receiving box: a horizontal floor receiver-depth below the lowest point of the
  // deck, vertical partitions below the zone boundaries of the deck's bottom face.
  const double floor_z = deck.to_world(Vec3(Lb + Lp, 0, -t)).z() - p.get("receiver-depth");
  std::vector<double> bounds;
  for (int k = 0; k <= 4; ++k) bounds.push_back(deck.to_world(Vec3(Lb + k * Lp / 4, 0, -t)).x());
  const double g = -sim.settings().gravity.z();
  ScreeningResult res;
  res.particles = sim.bodies().size();
  res.zones_count.assign(5, 0);
  // Seeds whose centre passed below the deck's bottom face through the perforated section.
  std::unordered_map<std::int64_t, PassedSeed> falling;
  auto land = [&](PassedSeed s, double world_x, bool extrapolated) {
    s.landed_world_x = world_x;
    s.zone = landing_zone(world_x, bounds);
    s.extrapolated = extrapolated;
    ++res.zones_count[s.zone - 1];
    res.passed.push_back(s);
  };
  detail::Procedure proc = detail::make_procedure(p, deck.rotation * Vec3(0, 0, p.get("plug-speed")),
                                                  p.get("plug-lift"));
  proc.per_check = [&](Simulation& s) {
    const BodyArrays& b = s.bodies();
    bool any_gone = false;
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (falling.count(b.id[i])) {
        any_gone = any_gone || b.position[i].z() <= floor_z;
        continue;
      }
      const Vec3 local = deck.to_local(b.position[i]);
      if (local.z() >= -t) continue;
      if (local.x() > Lb + Lp || local.x() < Lb) {
        any_gone = true;  // off the lower end: not passed, zone 5
        continue;
      }
      falling[b.id[i]] = PassedSeed{b.id[i], local.x(), b.position[i].x(), 0, 0, false};
      any_gone = any_gone || b.position[i].z() <= floor_z;
    }
    if (!any_gone) return;
    s.remove_bodies([&](std::size_t i) {
      const BodyArrays& bb = s.bodies();
      auto it = falling.find(bb.id[i]);
      if (it == falling.end()) {
        const Vec3 local = deck.to_local(bb.position[i]);
        if (local.z() >= -t) return false;
        ++res.zones_count[4];
        return true;
      }
      if (bb.position[i].z() > floor_z) return false;
      land(it->second, bb.position[i].x(), false);
      falling.erase(it);
      return true;
    });
  };
  proc.done = [](const Simulation& s) { return s.bodies().size() == 0 ? std::string("all seeds left the deck") : ""; };
  const detail::ProcedureOutcome o = detail::run_procedure(sc, c, dir, proc);
  // Seeds still present: falling below the deck (their free-flight landing point) or on it (zone 5).
  const BodyArrays& b = sim.bodies();
  for (std::size_t i = 0; i < b.size(); ++i) {
    auto it = falling.find(b.id[i]);
    if (it == falling.end()) {
      ++res.zones_count[4];
      continue;
    }
    const Vec3& x = b.position[i];
    const Vec3& v = b.velocity[i];
    land(it->second, free_flight_landing_x(x.x(), x.z(), v.x(), v.z(), g, floor_z), true);
  }
  res.zones_percent.resize(5);
  std::size_t passed = 0;
  for (int z = 0; z < 5; ++z) {
    res.zones_percent[z] = 100.0 * static_cast<double>(res.zones_count[z]) / static_cast<double>(res.particles);
    if (z < 4) passed += res.zones_count[z];
  }
  res.passing_percent = 100.0 * static_cast<double>(passed) / static_cast<double>(res.particles);
  detail::fill_run_info(res, o, sim);
  detail::write_rig_summary(sc, dir, o.report, res.to_json(c), p);
  return res;
}

}  // namespace soydem::rigs
