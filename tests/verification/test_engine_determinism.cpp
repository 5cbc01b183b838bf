// Determinism (a few hundred to a couple of thousand steps each, to stay fast): the same pile run twice gives bit-identical states, and so does running it
// on 1 and on 2 threads. The engine's parallel loops write per item (contact, body) and
// sums are gathered per body in a fixed contact order, so no result depends on the thread
// schedule. The parallel paths only switch on above some sizes (kParallelMin = 2048 bodies
// or spheres for the per-item loops, 256 body pairs for the force loops), so one case has
// 200 Yan-13B clumps (2600 spheres) and one 2100 single spheres.
#include "soydem/shapes.hpp"
#include "support/engine_setup.hpp"
#include "support/scene.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace soydem;
using namespace soydem::testing;

namespace {

struct State {
  std::vector<Vec3> position, velocity, angular_momentum;
  std::vector<Quat> orientation;
  std::size_t touching = 0, particle_touching = 0;
};

// A box 40 mm wide; bodies on a lattice with 0.4 mm gaps, random velocities of ~0.3 m/s and
// random orientations, so they collide with each other and the walls from the first steps.
State run_pile(int n_spheres, int n_clumps, int threads, int steps) {
  SimulationSettings s;
  s.threads = threads;
  Simulation sim(s);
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
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto lattice = [&](int count, double pitch, int tmpl, bool rotate, double& z0) {
    const int per_row = static_cast<int>(width / pitch);
    for (int i = 0; i < count; ++i) {
      const int ix = i % per_row, iy = (i / per_row) % per_row, iz = i / (per_row * per_row);
      const Vec3 x(pitch * (ix + 0.5), pitch * (iy + 0.5), z0 + pitch * iz);
      const Quat q = rotate ? Quat(u(rng), u(rng), u(rng), u(rng)).normalized() : Quat::Identity();
      sim.add_body(tmpl, x, q, 0.3 * Vec3(u(rng), u(rng), u(rng)), 20.0 * Vec3(u(rng), u(rng), u(rng)));
    }
    z0 += pitch * (count / (per_row * per_row) + 1);
  };
  double z0 = 0.0040;
  lattice(n_clumps, 0.0080, seed, true, z0);  // bounding diameter 7.6 mm
  lattice(n_spheres, 0.0064, ball, false, z0);
  for (int i = 0; i < steps; ++i) sim.step();
  State st;
  const std::size_t n = sim.bodies().size();
  for (std::int64_t id = 0; id < static_cast<std::int64_t>(n); ++id) {
    const std::size_t k = sim.slot_of(id);
    st.position.push_back(sim.bodies().position[k]);
    st.velocity.push_back(sim.bodies().velocity[k]);
    st.angular_momentum.push_back(sim.bodies().angular_momentum_body[k]);
    st.orientation.push_back(sim.bodies().orientation[k]);
  }
  st.touching = sim.touching_contact_count();
  st.particle_touching = sim.particle_contacts().size();
  return st;
}

// Number of bodies whose state differs in any bit.
int differences(const State& a, const State& b) {
  int d = 0;
  for (std::size_t i = 0; i < a.position.size(); ++i)
    if (a.position[i] != b.position[i] || a.velocity[i] != b.velocity[i] ||
        a.angular_momentum[i] != b.angular_momentum[i] || a.orientation[i].coeffs() != b.orientation[i].coeffs())
      ++d;
  return d;
}

}  // namespace

TEST(Determinism, SamePileTwiceIsBitIdentical) {
  const State a = run_pile(300, 60, 2, 1000);
  const State b = run_pile(300, 60, 2, 1000);
  ASSERT_EQ(a.position.size(), 360u);
  EXPECT_GT(a.particle_touching, 20u);  // the bodies did interact
  EXPECT_EQ(differences(a, b), 0);
}

TEST(Determinism, ClumpPileIsBitIdenticalOnOneAndTwoThreads) {
  const State a = run_pile(0, 200, 1, 800);
  const State b = run_pile(0, 200, 2, 800);
  EXPECT_GT(a.particle_touching, 10u);
  EXPECT_EQ(a.touching, b.touching);
  EXPECT_EQ(differences(a, b), 0);
}

TEST(Determinism, LargeSpherePileIsBitIdenticalOnOneAndTwoThreads) {
  const State a = run_pile(2100, 0, 1, 400);
  const State b = run_pile(2100, 0, 2, 400);
  EXPECT_GT(a.particle_touching, 100u);
  EXPECT_EQ(differences(a, b), 0);
}
