// Moving walls push resting particles at the wall's speed (issue #4), built from scenario
// text so the config's motion keys are exercised too:
//  - a horizontal plate lifting at constant speed carries a sphere resting on it: the sphere
//    rises at the plate's speed and the contact force is its weight (no acceleration). Had
//    the wall velocity been left out of the contact's relative velocity, the normal damping
//    would see the approach speed and the force would differ from m g;
//  - a vertical pusher moving at constant speed pushes a flat three-sphere clump (it cannot
//    roll) across a floor: once the impact transient has died out the clump moves at the
//    pusher's speed and the pusher carries the sliding friction mu m g.
#include "soydem/config.hpp"
#include "support/scene.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace soydem;
using soydem::testing::group_index;

namespace {

const char* const kCommon = soydem::testing::kGrainAndSteelHead;


}  // namespace

TEST(MovingWall, LiftingPlateCarriesARestingSphereAtItsSpeed) {
  const double v = 0.05;
  const std::string text = std::string(kCommon) + fmt::format(R"(templates:
  ball: {{material: grain, sphere: {{radius: 5 mm}}}}
walls:
  - name: lift
    type: rectangle
    center: [0, 0, 0]
    u: [1, 0, 0]
    v: [0, 1, 0]
    half_u: 20 mm
    half_v: 20 mm
    material: steel
    motion: {{start: 0.02, velocity: [0, 0, {}], distance: 20 mm}}
particles:
  - {{template: ball, position: [0, 0, 0.005]}}
)",
                                                                v);
  Scenario sc = load_scenario_text(text, "lift.yaml");
  Simulation& sim = *sc.sim;
  const int lift = group_index(sim, "lift");
  ASSERT_GE(lift, 0);
  const double mg = sim.bodies().mass[0] * 9.81;
  sim.run_until(0.15);  // settled on the plate and carried for 0.13 s
  const double z_rel0 = sim.bodies().position[0].z() - sim.wall_groups()[lift].pose.translation.z();
  double max_dv = 0, max_df = 0, max_drel = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    sim.step();
    const double vz = sim.bodies().velocity[0].z();
    max_dv = std::max(max_dv, std::abs(vz - v));
    max_df = std::max(max_df, std::abs(-sim.wall_groups()[lift].force.z() / mg - 1));
    const double z_rel = sim.bodies().position[0].z() - sim.wall_groups()[lift].pose.translation.z();
    max_drel = std::max(max_drel, std::abs(z_rel - z_rel0));
  }
  std::printf("lift: max |vz - v| = %.2e m/s, max |F/mg - 1| = %.2e, max change of height above the plate %.2e m\n",
              max_dv, max_df, max_drel);
  EXPECT_NEAR(sim.wall_groups()[lift].pose.translation.z(), v * (sim.time() - 0.02), 1e-9);
  EXPECT_LT(max_dv, 1e-3 * v);
  EXPECT_LT(max_df, 1e-3);
  EXPECT_LT(max_drel, 1e-8);
  EXPECT_NEAR(sim.bodies().velocity[0].x(), 0.0, 1e-9);
}

TEST(MovingWall, PusherPushesASlidingClumpAtItsSpeedWithTheFrictionForce) {
  const double v = 0.05, mu = 0.3;
  // Equilateral clump of three 5 mm spheres (sides 7.5 mm) lying flat; its rear edge
  // (two spheres at x = 0, y = +-3.75 mm) faces the pusher, so the push has no yaw moment.
  const std::string text = std::string(kCommon) + fmt::format(R"(templates:
  tri: {{material: grain, unit: mm, spheres: [[0, -3.75, 0, 5], [0, 3.75, 0, 5], [6.495190528, 0, 0, 5]]}}
walls:
  - {{name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: steel}}
  - name: pusher
    type: rectangle
    center: [-0.007, 0, 0.005]
    u: [0, 1, 0]
    v: [0, 0, 1]
    half_u: 20 mm
    half_v: 5 mm
    material: steel
    motion: {{start: 0, velocity: [{}, 0, 0], distance: 60 mm}}
particles:
  - {{template: tri, position: [0, 0, 0.005]}}
)",
                                                                v);
  Scenario sc = load_scenario_text(text, "pusher.yaml");
  Simulation& sim = *sc.sim;
  const int pusher = group_index(sim, "pusher");
  ASSERT_GE(pusher, 0);
  const double m = sim.bodies().mass[0];
  sim.run_until(0.5);  // contact at 0.04 s; the impact transient is over long before 0.5 s
  const double x_a = sim.bodies().position[0].x(), t_a = sim.time();
  const double wall_a = sim.wall_groups()[pusher].pose.translation.x();
  double fx_sum = 0, max_dv = 0;
  int n = 0;
  while (sim.time() < 0.9) {
    sim.step();
    fx_sum += -sim.wall_groups()[pusher].force.x();
    max_dv = std::max(max_dv, std::abs(sim.bodies().velocity[0].x() - v));
    ++n;
  }
  const double speed = (sim.bodies().position[0].x() - x_a) / (sim.time() - t_a);
  const double wall_speed = (sim.wall_groups()[pusher].pose.translation.x() - wall_a) / (sim.time() - t_a);
  const double f_mean = fx_sum / n;
  std::printf("pusher: clump speed %.6f m/s (wall %.6f m/s), max |vx - v| = %.2e, push %.6g N (mu m g = %.6g N), "
              "|omega| = %.2e rad/s\n",
              speed, wall_speed, max_dv, f_mean, mu * m * 9.81, sim.angular_velocity(0).norm());
  EXPECT_NEAR(wall_speed / v, 1.0, 1e-9);
  EXPECT_NEAR(speed / v, 1.0, 1e-4);
  EXPECT_LT(max_dv, 1e-3 * v);
  EXPECT_NEAR(f_mean / (mu * m * 9.81), 1.0, 2e-3);
  EXPECT_LT(std::abs(sim.bodies().velocity[0].y()), 1e-6);
  EXPECT_LT(sim.angular_velocity(0).norm(), 1e-3);
}

// A vibrating plate (an oscillating motion segment), the classic test of a vibrated grain: the
// plate moves as A (1 - cos w t) (phase -90 deg: at rest at the start, then accelerating upwards),
// so its acceleration is A w^2 cos w t. A sphere resting on it stays on while Gamma = A w^2 / g < 1,
// its contact force following m (g + A w^2 cos w t) (the contact is far stiffer than the drive:
// quasi-static). With Gamma > 1 it leaves the plate where the plate's downward acceleration
// first reaches g, at cos w t = -1 / Gamma, with the plate's velocity A w sin w t, and flies
// ballistically: it rises v^2 / 2g above that point.
namespace {

struct Shaker {
  Scenario sc;
  int plate = -1;
  double a = 0, w = 0;
};

Shaker vibrating_plate(double gamma, double frequency) {
  Shaker s;
  s.w = 2 * kPi * frequency;
  s.a = gamma * 9.81 / (s.w * s.w);
  const std::string text = std::string(kCommon) + fmt::format(R"(templates:
  ball: {{material: grain, sphere: {{radius: 5 mm}}}}
walls:
  - name: shaker
    type: rectangle
    center: [0, 0, 0]
    u: [1, 0, 0]
    v: [0, 1, 0]
    half_u: 20 mm
    half_v: 20 mm
    material: steel
    motion: {{start: 0.05, frequency: {}, amplitude: [0, 0, {:.17g}], phase_deg: -90}}
particles:
  - {{template: ball, position: [0, 0, 0.005]}}
)",
                                                              frequency, s.a);
  s.sc = load_scenario_text(text, "shaker.yaml");
  s.plate = group_index(*s.sc.sim, "shaker");
  return s;
}

}  // namespace

TEST(MovingWall, VibratingPlateBelowOneGKeepsTheSphereWithTheQuasiStaticForce) {
  Shaker s = vibrating_plate(0.5, 20);
  Simulation& sim = *s.sc.sim;
  ASSERT_GE(s.plate, 0);
  const double mg = sim.bodies().mass[0] * 9.81;
  sim.run_until(0.05);  // settled on the plate before it starts
  double max_df = 0, min_f = 1e9, max_f = 0;
  while (sim.time() < 0.05 + 3 / 20.0) {  // three periods
    sim.step();
    const double tau = sim.time() - 0.05;
    // The plate's acceleration jumps from 0 to A w^2 at the start: the contact rings for a few
    // milliseconds (its own period is ~1 ms), as a step response, before it follows the drive.
    if (tau < 0.01) continue;
    const double f = -sim.wall_groups()[s.plate].force.z() / mg;
    max_df = std::max(max_df, std::abs(f - (1 + s.a * s.w * s.w * std::cos(s.w * tau) / 9.81)));
    min_f = std::min(min_f, f);
    max_f = std::max(max_f, f);
  }
  std::printf("shaker, Gamma 0.5: F / mg from %.4f to %.4f, max |F/mg - (1 + Gamma cos wt)| = %.2e\n", min_f, max_f,
              max_df);
  EXPECT_LT(max_df, 0.005);
  EXPECT_NEAR(min_f, 0.5, 0.005);
  EXPECT_NEAR(max_f, 1.5, 0.005);
  // The plate is where the closed form puts it (3 whole periods: back at the start).
  EXPECT_NEAR(sim.wall_groups()[s.plate].pose.translation.z(), s.a * (1 - std::cos(s.w * (sim.time() - 0.05))), 1e-12);
}

// At 5 Hz: the contact's compliance delays the lift-off by a fraction of a millisecond (as the load
// goes to zero, the Hertz stiffness does too), which is 0.04 rad of phase at 20 Hz, 0.01 at 5 Hz.
TEST(MovingWall, VibratingPlateAboveOneGThrowsTheSphereAtTheLiftOffPhase) {
  const double gamma = 2, frequency = 5;
  Shaker s = vibrating_plate(gamma, frequency);
  Simulation& sim = *s.sc.sim;
  ASSERT_GE(s.plate, 0);
  sim.run_until(0.05);
  double lift_tau = -1, lift_z = 0, lift_vz = 0, apex = -1e9;
  while (sim.time() < 0.05 + 1 / frequency) {  // one period: lift-off at 1/3 of it, the apex before its end
    sim.step();
    const bool touching = sim.wall_groups()[s.plate].force.z() != 0;
    if (lift_tau < 0 && !touching && sim.time() > 0.051) {
      lift_tau = sim.time() - 0.05;
      lift_z = sim.bodies().position[0].z();
      lift_vz = sim.bodies().velocity[0].z();
    }
    if (lift_tau >= 0) apex = std::max(apex, sim.bodies().position[0].z());
  }
  ASSERT_GT(lift_tau, 0) << "the sphere never left the plate";
  const double phase = std::acos(-1 / gamma);  // 2 pi / 3
  const double v_plate = s.a * s.w * std::sin(phase);
  const double v_plate_then = s.a * s.w * std::sin(s.w * lift_tau);  // at the step it was seen to leave
  std::printf("shaker, Gamma 2: lift-off at phase %.4f rad (expected %.4f), v %.5f m/s (plate then %.5f, at the "
              "expected phase %.5f), rise %.4e m (v^2/2g %.4e)\n",
              s.w * lift_tau, phase, lift_vz, v_plate_then, v_plate, apex - lift_z, lift_vz * lift_vz / (2 * 9.81));
  EXPECT_NEAR(s.w * lift_tau, phase, 0.02);
  EXPECT_NEAR(lift_vz / v_plate_then, 1.0, 0.005);  // it leaves with the plate's velocity
  EXPECT_NEAR(lift_vz / v_plate, 1.0, 0.015);
  EXPECT_NEAR((apex - lift_z) / (lift_vz * lift_vz / (2 * 9.81)), 1.0, 0.01);  // then flies freely
}
