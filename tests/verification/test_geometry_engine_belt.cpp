// Conveyor belts: a wall's `surface_velocity` moves its surface while its geometry stays put
// (EDEM's conveyor motion, LIGGGHTS' surface_vel). Built from scenario text, so the config key
// is exercised too. Closed forms, Coulomb friction mu, no rolling friction:
//  - a sphere set down at rest on a belt running at U slips, friction mu m g accelerating it
//    (a = mu g) and spinning it back (d omega/dt = 5 mu g / 2 r) until its contact point moves
//    with the belt at t* = 2 U / (7 mu g); from then on it rolls at v = 2 U / 7, with
//    omega r = -5 U / 7. The belt does not move, and carries the reaction -mu m g while
//    the sphere slips;
//  - a flat three-sphere clump (it cannot roll) slides with a = mu g until it moves at U, at
//    t = U / (mu g), then rides with the belt;
//  - the same clump on a belt inclined by 10 deg (the wall's pose turns the belt and its
//    surface velocity) is carried uphill: a = g (mu cos 10 - sin 10) along the slope until it
//    moves at U, then at U;
//  - on a box (faces of other normals) only the part of the surface velocity along the surface
//    acts: its normal part adds no damping force (the floor carries m g alone).
#include "soydem/config.hpp"
#include "support/scene.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace soydem;
using soydem::testing::group_index;

namespace {

constexpr double kMu = 0.3, kG = 9.81;

const char* const kCommon = soydem::testing::kGrainAndSteelHead;

// A flat clump of three 5 mm spheres, its centre of mass 5 mm above the wall it lies on.
const char* kClump = "  tri: {material: grain, unit: mm, spheres: [[0, -3.75, 0, 5], [0, 3.75, 0, 5], [6.495190528, 0, 0, 5]]}\n";

// Velocity along `dir` averaged over [t0, t1] from the positions (no single step's vibration).
double mean_speed(Simulation& sim, const Vec3& dir, double t0, double t1) {
  sim.run_until(t0);
  const Vec3 x0 = sim.bodies().position[0];
  const double s0 = sim.time();
  sim.run_until(t1);
  return (sim.bodies().position[0] - x0).dot(dir) / (sim.time() - s0);
}

}  // namespace

TEST(ConveyorBelt, ASphereSetDownOnABeltRollsAtTwoSeventhsOfItsSpeed) {
  const double u = 0.5, r = 5e-3;
  const std::string text = std::string(kCommon) + fmt::format(R"(templates:
  ball: {{material: grain, sphere: {{radius: 5 mm}}}}
walls:
  - {{name: belt, type: rectangle, center: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], half_u: 0.2, half_v: 0.02,
     material: steel, surface_velocity: [{}, 0, 0]}}
particles:
  - {{template: ball, position: [-0.02, 0, 0.005]}}
)",
                                                                u);
  Scenario sc = load_scenario_text(text, "belt.yaml");
  Simulation& sim = *sc.sim;
  const int belt = group_index(sim, "belt");
  ASSERT_GE(belt, 0);
  const double m = sim.bodies().mass[0];
  const double t_roll = 2 * u / (7 * kMu * kG);  // 0.0485 s
  // Slipping: the acceleration and the belt's reaction, over the middle of the slip.
  sim.run_until(0.2 * t_roll);
  const double v_a = sim.bodies().velocity[0].x(), w_a = sim.angular_velocity(0).y(), t_a = sim.time();
  double fx = 0;
  int n = 0;
  while (sim.time() < 0.8 * t_roll) {
    sim.step();
    fx += sim.wall_groups()[belt].force.x();
    ++n;
  }
  const double acc = (sim.bodies().velocity[0].x() - v_a) / (sim.time() - t_a);
  const double spin = (sim.angular_velocity(0).y() - w_a) / (sim.time() - t_a);
  // Rolling with the belt: speed and spin.
  const double v_roll = mean_speed(sim, Vec3::UnitX(), 2 * t_roll, 4 * t_roll);
  const double w_roll = sim.angular_velocity(0).y();
  std::printf("belt: slip a = %.5f m/s^2 (mu g = %.5f), spin rate %.2f rad/s^2 (%.2f), belt force %.6g N "
              "(-mu m g = %.6g); rolling at %.6f m/s (2U/7 = %.6f), omega r = %.6f m/s (-5U/7 = %.6f)\n",
              acc, kMu * kG, spin, -5 * kMu * kG / (2 * r), fx / n, -kMu * m * kG, v_roll, 2 * u / 7, w_roll * r,
              -5 * u / 7);
  EXPECT_NEAR(acc / (kMu * kG), 1.0, 5e-3);
  EXPECT_NEAR(spin / (-5 * kMu * kG / (2 * r)), 1.0, 5e-3);
  EXPECT_NEAR(fx / n / (-kMu * m * kG), 1.0, 5e-3);
  EXPECT_NEAR(v_roll / (2 * u / 7), 1.0, 2e-3);
  EXPECT_NEAR(w_roll * r / (-5 * u / 7), 1.0, 2e-3);
  // The belt's geometry stays where it is.
  EXPECT_EQ(sim.wall_groups()[belt].pose.translation, Vec3::Zero());
  EXPECT_LT(std::abs(sim.bodies().velocity[0].y()), 1e-9);
}

TEST(ConveyorBelt, AClumpSlidesUntilItRidesWithTheBelt) {
  const double u = 0.2;
  const std::string text = std::string(kCommon) + "templates:\n" + kClump + fmt::format(R"(walls:
  - {{name: belt, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: steel, surface_velocity: [0, {}, 0]}}
particles:
  - {{template: tri, position: [0, 0, 0.005]}}
)",
                                                                                       u);
  Scenario sc = load_scenario_text(text, "belt.yaml");
  Simulation& sim = *sc.sim;
  const double t_ride = u / (kMu * kG);  // 0.068 s
  sim.run_until(0.2 * t_ride);
  const double v_a = sim.bodies().velocity[0].y(), t_a = sim.time();
  sim.run_until(0.8 * t_ride);
  const double acc = (sim.bodies().velocity[0].y() - v_a) / (sim.time() - t_a);
  const double v_ride = mean_speed(sim, Vec3::UnitY(), 2 * t_ride, 4 * t_ride);
  std::printf("clump on a belt: slide a = %.5f m/s^2 (mu g = %.5f), then %.6f m/s (U = %.6f), |omega| %.2e rad/s\n",
              acc, kMu * kG, v_ride, u, sim.angular_velocity(0).norm());
  EXPECT_NEAR(acc / (kMu * kG), 1.0, 5e-3);
  EXPECT_NEAR(v_ride / u, 1.0, 1e-4);
  EXPECT_LT(std::abs(sim.bodies().velocity[0].x()), 1e-6);
  EXPECT_LT(sim.angular_velocity(0).norm(), 1e-2);
}

TEST(ConveyorBelt, AnInclinedBeltCarriesAClumpUphill) {
  const double u = 0.1, theta = 10 * kPi / 180;
  // The belt along x, turned by -10 deg about y (its x axis then rises); the clump on it, turned
  // the same way.
  const double r = 5e-3;
  const std::string text = std::string(kCommon) + "templates:\n" + kClump + fmt::format(R"(walls:
  - {{name: belt, type: rectangle, center: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], half_u: 0.2, half_v: 0.02,
     material: steel, surface_velocity: [{}, 0, 0], pose: {{rotation: {{axis: [0, 1, 0], angle_deg: -10}}}}}}
particles:
  - {{template: tri, position: [{}, 0, {}], orientation: {{axis: [0, 1, 0], angle_deg: -10}}}}
)",
                                                                                       u, -r * std::sin(theta),
                                                                                       r * std::cos(theta));
  Scenario sc = load_scenario_text(text, "belt.yaml");
  Simulation& sim = *sc.sim;
  const Vec3 up_slope(std::cos(theta), 0, std::sin(theta));
  const double a_slip = kG * (kMu * std::cos(theta) - std::sin(theta));  // 1.195 m/s^2
  const double t_ride = u / a_slip;                                        // 0.084 s
  sim.run_until(0.2 * t_ride);
  const double v_a = sim.bodies().velocity[0].dot(up_slope), t_a = sim.time();
  sim.run_until(0.8 * t_ride);
  const double acc = (sim.bodies().velocity[0].dot(up_slope) - v_a) / (sim.time() - t_a);
  const double v_ride = mean_speed(sim, up_slope, 2 * t_ride, 4 * t_ride);
  std::printf("inclined belt: slide a = %.5f m/s^2 (g (mu cos - sin) = %.5f), then %.6f m/s up the slope (U = %.6f)\n",
              acc, a_slip, v_ride, u);
  EXPECT_NEAR(acc / a_slip, 1.0, 1e-2);
  EXPECT_NEAR(v_ride / u, 1.0, 1e-4);
}

// On a wall that is not flat (here a box, whose faces have other normals) the surface velocity
// is given as one vector and only its part along the surface acts at each contact: a sphere on
// the box's floor, surface velocity (0.3, 0, 0.3) m/s, slides under the x part alone (a = mu g)
// and sinks into the floor by the static Hertz overlap of its weight, (3 m g / (4 E* sqrt r))^(2/3)
// (a z part left in the relative velocity would add a damping force of ~0.3 N, sixty times the
// weight, which the elastic force would have to balance: the total load stays m g either way).
TEST(ConveyorBelt, OnlyThePartAlongTheSurfaceActs) {
  const std::string text = std::string(kCommon) + R"(templates:
  ball: {material: grain, sphere: {radius: 5 mm}}
walls:
  - {name: tray, type: box, lo: [-0.2, -0.02, 0], hi: [0.2, 0.02, 0.05], faces: [z-], material: steel,
     surface_velocity: [0.3, 0, 0.3]}
particles:
  - {template: ball, position: [0, 0, 0.005]}
)";
  Scenario sc = load_scenario_text(text, "tray.yaml");
  Simulation& sim = *sc.sim;
  const int tray = group_index(sim, "tray");
  const double m = sim.bodies().mass[0];
  sim.run_until(0.005);
  const double v_a = sim.bodies().velocity[0].x(), t_a = sim.time();
  double fz = 0;
  int n = 0;
  while (sim.time() < 0.02) {
    sim.step();
    fz += sim.wall_groups()[tray].force.z();
    ++n;
  }
  const double acc = (sim.bodies().velocity[0].x() - v_a) / (sim.time() - t_a);
  const double r = 5e-3, e_star = 1 / ((1 - 0.09) / 1.0e8 + (1 - 0.09) / 2.0e11);
  const double hertz = std::pow(3 * m * kG / (4 * e_star * std::sqrt(r)), 2.0 / 3.0);  // 0.63 um
  const double sunk = r - sim.bodies().position[0].z();
  std::printf("tray: slide a = %.5f m/s^2 (mu g = %.5f), floor load %.6g N (m g = %.6g), overlap %.4g um (Hertz "
              "%.4g um)\n",
              acc, kMu * kG, -fz / n, m * kG, 1e6 * sunk, 1e6 * hertz);
  EXPECT_NEAR(acc / (kMu * kG), 1.0, 5e-3);
  EXPECT_NEAR(-fz / n / (m * kG), 1.0, 1e-3);
  EXPECT_NEAR(sunk / hertz, 1.0, 1e-2);
}
