// Contact detection against brute force: at every step of a lively pile, the touching
// particle contacts are exactly the overlapping sub-sphere pairs of different bodies, found by
// comparing every pair. This checks what the force pass skips (groups and candidates whose gap
// at the last neighbour build exceeds how far their bodies have moved since, the per-group
// front records with their float gaps) and the active list's layout on two threads.
#include "support/lively_pile.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <utility>

using namespace soydem;
using namespace soydem::testing;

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
