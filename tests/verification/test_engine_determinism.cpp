// Determinism (a few hundred to a couple of thousand steps each, to stay fast): the same pile run twice gives bit-identical states (bodies and the walls' reactions), and so does running it
// on 1 and on 2 threads. The engine's parallel loops write per item (contact, body) and
// sums are gathered per body in a fixed contact order, so no result depends on the thread
// schedule. The parallel paths only switch on above some sizes (1536 body pairs near each other,
// 2048 wall candidates or 2048 bodies; `shares_steps_between_threads()`, checked in each case),
// so one case has 2100 Yan-13B clumps and one 2100 single spheres.
#include "soydem/shapes.hpp"
#include "support/lively_pile.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>

using namespace soydem;
using namespace soydem::testing;

namespace {

struct State {
  std::vector<Vec3> position, velocity, angular_momentum;
  std::vector<Quat> orientation;
  std::size_t touching = 0, particle_touching = 0, wall_touching = 0;
  bool shared = false;  // the steps were shared between the threads (when there were two)
  std::vector<Vec3> wall_force, wall_torque;  // the reactions on the wall groups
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
  st.shared = sim.shares_steps_between_threads();
  st.particle_touching = sim.particle_contacts().size();
  st.wall_touching = sim.wall_contacts().size();
  for (const WallGroup& w : sim.wall_groups()) {
    st.wall_force.push_back(w.force);
    st.wall_torque.push_back(w.torque);
  }
  return st;
}

// Number of bodies (and wall groups, by their reactions) whose state differs in any bit.
int differences(const State& a, const State& b) {
  int d = 0;
  for (std::size_t i = 0; i < a.position.size(); ++i)
    if (a.position[i] != b.position[i] || a.velocity[i] != b.velocity[i] ||
        a.angular_momentum[i] != b.angular_momentum[i] || a.orientation[i].coeffs() != b.orientation[i].coeffs())
      ++d;
  for (std::size_t g = 0; g < a.wall_force.size(); ++g)
    if (a.wall_force[g] != b.wall_force[g] || a.wall_torque[g] != b.wall_torque[g]) ++d;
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
  const State a = run_pile(0, 2100, 1, 800);
  const State b = run_pile(0, 2100, 2, 800);
  EXPECT_TRUE(b.shared);
  EXPECT_GT(a.particle_touching, 10u);
  EXPECT_EQ(a.touching, b.touching);
  EXPECT_EQ(differences(a, b), 0);
}

// With `multi_contact: restitution` a (body, wall group) pair's contacts are evaluated as one
// group (their damping rescaled together), so the groups must be the same on any thread count.
// 728 rods of three equal spheres lie on a floor, each touching it with all three: the wall
// pass runs in parallel (2184 floor candidates, over 2048), each thread evaluating the groups
// of its own run of candidates, which must begin at a body (a block of 64 bodies), never inside
// a rod's run.
TEST(Determinism, WallContactGroupsAreTheSameOnOneAndTwoThreads) {
  constexpr int kRods = 28 * 26;
  auto run = [](int threads) {
    SimulationSettings s;
    s.threads = threads;
    s.contact.multi_contact = MultiContact::Restitution;
    Simulation sim(s);
    const int grain = add_material(sim, "grain", 1213, 5e6, 0.4);
    const int wall = add_material(sim, "wall", 7850, 1e9, 0.3);
    sim.materials().set_pair(grain, grain, coefficients(0.56, 0.2, 0.03));
    sim.materials().set_pair(grain, wall, coefficients(0.7, 0.25, 0.05));
    ParticleModel rod;
    rod.name = "user";
    rod.label = "rod of three";
    for (int k = -1; k <= 1; ++k) rod.spheres.push_back({Vec3(0.003 * k, 0, 0), 0.002});
    const int t = sim.add_template(make_body_template(rod, 1213, grain));
    add_plane_box(sim, wall, 0.3, false);
    const Quat flat = sim.templates()[t].shape_to_principal.inverse();  // the rod's axis along x
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < kRods; ++i) {
      const Vec3 x(0.02 + 0.0095 * (i % 28), 0.02 + 0.0055 * (i / 28), 0.002 - 2e-6);
      sim.add_body(t, x, flat, 0.002 * Vec3(u(rng), u(rng), 0.0));
    }
    for (int i = 0; i < 200; ++i) sim.step();
    EXPECT_TRUE(sim.shares_steps_between_threads());
    std::size_t runs_of_three = 0;
    const auto& wc = sim.wall_contacts();
    for (std::size_t c = 2; c < wc.size(); ++c)
      runs_of_three += wc[c].body == wc[c - 2].body && wc[c].group == wc[c - 2].group;
    EXPECT_GT(runs_of_three, 550u);
    std::vector<Vec3> v;
    for (std::int64_t id = 0; id < kRods; ++id) v.push_back(sim.bodies().velocity[sim.slot_of(id)]);
    return std::make_pair(v, sim.wall_groups()[0].force);
  };
  const auto a = run(1), b = run(2);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
}

TEST(Determinism, LargeSpherePileIsBitIdenticalOnOneAndTwoThreads) {
  const State a = run_pile(2100, 0, 1, 400);
  const State b = run_pile(2100, 0, 2, 400);
  EXPECT_TRUE(b.shared);
  EXPECT_GT(a.particle_touching, 100u);
  EXPECT_EQ(differences(a, b), 0);
}

// Two layers of 32 x 32 single spheres settling on a 0.2 m floor, the lower one touching it:
// about a thousand floor contacts, so the wall pass runs in parallel and its reactions are summed
// in several blocks (64 bodies each, some on each thread); the floor's reaction must come out with
// the same bits.
TEST(Determinism, FloorReactionOfManyContactsIsBitIdenticalOnOneAndTwoThreads) {
  auto run = [](int threads) {
    SimulationSettings s;
    s.threads = threads;
    Simulation sim(s);
    const int grain = add_material(sim, "grain", 1213, 5e6, 0.4);
    const int wall = add_material(sim, "wall", 7850, 1e9, 0.3);
    sim.materials().set_pair(grain, grain, coefficients(0.56, 0.2, 0.03));
    sim.materials().set_pair(grain, wall, coefficients(0.7, 0.25, 0.05));
    const int ball = sim.add_template(make_sphere_template("ball", 0.003, 1213, grain));
    add_plane_box(sim, wall, 0.2, false);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int layer = 0; layer < 2; ++layer)
      for (int i = 0; i < 32 * 32; ++i) {
        const Vec3 x(0.0062 * (i % 32 + 0.5), 0.0062 * (i / 32 + 0.5), 0.003 + 0.0061 * layer);
        sim.add_body(ball, x, Quat::Identity(), 0.005 * Vec3(u(rng), u(rng), u(rng)));
      }
    for (int i = 0; i < 300; ++i) sim.step();
    EXPECT_TRUE(sim.shares_steps_between_threads());
    std::size_t floor_contacts = 0;
    for (const WallContactState& c : sim.wall_contacts()) floor_contacts += c.point.z() < 1e-3;
    EXPECT_GT(floor_contacts, 600u);
    return std::make_pair(sim.wall_groups()[0].force, sim.wall_groups()[0].torque);
  };
  const auto a = run(1), b = run(2);
  // The reaction is the spheres' push on the box: downward, of the order of their weight (2.76 N).
  EXPECT_LT(a.first.z(), -0.3);
  EXPECT_GT(a.first.z(), -30.0);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
}
