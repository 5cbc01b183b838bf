// Small helpers to set up engine tests: a material pair, sphere templates, planes, and
// a recorder of one contact's force/overlap history during an impact.
#pragma once

#include "soydem/simulation.hpp"

#include <cmath>
#include <memory>
#include <string>

namespace soydem::testing {

struct ImpactRecord {
  double max_force = 0;
  double max_overlap = 0;
  double t_first = -1, t_last = -1;  // first and last time with an overlap
  double duration() const { return t_last - t_first; }
  bool ended = false;
};

inline int add_material(Simulation& sim, const std::string& name, double density, double e_mod, double nu) {
  return sim.materials().add(Material{name, density, e_mod, nu});
}

inline PairCoefficients coefficients(double restitution, double friction, double rolling = 0) {
  PairCoefficients c;
  c.restitution = restitution;
  c.friction = friction;
  c.rolling_friction = rolling;
  return c;
}

// The head of a scenario config for wall tests: 1 s under gravity, Hertz-Mindlin without rolling
// friction, a "grain" (1000 kg/m^3, 1e8 Pa) and "steel", restitution 0.5 and friction 0.3 for
// grain on grain and on steel. A test adds its templates, walls and particles.
inline constexpr const char* kGrainAndSteelHead = R"(simulation:
  duration: 1
  gravity: [0, 0, -9.81]
contact: {law: hertz, rolling: none}
materials:
  grain: {density: 1000, youngs_modulus: 1.0e8, poisson_ratio: 0.3}
  steel: {density: 7850, youngs_modulus: 2.0e11, poisson_ratio: 0.3}
interactions:
  - {materials: [grain, grain], restitution: 0.5, friction: 0.3}
  - {materials: [grain, steel], restitution: 0.5, friction: 0.3}
)";

// The index of the wall group named `name`; -1 when there is none.
inline int group_index(const Simulation& sim, const std::string& name) {
  for (std::size_t g = 0; g < sim.wall_groups().size(); ++g)
    if (sim.wall_groups()[g].name == name) return static_cast<int>(g);
  return -1;
}

inline int add_plane(Simulation& sim, int material, const Vec3& point, const Vec3& normal) {
  WallGroup g;
  g.name = "plane";
  g.material = material;
  g.shapes.push_back(std::make_shared<PlaneShape>(point, normal));
  return sim.add_wall_group(std::move(g));
}

// A box of inward-facing planes: the floor z = 0, the sides x = 0, x = size, y = 0, y = size, and
// with `lid` the top z = size.
inline int add_plane_box(Simulation& sim, int material, double size, bool lid) {
  WallGroup box;
  box.name = "box";
  box.material = material;
  box.shapes.push_back(std::make_shared<PlaneShape>(Vec3::Zero(), Vec3::UnitZ()));
  for (int axis = 0; axis < 2; ++axis)
    for (int side = 0; side < 2; ++side) {
      Vec3 point = Vec3::Zero(), normal = Vec3::Zero();
      point[axis] = side * size;
      normal[axis] = side == 0 ? 1 : -1;
      box.shapes.push_back(std::make_shared<PlaneShape>(point, normal));
    }
  if (lid) box.shapes.push_back(std::make_shared<PlaneShape>(size * Vec3::UnitZ(), -Vec3::UnitZ()));
  return sim.add_wall_group(std::move(box));
}

// Total contact force on the body with id 0 and its largest overlap, from the contact lists.
inline void contact_state(const Simulation& sim, Vec3& force, double& overlap) {
  force.setZero();
  overlap = 0;
  const int slot = static_cast<int>(sim.slot_of(0));
  for (const auto& c : sim.particle_contacts())
    if (c.body_a == slot) {
      force += c.force;
      overlap = std::max(overlap, c.overlap);
    } else if (c.body_b == slot) {
      force -= c.force;
      overlap = std::max(overlap, c.overlap);
    }
  for (const auto& c : sim.wall_contacts())
    if (c.body == slot) {
      force += c.force;
      overlap = std::max(overlap, c.overlap);
    }
}

// Steps until the body has touched and separated again (or t_max), recording the impact.
inline ImpactRecord record_impact(Simulation& sim, double t_max) {
  ImpactRecord r;
  sim.prepare();
  while (sim.time() < t_max) {
    sim.step();
    Vec3 f;
    double d;
    contact_state(sim, f, d);
    if (d > 0) {
      if (r.t_first < 0) r.t_first = sim.time() - 0.5 * sim.dt();
      r.t_last = sim.time() + 0.5 * sim.dt();
      r.max_force = std::max(r.max_force, f.norm());
      r.max_overlap = std::max(r.max_overlap, d);
    } else if (r.t_first >= 0) {
      r.ended = true;
      break;
    }
  }
  return r;
}

struct HertzPrediction {
  double overlap, force, duration;
};
// Hertz theory for an elastic normal impact (Chung & Ooi 2011, eqs. for delta_max, F_max, t_c).
inline HertzPrediction hertz_impact(double e_star, double r_star, double m_star, double v) {
  HertzPrediction p;
  p.overlap = std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
  p.force = 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(p.overlap, 1.5);
  p.duration = 2.868265699 * std::pow(m_star * m_star / (r_star * e_star * e_star * v), 0.2);
  return p;
}

}  // namespace soydem::testing
