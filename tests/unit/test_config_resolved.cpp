// The resolved config (issue #5): summary.json and checkpoints hold every key the loader
// accepts with the value it used (defaults filled in, lengths in metres, canonical law names,
// absolute paths), and loading that resolved config again gives the same run.
#include "soydem/runner.hpp"
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

// Only what is required, plus a few values written with units or aliases.
const char* kMinimal = R"(simulation:
  duration: 0.01
contact: {law: hertz-mindlin}
materials:
  glass: {density: 2800, youngs_modulus: 4.8e10, poisson_ratio: 0.2}
interactions:
  - {materials: [glass, glass], restitution: 0.5}
templates:
  ball: {material: glass, sphere: {radius: 10 mm}}
walls:
  - {type: plane, normal: [0, 0, 1], material: glass}
particles:
  - {template: ball, position: [0, 0, 0.02]}
)";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(ResolvedConfig, HoldsEveryDefault) {
  const Scenario sc = load_scenario_text(kMinimal, "minimal.yaml");
  const auto& r = sc.resolved;
  const auto& sim = r.at("simulation");
  EXPECT_EQ(sim.at("duration"), 0.01);
  EXPECT_EQ(sim.at("time_step"), "auto");
  EXPECT_EQ(sim.at("time_step_safety"), 0.15);
  EXPECT_EQ(sim.at("linear_steps_per_contact"), 50.0);
  EXPECT_EQ(sim.at("gravity"), nlohmann::ordered_json::array({0.0, 0.0, -9.81}));
  EXPECT_DOUBLE_EQ(sim.at("skin").get<double>(), 0.25 * 0.01);  // a quarter of the smallest radius
  EXPECT_EQ(sim.at("threads"), 0);
  EXPECT_EQ(sim.at("seed"), 1);
  EXPECT_EQ(sim.at("sort_interval"), 50);
  EXPECT_EQ(sim.at("allow_initial_overlap"), false);
  const auto& c = r.at("contact");
  EXPECT_EQ(c.at("law"), "hertz");  // the alias, canonical
  EXPECT_EQ(c.at("rolling"), "cdt");
  EXPECT_EQ(c.at("multi_contact"), "sum");
  EXPECT_EQ(c.at("attractive_normal_force"), true);
  const auto& pair = r.at("interactions").at(0);
  for (const char* k : {"restitution", "friction", "rolling_friction", "normal_stiffness", "tangential_stiffness",
                        "normal_damping", "tangential_damping", "rolling_damping"})
    EXPECT_TRUE(pair.contains(k)) << k;
  EXPECT_EQ(pair.at("friction"), PairCoefficients{}.friction);
  EXPECT_EQ(r.at("templates").at("ball").at("sphere").at("radius"), 0.01);  // metres
  const auto& wall = r.at("walls").at(0);
  EXPECT_EQ(wall.at("name"), "wall0");
  EXPECT_EQ(wall.at("point"), nlohmann::ordered_json::array({0.0, 0.0, 0.0}));
  EXPECT_EQ(wall.at("motion"), "stationary");
  EXPECT_EQ(wall.at("pose").at("rotation"), nlohmann::ordered_json::array({1.0, 0.0, 0.0, 0.0}));
  const auto& p = r.at("particles").at(0);
  EXPECT_EQ(p.at("velocity"), nlohmann::ordered_json::array({0.0, 0.0, 0.0}));
  EXPECT_EQ(p.at("orientation"), nlohmann::ordered_json::array({1.0, 0.0, 0.0, 0.0}));
  const auto& o = r.at("outputs");
  EXPECT_EQ(o.at("directory"), "out");
  for (const char* k : {"trajectories", "contacts", "vtk", "checkpoint", "regions"}) EXPECT_EQ(o.at(k), 0.0) << k;
  EXPECT_EQ(o.at("snapshots"), nlohmann::ordered_json::array());
  EXPECT_EQ(o.at("snapshot_view"), "front");
  EXPECT_EQ(o.at("color_by"), "velocity");
  for (const char* k : {"presets", "factories", "sinks", "regions"})
    EXPECT_EQ(r.at(k), nlohmann::ordered_json::array()) << k;
}

TEST(ResolvedConfig, LoadingItAgainGivesTheSameResolvedConfig) {
  const Scenario a = load_scenario_text(kMinimal, "minimal.yaml");
  const std::string text = resolved_yaml(a.resolved);
  const Scenario b = load_scenario_text(text, "resolved.yaml");
  EXPECT_EQ(resolved_yaml(b.resolved), text);
  EXPECT_EQ(b.sim->dt(), a.sim->dt());
  EXPECT_EQ(b.sim->time_step_info().method, a.sim->time_step_info().method);
}

TEST(ResolvedConfig, PathsAreAbsolute) {
  const fs::path dir = fs::temp_directory_path() / "soydem_test_resolved_paths";
  fs::create_directories(dir);
  SurfaceMesh m;
  m.vertices = {{-0.1, -0.1, 0}, {0.1, -0.1, 0}, {0, 0.1, 0}};
  m.triangles = {{0, 1, 2}};
  write_stl((dir / "tri.stl").string(), m, StlFormat::Ascii);
  std::string text = kMinimal;
  text.replace(text.find("{type: plane, normal: [0, 0, 1], material: glass}"),
               std::string("{type: plane, normal: [0, 0, 1], material: glass}").size(),
               "{type: stl, file: tri.stl, unit: mm, material: glass}");
  std::ofstream((dir / "with_stl.yaml").string()) << text;
  const Scenario sc = load_scenario_file((dir / "with_stl.yaml").string());
  const std::string file = sc.resolved.at("walls").at(0).at("file");
  EXPECT_TRUE(fs::path(file).is_absolute()) << file;
  EXPECT_TRUE(fs::exists(file)) << file;
  EXPECT_EQ(sc.resolved.at("walls").at(0).at("unit"), "mm");
  EXPECT_EQ(sc.resolved.at("walls").at(0).at("euler_deg"), nlohmann::ordered_json::array({0.0, 0.0, 0.0}));
  // Loadable from another folder.
  const Scenario again = load_scenario_text(resolved_yaml(sc.resolved), "elsewhere/resolved.yaml");
  EXPECT_EQ(again.sim->wall_groups().size(), 1u);
}

// A scenario using most sections (presets, a model template with a size distribution,
// factories, a moving wall and an oscillating one, sinks, regions) run twice: from its text and from its resolved
// config. The runs must agree bit for bit.
TEST(ResolvedConfig, TheResolvedConfigReproducesTheRun) {
  const char* text = R"(simulation:
  duration: 0.04
  seed: 9
presets: [J-17]
templates:
  bean: {material: soybean, model: 4b, variety: J-17}
  ball: {material: soybean, sphere: {radius: 3.3 mm}}
walls:
  - {name: box, type: box, lo: [-0.03, -0.03, 0], hi: [0.03, 0.03, 0.1], faces: [x-, x+, y-, y+],
     material: organic-glass, motion: {frequency: 30, amplitude: [1 mm, 0, 0.5 mm], phase_deg: [0, 0, 90],
     angular_amplitude_deg: 2, axis: [0, 0, 1], angular_phase_deg: 45}}
  - name: floor
    type: rectangle
    center: [0, 0, 0]
    u: [1, 0, 0]
    v: [0, 1, 0]
    half_u: 0.03
    half_v: 0.03
    material: galvanized-steel
    motion: {start: 0.01, velocity: [0, 0, -1], distance: 20 mm}
factories:
  - {name: fill, template: bean, count: 12, method: lattice, region: {lo: [-0.028, -0.028, 0.002], hi: [0.028, 0.028, 0.05]},
     size_distribution: {relative_sd: 0.05}}
  - {template: ball, count: 6, region: {lo: [-0.028, -0.028, 0.05], hi: [0.028, 0.028, 0.09]}, velocity: [0, 0, -0.5]}
sinks:
  - {name: out, plane: {point: [0, 0, -0.01], normal: [0, 0, 1]}}
regions:
  - {name: low, lo: [-0.03, -0.03, -0.01], hi: [0.03, 0.03, 0.02]}
outputs:
  regions: 0.01
)";
  const fs::path d1 = fs::temp_directory_path() / "soydem_test_resolved_run1";
  const fs::path d2 = fs::temp_directory_path() / "soydem_test_resolved_run2";
  fs::remove_all(d1);
  fs::remove_all(d2);
  RunOptions ro;
  ro.quiet = true;
  Scenario a = load_scenario_text(text, "rich.yaml");
  ro.out_dir = d1.string();
  Runner ra(a, ro);
  ra.write_summary(ra.run());
  const std::string resolved_text = resolved_yaml(a.resolved);

  Scenario b = load_scenario_text(resolved_text, "rich-resolved.yaml");
  EXPECT_EQ(resolved_yaml(b.resolved), resolved_text);
  ro.out_dir = d2.string();
  Runner rb(b, ro);
  rb.write_summary(rb.run());

  ASSERT_EQ(a.sim->bodies().size(), b.sim->bodies().size());
  for (std::size_t i = 0; i < a.sim->bodies().size(); ++i) {
    EXPECT_EQ(a.sim->bodies().id[i], b.sim->bodies().id[i]);
    EXPECT_EQ(a.sim->bodies().position[i], b.sim->bodies().position[i]) << "body slot " << i;
  }
  const auto s1 = nlohmann::json::parse(slurp(d1 / "summary.json"));
  const auto s2 = nlohmann::json::parse(slurp(d2 / "summary.json"));
  EXPECT_EQ(s1["results"], s2["results"]);
  EXPECT_EQ(s1["config"], s2["config"]);
  EXPECT_EQ(s1["time_step"], s2["time_step"]);
  EXPECT_EQ(s1["total_steps"], s2["total_steps"]);
  EXPECT_EQ(slurp(d1 / "regions.csv"), slurp(d2 / "regions.csv"));
  // The summary's config is the resolved one, defaults included.
  EXPECT_EQ(s1["config"]["simulation"]["time_step_safety"], 0.15);
  EXPECT_EQ(s1["config"]["contact"]["rolling"], "cdt");
  EXPECT_EQ(s1["config"]["factories"][0]["seed"], 9);
  EXPECT_EQ(s1["config"]["factories"][0]["size_distribution"]["truncation_sd"], 2.5);
  EXPECT_EQ(s1["config"]["factories"][1]["name"], "factory1");
  EXPECT_EQ(s1["config"]["presets"][0], "J-17");
  EXPECT_EQ(s1["config"]["walls"][0]["motion"]["angular_phase_deg"], 45.0);
  EXPECT_EQ(s1["config"]["walls"][0]["motion"]["amplitude"], nlohmann::json::array({0.001, 0.0, 0.0005}));
}

// An STL has no unit and the default is metres: a mesh exported in millimetres is 1000x too
// large. Without a `unit` key, a mesh more than 20 m across is a load warning naming the key;
// with any unit given, or a mesh of a plausible size, there is none.
TEST(StlUnit, AMeshInMetresThatLooksLikeMillimetresIsWarnedAbout) {
  const fs::path dir = fs::temp_directory_path() / "soydem_test_stl_unit";
  fs::create_directories(dir);
  SurfaceMesh m;
  m.vertices = {{-100, -100, 0}, {100, -100, 0}, {0, 100, 0}};  // a 200 mm triangle, in mm
  m.triangles = {{0, 1, 2}};
  write_stl((dir / "mm.stl").string(), m, StlFormat::Ascii);
  auto warnings_with = [&](const std::string& wall) {
    std::string text = kMinimal;
    const std::string plane = "{type: plane, normal: [0, 0, 1], material: glass}";
    text.replace(text.find(plane), plane.size(), wall);
    std::ofstream((dir / "s.yaml").string()) << text;
    return load_scenario_file((dir / "s.yaml").string()).warnings;
  };
  const auto none_given = warnings_with("{type: stl, file: mm.stl, material: glass}");
  ASSERT_EQ(none_given.size(), 1u);
  EXPECT_NE(none_given[0].find("'walls.0.file': the mesh"), std::string::npos) << none_given[0];
  EXPECT_NE(none_given[0].find("is 200 m across"), std::string::npos) << none_given[0];
  EXPECT_NE(none_given[0].find("add 'unit: mm'"), std::string::npos) << none_given[0];
  EXPECT_TRUE(warnings_with("{type: stl, file: mm.stl, unit: mm, material: glass}").empty());
  EXPECT_TRUE(warnings_with("{type: stl, file: mm.stl, unit: m, material: glass}").empty());
  EXPECT_TRUE(warnings_with("{type: stl, file: mm.stl, scale: 0.001, material: glass}").empty());
}

// Zero-area triangles (slivers of a CAD export) are dropped from an STL wall; with some left
// the wall loads, and the load warns with the count, at the wall's file key.
TEST(StlUnit, DroppedTrianglesAreAWarningWithTheirCount) {
  const fs::path dir = fs::temp_directory_path() / "soydem_test_stl_dropped";
  fs::create_directories(dir);
  SurfaceMesh m;
  m.vertices = {{-0.1, -0.1, 0}, {0.1, -0.1, 0}, {0, 0.1, 0}, {0.2, -0.1, 0}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}};  // the second is collinear
  write_stl((dir / "sliver.stl").string(), m, StlFormat::Ascii);
  std::string text = kMinimal;
  const std::string plane = "{type: plane, normal: [0, 0, 1], material: glass}";
  text.replace(text.find(plane), plane.size(), "{type: stl, file: sliver.stl, unit: m, material: glass}");
  std::ofstream((dir / "s.yaml").string()) << text;
  const auto warnings = load_scenario_file((dir / "s.yaml").string()).warnings;
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("s.yaml:11: 'walls.0.file': the mesh"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("sliver.stl': 1 of its 2 triangles were dropped"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("the other 1"), std::string::npos) << warnings[0];
  fs::remove_all(dir);
}

// A material or pair value far outside real materials (a density in g/cm^3, a modulus in MPa,
// friction 30 for 0.30) loads with a warning naming its key; values in range give none.
TEST(ResolvedConfig, ValuesOutsideRealMaterialsAreWarnedAbout) {
  auto warnings_with = [](const std::string& from, const std::string& to) {
    std::string text = kMinimal;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return load_scenario_text(text, "w.yaml").warnings;
  };
  EXPECT_TRUE(warnings_with("", "").empty());
  const auto density = warnings_with("density: 2800", "density: 2.8");
  ASSERT_EQ(density.size(), 1u);
  EXPECT_NE(density[0].find("w.yaml:"), std::string::npos) << density[0];
  EXPECT_NE(density[0].find("'materials.glass.density': 2.8 is below 50"), std::string::npos) << density[0];
  EXPECT_NE(density[0].find("not g/cm^3"), std::string::npos) << density[0];
  // 4.8e10 Pa written in kPa, with a time step given (the automatic one of so soft a ball is
  // longer than the run).
  const auto modulus = warnings_with(
      "duration: 0.01\ncontact: {law: hertz-mindlin}\nmaterials:\n  glass: {density: 2800, youngs_modulus: 4.8e10, "
      "poisson_ratio: 0.2}",
      "duration: 0.01\n  time_step: 1.0e-5\ncontact: {law: hertz-mindlin}\nmaterials:\n  glass: {density: 2800, "
      "youngs_modulus: 4.8e3, poisson_ratio: 0.2}\n  hard: {density: 2.7e6, youngs_modulus: 1e20, poisson_ratio: 0.3}");
  ASSERT_EQ(modulus.size(), 1u);  // a heavy, "rigid" material of a benchmark is not warned about
  EXPECT_NE(modulus[0].find("'materials.glass.youngs_modulus': 4800 is below 10000"), std::string::npos) << modulus[0];
  const auto friction = warnings_with("restitution: 0.5}", "restitution: 0.5, friction: 30}");
  ASSERT_EQ(friction.size(), 1u);
  EXPECT_NE(friction[0].find("'interactions.0.friction': 30 is above 2"), std::string::npos) << friction[0];
  EXPECT_TRUE(warnings_with("restitution: 0.5}", "restitution: 0.5, friction: 1.5, rolling_friction: 0.2}").empty());
  const auto rolling = warnings_with("restitution: 0.5}", "restitution: 0.5, rolling_friction: 5}");
  ASSERT_EQ(rolling.size(), 1u);
  EXPECT_NE(rolling[0].find("'interactions.0.rolling_friction': 5 is above 1"), std::string::npos) << rolling[0];
}

// A template's sphere list takes the same length units as every other input (m, cm, mm): one
// clump written in each gives the same body.
TEST(ResolvedConfig, SphereListsTakeMetresCentimetresAndMillimetres) {
  auto clump = [](const std::string& unit, const std::string& spheres) {
    std::string text = kMinimal;
    const std::string ball = "ball: {material: glass, sphere: {radius: 10 mm}}";
    text.replace(text.find(ball), ball.size(), "ball: {material: glass, unit: " + unit + ", spheres: " + spheres + "}");
    const Scenario sc = load_scenario_text(text, unit + ".yaml");
    return sc.sim->templates()[sc.sim->bodies().template_index[0]];
  };
  const BodyTemplate m = clump("m", "[[0, 0, 0, 0.01], [0.008, 0, 0, 0.006]]");
  const BodyTemplate cm = clump("cm", "[[0, 0, 0, 1], [0.8, 0, 0, 0.6]]");
  const BodyTemplate mm = clump("mm", "[[0, 0, 0, 10], [8, 0, 0, 6]]");
  for (const BodyTemplate* t : {&cm, &mm}) {
    EXPECT_NEAR(t->mass, m.mass, 1e-12 * m.mass);
    EXPECT_NEAR(t->bounding_radius, m.bounding_radius, 1e-12);
    ASSERT_EQ(t->spheres.size(), 2u);
    EXPECT_NEAR(t->spheres[1].radius, 0.006, 1e-15);
  }
}
