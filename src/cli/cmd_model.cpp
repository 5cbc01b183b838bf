// `soydem model`: build a particle model for a variety or a seed size and show it before any
// simulation: sub-sphere table, mass properties, JSON, CSV for other DEM codes, pictures.
#include "cli/commands.hpp"
#include "soydem/io/vtk.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include <memory>
#include <optional>

namespace soydem::cli {
namespace {

constexpr double kAssumedDensity = 1200;  // kg/m^3, only when neither --density nor --variety
// --L, --W, --T: each within kMinSeedDimension .. kMaxSeedDimension (shapes.hpp), named.

double seed_dimension(const std::string& text, const std::string& option) {
  const double v = parse_length_with_unit(text, option);
  if (!(v >= kMinSeedDimension && v <= kMaxSeedDimension))
    throw Error(fmt::format("{}: '{}' ({:g} m) is not a seed dimension soydem model builds: give {:g} mm to {:g} mm",
                            option, text, v, kMinSeedDimension * 1e3, kMaxSeedDimension * 1e3));
  return v;
}

struct ModelArgs {
  std::string variety;
  std::string model = "yan-13";
  std::string L, W, T;
  std::optional<double> density;
  bool json = false;
  bool all = false;
  bool list = false;
  std::string csv, png, vtk;
  std::string mass_convention = "union";
  std::string spheres_csv, unit;
  CLI::App* cmd = nullptr;
};

struct Report {
  ParticleModel model;
  PhysicalProperties props;
  bool density_assumed = false;
};

// How far the model reaches beyond its target ellipsoid (0 when every ball lies inside).
double max_protrusion(const ParticleModel& m) {
  double out = 0;
  for (const auto& s : m.spheres) out = std::max(out, sphere_protrusion(s, m.semi_axes()));
  return out;
}

nlohmann::json vec_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// Rounding noise of a symmetric body's centroid printed as 0, not -0.0000.
double tidy(double v, double scale) { return std::abs(v) < 1e-12 * scale ? 0.0 : v; }

nlohmann::json report_json(const Report& r) {
  const auto& m = r.model;
  const auto& g = r.props.geometry;
  nlohmann::json j;
  j["model"] = m.name;
  j["label"] = m.label;
  j["variety"] = m.variety;
  j["kind"] = m.ellipsoid ? "ellipsoid" : "spheres";
  j["L_m"] = m.L;
  j["W_m"] = m.W;
  j["T_m"] = m.T;
  SeedSize sorted{m.L, m.W, m.T};
  {
    double v[3] = {m.L, m.W, m.T};
    std::sort(v, v + 3, [](double a, double b) { return a > b; });
    sorted = {v[0], v[1], v[2]};
  }
  j["sphericity"] = sphericity(sorted);
  nlohmann::json spheres = nlohmann::json::array();
  for (const auto& s : m.spheres)
    spheres.push_back({{"x", s.center.x()}, {"y", s.center.y()}, {"z", s.center.z()}, {"r", s.radius}});
  j["spheres"] = spheres;
  j["n_spheres"] = m.spheres.size();
  if (m.ellipsoid) j["semi_axes_m"] = vec_json(m.semi_axes());
  const Aabb box = m.extents();
  j["extents_m"] = vec_json(box.hi - box.lo);
  j["max_protrusion_m"] = max_protrusion(m);
  j["volume_m3"] = g.volume;
  j["ellipsoid_volume_m3"] = r.props.ellipsoid_volume;
  j["volume_ratio"] = g.volume / r.props.ellipsoid_volume;
  j["density_kg_m3"] = r.props.density;
  j["density_assumed"] = r.density_assumed;
  j["mass_convention"] = to_string(r.props.convention);
  j["mass_kg"] = r.props.mass;
  j["centre_of_mass_m"] = vec_json(g.centroid);
  j["principal_moments_kgm2"] = vec_json(r.props.principal_moments);
  j["principal_axes"] = {vec_json(g.principal_axes.col(0)), vec_json(g.principal_axes.col(1)),
                         vec_json(g.principal_axes.col(2))};
  j["estimated_rel_error"] = g.estimated_rel_error;
  j["grid_cells"] = g.cells;
  j["reconstruction"] = m.reconstruction;
  j["rule"] = m.rule;
  j["warnings"] = m.warnings;
  return j;
}

void print_report(const Report& r) {
  const auto& m = r.model;
  const auto& g = r.props.geometry;
  fmt::print("Model {}{}{}\n", m.label, m.variety.empty() ? "" : " for " + m.variety,
             m.reconstruction ? "  [ASSUMED RECONSTRUCTION]" : "");
  fmt::print("  rule: {}\n", m.rule);
  fmt::print("Target seed: L x W x T = {:.3f} x {:.3f} x {:.3f} mm, sphericity {:.2f} %\n",
             m.L * 1e3, m.W * 1e3, m.T * 1e3,
             100 * std::cbrt(m.L * m.W * m.T) / std::max({m.L, m.W, m.T}));
  if (!m.ellipsoid) {
    fmt::print("\nSub-spheres (seed frame: x length, y width, z thickness; mm)\n");
    fmt::print("  {:>3} {:>9} {:>9} {:>9} {:>9}\n", "#", "x", "y", "z", "r");
    for (std::size_t i = 0; i < m.spheres.size(); ++i) {
      const auto& s = m.spheres[i];
      fmt::print("  {:>3} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", i + 1, s.center.x() * 1e3,
                 s.center.y() * 1e3, s.center.z() * 1e3, s.radius * 1e3);
    }
  } else {
    fmt::print("\nTrue ellipsoid, semi-axes {:.4f} x {:.4f} x {:.4f} mm\n", m.L * 500, m.W * 500,
               m.T * 500);
  }
  const Aabb box = m.extents();
  const Vec3 ext = (box.hi - box.lo) * 1e3;
  fmt::print("\nProperties (density {:.0f} kg/m^3{}, mass convention: {})\n", r.props.density,
             r.density_assumed ? " ASSUMED, give --density or --variety" : "",
             to_string(r.props.convention));
  fmt::print("  {:<26} {}\n", "spheres", m.ellipsoid ? std::string("-") : std::to_string(m.spheres.size()));
  fmt::print("  {:<26} {:.4f} x {:.4f} x {:.4f} mm\n", "extents x, y, z", ext.x(), ext.y(), ext.z());
  fmt::print("  {:<26} {:.4f} mm\n", "beyond the ellipsoid", max_protrusion(m) * 1e3);
  fmt::print("  {:<26} {:.4f} mm^3\n", m.ellipsoid ? "volume" : "union volume", g.volume * 1e9);
  fmt::print("  {:<26} {:.4f} mm^3\n", "ellipsoid volume", r.props.ellipsoid_volume * 1e9);
  fmt::print("  {:<26} {:.4f}\n", "volume ratio", g.volume / r.props.ellipsoid_volume);
  fmt::print("  {:<26} {:.4f} mg\n", "mass", r.props.mass * 1e6);
  fmt::print("  {:<26} ({:.4e}, {:.4e}, {:.4e}) kg m^2\n", "principal moments",
             r.props.principal_moments.x(), r.props.principal_moments.y(),
             r.props.principal_moments.z());
  if (g.principal_axes.isIdentity(1e-9))
    fmt::print("  {:<26} the seed axes x, y, z\n", "principal axes");
  else
    for (int i = 0; i < 3; ++i)
      fmt::print("  {:<26} ({:+.4f}, {:+.4f}, {:+.4f})\n", i == 0 ? "principal axes (columns)" : "",
                 g.principal_axes(i, 0), g.principal_axes(i, 1), g.principal_axes(i, 2));
  fmt::print("  {:<26} ({:.4f}, {:.4f}, {:.4f}) mm\n", "centre of mass",
             tidy(g.centroid.x(), m.L) * 1e3, tidy(g.centroid.y(), m.L) * 1e3,
             tidy(g.centroid.z(), m.L) * 1e3);
  if (m.ellipsoid)
    fmt::print("  {:<26} exact (analytical)\n", "accuracy");
  else
    fmt::print("  {:<26} {:.1e} relative ({} cells, two grids agree)\n", "estimated error",
               g.estimated_rel_error, g.cells);
  for (const auto& w : m.warnings) fmt::print("  warning: {}\n", w);
}

void print_side_by_side(const std::vector<Report>& reports) {
  const auto& first = reports.front().model;
  fmt::print("{}: L x W x T = {:.3f} x {:.3f} x {:.3f} mm, sphericity {:.2f} %, density {:.0f} "
             "kg/m^3{}, mass convention {}\n\n",
             first.variety.empty() ? std::string("seed") : first.variety, first.L * 1e3,
             first.W * 1e3, first.T * 1e3, 100 * sphericity(first.size()),
             reports.front().props.density, reports.front().density_assumed ? " (ASSUMED)" : "",
             to_string(reports.front().props.convention));
  fmt::print("{:<11} {:>5} {:>10} {:>7} {:>22} {:>7} {:>9} {:>10} {:>10} {:>10}\n", "model",
             "balls", "V mm^3", "V/Vell", "extents mm", "out mm", "mass mg", "I1 kgm2", "I2 kgm2",
             "I3 kgm2");
  for (const auto& r : reports) {
    const auto& m = r.model;
    const Vec3 ext = (m.extents().hi - m.extents().lo) * 1e3;
    const std::string name = m.label + (m.reconstruction ? "*" : "");
    fmt::print("{:<11} {:>5} {:>10.3f} {:>7.4f} {:>22} {:>7.3f} {:>9.3f} {:>10.3e} {:>10.3e} "
               "{:>10.3e}\n",
               name, m.ellipsoid ? std::string("-") : std::to_string(m.spheres.size()),
               r.props.geometry.volume * 1e9, r.props.geometry.volume / r.props.ellipsoid_volume,
               fmt::format("{:.3f}x{:.3f}x{:.3f}", ext.x(), ext.y(), ext.z()),
               max_protrusion(m) * 1e3, r.props.mass * 1e6,
               r.props.principal_moments.x(), r.props.principal_moments.y(),
               r.props.principal_moments.z());
  }
  fmt::print("\n* assumed reconstruction (the original coordinates are not published); out: how "
             "far the balls reach beyond the target ellipsoid\n");
}

void run_model(const ModelArgs& a) {
  if (a.list) {
    fmt::print("Variety presets (sizes are assumed, chosen to match the published sphericity):\n{}",
               describe_variety_presets());
    std::string names;
    for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
    fmt::print("Models: {}\n", names);
    return;
  }
  const bool any_size = !a.L.empty() || !a.W.empty() || !a.T.empty();
  const bool user_table = !a.spheres_csv.empty();
  const VarietyPreset* preset = a.variety.empty() ? nullptr : &find_variety(a.variety);
  if (user_table && (a.all || any_size || a.cmd->count("--model") > 0))
    throw Error("--spheres-csv gives the model itself: do not combine it with --model, --all or "
                "--L/--W/--T");
  if (user_table && a.unit.empty())
    throw Error("--spheres-csv needs --unit mm, --unit cm or --unit m (the unit of the table)");
  if (!user_table && !a.unit.empty()) throw Error("--unit applies only to --spheres-csv");
  if (a.all && !a.csv.empty()) throw Error("--csv writes one model; drop --all or --csv");

  SeedSize size;
  if (any_size) {
    if (a.L.empty() || a.W.empty() || a.T.empty())
      throw Error("give all three of --L, --W and --T (e.g. --L 7.6mm --W 6.8mm --T 5.57mm)");
    size = {seed_dimension(a.L, "--L"), seed_dimension(a.W, "--W"), seed_dimension(a.T, "--T")};
    check_seed_size(size, "--L/--W/--T");
  } else if (preset) {
    size = preset->size;
  } else if (!user_table) {
    throw Error("give --variety (" + std::string("S-42, J-17 or Z-39") +
                "), or --L, --W and --T with units, or --spheres-csv");
  }

  bool density_assumed = false;
  double density = kAssumedDensity;
  if (a.density) {
    density = *a.density;
    if (!(density > 0)) throw Error(fmt::format("--density must be > 0 kg/m^3, got {}", density));
  } else if (preset) {
    density = preset->soybean.density;
  } else {
    density_assumed = true;
  }
  const MassConvention convention = parse_mass_convention(a.mass_convention, "--mass-convention");
  const std::string variety = preset ? preset->name : "";

  std::vector<ParticleModel> models;
  if (user_table) {
    models.push_back(model_from_sphere_table(read_sphere_table(a.spheres_csv,
                                                               length_unit_factor(a.unit, "--unit")),
                                             a.spheres_csv));
    models.back().variety = variety;
  } else if (a.all) {
    for (const auto& name : model_names()) models.push_back(build_model(name, size, variety));
  } else {
    models.push_back(build_model(a.model, size, variety));
  }

  std::vector<Report> reports;
  for (const auto& m : models)
    reports.push_back({m, physical_properties(m, density, convention), density_assumed});

  if (!a.csv.empty()) {
    if (models.front().ellipsoid)
      throw Error("--csv: the ellipsoid model has no sub-spheres; pick a multi-sphere model");
    write_sphere_table_mm(models.front().spheres, a.csv);
  }
  if (!a.vtk.empty()) {
    if (a.all) throw Error("--vtk writes one model; drop --all or --vtk");
    const ParticleModel& m = models.front();
    if (m.ellipsoid) {
      io::write_ellipsoids_vtu(a.vtk, {Vec3::Zero()}, {Quat::Identity()}, {m.semi_axes()});
    } else {
      std::vector<Vec3> centers;
      std::vector<double> radii;
      std::vector<int> index;
      for (std::size_t i = 0; i < m.spheres.size(); ++i) {
        centers.push_back(m.spheres[i].center);
        radii.push_back(m.spheres[i].radius);
        index.push_back(static_cast<int>(i) + 1);
      }
      io::write_spheres_vtu(a.vtk, centers, radii, {io::DataArray::integers("ball", index)});
    }
  }
  if (!a.png.empty()) {
    if (a.all) {
      const std::string who = variety.empty() ? std::string("seed") : variety;
      draw_models_comparison_png(
          models,
          fmt::format("{}: particle models, L x W x T = {:.2f} x {:.2f} x {:.2f} mm, sphericity "
                      "{:.2f} %",
                      who, size.L * 1e3, size.W * 1e3, size.T * 1e3, 100 * sphericity(size)),
          a.png);
    } else {
      draw_model_png(models.front(), a.png);
    }
  }

  if (a.json) {
    if (a.all) {
      nlohmann::json j;
      j["variety"] = variety;
      j["L_m"] = size.L;
      j["W_m"] = size.W;
      j["T_m"] = size.T;
      j["sphericity"] = sphericity(size);
      j["models"] = nlohmann::json::array();
      for (const auto& r : reports) j["models"].push_back(report_json(r));
      fmt::print("{}\n", j.dump(2));
    } else {
      fmt::print("{}\n", report_json(reports.front()).dump(2));
    }
    return;
  }
  if (a.all) {
    print_side_by_side(reports);
  } else {
    print_report(reports.front());
  }
  if (!a.csv.empty()) fmt::print("\nwrote {} (x,y,z,r in mm)\n", a.csv);
  if (!a.png.empty()) fmt::print("wrote {}\n", a.png);
  if (!a.vtk.empty()) {
    // A sphere glyph scaled by 'radius' (the largest semi-axis) would draw an ellipsoid's
    // bounding sphere: the ellipsoid file is drawn by the Tensor Glyph of its 'shape' tensor.
    if (models.front().ellipsoid)
      fmt::print("wrote {} (ParaView: Tensor Glyph filter, tensors 'shape', sphere, extract eigenvalues, factor 2)\n",
                 a.vtk);
    else
      fmt::print("wrote {} (ParaView: Glyph filter, sphere, scale by 'radius', factor 2)\n", a.vtk);
  }
}

const CommandRegistrar registrar("model", [](CLI::App& app) {
  auto args = std::make_shared<ModelArgs>();
  CLI::App* cmd = app.add_subcommand(
      "model", "Build a soybean particle model and show its sub-spheres and mass properties");
  args->cmd = cmd;
  cmd->add_option("--variety", args->variety, "Variety preset: S-42, J-17 or Z-39");
  cmd->add_option("--model", args->model,
                  "1b, 4b, yan-5, yan-9, yan-13 (default), lv-5, lv-9, lv-13, xu-5, xu-9, xu-13, "
                  "ellipsoid");
  cmd->add_option("--L", args->L, "Seed length with unit, e.g. 7.6mm (instead of a variety)");
  cmd->add_option("--W", args->W, "Seed width with unit, e.g. 6.8mm");
  cmd->add_option("--T", args->T, "Seed thickness with unit, e.g. 5.57mm");
  cmd->add_option("--density", args->density, "Seed density kg/m^3 (default: the variety's)");
  cmd->add_option("--mass-convention", args->mass_convention,
                  "union (mass of the sphere union, default) or ellipsoid (the seed's mass)");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of the table");
  cmd->add_flag("--all", args->all, "Every model side by side (with --png: one comparison figure)");
  cmd->add_option("--csv", args->csv, "Write the sub-sphere table x,y,z,r in mm to this file")->check(non_empty_path());
  cmd->add_option("--png", args->png, "Draw the model (three orthographic views) to this PNG")->check(non_empty_path());
  cmd->add_option("--vtk", args->vtk, "Write the sub-spheres (seed frame, m) as a VTK .vtu file for ParaView")->check(non_empty_path());
  cmd->add_option("--spheres-csv", args->spheres_csv,
                  "Use a sub-sphere table (rows x,y,z,r; '#' comments) instead of a built-in model");
  cmd->add_option("--unit", args->unit, "Unit of --spheres-csv: mm, cm or m");
  cmd->add_flag("--list", args->list, "List the variety presets and the model names");
  cmd->callback([args] { run_model(*args); });
});

}  // namespace
}  // namespace soydem::cli
