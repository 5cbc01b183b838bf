// Torque-free rigid body with three different principal moments (no contacts, no gravity).
// The integrator's free-rotor splitting (src/engine/rigid_body.hpp) rotates the body-frame
// angular momentum and the orientation together by exact rotations, so the world angular
// momentum is conserved to round-off and the kinetic energy error stays bounded (a
// symplectic method). Euler's equations give the classical stability result: rotation about
// the axes of the smallest and largest moments is stable, about the intermediate axis it
// is not (the component flips). Linearised about axis k, the small components oscillate at
//   Omega_1 = w sqrt((I2 - I1)(I3 - I1) / (I2 I3)),  Omega_3 = w sqrt((I3 - I1)(I3 - I2) / (I1 I2)).
#include "engine/rigid_body.hpp"
#include "support/scene.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;
using namespace soydem::testing;

namespace {

const Vec3 kInertia(1e-4, 2e-4, 3e-4);  // kg m^2: I1 < I2 < I3
constexpr double kDt = 2e-4;  // 0.36 of the sphere's Rayleigh time (the limit is 0.4)

struct Top {
  std::unique_ptr<Simulation> sim;
  std::int64_t id = 0;
};

Top make_top(const Vec3& omega_body) {
  SimulationSettings s;
  s.gravity = Vec3::Zero();
  s.time_step = kDt;
  Top top;
  top.sim = std::make_unique<Simulation>(s);
  Simulation& sim = *top.sim;
  const int mat = add_material(sim, "m", 1000, 1e7, 0.3);
  sim.materials().set_pair(mat, mat, coefficients(0.5, 0.5));
  BodyTemplate t;
  t.name = "asymmetric top";
  t.spheres = {SubSphere{Vec3::Zero(), 0.01}};
  t.mass = 0.1;
  t.principal_inertia = kInertia;
  t.material = mat;
  const int ti = sim.add_template(t);
  // Orientation identity: the principal axes are the world axes at t = 0.
  top.id = sim.add_body(ti, Vec3::Zero(), Quat::Identity(), Vec3::Zero(), omega_body);
  sim.prepare();
  return top;
}

Vec3 body_omega(const Top& t) {
  const std::size_t s = t.sim->slot_of(t.id);
  return t.sim->bodies().inv_inertia[s].cwiseProduct(t.sim->bodies().angular_momentum_body[s]);
}

// Mean period of the sign changes of component `k` of the body-frame angular velocity.
double oscillation_period(Top& t, int k, int steps) {
  double last_sign = body_omega(t)[k] > 0 ? 1 : -1, first = -1, last = -1;
  int crossings = 0;
  for (int i = 0; i < steps; ++i) {
    t.sim->step();
    const double sign = body_omega(t)[k] > 0 ? 1 : -1;
    if (sign != last_sign) {
      if (first < 0) first = t.sim->time();
      last = t.sim->time();
      ++crossings;
      last_sign = sign;
    }
  }
  return crossings > 1 ? 2 * (last - first) / (crossings - 1) : -1;
}

}  // namespace

// 10^6 steps of the integrator's free-rotor step itself (the function Simulation::drift calls
// for every body; an engine step of a free body does nothing else to its rotation, which the
// next test checks), at w dt ~ 4e-4.
TEST(FreeRotation, AngularMomentumConservedToRoundOffAndEnergyBoundedOverAMillionSteps) {
  const Vec3 inv_inertia = kInertia.cwiseInverse();
  Vec3 pi = kInertia.cwiseProduct(Vec3(3.0, -2.0, 1.5));  // body frame, tumbling about all axes
  Quat q = Quat::Identity();
  const Vec3 l0 = q * pi;
  auto energy = [&](const Vec3& p) { return 0.5 * p.dot(inv_inertia.cwiseProduct(p)); };
  const double e0 = energy(pi);
  double max_l = 0, max_e = 0, max_q = 0;
  for (int i = 1; i <= 1000000; ++i) {
    engine::free_rotation(1e-4, inv_inertia, pi, q);
    if (i % 100 == 0) {
      max_l = std::max(max_l, (q * pi - l0).norm() / l0.norm());
      max_e = std::max(max_e, std::abs(energy(pi) - e0) / e0);
      max_q = std::max(max_q, std::abs(q.norm() - 1));
    }
  }
  std::printf("10^6 free-rotor steps: max |dL|/|L| = %.3g, max |dE|/E = %.3g, max ||q| - 1| = %.3g\n", max_l, max_e,
              max_q);
  // Round-off only. The angles hardly change from step to step, so each step's rounding is
  // nearly the last one's and the drift can grow linearly rather than as a random walk:
  // 1.7e-13 with FMA (-march=native, the default build), 1.3e-11 without (SOYDEM_NATIVE=OFF).
  // A wrong factor (an angle or a sign) breaks L at ~1e-4 within a few steps.
  EXPECT_LT(max_l, 5e-11);
  EXPECT_LT(max_q, 1e-15);  // renormalised every step
  EXPECT_LT(max_e, 1e-6);
  EXPECT_GT(q.angularDistance(Quat::Identity()), 0.1);  // it did tumble
}

// Simulation::drift rotates bodies engine::kRotorLanes at a time (SIMD over the bodies). Each
// lane must do the one-body step's operations exactly, or results would depend on where a body
// falls in the batches (and so on how many bodies there are before it). Checked for batches of
// four and of the engine's width: Eigen's 8-wide packet root is an approximation (AVX-512), and
// a batch of eight through it differed from one body alone in the last bits. Lane 2 turns by
// more than 1e-3 rad per half step, which takes the library sin/cos instead of the series; the
// lanes after the fourth repeat the first four, scaled.
template <int N>
void expect_batch_gives_the_bits_of_one_at_a_time() {
  const Vec3 inv0[4] = {kInertia.cwiseInverse(), Vec3(3e3, 1e4, 7e3), Vec3(5e4, 2e4, 9e4), Vec3(1e4, 1.0001e4, 2e4)};
  const Vec3 pi0[4] = {kInertia.cwiseProduct(Vec3(3.0, -2.0, 1.5)), Vec3(-1e-4, 2e-5, 3e-4), Vec3(0.5, -0.2, 0.1),
                       Vec3(0.0, 0.0, 0.0)};
  const Quat q0[4] = {Quat::Identity(), Quat(0.5, 0.5, -0.5, 0.5),
                      Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())), Quat(0.0, 1.0, 0.0, 0.0)};
  Vec3 inv[N], pi[N], pi_one[N];
  Quat q[N], q_one[N];
  for (int l = 0; l < N; ++l) {
    inv[l] = inv0[l % 4];
    pi[l] = pi_one[l] = pi0[l % 4] * (1.0 + 0.25 * (l / 4));
    q[l] = q_one[l] = q0[l % 4];
  }
  const double dt = 1e-4;
  EXPECT_GT(0.5 * dt * std::abs(pi[2].x() * inv[2].x()), 1e-3);  // lane 2 takes sin/cos
  engine::RotorBatch<N> b;
  for (int step = 0; step < 2000; ++step) {
    for (int l = 0; l < N; ++l) engine::load_rotor(b, l, inv[l], pi[l], q[l]);
    engine::free_rotation(dt, b);
    for (int l = 0; l < N; ++l) engine::store_rotor(b, l, pi[l], q[l]);
    for (int l = 0; l < N; ++l) engine::free_rotation(dt, inv[l], pi_one[l], q_one[l]);
  }
  for (int l = 0; l < N; ++l) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(pi[l][c], pi_one[l][c]) << "lane " << l << " pi " << c;
    EXPECT_EQ(q[l].coeffs(), q_one[l].coeffs()) << "lane " << l;
  }
  EXPECT_GT(q[2].angularDistance(Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()))), 0.5);  // it turned
}

TEST(FreeRotation, FourBodiesAtOnceGiveTheSameBitsAsOneAtATime) { expect_batch_gives_the_bits_of_one_at_a_time<4>(); }

TEST(FreeRotation, TheEnginesBatchGivesTheSameBitsAsOneAtATime) {
  static_assert(engine::kRotorLanes >= 4);
  expect_batch_gives_the_bits_of_one_at_a_time<engine::kRotorLanes>();
}

// The same for bodies with three equal moments (spheres), which take the one-factor step: lane 1
// does not turn (its orientation must stay exactly as it was), lane 2 takes the library sin/cos.
// The one-body call goes through a batch of kRotorLanes.
template <int N>
void expect_isotropic_batch_gives_the_bits_of_one_at_a_time() {
  const double inv0[4] = {2e4, 5e3, 8e4, 1e4};
  const Vec3 pi0[4] = {Vec3(3e-4, -2e-4, 1e-4), Vec3::Zero(), Vec3(0.3, 0.4, -0.1), Vec3(-1e-5, 0.0, 2e-5)};
  const Quat q0[4] = {Quat::Identity(), Quat(0.5, 0.5, -0.5, 0.5),
                      Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())), Quat(0.0, 1.0, 0.0, 0.0)};
  double inv[N];
  Vec3 pi[N];
  Quat q[N], q_one[N];
  for (int l = 0; l < N; ++l) {
    inv[l] = inv0[l % 4];
    pi[l] = pi0[l % 4] * (1.0 + 0.25 * (l / 4));
    q[l] = q_one[l] = q0[l % 4];
  }
  const Quat still = q[1];
  const double dt = 1e-4;
  EXPECT_GT(0.5 * dt * inv[2] * pi[2].norm(), 1e-3);  // lane 2 takes sin/cos
  engine::RotorBatch<N> b;
  for (int step = 0; step < 2000; ++step) {
    for (int l = 0; l < N; ++l) engine::load_rotor(b, l, Vec3::Constant(inv[l]), pi[l], q[l]);
    engine::free_rotation_isotropic(dt, b);
    Vec3 pi_out;
    for (int l = 0; l < N; ++l) engine::store_rotor(b, l, pi_out, q[l]);
    for (int l = 0; l < N; ++l) engine::free_rotation_isotropic(dt, inv[l], pi[l], q_one[l]);
  }
  for (int l = 0; l < N; ++l) EXPECT_EQ(q[l].coeffs(), q_one[l].coeffs()) << "lane " << l;
  EXPECT_EQ(q[1].coeffs(), still.coeffs());
  // Lane 0 turned by |omega| t about its fixed axis (exact motion; round-off only).
  const Quat exact0 = Quat(Eigen::AngleAxisd(inv[0] * pi[0].norm() * 2000 * dt, pi[0].normalized()));
  EXPECT_LT(q[0].angularDistance(exact0), 1e-12);
}

TEST(FreeRotation, FourSpheresAtOnceGiveTheSameBitsAsOneAtATime) {
  expect_isotropic_batch_gives_the_bits_of_one_at_a_time<4>();
}

TEST(FreeRotation, TheEnginesBatchOfSpheresGivesTheSameBitsAsOneAtATime) {
  expect_isotropic_batch_gives_the_bits_of_one_at_a_time<engine::kRotorLanes>();
}

TEST(FreeRotation, EngineStepOfAFreeBodyIsTheFreeRotorStep) {
  const Vec3 omega0(30.0, -20.0, 15.0);
  Top t = make_top(omega0);
  const std::size_t s = t.sim->slot_of(t.id);
  const Vec3 l0 = t.sim->angular_momentum(s);
  const double e0 = t.sim->kinetic_energy();
  Vec3 pi = kInertia.cwiseProduct(omega0);
  Quat q = Quat::Identity();
  const Vec3 inv_inertia = kInertia.cwiseInverse();
  double max_l = 0, max_e = 0;
  for (int i = 0; i < 20000; ++i) {
    t.sim->step();
    engine::free_rotation(kDt, inv_inertia, pi, q);
    max_l = std::max(max_l, (t.sim->angular_momentum(s) - l0).norm() / l0.norm());
    max_e = std::max(max_e, std::abs(t.sim->kinetic_energy() - e0) / e0);
  }
  std::printf("2e4 engine steps at w dt ~ 8e-3: max |dL|/|L| = %.3g, max |dE|/E = %.3g\n", max_l, max_e);
  EXPECT_LT(max_l, 1e-13);
  EXPECT_LT(max_e, 1e-5);  // O((w dt)^2), bounded
  EXPECT_LT((t.sim->bodies().angular_momentum_body[s] - pi).norm(), 1e-12 * pi.norm());
  EXPECT_LT(t.sim->bodies().orientation[s].angularDistance(q), 1e-12);
  EXPECT_EQ(t.sim->bodies().position[s], Vec3::Zero());
}

// A body with three equal moments (a sphere) takes the one-factor exact step: its body-frame
// angular velocity is constant, so after time t it has turned by |w| t about that axis, to
// round-off, and pi has not changed at all. Compared with the closed form over 2e4 engine steps
// (40 rad of rotation); the splitting would also pass the pi check only to ~1e-9.
TEST(FreeRotation, EngineStepOfASphereIsTheExactRotationAboutItsSpinAxis) {
  SimulationSettings s;
  s.gravity = Vec3::Zero();
  s.time_step = kDt;
  Simulation sim(s);
  const int mat = add_material(sim, "m", 1000, 1e7, 0.3);
  sim.materials().set_pair(mat, mat, coefficients(0.5, 0.5));
  const BodyTemplate t = make_sphere_template("ball", 0.01, 1000, mat);
  const int ti = sim.add_template(t);
  const Vec3 omega(30.0, -20.0, 15.0);
  const Quat q0(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  const std::int64_t id = sim.add_body(ti, Vec3::Zero(), q0, Vec3::Zero(), omega);
  sim.prepare();
  const std::size_t slot = sim.slot_of(id);
  const Vec3 pi0 = sim.bodies().angular_momentum_body[slot];
  const int n = 20000;
  for (int i = 0; i < n; ++i) sim.step();
  const Vec3 w_world = omega;  // world frame; the spin axis is fixed in the world too
  const Quat exact = Quat(Eigen::AngleAxisd(w_world.norm() * n * kDt, w_world.normalized())) * q0;
  EXPECT_LT(sim.bodies().orientation[slot].angularDistance(exact), 1e-10);
  EXPECT_EQ(sim.bodies().angular_momentum_body[slot], pi0);
  EXPECT_LT((sim.angular_velocity(slot) - w_world).norm(), 1e-12 * w_world.norm());
}

TEST(FreeRotation, IntermediateAxisIsUnstable) {
  // 20000 steps = 4 s = 40 rad; the perturbation grows as exp(0.58 w t): a flip after ~20 rad.
  Top t = make_top(Vec3(1e-4, 10.0, 1e-4));
  double min_w2 = 10.0;
  for (int i = 0; i < 20000; ++i) {
    t.sim->step();
    min_w2 = std::min(min_w2, body_omega(t).y());
  }
  // The rotation flips over (Dzhanibekov effect): w2 passes through about -10.
  EXPECT_LT(min_w2, -9.5);
}

TEST(FreeRotation, SmallestAndLargestAxesAreStableWithTheLinearisedFrequency) {
  const double w = 10.0, eps = 1e-3;
  const double i1 = kInertia[0], i2 = kInertia[1], i3 = kInertia[2];
  {
    Top t = make_top(Vec3(w, eps * w, eps * w));
    const double period = oscillation_period(t, 1, 20000);
    const double expected = 2 * kPi / (w * std::sqrt((i2 - i1) * (i3 - i1) / (i2 * i3)));
    EXPECT_NEAR(period / expected, 1.0, 0.01) << "axis 1";
    EXPECT_GT(body_omega(t).x(), 0.999 * w);
  }
  {
    Top t = make_top(Vec3(eps * w, eps * w, w));
    const double period = oscillation_period(t, 0, 20000);
    const double expected = 2 * kPi / (w * std::sqrt((i3 - i1) * (i3 - i2) / (i1 * i2)));
    EXPECT_NEAR(period / expected, 1.0, 0.01) << "axis 3";
    EXPECT_GT(body_omega(t).z(), 0.999 * w);
  }
}

// The series used for the tiny per-step angles agrees with the library to round-off on both
// sides of the switch, and for negative angles.
TEST(FreeRotation, SmallAngleSineCosineMatchTheLibrary) {
  for (double x : {1e-12, 3e-8, 2e-5, 4.7e-4, 9.99e-4, 1.001e-3, 0.3, 2.5}) {
    for (double sign : {1.0, -1.0}) {
      double s = 0, c = 0;
      engine::sin_cos(sign * x, s, c);
      EXPECT_NEAR(s, std::sin(sign * x), 2e-16 * std::abs(std::sin(x)) + 1e-300) << x;
      EXPECT_NEAR(c, std::cos(sign * x), 2.3e-16) << x;
    }
  }
}
