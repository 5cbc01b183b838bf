// The piling-angle rig (docs/rig-piling.md). World frame: box inner x in [0, L],
// y in [-W/2, W/2], floor z = 0; the slot x in [(L - s)/2, (L + s)/2] across the full width is
// closed by the plugboard, which is pulled away along +y (backwards, away from the camera).
#include "rigs/rig_support.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace soydem::rigs {

using detail::num;
using detail::vec;

namespace {
// The front view the rig measures: the inner box, box-length x box-height.
FrontViewWindow box_front_window(const RigParams& p) {
  FrontViewWindow win;
  win.x_min = 0;
  win.x_max = p.get("box-length");
  win.z_min = 0;
  win.z_max = p.get("box-height");
  return win;
}
}  // namespace

RigParams piling_params(const std::string& variety, bool quick) {
  (void)find_variety(variety);
  RigParams p;
  p.add({"particles", quick ? 260.0 : 4000.0, "1", "number of seeds created in the box", false});
  p.add({"box-length", quick ? 0.11 : 0.22, "m", "inner length of the box (paper: 220 mm)", false});
  p.add({"box-width", quick ? 0.02 : 0.048, "m", "inner width of the box (paper: 48 mm)", false});
  p.add({"box-height", quick ? 0.12 : 0.2, "m",
         "height of the box and of the front view (walls extended above it if the initial lattice needs it)", true});
  p.add({"slot-length", quick ? 0.022 : 0.04, "m", "length of the slot in the middle of the floor, full width", true});
  p.add({"plug-speed", quick ? 0.5 : 0.1, "m/s", "plugboard speed (pulled along +y)", true});
  p.add({"plug-travel", quick ? 0.025 : 0.06, "m", "plugboard travel (more than the box width)", true});
  p.add({"size-sd", 0.04, "1", "relative standard deviation of L, W, T (0: all seeds the mean size)", true});
  p.add({"rest-speed", 0.01, "m/s", "at rest when the mean kinetic energy is that of this speed", true});
  p.add({"settle-time", quick ? 0.3 : 1.5, "s", "longest settling before the plugboard opens", true});
  p.add({"run-time", quick ? 1.5 : 3.0, "s", "longest draining after the plugboard opens", true});
  p.add({"sink-depth", quick ? 0.01 : 0.02, "m", "seeds this far below the floor are removed", true});
  p.add({"pixels-per-mm", 4.0, "1", "scale of the rendered front view", true});
  p.add({"vtk-interval", 0.05, "s", "simulated time between VTK frames", true});
  p.add({"time-step-safety", quick ? 0.25 : 0.15, "1",
         "time step as a fraction of the Rayleigh time of the smallest sub-sphere", true});
  p.add({"min-r2", 0.5, "1",
         "a slope whose line fit has R^2 below this (0..1) makes the angle unreliable (as soydem angle --min-r2)",
         false});
  return p;
}

std::string piling_config(const RigCommon& c, const RigParams& p) {
  for (const char* k : {"box-length", "box-width", "box-height", "slot-length", "plug-speed", "plug-travel",
                        "settle-time", "run-time", "sink-depth", "pixels-per-mm", "vtk-interval", "rest-speed"})
    if (!(p.get(k) > 0)) throw Error(fmt::format("--{}: must be greater than zero", k));
  const double L = p.get("box-length"), W = p.get("box-width"), H = p.get("box-height"), s = p.get("slot-length");
  if (!(s < 0.8 * L)) throw Error("--slot-length: the slot must be shorter than the box");
  // The front view (box-length x box-height at pixels-per-mm) is rendered after the run: check
  // its size now, against render_front_view's limit, rather than after the run.
  const FrontViewWindow win = box_front_window(p);
  auto pixels = [&](double ppmm) {
    const auto [cols, rows] = front_view_pixels(win, ppmm * 1e3);
    return cols * rows;
  };
  const double ppmm = p.get("pixels-per-mm");
  if (!std::isfinite(ppmm) || pixels(ppmm) > kMaxFrontViewPixels) {
    double most = std::floor(1e4 / std::sqrt(L * 1e3 * H * 1e3) * 1e3) / 1e3;  // to 0.001
    while (most > 0.001 && pixels(most) > kMaxFrontViewPixels) most -= 0.001;
    const auto [cols, rows] = front_view_pixels(win, ppmm * 1e3);
    throw Error(fmt::format("--pixels-per-mm: {:g} gives a {:.0f} x {:.0f} pixel front view of the {:g} x {:g} mm "
                            "box (box-length x box-height), more than 10^8 pixels; at most {:.3f} for this box",
                            ppmm, cols, rows, L * 1e3, H * 1e3, most));
  }
  const double n = p.get("particles");
  if (!(n >= 1)) throw Error("--particles: at least one seed");
  const double min_r2 = p.get("min-r2");
  if (!(min_r2 >= 0 && min_r2 <= 1)) throw Error(fmt::format("--min-r2: must be in [0, 1], got {}", min_r2));
  const double sd = detail::size_sd(p);
  const double r = detail::max_bounding_radius(c, sd);
  const detail::FillRegion fill = detail::fill_region(L, W, H, 0.0, static_cast<std::size_t>(n), r, "piling box");
  const Aabb& region = fill.region;
  const double side = (L - s) / 2;
  std::string y = "# soydem piling-angle rig (docs/rig-piling.md); lengths in m.\n";
  y += fmt::format("# variety {}, model {}, box {} x {} x {} mm, slot {} mm\n", find_variety(c.variety).name,
                   model_label(canonical_model_name(c.model)), num(L * 1e3), num(W * 1e3), num(H * 1e3),
                   num(s * 1e3));
  if (fill.wall_height > H)
    y += fmt::format("# walls extended to {:.1f} mm to hold the initial lattice (box-height {} mm)\n",
                     fill.wall_height * 1e3, num(H * 1e3));
  const double safety = p.get("time-step-safety");
  if (!(safety > 0 && safety <= 0.4)) throw Error("--time-step-safety: expected more than 0 and at most 0.4");
  y += detail::yaml_header(c, p.get("settle-time") + p.get("run-time"), safety);
  y += "walls:\n";
  y += "  - name: box\n    type: box\n    material: organic-glass\n";
  y += fmt::format("    lo: {}\n    hi: {}\n    faces: [x-, x+, y-, y+]\n", vec(Vec3(0, -W / 2, 0)),
                   vec(Vec3(L, W / 2, fill.wall_height)));
  for (int k = 0; k < 2; ++k) {
    y += fmt::format("  - name: floor-{}\n    type: rectangle\n    material: organic-glass\n", k == 0 ? "left" : "right");
    y += fmt::format("    center: {}\n    u: [1, 0, 0]\n    v: [0, 1, 0]\n    half_u: {}\n    half_v: {}\n",
                     vec(Vec3(k == 0 ? side / 2 : L - side / 2, 0, 0)), num(side / 2), num(W / 2));
  }
  y += "  - name: plugboard\n    type: rectangle\n    material: organic-glass\n";
  y += fmt::format("    center: {}\n    u: [1, 0, 0]\n    v: [0, 1, 0]\n    half_u: {}\n    half_v: {}\n",
                   vec(Vec3(L / 2, 0, 0)), num(s / 2), num(W / 2));
  y += fmt::format("    motion: {{start: {}, velocity: {}, distance: {}}}\n", num(p.get("settle-time")),
                   vec(Vec3(0, p.get("plug-speed"), 0)), num(p.get("plug-travel")));
  y += detail::yaml_fill_factory(c, static_cast<std::size_t>(n), region, sd);
  y += fmt::format("outputs:\n  vtk: {}\n", num(p.get("vtk-interval")));
  return y;
}

nlohmann::json PilingResult::to_json(const RigCommon& c) const {
  nlohmann::json j;
  detail::add_common_json(j, "piling", c);
  if (measured) {
    j["angle_left_deg"] = angle_left_deg;
    j["angle_right_deg"] = angle_right_deg;
    j["angle_mean_deg"] = angle_mean_deg;
    j["fit"] = angle_result_to_json(fit);
  } else {
    j["angle_left_deg"] = j["angle_right_deg"] = j["angle_mean_deg"] = nullptr;
  }
  j["reliable"] = reliable;
  j["min_r2"] = min_r2;
  j["warnings"] = warnings;
  j["particles"] = particles;
  j["particles_in_box"] = particles_left;
  add_to_json(j);
  if (!front_view_png.empty()) j["front_view_png"] = front_view_png;
  if (!fit_png.empty()) j["fit_png"] = fit_png;
  return j;
}

cv::Mat render_bodies_front_view(const Simulation& sim, const FrontViewWindow& window, double pixels_per_metre) {
  const BodyArrays& b = sim.bodies();
  const SphereArrays& sp = sim.spheres();
  std::vector<Vec3> centres, e_centres, e_axes;
  std::vector<double> radii;
  std::vector<Mat3> e_rot;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const BodyTemplate& t = sim.templates()[b.template_index[i]];
    if (t.kind == ShapeKind::Ellipsoid) {
      // The body's one sphere is only its bounding sphere for the neighbour search.
      e_centres.push_back(b.position[i]);
      e_rot.push_back(b.orientation[i].toRotationMatrix());
      e_axes.push_back(t.semi_axes);
      continue;
    }
    for (int k = b.first_sphere[i]; k < b.first_sphere[i + 1]; ++k) {
      centres.push_back(sp.position[k]);
      radii.push_back(sp.radius[k]);
    }
  }
  cv::Mat image = render_front_view(centres, radii, window, pixels_per_metre);
  if (!e_centres.empty()) draw_front_view_ellipsoids(image, e_centres, e_rot, e_axes, window, pixels_per_metre);
  return image;
}

PilingResult run_piling(const RigCommon& c, const RigParams& p) {
  const std::string yaml = piling_config(c, p);
  Scenario sc = detail::load_rig(yaml, "piling rig");
  detail::WorkDir dir(c.out_dir);
  Simulation& sim = *sc.sim;
  const double sink = -p.get("sink-depth");
  PilingResult res;
  res.particles = sim.bodies().size();
  detail::Procedure proc = detail::make_procedure(p, Vec3(0, p.get("plug-speed"), 0), p.get("plug-travel"));
  proc.per_check = [&](Simulation& s) {
    bool any = false;
    for (const Vec3& x : s.bodies().position) any = any || x.z() < sink;
    if (any) s.remove_bodies([&](std::size_t i) { return s.bodies().position[i].z() < sink; });
  };
  // The front view ends at box-height: a settled bed above it would be cut off (and would
  // overflow a real box of that height).
  const double H = p.get("box-height");
  proc.on_open = [H](const Simulation& s) {
    double top = 0;
    for (std::size_t i = 0; i < s.bodies().size(); ++i)
      top = std::max(top, s.bodies().position[i].z() + s.templates()[s.bodies().template_index[i]].bounding_radius);
    if (top > H)
      throw Error(fmt::format("piling box: the settled seeds reach {:.0f} mm, above the box height of {:.0f} mm "
                              "(the front view would cut the pile off): raise --box-height or place fewer seeds",
                              1e3 * top, 1e3 * H));
  };
  // The pile is what is left in the box: seeds below the floor fall freely to the sink and
  // must not keep the run going.
  proc.rest_counts = [](const Simulation& s, std::size_t i) { return s.bodies().position[i].z() > 0; };
  const detail::ProcedureOutcome o = detail::run_procedure(sc, c, dir, proc);
  res.particles_left = 0;
  for (const Vec3& x : sim.bodies().position) res.particles_left += x.z() > 0 ? 1 : 0;

  const cv::Mat front = render_bodies_front_view(sim, box_front_window(p), p.get("pixels-per-mm") * 1e3);
  AngleOptions ao;
  ao.threshold = 127;  // the rendering is exactly 0 / 255
  ao.option_hints = false;  // soydem angle's --crop, --threshold ... are no options of this rig
  // The same rule as soydem angle --min-r2: a fit with a low R^2 is no straight slope (a few
  // seeds, a pile that did not drain into two slopes). The run's results are kept and the
  // angle is flagged rather than the run refused; no angle at all is an error after
  // summary.json is written.
  res.min_r2 = p.get("min-r2");
  const std::string seeds_left =
      fmt::format("{} of {} seeds are left in the box", res.particles_left, res.particles);
  try {
    res.fit = measure_piling_angle(front, ao, "rendered front view of the piling box");
    res.angle_left_deg = res.fit.left.angle_deg;
    res.angle_right_deg = res.fit.right.angle_deg;
    res.angle_mean_deg = res.fit.angle_mean_deg;
    for (const auto& [side, f] : {std::pair{"left", &res.fit.left}, std::pair{"right", &res.fit.right}})
      if (!(f->r_squared >= res.min_r2))
        res.warnings.push_back(fmt::format(
            "the {} slope is not a straight line: R^2 = {:.3f} (at least {:g} needed, --min-r2), so its angle of "
            "{:.2f} deg is not a piling angle; {}: place more seeds (--particles)",
            side, f->r_squared, res.min_r2, f->angle_deg, seeds_left));
  } catch (const Error& e) {
    res.measured = false;
    res.warnings.push_back(fmt::format("no piling angle: {}; {}: place more seeds (--particles)", e.what(), seeds_left));
  }
  res.reliable = res.warnings.empty();
  detail::fill_run_info(res, o, sim);
  if (!dir.temporary() && c.pictures) {
    const std::filesystem::path d(dir.path());
    res.front_view_png = (d / "front_view.png").string();
    if (!cv::imwrite(res.front_view_png, front)) throw Error(fmt::format("cannot write '{}'", res.front_view_png));
    if (res.measured) {
      res.fit_png = (d / "front_view_fit.png").string();
      write_angle_debug_image(res.fit_png, res.fit);
    }
  }
  detail::write_rig_summary(sc, dir, o.report, res.to_json(c), p);
  if (!res.measured)
    throw RigRunError(fmt::format("piling rig: {}{}", res.warnings.front(),
                                  dir.temporary() ? ""
                                                  : fmt::format(" (the run's summary.json is in '{}')", dir.path())),
                      fmt::format("piling rig: no piling angle, {} of {} seed{} left in the box", res.particles_left,
                                  res.particles, res.particles == 1 ? "" : "s"));
  return res;
}

}  // namespace soydem::rigs
