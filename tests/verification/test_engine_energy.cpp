// Energy conservation: 50 elastic (e = 1), frictionless spheres bouncing in a closed box of
// six planes under gravity. Without damping or friction the Hertz contact is conservative,
// so kinetic + potential + elastic energy is constant; velocity Verlet keeps its error
// bounded (no drift). The elastic energy stored in a Hertz contact is
//   U = 8/15 E* sqrt(R*) delta^(5/2)  (the integral of 4/3 E* sqrt(R*) delta^(3/2)),
// counted for every touching contact (R* = r/2 between two spheres, r against a wall).
#include "support/engine_setup.hpp"
#include "support/scene.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace soydem;
using namespace soydem::testing;

namespace {

constexpr double kR = 0.005, kRho = 1000, kE = 1e7, kNu = 0.3, kBox = 0.1;

double e_star(double e1, double nu1, double e2, double nu2) {
  return 1.0 / ((1 - nu1 * nu1) / e1 + (1 - nu2 * nu2) / e2);
}

struct Energies {
  double kinetic = 0, potential = 0, elastic = 0;
  double total() const { return kinetic + potential + elastic; }
};

Energies energies(const Simulation& sim) {
  Energies e;
  e.kinetic = sim.kinetic_energy();
  const Vec3 g = sim.settings().gravity;
  for (std::size_t i = 0; i < sim.bodies().size(); ++i) e.potential -= sim.bodies().mass[i] * g.dot(sim.bodies().position[i]);
  const double es_pp = e_star(kE, kNu, kE, kNu), es_pw = e_star(kE, kNu, 1e13, kNu);
  for (const auto& c : sim.particle_contacts())
    e.elastic += 8.0 / 15.0 * es_pp * std::sqrt(kR / 2) * std::pow(c.overlap, 2.5);
  for (const auto& c : sim.wall_contacts()) e.elastic += 8.0 / 15.0 * es_pw * std::sqrt(kR) * std::pow(c.overlap, 2.5);
  return e;
}

}  // namespace

TEST(EnergyConservation, ElasticFrictionlessSpheresInAClosedBox) {
  SimulationSettings s;
  s.contact.rolling = RollingLaw::None;
  Simulation sim(s);
  const int ball = add_material(sim, "ball", kRho, kE, kNu);
  const int wall = add_material(sim, "wall", 7850, 1e13, kNu);
  sim.materials().set_pair(ball, ball, coefficients(1.0, 0.0));
  sim.materials().set_pair(ball, wall, coefficients(1.0, 0.0));
  const int t = sim.add_template(make_sphere_template("ball", kR, kRho, ball));
  add_plane_box(sim, wall, kBox, true);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int n = 0;
  for (int i = 0; i < 5 && n < 50; ++i)
    for (int j = 0; j < 5 && n < 50; ++j)
      for (int k = 0; k < 2 && n < 50; ++k, ++n) {
        const Vec3 x(0.01 + 0.02 * i, 0.01 + 0.02 * j, 0.03 + 0.04 * k);
        sim.add_body(t, x, Quat::Identity(), Vec3(u(rng), u(rng), u(rng)));
      }
  sim.prepare();
  const Energies e0 = energies(sim);
  double max_dev = 0;
  std::int64_t touches = 0;
  std::vector<char> was_touching;
  const double t_end = 2.0;
  while (sim.time() < t_end) {
    sim.step();
    const Energies e = energies(sim);
    max_dev = std::max(max_dev, std::abs(e.total() - e0.total()) / e0.total());
    touches += static_cast<std::int64_t>(sim.touching_contact_count());
  }
  const Energies e1 = energies(sim);
  std::printf("E0 = %.6g J (kinetic %.4g, potential %.4g), after %.1f s: %.6g J; max |dE|/E0 = %.3g; "
              "%lld contact-steps, %lld steps\n",
              e0.total(), e0.kinetic, e0.potential, t_end, e1.total(), max_dev, static_cast<long long>(touches),
              static_cast<long long>(sim.step_count()));
  // Many collisions happened (each lasts ~17 steps at the automatic step).
  EXPECT_GT(touches / 17, 500);
  EXPECT_LT(max_dev, 5e-3);
  // No spheres escaped the box.
  for (const auto& x : sim.bodies().position) EXPECT_TRUE((x.array() > 0).all() && (x.array() < kBox).all());
}
