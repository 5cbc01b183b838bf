// The linear law's automatic time step rests on the contact duration t_c = pi sqrt(m*/k_n),
// m* the effective mass the contact sees. For a contact at r from the centre of mass with
// normal n, a rigid body responds with 1/m* = 1/m + (r x n)^T I^-1 (r x n) (the contact force
// also spins the body), so an off-centre contact is softer in time than the body's mass says.
// Checked two ways: the engine's critical time equals the closed form for a sphere and for an
// asymmetric dumbbell, and an undamped dumbbell bounce on a wall lasts exactly that long.
#include "soydem/shapes.hpp"
#include "support/engine_setup.hpp"
#include "support/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;
using namespace soydem::testing;

namespace {

constexpr double kStiffness = 1000;  // N/m
constexpr double kDensity = 1200;

struct LinearWorld {
  std::unique_ptr<Simulation> sim;
  int particle = 0, wall = 0;
};

LinearWorld linear_world(double steps_per_contact) {
  SimulationSettings s;
  s.gravity = Vec3::Zero();
  s.contact.normal = NormalLaw::Linear;
  s.contact.rolling = RollingLaw::None;
  s.linear_steps_per_contact = steps_per_contact;
  LinearWorld w;
  w.sim = std::make_unique<Simulation>(s);
  w.particle = w.sim->materials().add({"p", kDensity, 1e8, 0.3});
  w.wall = w.sim->materials().add({"w", 7800, 2e11, 0.3});
  PairCoefficients c;
  c.friction = 0;
  c.normal_stiffness = kStiffness;
  c.tangential_stiffness = kStiffness;
  c.normal_damping = 0;
  c.tangential_damping = 0;
  w.sim->materials().set_pair(w.particle, w.wall, c);
  w.sim->materials().set_pair(w.particle, w.particle, c);
  return w;
}

// Big ball (r 2 mm) and small ball (r 1 mm), centres 3.5 mm apart.
std::vector<SubSphere> dumbbell() { return {{Vec3(0, 0, 0), 2e-3}, {Vec3(3.5e-3, 0, 0), 1e-3}}; }

// m* of a floor contact (normal +z) on sub-sphere k of a body at orientation q.
double floor_contact_mass(const BodyTemplate& t, const Quat& q, int k) {
  const Vec3 arm_x_n = t.spheres[k].center.cross(q.conjugate() * Vec3::UnitZ());
  const Vec3 inv_i = t.principal_inertia.cwiseInverse();
  return 1.0 / (1.0 / t.mass + arm_x_n.dot(inv_i.cwiseProduct(arm_x_n)));
}

}  // namespace

TEST(EngineTimeStep, LinearCriticalTimeOfASphereUsesItsMass) {
  LinearWorld w = linear_world(50);
  const BodyTemplate t = make_sphere_template("ball", 2e-3, kDensity, w.particle);
  w.sim->add_template(t);
  add_plane(*w.sim, w.wall, Vec3::Zero(), Vec3::UnitZ());
  w.sim->prepare();
  // Particle-particle is the shorter: m* = m/2.
  const double expected = kPi * std::sqrt(0.5 * t.mass / kStiffness);
  EXPECT_NEAR(w.sim->time_step_info().limit / expected, 1.0, 1e-12);
  EXPECT_NEAR(w.sim->time_step_info().dt / (expected / 50), 1.0, 1e-12);
}

TEST(EngineTimeStep, LinearCriticalTimeOfAClumpIncludesItsRotation) {
  LinearWorld w = linear_world(50);
  const BodyTemplate t = clump_template(dumbbell(), kDensity, w.particle);
  ASSERT_GT(t.principal_inertia.y(), 0.99 * t.principal_inertia.z());  // axisymmetric: any normal across the
  ASSERT_LT(t.principal_inertia.y(), 1.01 * t.principal_inertia.z());  // axis is as bad as another
  w.sim->add_template(t);
  add_plane(*w.sim, w.wall, Vec3::Zero(), Vec3::UnitZ());
  w.sim->prepare();
  // The worst contact is across the longer arm (the small ball's), for any normal across the axis.
  double arm2 = 0;
  for (const SubSphere& b : t.spheres) arm2 = std::max(arm2, b.center.squaredNorm());
  const double m_star = 1.0 / (1.0 / t.mass + arm2 / std::min(t.principal_inertia.y(), t.principal_inertia.z()));
  EXPECT_LT(m_star, 0.5 * t.mass);  // the rotation matters for this shape
  const double expected = kPi * std::sqrt(0.5 * m_star / kStiffness);
  EXPECT_NEAR(w.sim->time_step_info().limit / expected, 1.0, 1e-9);
}

TEST(EngineTimeStep, UndampedDumbbellBounceLastsTheEffectiveMassDuration) {
  LinearWorld w = linear_world(2000);  // resolve the contact finely
  const BodyTemplate t = clump_template(dumbbell(), kDensity, w.particle);
  const int ti = w.sim->add_template(t);
  add_plane(*w.sim, w.wall, Vec3::Zero(), Vec3::UnitZ());
  // Axis tilted 25 deg, small ball down: only the small ball touches, with a long arm across
  // the normal.
  const int small = t.spheres[0].radius < t.spheres[1].radius ? 0 : 1, big = 1 - small;
  const Vec3 axis = (t.spheres[small].center - t.spheres[big].center).normalized();
  const double alpha = 25 * kPi / 180;
  const Quat q = Quat::FromTwoVectors(axis, Vec3(std::cos(alpha), 0, -std::sin(alpha)));
  double lowest = 1e9;
  for (const SubSphere& b : t.spheres) lowest = std::min(lowest, (q * b.center).z() - b.radius);
  ASSERT_LT((q * t.spheres[small].center).z() - t.spheres[small].radius + 1e-4,
            (q * t.spheres[big].center).z() - t.spheres[big].radius);
  const double v = 0.02;
  const std::int64_t id = w.sim->add_body(ti, Vec3(0, 0, 1e-9 - lowest), q, Vec3(0, 0, -v));
  w.sim->prepare();
  const double dt = w.sim->time_step_info().dt;
  int steps_in_contact = 0, touches_other = 0;
  bool touched = false;
  for (int i = 0; i < 200000; ++i) {
    w.sim->step();
    const int k = wall_touches(*w.sim, w.sim->slot_of(id));
    if (k > 1) ++touches_other;
    if (k > 0) {
      touched = true;
      ++steps_in_contact;
    } else if (touched) {
      break;
    }
  }
  ASSERT_TRUE(touched);
  EXPECT_EQ(touches_other, 0);
  const double m_star = floor_contact_mass(t, q, small);
  const double expected = kPi * std::sqrt(m_star / kStiffness);
  // The body turns by about a degree during the contact, so the arm barely changes; with the
  // whole mass instead of m* the duration would be about twice as long.
  EXPECT_NEAR(steps_in_contact * dt / expected, 1.0, 0.01);
  EXPECT_GT(std::sqrt(t.mass / m_star), 1.5);
}
