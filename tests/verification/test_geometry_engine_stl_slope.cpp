// A body on an inclined STL mesh (issue #4): the slope is a flat, irregularly triangulated
// sheet written to a binary STL in millimetres and tilted by the reader's transform, gravity
// stays vertical. Hertz-Mindlin with Coulomb friction mu, no rolling resistance. Rigid-body
// answers (the same as on an analytical plane, test_engine_incline):
//  - a solid sphere rolls without slip while tan(theta) < 7/2 mu: a = 5/7 g sin(theta);
//  - above that it slips: a = g (sin(theta) - mu cos(theta));
//  - a flat three-sphere clump cannot roll: it slides at g (sin(theta) - mu cos(theta))
//    above the friction angle atan(mu) and stays put below it.
// The sphere crosses many triangle edges on its way (the history of the tangential spring
// starts again on each new triangle), the clump's three contacts sit on different triangles.
#include "soydem/shapes_wall.hpp"
#include "support/engine_setup.hpp"
#include "support/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

using namespace soydem;
using namespace soydem::testing;

namespace {

constexpr double kRadius = 0.005, kDensity = 1000, kE = 1e8, kNu = 0.3, kG = 9.81;
constexpr double kDeg = kPi / 180;
constexpr double kWallE = 1e13;

// A flat sheet z = 0, x in [-50, 350] mm, y in [-50, 50] mm, 16 x 4 cells whose inner
// vertices are jittered within the plane; cells split along alternating diagonals.
SurfaceMesh jittered_sheet_mm() {
  SurfaceMesh m;
  const int nx = 16, ny = 4;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-6.0, 6.0);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      double x = -50.0 + 400.0 * i / nx, y = -50.0 + 100.0 * j / ny;
      if (i > 0 && i < nx && j > 0 && j < ny) {
        x += jitter(rng);
        y += jitter(rng);
      }
      m.vertices.emplace_back(x, y, 0.0);
    }
  auto v = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if ((i + j) % 2 == 0) {
        m.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
        m.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
      } else {
        m.triangles.push_back({v(i, j), v(i + 1, j), v(i, j + 1)});
        m.triangles.push_back({v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
      }
    }
  return m;
}

// Rotation of the slope: about +y by theta, so the sheet's +x runs downhill.
Quat slope_rotation(double theta) { return Quat(Eigen::AngleAxisd(theta, Vec3::UnitY())); }

struct SlopeRun {
  std::unique_ptr<Simulation> sim;
  std::int64_t id = 0;
  Quat q;  // slope rotation
  std::size_t triangles = 0;
};

SlopeRun body_on_stl_slope(double theta, double mu, bool clump) {
  namespace fs = std::filesystem;
  // One folder per test: ctest runs the tests of this file in parallel processes, and a shared
  // sheet.stl was read by one while another rewrote it.
  const fs::path dir = fs::temp_directory_path() /
                       ("soydem_test_stl_slope_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  fs::create_directories(dir);
  const std::string file = (dir / "sheet.stl").string();
  write_stl(file, jittered_sheet_mm(), StlFormat::Binary, "slope");

  SimulationSettings s;
  s.contact.rolling = RollingLaw::None;
  SlopeRun out;
  out.q = slope_rotation(theta);
  out.sim = std::make_unique<Simulation>(s);
  Simulation& sim = *out.sim;
  const int mat = add_material(sim, "grain", kDensity, kE, kNu);
  const int rigid = add_material(sim, "rigid", 7850, kWallE, kNu);
  sim.materials().set_pair(mat, rigid, coefficients(0.5, mu));
  sim.materials().set_pair(mat, mat, coefficients(0.5, mu));
  StlReadOptions o;
  o.unit = length_unit_factor("mm", "test");
  o.transform.rotation = out.q;
  const MeshShape mesh = MeshShape::from_stl(file, o);
  out.triangles = mesh.triangle_count();
  WallGroup g;
  g.name = "slope";
  g.material = rigid;
  g.shapes.push_back(std::make_shared<MeshShape>(mesh));
  sim.add_wall_group(std::move(g));

  const double e_star = 1.0 / ((1 - kNu * kNu) / kE + (1 - kNu * kNu) / kWallE);
  auto rest_overlap = [&](double fn) { return std::pow(3 * fn / (4 * e_star * std::sqrt(kRadius)), 2.0 / 3.0); };
  // Start 20 mm down the sheet, off its edges and inside a triangle.
  const Vec3 start_local(0.02, 0.003, 0.0);
  if (!clump) {
    const int t = sim.add_template(make_sphere_template("ball", kRadius, kDensity, mat));
    const double d = rest_overlap(sim.templates()[t].mass * kG * std::cos(theta));
    out.id = sim.add_body(t, out.q * (start_local + Vec3(0, 0, kRadius - d)), out.q);
  } else {
    const double c = 1.5 * kRadius / std::sqrt(3.0);  // centre to vertex: sides 1.5 r
    std::vector<SubSphere> tri;
    for (int k = 0; k < 3; ++k)
      tri.push_back({Vec3(c * std::cos(2 * kPi * k / 3 + 0.3), c * std::sin(2 * kPi * k / 3 + 0.3), 0), kRadius});
    const int t = sim.add_template(clump_template(tri, kDensity, mat, "triangle"));
    const BodyTemplate& bt = sim.templates()[t];
    const double d = rest_overlap(bt.mass * kG * std::cos(theta) / 3);
    out.id = sim.add_body(t, com_position(bt, out.q, out.q * (start_local + Vec3(0, 0, kRadius - d))),
                          principal_orientation(bt, out.q));
  }
  sim.prepare();
  return out;
}

struct Measured {
  double accel;       // along the slope's downhill direction
  double spin_accel;  // about the slope's +y axis
  double slip_end;    // |v - omega x r| at the contact point at the end, along downhill
  double v_end;
};

Measured measure(SlopeRun& s, double t1, double t2) {
  Simulation& sim = *s.sim;
  const Vec3 down = s.q * Vec3::UnitX(), axis = s.q * Vec3::UnitY(), normal = s.q * Vec3::UnitZ();
  sim.run_until(t1);
  const double ta = sim.time();
  const double va = sim.bodies().velocity[sim.slot_of(s.id)].dot(down);
  const double wa = sim.angular_velocity(sim.slot_of(s.id)).dot(axis);
  sim.run_until(t2);
  const std::size_t slot = sim.slot_of(s.id);
  const double tb = sim.time();
  const Vec3 v = sim.bodies().velocity[slot];
  const Vec3 w = sim.angular_velocity(slot);
  Measured m;
  m.accel = (v.dot(down) - va) / (tb - ta);
  m.spin_accel = (w.dot(axis) - wa) / (tb - ta);
  m.slip_end = (v + w.cross(-kRadius * normal)).dot(down);
  m.v_end = v.dot(down);
  return m;
}

}  // namespace

TEST(StlSlope, TheSheetHasManyTriangles) {
  SlopeRun s = body_on_stl_slope(20 * kDeg, 0.3, false);
  EXPECT_EQ(s.triangles, 128u);
}

TEST(StlSlope, SphereRollsWithoutSlipAtFiveSeventhsGSinTheta) {
  // mu = 0.3: rolling without slip up to atan(1.05) = 46 deg.
  const double mu = 0.3;
  for (double deg : {15.0, 25.0}) {
    SlopeRun s = body_on_stl_slope(deg * kDeg, mu, false);
    const Measured m = measure(s, 0.05, 0.25);
    const double expected = 5.0 / 7.0 * kG * std::sin(deg * kDeg);
    std::printf("sphere, mu %.1f, %.0f deg: a = %.5f m/s^2 (5/7 g sin = %.5f), slip %.2e m/s of %.3f m/s\n", mu, deg,
                m.accel, expected, m.slip_end, m.v_end);
    EXPECT_NEAR(m.accel / expected, 1.0, 0.002) << deg << " deg";
    EXPECT_NEAR(m.spin_accel * kRadius / expected, 1.0, 0.002) << deg << " deg";
    // Rolling: the contact point does not slide (a slipping sphere here would slide at
    // more than 0.1 m/s by the end).
    EXPECT_LT(std::abs(m.slip_end), 1e-3 * m.v_end) << deg << " deg";
  }
}

TEST(StlSlope, SphereSlipsAboveTheRollingLimit) {
  // mu = 0.1: tan(theta) > 0.35 above 19.3 deg, then a = g (sin - mu cos).
  const double mu = 0.1;
  for (double deg : {30.0, 45.0}) {
    SlopeRun s = body_on_stl_slope(deg * kDeg, mu, false);
    const Measured m = measure(s, 0.05, 0.2);
    const double th = deg * kDeg;
    const double expected = kG * (std::sin(th) - mu * std::cos(th));
    std::printf("sphere, mu %.1f, %.0f deg: a = %.5f m/s^2 (g (sin - mu cos) = %.5f), slip %.3f m/s\n", mu, deg,
                m.accel, expected, m.slip_end);
    EXPECT_NEAR(m.accel / expected, 1.0, 0.002) << deg << " deg";
    EXPECT_NEAR(m.spin_accel / (2.5 * mu * kG * std::cos(th) / kRadius), 1.0, 0.002) << deg << " deg";
    EXPECT_GT(m.slip_end, 0.1) << deg << " deg";
  }
}

TEST(StlSlope, ClumpSlidesAboveTheFrictionAngle) {
  // mu = 0.3: friction angle 16.7 deg.
  const double mu = 0.3;
  for (double deg : {22.0, 30.0}) {
    SlopeRun s = body_on_stl_slope(deg * kDeg, mu, true);
    const Measured m = measure(s, 0.05, 0.2);
    const double th = deg * kDeg;
    const double expected = kG * (std::sin(th) - mu * std::cos(th));
    std::printf("clump, mu %.1f, %.0f deg: a = %.5f m/s^2 (g (sin - mu cos) = %.5f)\n", mu, deg, m.accel, expected);
    EXPECT_NEAR(m.accel / expected, 1.0, 0.002) << deg << " deg";
    const std::size_t slot = s.sim->slot_of(s.id);
    EXPECT_LT(s.sim->angular_velocity(slot).norm() * kRadius, 1e-3 * m.v_end) << deg << " deg";
  }
}

TEST(StlSlope, ClumpStaysPutBelowTheFrictionAngle) {
  const double mu = 0.3;
  for (double deg : {8.0, 14.0}) {
    SlopeRun s = body_on_stl_slope(deg * kDeg, mu, true);
    Simulation& sim = *s.sim;
    const Vec3 x0 = sim.bodies().position[sim.slot_of(s.id)];
    sim.run_until(0.1);
    const Vec3 x_mid = sim.bodies().position[sim.slot_of(s.id)];
    sim.run_until(0.3);
    const Vec3 x_end = sim.bodies().position[sim.slot_of(s.id)];
    std::printf("clump, mu %.1f, %.0f deg: moved %.3g m in 0.3 s, %.3g m in the last 0.2 s\n", mu, deg,
                (x_end - x0).norm(), (x_end - x_mid).norm());
    // Only the tangential springs' elastic deflection (sub-micrometre); sliding at even
    // 1 % of g for 0.3 s would move it 4 mm.
    EXPECT_LT((x_end - x0).norm(), 1e-6) << deg << " deg";
    EXPECT_LT((x_end - x_mid).norm(), 1e-8) << deg << " deg";
  }
}
