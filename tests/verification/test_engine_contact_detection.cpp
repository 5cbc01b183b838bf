// Contact detection against brute force: at every step of a lively pile, the touching
// particle contacts are exactly the overlapping sub-sphere pairs of different bodies, found by
// comparing every pair. This checks what the force pass skips (groups and candidates whose gap
// at the last neighbour build exceeds how far their bodies have moved since, the per-group
// front records with their float gaps) and the active list's layout on two threads, and the
// bounds on how far the bodies have moved between the steps that compute it exactly.
#include "support/lively_pile.hpp"
#include "support/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <utility>

using namespace soydem;
using namespace soydem::testing;

namespace {

// Compares the engine's touching contacts with every pair of sub-spheres of different bodies:
// the overlapping pairs, the same overlaps. Returns the number of touching pairs (a failure
// is reported for the step given).
std::size_t check_contacts_by_brute_force(const Simulation& sim, int step) {
  const auto& spheres = sim.spheres();
  const std::size_t ns = spheres.size();
  std::map<std::pair<int, int>, double> engine;  // (sphere a, sphere b), a < b -> overlap
  for (const auto& c : sim.particle_contacts()) {
    const auto key = std::minmax(c.sphere_a, c.sphere_b);
    if (!engine.emplace(key, c.overlap).second) ADD_FAILURE() << "step " << step << ": a contact listed twice";
  }
  std::size_t touching = 0;
  for (std::size_t i = 0; i < ns; ++i)
    for (std::size_t j = i + 1; j < ns; ++j) {
      if (spheres.body[i] == spheres.body[j]) continue;
      const double reach = spheres.radius[i] + spheres.radius[j];
      if ((spheres.position[i] - spheres.position[j]).squaredNorm() >= reach * reach) continue;
      ++touching;
      if (!engine.count({static_cast<int>(i), static_cast<int>(j)}))
        ADD_FAILURE() << "step " << step << ": spheres " << i << " and " << j << " overlap and are not a contact";
    }
  for (const auto& [key, overlap] : engine) {
    const double dist = (spheres.position[key.first] - spheres.position[key.second]).norm();
    EXPECT_NEAR(overlap, spheres.radius[key.first] + spheres.radius[key.second] - dist, 1e-15)
        << "step " << step << ": spheres " << key.first << " and " << key.second;
  }
  EXPECT_EQ(touching, engine.size()) << "step " << step;
  return touching;
}

}  // namespace

TEST(ContactDetection, TouchingContactsAreExactlyTheOverlappingSpherePairsAtEveryStep) {
  SimulationSettings s;
  s.threads = 2;
  Simulation sim(s);
  LivelyPile lively;  // ~1 m/s and 30 rad/s: contacts open and close, many rebuilds
  lively.speed = 1.0;
  lively.spin = 30.0;
  lively.seed = 2026;
  add_lively_pile(sim, 75, 150, lively);  // 975 + 150 spheres
  sim.prepare();
  std::size_t checked_steps = 0, max_touching = 0, total_touching = 0;
  const auto rebuilds0 = sim.neighbour_rebuilds();
  for (int step = 0; step < 4000; ++step) {
    sim.step();
    const std::size_t touching = check_contacts_by_brute_force(sim, step);
    if (::testing::Test::HasFailure()) return;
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

// Rods spinning in place (no translation, no gravity) on a lattice tighter than their length:
// their tips sweep into each other's spheres. Between the steps that compute the bodies'
// displacements exactly, only the bound from each body's turn says how far its spheres have
// gone (its speed is zero), so a bound that left the turn out would miss these contacts.
TEST(ContactDetection, SpinningRodsInPlaceFindEveryTouchTheStepItHappens) {
  SimulationSettings s;
  s.gravity = Vec3::Zero();
  Simulation sim(s);
  const int grain = add_material(sim, "grain", 1213, 5e6, 0.4);
  sim.materials().set_pair(grain, grain, coefficients(0.56, 0.2, 0.03));
  ParticleModel rod;
  rod.name = "user";
  rod.label = "rod of five";
  for (int k = -2; k <= 2; ++k) rod.spheres.push_back({Vec3(0.003 * k, 0, 0), 0.002});  // tips 8 mm out
  const int t = sim.add_template(make_body_template(rod, 1213, grain));
  const Quat along_x = sim.templates()[t].shape_to_principal.inverse();
  const Quat along_y = Quat(Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitZ())) * along_x;
  constexpr int kSide = 6;
  for (int i = 0; i < kSide * kSide; ++i) {
    const int ix = i % kSide, iy = i / kSide;
    // A checkerboard of the two directions, 10.5 mm apart: 0.5 mm from a tip to the next rod.
    sim.add_body(t, Vec3(0.0105 * ix, 0.0105 * iy, 0), (ix + iy) % 2 ? along_y : along_x, Vec3::Zero(),
                 Vec3(0, 0, 400.0));
  }
  sim.prepare();
  std::size_t contact_steps = 0;
  for (int step = 0; step < 400; ++step) {
    sim.step();
    contact_steps += check_contacts_by_brute_force(sim, step) > 0;
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(contact_steps, 30u);  // the rods did hit each other (here: 49 of 400 steps)
  EXPECT_GT(sim.neighbour_rebuilds(), 10);
}
