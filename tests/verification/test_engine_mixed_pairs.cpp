// Contacts of different material pairs evaluated side by side: the engine evaluates the laws a
// block of contacts at a time (src/contact/contact_lanes.hpp), each lane with its own material
// pair, so a block may mix pairs (a seed on the steel deck next to one at a glass side wall).
// Two balls of different materials roll on one plane, their two contacts in one block: each must
// keep its own pair's rest overlap (Hertz: m g = 4/3 E* sqrt(R) d^1.5) and decelerate at its own
// pair's constant-torque rate, 5/7 mu_r g (as in test_engine_rolling.cpp for one ball).
#include "support/engine_setup.hpp"
#include "support/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace soydem;
using namespace soydem::testing;

TEST(MixedPairs, TwoBallsOfTwoMaterialsEachFollowTheirOwnPairOnOnePlane) {
  constexpr double kRadius = 0.01, kDensity = 1000, kNu = 0.3, kG = 9.81;
  const double youngs[2] = {1e8, 4e8}, mu_r[2] = {0.05, 0.1};
  SimulationSettings s;
  s.gravity = Vec3(0, 0, -kG);
  s.contact.rolling = RollingLaw::ConstantTorque;
  Simulation sim(s);
  const int rigid = add_material(sim, "rigid", 7850, 1e13, kNu);
  int mat[2], tpl[2];
  for (int i = 0; i < 2; ++i) {
    mat[i] = add_material(sim, i == 0 ? "soft" : "stiff", kDensity, youngs[i], kNu);
    sim.materials().set_pair(mat[i], rigid, coefficients(0.5, 0.5, mu_r[i]));
    tpl[i] = sim.add_template(make_sphere_template(i == 0 ? "soft" : "stiff", kRadius, kDensity, mat[i]));
  }
  sim.materials().set_pair(mat[0], mat[1], coefficients(0.5, 0.5));
  for (int i = 0; i < 2; ++i) sim.materials().set_pair(mat[i], mat[i], coefficients(0.5, 0.5));
  add_plane(sim, rigid, Vec3::Zero(), Vec3::UnitZ());
  const double mass = sim.templates()[tpl[0]].mass;
  double overlap[2];
  std::int64_t id[2];
  for (int i = 0; i < 2; ++i) {
    const double e_star = 1.0 / ((1 - kNu * kNu) / youngs[i] + (1 - kNu * kNu) / 1e13);
    overlap[i] = std::pow(3 * mass * kG / (4 * e_star * std::sqrt(kRadius)), 2.0 / 3.0);
    // 0.1 m apart across the rolling direction, rolling along +x without slip.
    id[i] = sim.add_body(tpl[i], Vec3(0, 0.1 * i, kRadius - overlap[i]), Quat::Identity(), Vec3(1.0, 0, 0),
                         Vec3(0, 1.0 / (kRadius - 0.5 * overlap[i]), 0));
  }
  ASSERT_GT(overlap[0] / overlap[1], 2.0);  // the two pairs are far apart
  sim.prepare();
  sim.run_until(0.1);
  const double t1 = sim.time();
  double v1[2];
  for (int i = 0; i < 2; ++i) v1[i] = sim.bodies().velocity[sim.slot_of(id[i])].x();
  sim.run_until(0.4);
  const double t2 = sim.time();
  for (int i = 0; i < 2; ++i) {
    const std::size_t k = sim.slot_of(id[i]);
    const double a = (v1[i] - sim.bodies().velocity[k].x()) / (t2 - t1);
    const double expected = 5.0 / 7.0 * mu_r[i] * kG;
    const double height = sim.bodies().position[k].z();
    std::printf("ball %d: deceleration %.5f m/s^2 (5/7 mu_r g = %.5f), overlap %.4g m (Hertz %.4g m)\n", i, a,
                expected, kRadius - height, overlap[i]);
    EXPECT_NEAR(a / expected, 1.0, 0.005) << "ball " << i;
    EXPECT_NEAR((kRadius - height) / overlap[i], 1.0, 0.01) << "ball " << i;
  }
}
