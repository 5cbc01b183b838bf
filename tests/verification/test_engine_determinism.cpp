// Determinism (a few hundred to a couple of thousand steps each, to stay fast): the same pile run twice gives bit-identical states, and so does running it
// on 1 and on 2 threads. The engine's parallel loops write per item (contact, body) and
// sums are gathered per body in a fixed contact order, so no result depends on the thread
// schedule. The parallel paths only switch on above some sizes (kParallelMin = 2048 bodies
// or spheres for the per-item loops, 256 body pairs for the force loops), so one case has
// 200 Yan-13B clumps (2600 spheres) and one 2100 single spheres.
#include "soydem/shapes.hpp"
#include "support/lively_pile.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;
using namespace soydem::testing;

namespace {

struct State {
  std::vector<Vec3> position, velocity, angular_momentum;
  std::vector<Quat> orientation;
  std::size_t touching = 0, particle_touching = 0;
};

// The pile of support/lively_pile.hpp: bodies 0.4 mm apart on lattices, random velocities of
// ~0.3 m/s and random orientations, so they collide with each other and the walls from the first steps.
State run_pile(int n_spheres, int n_clumps, int threads, int steps) {
  SimulationSettings s;
  s.threads = threads;
  Simulation sim(s);
  add_lively_pile(sim, n_clumps, n_spheres);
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
