// Factories that insert at a rate during a run (issue #4, "at once or at a rate"): the first
// particle at `start`, then one every 1/rate, each placed clear of the particles already there
// and of the walls at their current poses; reproducible, and continued exactly by a resume.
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

const char* kHopper = R"(simulation:
  duration: 0.12
  seed: 3
materials:
  grain: {density: 1100, youngs_modulus: 1.0e7, poisson_ratio: 0.3}
  steel: {density: 7850, youngs_modulus: 2.0e11, poisson_ratio: 0.3}
interactions:
  - {materials: [grain, grain], restitution: 0.3, friction: 0.5}
  - {materials: [grain, steel], restitution: 0.3, friction: 0.5}
templates:
  ball: {material: grain, sphere: {radius: 3 mm}}
walls:
  - {name: box, type: box, lo: [-0.02, -0.02, 0], hi: [0.02, 0.02, 0.1], faces: [x-, x+, y-, y+, z-], material: steel}
factories:
  - {name: pour, template: ball, count: 40, rate: 500, start: 0.01, velocity: [0, 0, -0.3],
     region: {lo: [-0.02, -0.02, 0.06], hi: [0.02, 0.02, 0.08]}}
)";

}  // namespace

TEST(FactoryRate, InsertsOnScheduleWithoutOverlaps) {
  Scenario sc = load_scenario_text(kHopper, "hopper.yaml");
  EXPECT_EQ(sc.sim->bodies().size(), 0u);
  ASSERT_EQ(sc.timed_factories.size(), 1u);
  const fs::path dir = runtest::temp_dir("factory_rate");
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.quiet = true;
  Runner runner(sc, ro);
  std::size_t seen = 0;
  int late = 0, checked = 0;
  double worst_gap = 1e300;
  auto observe = [&](const Simulation& s) {
    const BodyArrays& b = s.bodies();
    // Due so far: one at 0.01 s, then one every 2 ms, 40 at most.
    const double t = s.time() + 0.5 * s.dt();
    const std::size_t due = t < 0.01 ? 0 : std::min<std::size_t>(40, static_cast<std::size_t>((t - 0.01) * 500) + 1);
    if (b.size() < due) ++late;
    EXPECT_LE(b.size(), due) << "t = " << s.time();
    for (std::size_t i = seen; i < b.size(); ++i) {  // the new ones (appended at the end of the arrays)
      const double r = s.templates()[b.template_index[i]].bounding_radius;
      for (std::size_t j = 0; j < b.size(); ++j) {
        if (j == i) continue;
        const double gap = (b.position[i] - b.position[j]).norm() - r - s.templates()[b.template_index[j]].bounding_radius;
        worst_gap = std::min(worst_gap, gap);
      }
      EXPECT_LE(b.position[i].z() + r, 0.08 + 1e-12);
      EXPECT_GE(b.position[i].z() - r, 0.06 - 1e-12);
      EXPECT_NEAR(b.velocity[i].z(), -0.3, 1e-12);
      ++checked;
    }
    seen = b.size();
  };
  const RunReport rep = runner.run({}, observe);
  EXPECT_EQ(sc.sim->bodies().size(), 40u);
  EXPECT_EQ(checked, 40);
  EXPECT_GE(worst_gap, 0.0);
  EXPECT_EQ(late, 0) << "the region had room for every particle on time";
  EXPECT_EQ(rep.results["factories"]["pour"]["inserted"], 40);
  EXPECT_EQ(sc.resolved.at("factories").at(0).at("rate"), 500.0);
  EXPECT_EQ(sc.resolved.at("factories").at(0).at("start"), 0.01);
}

TEST(FactoryRate, AResumedRunInsertsTheSameParticles) {
  const fs::path full = runtest::temp_dir("factory_rate_full");
  const fs::path part = runtest::temp_dir("factory_rate_part");
  RunOptions ro;
  ro.quiet = true;
  ro.checkpoint_every = 10;  // only the final checkpoint
  Scenario a = load_scenario_text(kHopper, "hopper.yaml");
  ro.out_dir = full.string();
  Runner ra(a, ro);
  ra.run();
  {
    Scenario b = load_scenario_text(kHopper, "hopper.yaml");
    ro.out_dir = part.string();
    Runner rb(b, ro);
    rb.run([](const Simulation& s) { return s.time() >= 0.04 ? std::string("stop") : std::string(); });
    ASSERT_LT(b.sim->bodies().size(), 40u);
    ASSERT_GT(b.sim->bodies().size(), 5u);
  }
  Scenario c = load_scenario_text(kHopper, "hopper.yaml");
  Runner rc(c, ro);
  rc.resume(part.string());
  rc.run();
  ASSERT_EQ(a.sim->bodies().size(), c.sim->bodies().size());
  for (std::size_t i = 0; i < a.sim->bodies().size(); ++i) {
    EXPECT_EQ(a.sim->bodies().id[i], c.sim->bodies().id[i]);
    EXPECT_EQ(a.sim->bodies().position[i], c.sim->bodies().position[i]) << "slot " << i;
  }
}

TEST(FactoryRate, StartWithoutRateIsAnError) {
  std::string text = kHopper;
  text.replace(text.find("rate: 500, "), 11, "");
  try {
    load_scenario_text(text, "hopper.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a start time needs a rate"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("hopper.yaml:15"), std::string::npos) << e.what();
  }
}

// Factories at the start keep clear of the bodies already there: the listed particles and the
// earlier factories' (two fills of one region, a listed ball in it). Each used to be placed as
// if it were alone, and the start check refused the overlaps.
TEST(FactoryRate, FillsAtTheStartKeepClearOfListedParticlesAndEarlierFactories) {
  std::string text = kHopper;
  const std::string pour = text.substr(text.find("  - {name: pour"));
  text.replace(text.find(pour), pour.size(),
               "  - {name: first, template: ball, count: 60, method: lattice, region: {lo: [-0.02, -0.02, 0], hi: [0.02, 0.02, 0.05]}}\n"
               "  - {name: second, template: ball, count: 60, method: lattice, region: {lo: [-0.02, -0.02, 0], hi: [0.02, 0.02, 0.05]}}\n"
               "  - {name: third, template: ball, count: 30, region: {lo: [-0.02, -0.02, 0], hi: [0.02, 0.02, 0.05]}}\n"
               "particles:\n  - {template: big, position: [0, 0, 0.025]}\n");
  text.replace(text.find("templates:\n"), 11, "templates:\n  big: {material: grain, sphere: {radius: 8 mm}}\n");
  Scenario sc = load_scenario_text(text, "fills.yaml");
  const BodyArrays& b = sc.sim->bodies();
  ASSERT_EQ(b.size(), 151u);
  std::size_t close = 0;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      const double need = sc.sim->templates()[b.template_index[i]].bounding_radius +
                          sc.sim->templates()[b.template_index[j]].bounding_radius;
      const double d = (b.position[i] - b.position[j]).norm();
      ASSERT_GE(d, need - 1e-15) << "bodies " << i << " and " << j;
      close += d < need + 0.001;
    }
  EXPECT_GT(close, 20u);  // a dense fill: the check above bites
  RunOptions ro;
  ro.quiet = true;
  ro.out_dir = (fs::temp_directory_path() / "soydem_factory_fills").string();
  sc.duration = 1e-4;
  EXPECT_NO_THROW(Runner(sc, ro).run());  // the start checks pass
}
