// Ellipsoid against plane, sphere, line and triangle.
#include "soydem/ellipsoid.hpp"

#include "unit/ellipsoid_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace soydem;
using namespace soydem::testing;

namespace {

const Vec3 kAxes(3.0, 2.0, 1.0);

// Deepest penetration of the ellipsoid past the plane by sampling its surface.
double sampled_plane_overlap(const Ellipsoid& e, const Vec3& q, const Vec3& n) {
  double best = -1e300, bt = 0, bp = 0;
  const int nt = 400, np = 800;
  for (int i = 0; i <= nt; ++i)
    for (int j = 0; j < np; ++j) {
      const double t = kPi * i / nt, p = 2 * kPi * j / np;
      const double depth = (q - surface_point(e, t, p)).dot(n);
      if (depth > best) best = depth, bt = t, bp = p;
    }
  const auto r = nelder_mead(
      [&](const std::vector<double>& x) { return -(q - surface_point(e, x[0], x[1])).dot(n); },
      {bt, bp}, 0.005);
  return std::max(best, (q - surface_point(e, r[0], r[1])).dot(n));
}

// Closest point of a triangle to p (Voronoi regions), independent of the ellipsoid code.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// -min over the triangle of the signed distance to the ellipsoid, by a barycentric grid and
// Nelder-Mead (signed distances from the brute-force surface search).
double brute_triangle_overlap(const Ellipsoid& e, const Vec3& v0, const Vec3& v1, const Vec3& v2) {
  auto at = [&](double s, double t) {
    s = std::clamp(s, 0.0, 1.0);
    t = std::clamp(t, 0.0, 1.0 - s);
    return Vec3(v0 + s * (v1 - v0) + t * (v2 - v0));
  };
  // The grid uses the validated point solver for speed; the refinement re-checks the winner
  // with the brute-force surface search.
  double best = 1e300, bs = 0, bt = 0;
  const int n = 60;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n - i; ++j) {
      const double d = closest_point_on_ellipsoid(e, at(double(i) / n, double(j) / n)).signed_distance;
      if (d < best) best = d, bs = double(i) / n, bt = double(j) / n;
    }
  const auto r = nelder_mead(
      [&](const std::vector<double>& x) {
        return closest_point_on_ellipsoid(e, at(x[0], x[1])).signed_distance;
      },
      {bs, bt}, 0.01);
  return -brute_signed_distance(e, at(r[0], r[1]));
}

}  // namespace

TEST(EllipsoidPlane, ClosedFormMatchesSampling) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 12; ++trial) {
    const Ellipsoid e{random_unit(rng), random_rotation(rng), kAxes};
    const Vec3 n = random_unit(rng);
    const Vec3 q = e.center - (1.0 + 0.2 * trial) * n;
    const EllipsoidContact c = ellipsoid_plane_contact(e, q, n);
    EXPECT_NEAR(c.overlap, sampled_plane_overlap(e, q, n), 1e-9);
    EXPECT_NEAR((c.normal - n).norm(), 0.0, 1e-15);
    EXPECT_NEAR((c.point - c.point_a).dot(n), c.overlap, 1e-12);
    EXPECT_NEAR((c.point - q).dot(n), 0.0, 1e-12);  // on the plane
    EXPECT_NEAR(level(e, c.point_a), 1.0, 1e-12);
    EXPECT_NEAR(c.radius, ellipsoid_gaussian_radius(e, -n), 1e-12);
    EXPECT_EQ(c.touching, c.overlap > 0);
  }
  // Wholly behind the plane: not a contact even though "overlap" is large.
  const Ellipsoid e{Vec3(0, 0, -5), Mat3::Identity(), kAxes};
  EXPECT_FALSE(ellipsoid_plane_contact(e, Vec3::Zero(), Vec3::UnitZ()).touching);
  EXPECT_THROW(ellipsoid_plane_contact(e, Vec3::Zero(), Vec3::Zero()), Error);
}

TEST(EllipsoidPlane, RestingHeightIsLowestOnTheFlattestSide) {
  // Resting on z = 0 (overlap 0), the centre height is sqrt(n^T M n): c for the flat side,
  // a standing on the tip, and never below c.
  std::mt19937 rng(22);
  const Vec3 n = Vec3::UnitZ();
  auto resting_height = [&](const Mat3& rot) {
    const Ellipsoid e{Vec3::Zero(), rot, kAxes};
    // With the plane 10 below the centre, overlap = h_rest - 10.
    return ellipsoid_plane_contact(e, Vec3(0, 0, -10), n).overlap + 10.0;
  };
  double lowest = 1e300, highest = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    const double h = resting_height(random_rotation(rng));
    lowest = std::min(lowest, h);
    highest = std::max(highest, h);
    EXPECT_GE(h, kAxes.z() - 1e-12);
    EXPECT_LE(h, kAxes.x() + 1e-12);
  }
  EXPECT_NEAR(resting_height(Mat3::Identity()), kAxes.z(), 1e-14);
  EXPECT_NEAR(resting_height(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()).toRotationMatrix()),
              kAxes.x(), 1e-14);
  EXPECT_LT(lowest, kAxes.z() + 0.05);   // random orientations come close to the flat side
  EXPECT_GT(highest, kAxes.x() - 0.05);
  // Placed at its resting height on the flat side it just touches.
  const Ellipsoid flat{Vec3(0, 0, kAxes.z()), Mat3::Identity(), kAxes};
  const EllipsoidContact c = ellipsoid_plane_contact(flat, Vec3::Zero(), n);
  EXPECT_NEAR(c.overlap, 0.0, 1e-15);
  EXPECT_NEAR(c.radius, kAxes.x() * kAxes.y() / kAxes.z(), 1e-12);
}

TEST(EllipsoidSphere, MatchesEllipsoidPairWithSphericalB) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Ellipsoid e{random_unit(rng), random_rotation(rng), kAxes};
    const double r = 0.3 + u(rng);
    const Vec3 dir = random_unit(rng);
    const Vec3 tip = ellipsoid_support_point(e, dir);
    // From clearly apart to the sphere centre inside the ellipsoid.
    const double off = r * (1.2 - 1.5 * u(rng));
    const Vec3 s = tip + off * dir;
    const EllipsoidContact c = ellipsoid_sphere_contact(e, s, r);
    const EllipsoidContact ref = ellipsoid_ellipsoid_contact(e, Ellipsoid{s, Mat3::Identity(), Vec3::Constant(r)}, 10.0);
    EXPECT_NEAR(c.overlap, ref.overlap, 1e-10) << trial;
    EXPECT_NEAR((c.normal - ref.normal).norm(), 0.0, 1e-7) << trial;
    EXPECT_NEAR((c.point - ref.point).norm(), 0.0, 1e-7) << trial;
    EXPECT_NEAR(c.radius, ref.radius, 1e-7 * ref.radius) << trial;
    EXPECT_NEAR(c.overlap, r - brute_signed_distance(e, s), 1e-9) << trial;
    EXPECT_EQ(c.touching, c.overlap > 0);
  }
  // Sphere on the flat side: R* = (R_e r)/(R_e + r) with K_e = diag(c/a^2, c/b^2), K_s = I/r.
  const Ellipsoid e{Vec3::Zero(), Mat3::Identity(), kAxes};
  const double r = 0.5;
  const EllipsoidContact c = ellipsoid_sphere_contact(e, Vec3(0, 0, 1.4), r);
  EXPECT_NEAR(c.overlap, 0.1, 1e-14);
  EXPECT_NEAR((c.normal - Vec3(0, 0, -1)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((c.point - Vec3(0, 0, 0.95)).norm(), 0.0, 1e-14);
  const double k1 = 1.0 / 9.0 + 2.0, k2 = 1.0 / 4.0 + 2.0;
  EXPECT_NEAR(c.radius, 1.0 / std::sqrt(k1 * k2), 1e-13);
}

TEST(EllipsoidLine, CommonNormalMatchesMinimumAlongTheLine) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    const Ellipsoid e{random_unit(rng), random_rotation(rng), kAxes};
    const Vec3 dir = random_unit(rng);
    const Vec3 n = dir.cross(random_unit(rng)).normalized();  // a direction across the line
    // Line passing at a signed depth between -0.2 (apart) and 0.2 (cutting) below the surface.
    const Vec3 tip = ellipsoid_support_point(e, n);
    const Vec3 p = tip - (0.4 * u(rng) - 0.2) * n + 0.7 * dir;
    double s = 0;
    const EllipsoidContact c = ellipsoid_line_contact(e, p, dir, &s);
    // Brute force: min over the line of the signed distance (convex in the parameter),
    // searched with the point solver and confirmed by the surface search at the optimum.
    const auto r = nelder_mead(
        [&](const std::vector<double>& x) {
          return closest_point_on_ellipsoid(e, p + x[0] * dir).signed_distance;
        },
        {s + 0.3}, 0.1);
    const double ref = brute_signed_distance(e, p + r[0] * dir);
    EXPECT_NEAR(c.overlap, -ref, 1e-8) << trial;
    EXPECT_NEAR((c.point - (p + s * dir)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(c.normal.dot(dir), 0.0, 1e-12);
    EXPECT_NEAR(level(e, c.point_a), 1.0, 1e-10);
    EXPECT_NEAR(((c.point - c.point_a) - c.overlap * c.normal).norm(), 0.0, 1e-10);
  }
}

TEST(EllipsoidTriangle, SphereLimitUsesTheClosestPointOfTheTriangle) {
  std::mt19937 rng(25);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int faces = 0, edges = 0, vertices = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double r = 0.8;
    const Ellipsoid e{Vec3(u(rng), u(rng), u(rng)), random_rotation(rng), Vec3::Constant(r)};
    const Vec3 v0(u(rng), u(rng), 0.0), v1(u(rng) + 1.5, u(rng), 0.2 * u(rng)),
        v2(u(rng), u(rng) + 1.5, 0.2 * u(rng));
    const EllipsoidContact c = ellipsoid_triangle_contact(e, v0, v1, v2);
    const Vec3 q = closest_on_triangle(e.center, v0, v1, v2);
    const double dist = (e.center - q).norm();
    EXPECT_NEAR(c.overlap, r - dist, 1e-12);
    EXPECT_NEAR((c.point - q).norm(), 0.0, 1e-9);
    EXPECT_NEAR((c.normal - (e.center - q) / dist).norm(), 0.0, 1e-9);
    EXPECT_NEAR(c.radius, r, 1e-12);
    if (c.feature == 0) ++faces;
    else if (c.feature <= 3) ++edges;
    else ++vertices;
  }
  EXPECT_GT(faces, 10);
  EXPECT_GT(edges, 10);
  EXPECT_GT(vertices, 10);
}

TEST(EllipsoidTriangle, AgreesWithBruteForceOnFacesEdgesAndVertices) {
  std::mt19937 rng(26);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int seen[3] = {0, 0, 0};
  for (int trial = 0; trial < 24; ++trial) {
    const Ellipsoid e{Vec3::Zero(), random_rotation(rng), kAxes};
    // A triangle near the surface point with normal n, shifted sideways so that the face,
    // an edge or a vertex is nearest.
    const Vec3 n = random_unit(rng);
    const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const Vec3 tip = ellipsoid_support_point(e, n);
    const double depth = 0.1 * (u(rng) - 0.3);  // up to 0.07 (7 % of c) deep, or apart
    const double side = trial % 3 == 0 ? 0.0 : (trial % 3 == 1 ? 1.0 : 1.6);
    const Vec3 base = tip - depth * n + side * t1;
    const double tilt = 0.3 * (u(rng) - 0.5);
    const Vec3 v0 = base + (-0.8 + side * 0.5) * t1 + tilt * n - 0.9 * t2;
    const Vec3 v1 = base + 0.9 * t1 - tilt * n + 0.1 * t2;
    const Vec3 v2 = base + (-0.7 + side * 0.5) * t1 + 0.9 * t2;
    const EllipsoidContact c = ellipsoid_triangle_contact(e, v0, v1, v2);
    const double ref = brute_triangle_overlap(e, v0, v1, v2);
    EXPECT_NEAR(c.overlap, ref, 1e-8) << trial << " feature " << c.feature;
    ++seen[c.feature == 0 ? 0 : (c.feature <= 3 ? 1 : 2)];
    // The reported pair is consistent: wall point minus ellipsoid point = overlap * normal.
    EXPECT_NEAR(((c.point - c.point_a) - c.overlap * c.normal).norm(), 0.0, 1e-9);
    EXPECT_NEAR(level(e, c.point_a), 1.0, 1e-10);
    EXPECT_NEAR(c.radius, ellipsoid_gaussian_radius(e, -c.normal), 1e-9 * c.radius);
  }
  EXPECT_GT(seen[0], 0);
  EXPECT_GT(seen[1], 0);
  EXPECT_GT(seen[2], 0);
}

// The margin only skips what cannot reach it: wherever the full answer overlaps by more than
// -margin, the answer with the margin is the same to the bit; elsewhere it is an upper bound
// that is <= -margin (as for the pairs). A bound without the margin, or from the smallest
// semi-axis instead of the largest, fails the first half.
TEST(EllipsoidTriangle, MarginSkipsOnlyFeaturesThatCannotReachIt) {
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int exact = 0, bounded = 0, by_edge = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Ellipsoid e{Vec3(u(rng), u(rng), u(rng)), random_rotation(rng), kAxes};
    const Vec3 n = random_unit(rng);
    const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const Vec3 tip = ellipsoid_support_point(e, n);
    // From 0.3 deep to 0.6 apart, and from over the face to 5 to the side of it.
    const Vec3 base = tip - (0.3 - 0.9 * u(rng)) * n + 5.0 * (u(rng) - 0.5) * t1 + 5.0 * (u(rng) - 0.5) * t2;
    const double size = 0.5 + 3.0 * u(rng);
    const Vec3 v0 = base + size * (-0.8 * t1 - 0.9 * t2) + 0.2 * (u(rng) - 0.5) * n;
    const Vec3 v1 = base + size * (0.9 * t1 + 0.1 * t2) + 0.2 * (u(rng) - 0.5) * n;
    const Vec3 v2 = base + size * (-0.7 * t1 + 0.9 * t2) + 0.2 * (u(rng) - 0.5) * n;
    const EllipsoidContact full = ellipsoid_triangle_contact(e, v0, v1, v2);
    for (const double margin : {0.0, 0.05, 0.4}) {
      const EllipsoidContact cut = ellipsoid_triangle_contact(e, v0, v1, v2, margin);
      if (full.overlap > -margin) {
        ++exact;
        if (full.feature != 0) ++by_edge;
        EXPECT_EQ(cut.overlap, full.overlap) << trial << " margin " << margin;
        EXPECT_EQ(cut.feature, full.feature) << trial << " margin " << margin;
        EXPECT_EQ(cut.touching, full.touching) << trial;
        EXPECT_EQ((cut.point - full.point).norm(), 0.0) << trial;
        EXPECT_EQ((cut.normal - full.normal).norm(), 0.0) << trial;
      } else {
        ++bounded;
        EXPECT_LE(cut.overlap, -margin) << trial << " margin " << margin;
        EXPECT_GE(cut.overlap, full.overlap) << trial << " margin " << margin;
        EXPECT_FALSE(cut.touching) << trial;
      }
    }
  }
  EXPECT_GT(exact, 200);
  EXPECT_GT(by_edge, 50);
  EXPECT_GT(bounded, 200);
}

TEST(EllipsoidTriangle, LargeTriangleEqualsThePlane) {
  const Ellipsoid e{Vec3(0.1, 0.2, 0.9), Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix(), kAxes};
  const EllipsoidContact t = ellipsoid_triangle_contact(e, Vec3(-50, -50, 0), Vec3(50, -50, 0), Vec3(0, 60, 0));
  const EllipsoidContact p = ellipsoid_plane_contact(e, Vec3::Zero(), Vec3::UnitZ());
  EXPECT_EQ(t.feature, 0u);
  EXPECT_NEAR(t.overlap, p.overlap, 1e-14);
  EXPECT_NEAR((t.point - p.point).norm(), 0.0, 1e-14);
  EXPECT_NEAR((t.normal - p.normal).norm(), 0.0, 1e-14);
  // Two-sided: from below, the normal flips.
  Ellipsoid below = e;
  below.center.z() = -0.9;
  const EllipsoidContact tb = ellipsoid_triangle_contact(below, Vec3(-50, -50, 0), Vec3(50, -50, 0), Vec3(0, 60, 0));
  EXPECT_NEAR(tb.normal.z(), -1.0, 1e-14);
  EXPECT_GT(tb.overlap, 0.0);
}
