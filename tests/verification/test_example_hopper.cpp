// The hopper example (examples/hopper/hopper.yaml with its hopper.stl in millimetres) run as a
// user runs it, through the Runner, shortened: 300 J-17 Yan-13B seeds fall onto the closed slide
// gate under the outlet of a pyramidal STL hopper, the gate is pulled out and seeds flow into
// the box below. Checked against the geometry the example describes (make_hopper_stl.py's
// defaults, translated 80 mm up):
//  - hopper.stl is what make_hopper_stl.py writes; it is read as 16 triangles in millimetres,
//    placed where the config says;
//  - the fill lies inside the hopper; for the first 30 ms the seeds fall freely (v = -g t);
//  - at every step no seed's centre is outside the hopper or the box, and none is below the
//    outlet while the gate is shut; each seed that crosses the outlet plane does so through
//    the 40 mm opening (a seed through a wall or a gap would show up in one of these);
//  - after the gate opens some seeds have left, the region counts add up to all 300, no NaN.
#include "soydem/config.hpp"
#include "soydem/runner.hpp"
#include "soydem/shapes_wall.hpp"
#include "support/example_run.hpp"
#include "support/shell.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <unistd.h>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

const std::string kDir = std::string(SOYDEM_SOURCE_DIR) + "/examples/hopper/";
const std::string kExample = kDir + "hopper.yaml";

// The hopper of the example, world frame (m): outlet 40 mm square at z = 80 mm, walls 30 deg
// from the vertical up to a 100 mm square, then a vertical bin up to 60 mm higher.
constexpr double kOutletZ = 0.08, kOutletHalf = 0.02, kTopHalf = 0.05;
constexpr double kFunnelTopZ = kOutletZ + 0.0519615242, kBinTopZ = kFunnelTopZ + 0.06;  // 30 mm / tan 30 deg
// The receiving box: |x|, |y| < 120 mm, floor z = 0.
constexpr double kBoxHalf = 0.12;
// A seed's centre stays at least its half thickness (2.8 mm for J-17) from any wall it touches,
// so a centre closer than this to a wall, or beyond it, means it went through.
constexpr double kInside = 1.5e-3;
constexpr double kG = 9.81;
constexpr int kSeeds = 300;
// The shortened run: the gate starts to move at 0.12 s and uncovers the outlet from 0.14 s (the
// example: 0.25 s, once the seeds have settled; here they landed on it about 30 ms before and
// are still bouncing), the run stops at 0.22 s.
constexpr double kGateStart = 0.12, kDuration = 0.22;

// Half width of the hopper's square cross-section at height z (inside the walls).
double hopper_half_width(double z) {
  if (z >= kFunnelTopZ) return kTopHalf;
  return kOutletHalf + (z - kOutletZ) * std::tan(30.0 * kPi / 180);
}

// How far a centre is inside the hopper (z >= outlet) or the box (below it); negative: outside.
double inside_by(const Vec3& p) {
  const double r = std::max(std::abs(p.x()), std::abs(p.y()));
  if (p.z() >= kOutletZ) {
    // Horizontal distance to the walls, or down from the open top (nothing goes up there).
    return std::min(hopper_half_width(p.z()) - r, kBinTopZ - p.z());
  }
  return std::min(kBoxHalf - r, p.z());
}

// Index of the wall named `name` in the example's walls list (for an override by index).
int wall_index(const std::string& name) {
  const YAML::Node walls = YAML::LoadFile(kExample)["walls"];
  for (std::size_t i = 0; i < walls.size(); ++i)
    if (walls[i]["name"] && walls[i]["name"].as<std::string>() == name) return static_cast<int>(i);
  return -1;
}

double wall_number(int index, const std::string& key) {
  return YAML::LoadFile(kExample)["walls"][index][key].as<double>();
}

const MeshShape* hopper_mesh(const Simulation& sim) {
  for (const auto& g : sim.wall_groups())
    if (g.name == "hopper" && g.shapes.size() == 1) return dynamic_cast<const MeshShape*>(g.shapes[0].get());
  return nullptr;
}

}  // namespace

TEST(ExampleHopper, StlIsWhatTheScriptWrites) {
  const fs::path dir = soydem::testing::fresh_dir(fmt::format("soydem_example_hopper_stl_{}", ::getpid()));
  const fs::path out = dir / "hopper.stl";
  const auto r = soydem::testing::shell(soydem::testing::python3() + " '" + kDir + "make_hopper_stl.py' --out '" +
                                        out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("16 triangles"), std::string::npos) << r.output;
  const std::string written = soydem::testing::file_text(out);
  const std::string committed = soydem::testing::file_text(kDir + "hopper.stl");
  EXPECT_FALSE(committed.empty());
  EXPECT_TRUE(written == committed) << "examples/hopper/hopper.stl differs from what make_hopper_stl.py writes";
  fs::remove_all(dir);
}

TEST(ExampleHopper, StlIsReadInMillimetresAndTheFillIsInside) {
  Scenario sc = load_scenario_file(kExample, {{"simulation.threads", "1"}});
  const Simulation& sim = *sc.sim;
  const MeshShape* mesh = hopper_mesh(sim);
  ASSERT_NE(mesh, nullptr) << "no wall group 'hopper' made of one STL mesh";
  EXPECT_EQ(mesh->triangle_count(), 16u);  // 4 funnel sides + 4 bin sides, 2 triangles each
  const Aabb b = mesh->bounds();
  std::printf("hopper mesh: %zu triangles, x [%.4f, %.4f] y [%.4f, %.4f] z [%.4f, %.4f] m\n",
              mesh->triangle_count(), b.lo.x(), b.hi.x(), b.lo.y(), b.hi.y(), b.lo.z(), b.hi.z());
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(b.lo[k], -kTopHalf, 1e-9);
    EXPECT_NEAR(b.hi[k], kTopHalf, 1e-9);
  }
  EXPECT_NEAR(b.lo.z(), kOutletZ, 1e-9);
  EXPECT_NEAR(b.hi.z(), kBinTopZ, 1e-9);
  // After welding: three rings of four corners (outlet, funnel top, bin top), each on the
  // hopper described above.
  const SurfaceMesh& m = mesh->mesh();
  EXPECT_EQ(m.vertices.size(), 12u);
  for (const Vec3& v : m.vertices) {
    EXPECT_NEAR(std::abs(v.x()), hopper_half_width(v.z()), 1e-9) << v.transpose();
    EXPECT_NEAR(std::abs(v.y()), hopper_half_width(v.z()), 1e-9) << v.transpose();
  }

  ASSERT_EQ(sim.bodies().size(), static_cast<std::size_t>(kSeeds));
  EXPECT_EQ(sim.templates()[sim.bodies().template_index[0]].spheres.size(), 13u);  // Yan-13B
  double worst = std::numeric_limits<double>::infinity();
  for (const Vec3& p : sim.bodies().position) {
    worst = std::min(worst, inside_by(p));
    EXPECT_GT(p.z(), kFunnelTopZ) << "the fill starts above the funnel";
  }
  EXPECT_GT(worst, kInside) << "a seed of the fill is outside the hopper";
}

TEST(ExampleHopper, GateHoldsThenSeedsLeaveThroughTheOutlet) {
  const int gate = wall_index("gate");
  ASSERT_GE(gate, 0) << "the example has no wall named 'gate'";
  // The gate (a rectangle centred under the outlet, pulled along +x) covers the outlet while it
  // has moved less than this.
  const double gate_travel_shut = wall_number(gate, "half_u") - kOutletHalf;
  ASSERT_GT(gate_travel_shut, 0);
  // As `soydem run hopper.yaml --set KEY=VALUE` would (the snapshot times lie beyond 0.22 s).
  Scenario sc = load_scenario_file(kExample, {{"simulation.duration", fmt::format("{}", kDuration)},
                                              {"simulation.threads", "1"},
                                              {fmt::format("walls.{}.motion.start", gate),
                                               fmt::format("{}", kGateStart)},
                                              {"outputs.snapshots", "[]"}});
  Simulation& sim = *sc.sim;
  const BodyArrays& b = sim.bodies();
  ASSERT_EQ(b.size(), static_cast<std::size_t>(kSeeds));
  // By body id (the engine reorders its slots in space now and then).
  std::int64_t max_id = 0;
  for (std::int64_t id : b.id) max_id = std::max(max_id, id);
  std::vector<Vec3> start(max_id + 1, Vec3::Constant(std::nan(""))), last(max_id + 1);
  std::vector<char> leaked(max_id + 1, 0);
  for (std::size_t s = 0; s < b.size(); ++s) start[b.id[s]] = last[b.id[s]] = b.position[s];

  struct Checks {
    double worst_inside = std::numeric_limits<double>::infinity();
    Vec3 worst_at{Vec3::Zero()};
    double worst_at_t = 0;
    int below_while_shut = 0;       // seeds whose centre went below the outlet plane while the gate covered it
    double opened_at = -1;          // when the gate stopped covering it
    int crossings = 0;              // downward crossings of the outlet plane
    double first_crossing = -1;     // time of the first
    double worst_crossing = 0;      // largest max(|x|, |y|) at a crossing
    int not_finite = 0;
    int free_fall_checked = 0, free_falling = 0;  // at t = 30 ms
    double mean_vz_30ms = 0;
  } c;
  const double t_fall = 0.03;
  bool fall_done = false;
  auto observe = [&](const Simulation& s) {
    const double t = s.time();
    const bool shut = s.wall_groups()[gate].pose.translation.x() < gate_travel_shut;
    if (!shut && c.opened_at < 0) c.opened_at = t;
    for (std::size_t i = 0; i < b.size(); ++i) {
      const Vec3& p = b.position[i];
      const Vec3& v = b.velocity[i];
      if (!p.allFinite() || !v.allFinite()) {
        ++c.not_finite;
        continue;
      }
      const double in = inside_by(p);
      if (in < c.worst_inside) {
        c.worst_inside = in;
        c.worst_at = p;
        c.worst_at_t = t;
      }
      if (shut && p.z() < kOutletZ && !leaked[b.id[i]]) {
        leaked[b.id[i]] = 1;
        ++c.below_while_shut;
      }
      Vec3& prev = last[b.id[i]];
      if (prev.z() >= kOutletZ && p.z() < kOutletZ) {
        ++c.crossings;
        if (c.first_crossing < 0) c.first_crossing = t;
        c.worst_crossing = std::max(c.worst_crossing, std::max(std::abs(p.x()), std::abs(p.y())));
      }
      prev = p;
    }
    if (!fall_done && t >= t_fall) {
      // 4.4 mm of fall: placed apart and all falling alike, the seeds have touched nothing yet.
      fall_done = true;
      for (std::size_t i = 0; i < b.size(); ++i) {
        ++c.free_fall_checked;
        c.mean_vz_30ms += b.velocity[i].z() / b.size();
        const Vec3 d = b.position[i] - start[b.id[i]];
        if (std::abs(b.velocity[i].z() + kG * t) < 1e-6 && std::abs(d.z() + 0.5 * kG * t * t) < 1e-9 &&
            b.velocity[i].head<2>().norm() < 1e-9)
          ++c.free_falling;
      }
    }
  };

  const fs::path dir = soydem::testing::fresh_example_dir("hopper");
  const RunReport rep = soydem::testing::run_quietly(sc, dir, observe);

  // Where every seed is at the end.
  int below = 0;
  double mean_drop = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (b.position[i].z() < kOutletZ) ++below;
    mean_drop += (start[b.id[i]].z() - b.position[i].z()) / b.size();
  }
  const int in_box = rep.results["regions"]["box"].get<int>();
  const int in_hopper = rep.results["regions"]["hopper"].get<int>();
  std::printf("t = %.3f s, %lld steps in %.2f s; at 30 ms %d of %d seeds in free fall, mean vz %.4f m/s "
              "(-g t = %.4f); outlet uncovered at %.4f s, seeds below the outlet before: %d; %d crossings of "
              "the outlet plane from %.4f s, max(|x|,|y|) there %.1f mm; at the end %d below the outlet "
              "(regions: hopper %d, box %d), mean drop %.1f mm; closest centre to a wall %.2f mm at "
              "(%.4f, %.4f, %.4f) t = %.4f s\n",
              sim.time(), static_cast<long long>(rep.steps), rep.wall_time, c.free_falling, c.free_fall_checked,
              c.mean_vz_30ms, -kG * t_fall, c.opened_at, c.below_while_shut, c.crossings, c.first_crossing,
              1e3 * c.worst_crossing, below,
              in_hopper, in_box, 1e3 * mean_drop, 1e3 * c.worst_inside, c.worst_at.x(), c.worst_at.y(),
              c.worst_at.z(), c.worst_at_t);

  EXPECT_NEAR(sim.time(), kDuration, 1e-5);
  EXPECT_EQ(c.not_finite, 0);
  EXPECT_EQ(b.size(), static_cast<std::size_t>(kSeeds));
  // Gravity pulls down: the seeds fall freely at first (a few placed next to the funnel's top
  // edge may meet it within 30 ms; none did), and on average by the right amount.
  EXPECT_TRUE(fall_done);
  EXPECT_GE(c.free_falling, 0.95 * kSeeds);
  EXPECT_NEAR(c.mean_vz_30ms, -kG * t_fall, 0.02 * kG * t_fall);
  EXPECT_GT(mean_drop, 0.04);  // the fill's bottom is 55 mm above the gate
  // Nothing through the walls or the gate, and out only through the outlet.
  EXPECT_GT(c.worst_inside, kInside) << "a seed's centre got outside the hopper or the box";
  EXPECT_GT(c.opened_at, kGateStart);
  EXPECT_EQ(c.below_while_shut, 0) << "seeds below the outlet before the gate opened";
  EXPECT_GE(c.first_crossing, c.opened_at);
  EXPECT_LT(c.worst_crossing, kOutletHalf - kInside) << "a seed crossed the outlet plane outside the outlet";
  // Some have left, and the counts agree: the seeds in the box passed the outlet (a seed crossing
  // back up would be a bug too), hopper + box hold all of them.
  EXPECT_GE(below, 20);
  EXPECT_LE(below, 150);  // the outlet uncovered only from 0.14 s: not most of them
  EXPECT_EQ(c.crossings, below);
  EXPECT_EQ(in_box, below);
  EXPECT_EQ(in_hopper + in_box, kSeeds);
  EXPECT_TRUE(fs::exists(dir / "series.pvd"));
  EXPECT_TRUE(fs::exists(dir / "regions.csv"));
  fs::remove_all(dir);
}
