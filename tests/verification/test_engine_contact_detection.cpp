// Contact detection against brute force: at every step of a lively pile, the touching
// particle contacts are exactly the overlapping sub-sphere pairs of different bodies, found by
// comparing every pair. This checks what the force pass skips (groups and candidates whose gap
// at the last neighbour build exceeds how far their bodies have moved since, the per-group
// front records with their float gaps) and the active list's layout on two threads.
#include "soydem/shapes.hpp"
#include "support/engine_setup.hpp"
#include "support/scene.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <utility>

using namespace soydem;
using namespace soydem::testing;

namespace {

// Clumps and single spheres on a lattice in a 40 mm box, random velocities (~1 m/s) and
// spins, so that contacts open and close and the neighbour list is rebuilt many times.
void build_pile(Simulation& sim, int n_clumps, int n_spheres) {
  const int grain = add_material(sim, "grain", 1213, 5e6, 0.4);
  const int wall = add_material(sim, "wall", 7850, 1e9, 0.3);
  sim.materials().set_pair(grain, grain, coefficients(0.56, 0.2, 0.03));
  sim.materials().set_pair(grain, wall, coefficients(0.7, 0.25, 0.05));
  const int ball = sim.add_template(make_sphere_template("ball", 0.003, 1213, grain));
  const int seed = sim.add_template(
      make_body_template(build_model("yan-13", find_variety("J-17").size, "J-17"), 1213, grain));
  const double width = 0.04;
  WallGroup box;
  box.name = "box";
  box.material = wall;
  box.shapes.push_back(std::make_shared<PlaneShape>(Vec3::Zero(), Vec3::UnitZ()));
  for (int axis = 0; axis < 2; ++axis)
    for (int side = 0; side < 2; ++side) {
      Vec3 p = Vec3::Zero(), n = Vec3::Zero();
      p[axis] = side * width;
      n[axis] = side == 0 ? 1 : -1;
      box.shapes.push_back(std::make_shared<PlaneShape>(p, n));
    }
  sim.add_wall_group(std::move(box));
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double z0 = 0.004;
  auto lattice = [&](int count, double pitch, int tmpl, bool rotate) {
    const int per_row = static_cast<int>(width / pitch);
    for (int i = 0; i < count; ++i) {
      const int ix = i % per_row, iy = (i / per_row) % per_row, iz = i / (per_row * per_row);
      const Vec3 x(pitch * (ix + 0.5), pitch * (iy + 0.5), z0 + pitch * iz);
      const Quat q = rotate ? Quat(u(rng), u(rng), u(rng), u(rng)).normalized() : Quat::Identity();
      sim.add_body(tmpl, x, q, 1.0 * Vec3(u(rng), u(rng), u(rng)), 30.0 * Vec3(u(rng), u(rng), u(rng)));
    }
    z0 += pitch * (count / (per_row * per_row) + 1);
  };
  lattice(n_clumps, 0.0080, seed, true);  // bounding diameter 7.6 mm
  lattice(n_spheres, 0.0064, ball, false);
}

}  // namespace

TEST(ContactDetection, TouchingContactsAreExactlyTheOverlappingSpherePairsAtEveryStep) {
  SimulationSettings s;
  s.threads = 2;
  Simulation sim(s);
  build_pile(sim, 75, 150);  // 975 + 150 spheres
  sim.prepare();
  const auto& spheres = sim.spheres();
  const std::size_t ns = spheres.size();
  std::size_t checked_steps = 0, max_touching = 0, total_touching = 0;
  const auto rebuilds0 = sim.neighbour_rebuilds();
  for (int step = 0; step < 4000; ++step) {
    sim.step();
    std::map<std::pair<int, int>, double> engine;  // (sphere a, sphere b), a < b -> overlap
    for (const auto& c : sim.particle_contacts()) {
      const auto key = std::minmax(c.sphere_a, c.sphere_b);
      ASSERT_TRUE(engine.emplace(key, c.overlap).second) << "step " << step << ": a contact listed twice";
    }
    std::size_t touching = 0;
    for (std::size_t i = 0; i < ns; ++i)
      for (std::size_t j = i + 1; j < ns; ++j) {
        if (spheres.body[i] == spheres.body[j]) continue;
        const double reach = spheres.radius[i] + spheres.radius[j];
        if ((spheres.position[i] - spheres.position[j]).squaredNorm() >= reach * reach) continue;
        ++touching;
        ASSERT_TRUE(engine.count({static_cast<int>(i), static_cast<int>(j)}))
            << "step " << step << ": spheres " << i << " and " << j << " overlap and are not a contact";
      }
    for (const auto& [key, overlap] : engine) {
      const double dist = (spheres.position[key.first] - spheres.position[key.second]).norm();
      EXPECT_NEAR(overlap, spheres.radius[key.first] + spheres.radius[key.second] - dist, 1e-15)
          << "step " << step << ": spheres " << key.first << " and " << key.second;
    }
    ASSERT_EQ(touching, engine.size()) << "step " << step;
    total_touching += touching;
    max_touching = std::max(max_touching, touching);
    ++checked_steps;
  }
  // The pile was lively enough to test something (here: 141 contacts on average, at most 349,
  // 336 neighbour rebuilds in 0.107 s).
  EXPECT_GT(total_touching / checked_steps, 100u);
  EXPECT_GT(max_touching, 250u);
  EXPECT_GT(sim.neighbour_rebuilds() - rebuilds0, 100);
}
