// A lively pile for engine tests: Yan-13B clumps (J-17 size) and 3 mm spheres on lattices with
// small gaps in a 40 mm open box, random orientations, velocities and spins, so that they collide
// with each other and with the walls from the first steps.
#pragma once

#include "soydem/shapes.hpp"
#include "soydem/simulation.hpp"
#include "support/scene.hpp"

#include <cstdint>
#include <random>

namespace soydem::testing {

struct LivelyPile {
  double speed = 0.3;  // each velocity component uniform in [-speed, speed] m/s
  double spin = 20.0;  // each angular velocity component uniform in [-spin, spin] rad/s
  std::uint64_t seed = 12345;
};

// Materials, the two templates, the box (floor and four sides) and the bodies: the clumps on an
// 8 mm lattice (bounding diameter 7.6 mm) from z = 4 mm, the spheres on a 6.4 mm one above them.
inline void add_lively_pile(Simulation& sim, int n_clumps, int n_spheres, const LivelyPile& p = {}) {
  const int grain = add_material(sim, "grain", 1213, 5e6, 0.4);
  const int wall = add_material(sim, "wall", 7850, 1e9, 0.3);
  sim.materials().set_pair(grain, grain, coefficients(0.56, 0.2, 0.03));
  sim.materials().set_pair(grain, wall, coefficients(0.7, 0.25, 0.05));
  const int ball = sim.add_template(make_sphere_template("ball", 0.003, 1213, grain));
  const int seed = sim.add_template(
      make_body_template(build_model("yan-13", find_variety("J-17").size, "J-17"), 1213, grain));
  const double width = 0.04;
  add_plane_box(sim, wall, width, false);
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double z0 = 0.004;
  auto lattice = [&](int count, double pitch, int tmpl, bool rotate) {
    const int per_row = static_cast<int>(width / pitch);
    for (int i = 0; i < count; ++i) {
      const int ix = i % per_row, iy = (i / per_row) % per_row, iz = i / (per_row * per_row);
      const Vec3 x(pitch * (ix + 0.5), pitch * (iy + 0.5), z0 + pitch * iz);
      const Quat q = rotate ? Quat(u(rng), u(rng), u(rng), u(rng)).normalized() : Quat::Identity();
      sim.add_body(tmpl, x, q, p.speed * Vec3(u(rng), u(rng), u(rng)), p.spin * Vec3(u(rng), u(rng), u(rng)));
    }
    z0 += pitch * (count / (per_row * per_row) + 1);
  };
  lattice(n_clumps, 0.0080, seed, true);
  lattice(n_spheres, 0.0064, ball, false);
}

}  // namespace soydem::testing
