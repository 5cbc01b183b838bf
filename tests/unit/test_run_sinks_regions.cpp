// Config sinks and counting regions through the runner (issue #4): 10 balls over an open
// drain fall through a plane sink, 5 balls fall into a box sink, 15 balls settle on a plate.
// The geometry fixes the answers: the drain removes 10, the box 5, the plate keeps 15; the
// region over the drain holds 10 at the start and none at the end. regions.csv and sinks.csv
// hold the time series and the removals; summary.json the final numbers. A run interrupted
// and resumed from its checkpoint writes the same files.
#include "run_test_support.hpp"
#include "soydem/runner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

const char* kDrain = R"(simulation:
  duration: 0.25
  gravity: [0, 0, -9.81]
  seed: 5
contact: {law: hertz, rolling: cdt}
materials:
  grain: {density: 1100, youngs_modulus: 1.0e7, poisson_ratio: 0.3}
  steel: {density: 7850, youngs_modulus: 2.0e11, poisson_ratio: 0.3}
interactions:
  - {materials: [grain, grain], restitution: 0.3, friction: 0.5, rolling_friction: 0.1}
  - {materials: [grain, steel], restitution: 0.3, friction: 0.5, rolling_friction: 0.1}
templates:
  ball: {material: grain, sphere: {radius: 3 mm}}
walls:
  - {name: plate, type: rectangle, center: [0.15, 0, 0], u: [1, 0, 0], v: [0, 1, 0], half_u: 0.07, half_v: 0.05,
     material: steel}
factories:
  - {name: over_drain, template: ball, count: 10, method: lattice, region: {lo: [-0.03, -0.03, 0.01], hi: [0.03, 0.03, 0.04]}}
  - {name: over_plate, template: ball, count: 15, method: lattice, region: {lo: [0.11, -0.02, 0.001], hi: [0.19, 0.02, 0.02]}}
  - {name: over_bin, template: ball, count: 5, method: lattice, region: {lo: [0.31, -0.02, 0.01], hi: [0.39, 0.02, 0.03]}}
sinks:
  - {name: bin, box: {lo: [0.3, -0.05, -0.04], hi: [0.4, 0.05, -0.02]}}
  - {name: drain, plane: {point: [0, 0, -0.05], normal: [0, 0, 1]}}
regions:
  - {name: above_drain, lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.2]}
  - {name: on_plate, lo: [0.08, -0.05, 0], hi: [0.22, 0.05, 0.05]}
  - {name: rotated_bin, lo: [-0.05, -0.05, -0.1], hi: [0.05, 0.05, 0.1],
     pose: {translation: [0.35, 0, 0], rotation: {axis: [0, 0, 1], angle_deg: 45}}}
outputs:
  regions: 0.05
)";

std::vector<std::vector<std::string>> csv_rows(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

fs::path fresh_dir(const std::string& name) { return runtest::temp_dir("sinks_" + name); }

}  // namespace

TEST(SinksAndRegions, CountsMatchTheGeometry) {
  const fs::path dir = fresh_dir("full");
  Scenario sc = load_scenario_text(kDrain, "drain.yaml");
  ASSERT_EQ(sc.sim->bodies().size(), 30u);
  ASSERT_EQ(sc.sinks.size(), 2u);
  ASSERT_EQ(sc.regions.size(), 3u);
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.quiet = true;
  Runner runner(sc, ro);
  RunReport rep = runner.run();
  runner.write_summary(rep);
  ASSERT_EQ(runner.sink_counts().size(), 2u);
  EXPECT_EQ(runner.sink_counts()[0], 5u);   // bin
  EXPECT_EQ(runner.sink_counts()[1], 10u);  // drain
  EXPECT_EQ(sc.sim->bodies().size(), 15u);

  const auto s = nlohmann::json::parse(runtest::read_text(dir / "summary.json"));
  EXPECT_EQ(s["results"]["sinks"]["bin"], 5);
  EXPECT_EQ(s["results"]["sinks"]["drain"], 10);
  // The mass each sink took: its count of balls of 3 mm, 1100 kg/m^3; sinks.csv has each one's.
  const double ball = 1100 * 4.0 / 3.0 * 3.141592653589793 * 2.7e-8;
  EXPECT_NEAR(s["results"]["sink_mass_kg"]["bin"].get<double>(), 5 * ball, 1e-12 * ball);
  EXPECT_NEAR(s["results"]["sink_mass_kg"]["drain"].get<double>(), 10 * ball, 1e-12 * ball);
  const auto with_mass = csv_rows(dir / "sinks.csv");
  ASSERT_EQ(with_mass.size(), 16u);
  EXPECT_EQ(with_mass[0].back(), "mass");
  for (std::size_t i = 1; i < with_mass.size(); ++i) EXPECT_NEAR(std::stod(with_mass[i].back()), ball, 1e-12 * ball);
  EXPECT_EQ(s["results"]["regions"]["above_drain"], 0);
  EXPECT_EQ(s["results"]["regions"]["on_plate"], 15);
  EXPECT_EQ(s["results"]["regions"]["rotated_bin"], 0);
  // The plate's total force at the end is reported as the engine has it; with 15 balls
  // settling on it, it pushes down by about their weight.
  const WallGroup& plate = sc.sim->wall_groups()[0];
  ASSERT_TRUE(s["results"]["walls"].contains("plate"));
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(s["results"]["walls"]["plate"]["force_N"][k].get<double>(), plate.force[k]);
    EXPECT_DOUBLE_EQ(s["results"]["walls"]["plate"]["torque_Nm"][k].get<double>(), plate.torque[k]);
  }
  const double weight = 15 * 1100 * 4.0 / 3.0 * kPi * std::pow(0.003, 3) * 9.81;
  EXPECT_NEAR(plate.force.z(), -weight, 0.2 * weight);
  EXPECT_EQ(s["config"]["sinks"][1]["plane"]["normal"][2], 1.0);

  const auto rows = csv_rows(dir / "regions.csv");
  ASSERT_GE(rows.size(), 3u);
  const std::vector<std::string> header{"time", "particles", "above_drain", "on_plate", "rotated_bin", "bin", "drain"};
  EXPECT_EQ(rows[0], header);
  // Start: everything where the factories put it; the rotated box (a 45-degree turned
  // square of side 0.1 m centred on the bin) holds the 5 balls over the bin.
  EXPECT_EQ(rows[1], (std::vector<std::string>{"0", "30", "10", "15", "5", "0", "0"}));
  // A row every 0.05 s, plus the start and the end: 0, 0.05, ..., 0.25.
  EXPECT_EQ(rows.size(), 1u + 6u);
  EXPECT_EQ(rows.back()[1], "15");
  EXPECT_EQ(rows.back()[5], "5");
  EXPECT_EQ(rows.back()[6], "10");
  // Counts only ever fall in the drain region, removals only rise.
  for (std::size_t i = 2; i < rows.size(); ++i) {
    EXPECT_LE(std::stoi(rows[i][2]), std::stoi(rows[i - 1][2]));
    EXPECT_GE(std::stoi(rows[i][6]), std::stoi(rows[i - 1][6]));
    EXPECT_EQ(std::stoi(rows[i][1]) + std::stoi(rows[i][5]) + std::stoi(rows[i][6]), 30);
  }
  // One removal row per particle, each below its sink.
  const auto removed = csv_rows(dir / "sinks.csv");
  ASSERT_EQ(removed.size(), 1u + 15u);
  int bin = 0, drain = 0;
  for (std::size_t i = 1; i < removed.size(); ++i) {
    const double z = std::stod(removed[i][5]);
    if (removed[i][1] == "bin") {
      ++bin;
      EXPECT_LE(z, -0.02);
      EXPECT_GE(z, -0.04);
    } else {
      EXPECT_EQ(removed[i][1], "drain");
      ++drain;
      EXPECT_LT(z, -0.05);
    }
  }
  EXPECT_EQ(bin, 5);
  EXPECT_EQ(drain, 10);
}

TEST(SinksAndRegions, ListedTimesGiveOneRowEach) {
  const fs::path dir = fresh_dir("times");
  Scenario sc = load_scenario_text(kDrain, "drain.yaml", {{"outputs.regions", "[0.2, 0.1]"}});
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.quiet = true;
  Runner runner(sc, ro);
  runner.run();
  const auto rows = csv_rows(dir / "regions.csv");
  // Start, 0.1, 0.2, end.
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_NEAR(std::stod(rows[2][0]), 0.1, sc.sim->dt());
  EXPECT_NEAR(std::stod(rows[3][0]), 0.2, sc.sim->dt());
  EXPECT_NEAR(std::stod(rows[4][0]), 0.25, sc.sim->dt());
}

TEST(SinksAndRegions, AResumedRunWritesTheSameCounts) {
  const fs::path full = fresh_dir("uninterrupted"), part = fresh_dir("resumed");
  RunOptions ro;
  ro.quiet = true;
  ro.checkpoint_every = 10;  // only the final checkpoint
  {
    Scenario sc = load_scenario_text(kDrain, "drain.yaml");
    ro.out_dir = full.string();
    Runner runner(sc, ro);
    runner.write_summary(runner.run());
  }
  {
    // Stop at 0.1 s (a row of the schedule), checkpointed; then continue in a new process's
    // worth of objects.
    Scenario sc = load_scenario_text(kDrain, "drain.yaml");
    ro.out_dir = part.string();
    Runner runner(sc, ro);
    const RunReport r = runner.run([](const Simulation& s) {
      return s.time() + 0.5 * s.dt() >= 0.1 ? std::string("stopped for the test") : std::string();
    });
    ASSERT_EQ(r.ended_by, "stopped for the test");
    EXPECT_LT(runner.sink_counts()[1], 10u) << "stop before every ball has drained, or the test shows nothing";
  }
  {
    Scenario sc = load_scenario_text(kDrain, "drain.yaml");
    Runner runner(sc, ro);
    runner.resume(part.string());
    runner.write_summary(runner.run());
  }
  EXPECT_EQ(runtest::read_text(full / "regions.csv"), runtest::read_text(part / "regions.csv"));
  EXPECT_EQ(runtest::read_text(full / "sinks.csv"), runtest::read_text(part / "sinks.csv"));
  const auto a = nlohmann::json::parse(runtest::read_text(full / "summary.json"));
  const auto b = nlohmann::json::parse(runtest::read_text(part / "summary.json"));
  EXPECT_EQ(a["results"], b["results"]);
}

// A run with no particles, or one that ends with none, measured nothing: it said nothing either.
// Now a warning on standard error and in summary.json ("warnings").
namespace {

const char* kOneBall = R"(simulation:
  duration: 0.002
  gravity: [0, 0, -9.81]
materials:
  grain: {density: 1100, youngs_modulus: 1.0e7, poisson_ratio: 0.3}
interactions:
  - {materials: [grain, grain], restitution: 0.3, friction: 0.5}
templates:
  ball: {material: grain, sphere: {radius: 3 mm}}
particles:
  - {template: ball, position: [0, 0, 0.01]}
)";

nlohmann::json warnings_of_run(const std::string& yaml, const std::string& name,
                               const std::vector<std::pair<std::string, std::string>>& sets = {}) {
  const fs::path dir = fresh_dir(name);
  Scenario sc = load_scenario_text(yaml, "case.yaml", sets);
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.quiet = true;
  Runner runner(sc, ro);
  const RunReport rep = runner.run();
  runner.write_summary(rep);
  const auto s = nlohmann::json::parse(runtest::read_text(dir / "summary.json"));
  EXPECT_EQ(s["warnings"].size(), rep.warnings.size());
  return s["warnings"];
}

}  // namespace

TEST(SinksAndRegions, ARunWithNoParticlesWarns) {
  std::string yaml = kOneBall;
  yaml.replace(yaml.find("particles:\n"), std::string::npos, "particles: []\n");
  const nlohmann::json w = warnings_of_run(yaml, "empty");
  ASSERT_EQ(w.size(), 1u) << w.dump();
  EXPECT_NE(w[0].get<std::string>().find("case.yaml: the run has no particles: the config lists none and no factory"),
            std::string::npos)
      << w.dump();
}

TEST(SinksAndRegions, ASinkThatRemovesEveryParticleWarnsAtTheEnd) {
  const nlohmann::json w =
      warnings_of_run(std::string(kOneBall) + "sinks:\n  - {name: drain, plane: {point: [0, 0, 0.02], normal: [0, 0, 1]}}\n",
                      "all_removed");
  ASSERT_EQ(w.size(), 1u) << w.dump();
  EXPECT_NE(w[0].get<std::string>().find("with no particles left (sink 'drain' removed 1)"), std::string::npos)
      << w.dump();
}

TEST(SinksAndRegions, ANormalRunHasNoWarnings) {
  const nlohmann::json w = warnings_of_run(kOneBall, "no_warnings");
  EXPECT_TRUE(w.is_array());
  EXPECT_EQ(w.size(), 0u) << w.dump();
}

// The run's particle-steps/s counts the particles each step moved: it was the step rate times
// the count at the end, so a run whose sinks emptied it reported 0. Here 15 balls stay for all
// N steps and each removed one counts the steps up to its removal (sinks.csv's time / dt).
TEST(SinksAndRegions, ParticleStepsCountTheParticlesEachStepMoved) {
  const fs::path dir = fresh_dir("rates");
  Scenario sc = load_scenario_text(kDrain, "drain.yaml");
  const double dt = sc.sim->dt();
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.quiet = true;
  Runner runner(sc, ro);
  const RunReport rep = runner.run();
  const auto rows = csv_rows(dir / "sinks.csv");
  ASSERT_EQ(rows.size(), 16u);  // header and 15 removals
  double expected = 15.0 * static_cast<double>(rep.steps);
  for (std::size_t i = 1; i < rows.size(); ++i) expected += std::round(std::stod(rows[i][0]) / dt);
  const double measured = rep.particle_steps_per_s / rep.steps_per_s * static_cast<double>(rep.steps);
  EXPECT_NEAR(measured / expected, 1.0, 1e-9);
  EXPECT_GT(measured, 15.0 * static_cast<double>(rep.steps));
  EXPECT_LT(measured, 30.0 * static_cast<double>(rep.steps));
  EXPECT_NEAR(rep.sphere_steps_per_s, rep.particle_steps_per_s, 1e-9 * rep.particle_steps_per_s);  // one sphere each
}
