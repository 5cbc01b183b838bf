// Mass properties of sphere unions and ellipsoids, mass conventions and body templates.
#include "soydem/shapes.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

using namespace soydem;

namespace {

double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// Volume of the lens common to two spheres at distance d (|r1 - r2| < d < r1 + r2).
double lens_volume(double r1, double r2, double d) {
  const double t = r1 + r2 - d;
  return kPi * t * t * (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) /
         (12 * d);
}

struct MonteCarlo {
  double volume, volume_sigma;
  Vec3 centroid;
  Mat3 inertia;  // about the centroid, per unit density
};

// Plain random sampling in the bounding box, a method independent of the grid integration.
MonteCarlo monte_carlo(const std::vector<SubSphere>& s, int n, std::uint64_t seed) {
  Aabb box;
  for (const auto& b : s) {
    box.extend(b.center - Vec3::Constant(b.radius));
    box.extend(b.center + Vec3::Constant(b.radius));
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  int hits = 0;
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  const Vec3 ext = box.hi - box.lo;
  for (int i = 0; i < n; ++i) {
    const Vec3 p = box.lo + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(ext);
    bool in = false;
    for (const auto& b : s) in = in || (p - b.center).squaredNorm() < b.radius * b.radius;
    if (!in) continue;
    ++hits;
    first += p;
    second += p * p.transpose();
  }
  const double box_v = ext.prod(), frac = double(hits) / n;
  MonteCarlo mc;
  mc.volume = box_v * frac;
  mc.volume_sigma = box_v * std::sqrt(frac * (1 - frac) / n);
  mc.centroid = first / hits;
  const Mat3 cov = second / hits - mc.centroid * mc.centroid.transpose();
  mc.inertia = mc.volume * (cov.trace() * Mat3::Identity() - cov);
  return mc;
}

}  // namespace

TEST(ShapesMass, SingleSphereMatchesAnalytical) {
  const double r = 2.5e-3;
  const Vec3 c(1e-3, -2e-3, 0.5e-3);
  const auto p = union_mass_properties({{c, r}});
  EXPECT_NEAR(p.volume / sphere_volume(r), 1, 1e-3);
  EXPECT_LT((p.centroid - c).norm(), 1e-9);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(p.principal_moments[i] / (0.4 * sphere_volume(r) * r * r), 1, 1e-3);
  EXPECT_GT(p.estimated_rel_error, 0);
  EXPECT_LE(p.estimated_rel_error, MassOptions{}.rel_tolerance);
}

TEST(ShapesMass, TwoSeparateSpheresMatchAnalytical) {
  // Radii 1 and 2 mm, 5 mm apart along a tilted direction: not touching.
  const double r1 = 1e-3, r2 = 2e-3, d = 5e-3;
  const Vec3 dir = Vec3(1, 2, 2).normalized();
  const Vec3 c1(0.3e-3, 0, 0), c2 = c1 + d * dir;
  const auto p = union_mass_properties({{c1, r1}, {c2, r2}});
  const double v1 = sphere_volume(r1), v2 = sphere_volume(r2), v = v1 + v2;
  EXPECT_NEAR(p.volume / v, 1, 1e-3);
  const Vec3 com = (v1 * c1 + v2 * c2) / v;
  EXPECT_LT((p.centroid - com).norm(), 1e-3 * d);
  // about the axis: sum of 2/5 m r^2; across it: plus the parallel-axis terms
  const double along = 0.4 * (v1 * r1 * r1 + v2 * r2 * r2);
  const double across = along + v1 * (c1 - com).squaredNorm() + v2 * (c2 - com).squaredNorm();
  Vec3 m = p.principal_moments;
  std::sort(m.data(), m.data() + 3);
  EXPECT_NEAR(m[0] / along, 1, 1e-3);
  EXPECT_NEAR(m[1] / across, 1, 1e-3);
  EXPECT_NEAR(m[2] / across, 1, 1e-3);
  // the axis of the smallest moment is the line of centres
  int k = 0;
  p.principal_moments.minCoeff(&k);
  EXPECT_NEAR(std::abs(p.principal_axes.col(k).dot(dir)), 1, 1e-6);
  EXPECT_NEAR(p.principal_axes.determinant(), 1, 1e-12);
}

TEST(ShapesMass, TwoOverlappingSpheresMatchLensFormula) {
  const double r1 = 2e-3, r2 = 1.5e-3, d = 2.2e-3;
  const auto p = union_mass_properties({{Vec3::Zero(), r1}, {Vec3(d, 0, 0), r2}});
  const double exact = sphere_volume(r1) + sphere_volume(r2) - lens_volume(r1, r2, d);
  EXPECT_NEAR(p.volume / exact, 1, 1e-3);
  // the lens formula itself: half-overlap of equal spheres at d = r (cap height r/2 each)
  const double r = 1e-3, h = r / 2;
  EXPECT_NEAR(lens_volume(r, r, r), 2 * kPi * h * h * (3 * r - h) / 3, 1e-22);
}

// A straw or stalk as a chain of 255 spheres (r = 1 mm, 1 mm apart, 256 mm long) did not
// converge by the 3072 cells that suffice for seeds: the cells must be small against the
// spheres, not the length. Only neighbours overlap (spheres two apart just touch), so the
// volume is 255 spheres less 254 lenses.
TEST(ShapesMass, ALongChainOfSmallSpheresConverges) {
  const double r = 1e-3;
  const int n = 255;
  std::vector<SubSphere> chain;
  for (int i = 0; i < n; ++i) chain.push_back({Vec3(i * r, 0, 0), r});
  const MassProperties p = union_mass_properties(chain);
  const double volume = n * sphere_volume(r) - (n - 1) * lens_volume(r, r, r);
  EXPECT_NEAR(p.volume / volume, 1, 2e-4);
  EXPECT_NEAR(p.centroid.x(), 0.5 * (n - 1) * r, 1e-9);
  EXPECT_GT(p.cells, 3072);
  EXPECT_LE(p.estimated_rel_error, 2e-4);
}

// The same chain laid diagonally in x-y: its box is square, and the grid's limit, which follows
// the box's aspect, stopped it with "did not converge by 6144 cells". It is integrated again
// turned into its centres' principal frame: the volume and moments of the chain along x, the
// long axis along (1, 1, 0) / sqrt 2, the centroid at the chain's middle.
TEST(ShapesMass, ALongChainLaidDiagonallyConvergesAsAlongAnAxis) {
  const double r = 1e-3;
  const int n = 255;
  std::vector<SubSphere> along_x, diagonal;
  const Vec3 dir = Vec3(1, 1, 0).normalized();
  for (int i = 0; i < n; ++i) {
    along_x.push_back({Vec3(i * r, 0, 0), r});
    diagonal.push_back({i * r * dir + Vec3(0.01, -0.02, 0.003), r});
  }
  const MassProperties a = union_mass_properties(along_x), d = union_mass_properties(diagonal);
  const double volume = n * sphere_volume(r) - (n - 1) * lens_volume(r, r, r);
  EXPECT_NEAR(d.volume / volume, 1, 2e-4);
  EXPECT_NEAR(d.volume / a.volume, 1, 2e-4);  // two grids, each converged to 2e-4
  EXPECT_LT((d.centroid - (0.5 * (n - 1) * r * dir + Vec3(0.01, -0.02, 0.003))).norm(), 1e-9);
  // The smallest moment is about the chain's axis; the moments those of the chain along x.
  int k = 0;
  d.principal_moments.minCoeff(&k);
  EXPECT_GT(std::abs(d.principal_axes.col(k).dot(dir)), 1 - 1e-9);
  Vec3 ma = a.principal_moments, md = d.principal_moments;
  std::sort(ma.data(), ma.data() + 3);
  std::sort(md.data(), md.data() + 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(md[i] / ma[i], 1, 2e-4) << i;
  EXPECT_LE(d.estimated_rel_error, 2e-4);
}

TEST(ShapesMass, UnionConvergesAndAgreesWithMonteCarlo) {
  for (const char* name : {"yan-13", "lv-9", "xu-13", "4b"}) {
    const auto m = build_model(name, find_variety("J-17").size);
    const auto p = union_mass_properties(m.spheres);
    EXPECT_LE(p.estimated_rel_error, 2e-4) << name;
    EXPECT_GE(p.grids, 2);
    // a much finer grid agrees to better than 0.1 %
    MassOptions fine;
    fine.single_pass = true;
    fine.initial_cells = 2400;
    const auto ref = union_mass_properties(m.spheres, fine);
    EXPECT_NEAR(p.volume / ref.volume, 1, 1e-3) << name;
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(p.principal_moments[i] / ref.principal_moments[i], 1, 1e-3) << name;
    // random sampling: within 4 sigma
    const auto mc = monte_carlo(m.spheres, 1500000, 11);
    EXPECT_NEAR(p.volume, mc.volume, 4 * mc.volume_sigma) << name;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.inertia(i, i) / mc.inertia(i, i), 1, 5e-3) << name;
    // symmetric models: centroid at the origin, axes the seed axes
    EXPECT_LT(p.centroid.norm(), 1e-12);
    EXPECT_TRUE(p.principal_axes.isIdentity(1e-12));
    EXPECT_LT(p.principal_moments.x(), p.principal_moments.y());
    if (std::string(name) == "4b")  // axisymmetric about x
      EXPECT_NEAR(p.principal_moments.y() / p.principal_moments.z(), 1, 1e-4);
    else
      EXPECT_LT(p.principal_moments.y(), p.principal_moments.z());
  }
}

TEST(ShapesMass, UnionIsBetweenLargestSphereAndSumOfSpheres) {
  const auto m = build_model("yan-13", find_variety("Z-39").size);
  const auto p = union_mass_properties(m.spheres);
  double sum = 0;
  for (const auto& s : m.spheres) sum += sphere_volume(s.radius);
  EXPECT_GT(p.volume, sphere_volume(m.spheres[0].radius));
  EXPECT_LT(p.volume, sum);
  EXPECT_LT(p.volume, ellipsoid_volume(m.semi_axes()));  // every ball inside
}

TEST(ShapesMass, EllipsoidAnalytical) {
  const Vec3 e(3e-3, 2e-3, 1e-3);
  const auto p = ellipsoid_mass_properties(e);
  EXPECT_NEAR(p.volume, 4.0 / 3 * kPi * 6e-9, 1e-20);
  EXPECT_NEAR(p.principal_moments.x(), p.volume * (4e-6 + 1e-6) / 5, 1e-24);
  // a sphere of radius r: 2/5 m r^2
  const auto s = ellipsoid_mass_properties(Vec3::Constant(2e-3));
  EXPECT_NEAR(s.principal_moments.z(), 0.4 * s.volume * 4e-6, 1e-24);
  // the ellipsoid agrees with random sampling
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  double ixx = 0;
  int hits = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const Vec3 q(u(rng), u(rng), u(rng));
    if (q.squaredNorm() > 1) continue;
    ++hits;
    const Vec3 x = q.cwiseProduct(e);
    ixx += x.y() * x.y() + x.z() * x.z();
  }
  EXPECT_NEAR(ixx / hits * p.volume / p.principal_moments.x(), 1, 1e-2);
}

TEST(ShapesMass, MassConventions) {
  const auto preset = find_variety("J-17");
  const auto m = build_model("yan-9", preset.size);
  const double rho = preset.soybean.density;
  const auto u = physical_properties(m, rho, MassConvention::Union);
  const auto e = physical_properties(m, rho, MassConvention::Ellipsoid);
  EXPECT_NEAR(u.mass, rho * u.geometry.volume, 1e-15);
  EXPECT_NEAR(e.mass, rho * ellipsoid_volume(m.semi_axes()), 1e-15);
  const double f = e.mass / u.mass;
  EXPECT_GT(f, 1.0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.principal_moments[i], f * u.principal_moments[i], 1e-20);
  // the ellipsoid model: analytical, the same under both conventions
  const auto ell = build_model("ellipsoid", preset.size);
  const auto pe = physical_properties(ell, rho, MassConvention::Union);
  EXPECT_NEAR(pe.mass, rho * ellipsoid_volume(ell.semi_axes()), 1e-15);
  EXPECT_THROW(physical_properties(m, -1, MassConvention::Union), Error);
  EXPECT_EQ(parse_mass_convention("ellipsoid", "x"), MassConvention::Ellipsoid);
  EXPECT_THROW(parse_mass_convention("seed", "--mass-convention"), Error);
}

TEST(ShapesMass, BodyTemplateIsInItsPrincipalFrame) {
  // An asymmetric, tilted user body: three spheres in a bent chain.
  const std::vector<SubSphere> s{{Vec3(0, 0, 0), 2e-3}, {Vec3(2e-3, 1e-3, 0.5e-3), 1.5e-3},
                                 {Vec3(3.5e-3, 2.5e-3, 1.5e-3), 1e-3}};
  const auto model = model_from_sphere_table(s, "test");
  const auto t = make_body_template(model, 1000, 3);
  EXPECT_EQ(t.kind, ShapeKind::Spheres);
  EXPECT_EQ(t.material, 3);
  ASSERT_EQ(t.spheres.size(), 3u);
  // recomputing the template's own spheres: centroid at the origin, inertia diagonal
  const auto again = union_mass_properties(t.spheres);
  EXPECT_LT(again.centroid.norm(), 1e-3 * 2e-3);
  const double scale = again.inertia.diagonal().maxCoeff();
  EXPECT_LT(std::abs(again.inertia(0, 1)) / scale, 2e-3);
  EXPECT_LT(std::abs(again.inertia(0, 2)) / scale, 2e-3);
  EXPECT_LT(std::abs(again.inertia(1, 2)) / scale, 2e-3);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(again.inertia(i, i) * 1000 / t.principal_inertia[i], 1, 2e-3);
  // seed-frame point p -> principal: shape_to_principal * (p - com)
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 mapped = t.shape_to_principal * (s[i].center - t.com_in_shape_frame);
    EXPECT_LT((mapped - t.spheres[i].center).norm(), 1e-15);
  }
  EXPECT_NEAR(t.mass, 1000 * union_mass_properties(s).volume, 1e-3 * t.mass);
  double reach = 0;
  for (const auto& b : t.spheres) reach = std::max(reach, b.center.norm() + b.radius);
  EXPECT_DOUBLE_EQ(t.bounding_radius, reach);
  EXPECT_DOUBLE_EQ(t.min_radius(), 1e-3);
}

TEST(ShapesMass, BodyTemplateForSeedModelsAndEllipsoid) {
  const auto preset = find_variety("Z-39");
  const auto yan = make_body_template(build_model("yan-13", preset.size, "Z-39"),
                                      preset.soybean.density, 0);
  EXPECT_EQ(yan.name, "Z-39 Yan-13B");
  EXPECT_TRUE(yan.shape_to_principal.toRotationMatrix().isIdentity(1e-12));
  EXPECT_NEAR(yan.bounding_radius, preset.size.L / 2, 1e-15);
  const auto ell = make_body_template(build_model("ellipsoid", preset.size), 1192, 1,
                                      MassConvention::Ellipsoid);
  EXPECT_EQ(ell.kind, ShapeKind::Ellipsoid);
  EXPECT_TRUE(ell.spheres.empty());
  EXPECT_DOUBLE_EQ(ell.semi_axes.x(), preset.size.L / 2);
  EXPECT_DOUBLE_EQ(ell.bounding_radius, preset.size.L / 2);
  EXPECT_DOUBLE_EQ(ell.min_radius(), preset.size.T / 2);
  const double m = 1192 * ellipsoid_volume(preset.size.semi_axes());
  EXPECT_NEAR(ell.mass, m, 1e-15);
  const Vec3 e = preset.size.semi_axes();
  EXPECT_NEAR(ell.principal_inertia.y(), m * (e.x() * e.x() + e.z() * e.z()) / 5, 1e-20);
}

TEST(ShapesMass, SphereTemplateAndFinalizeErrors) {
  const auto t = make_sphere_template("glass bead", 1e-3, 2500, 2);
  EXPECT_NEAR(t.mass, 2500 * sphere_volume(1e-3), 1e-18);
  EXPECT_NEAR(t.principal_inertia.x(), 0.4 * t.mass * 1e-6, 1e-24);
  EXPECT_DOUBLE_EQ(t.bounding_radius, 1e-3);
  EXPECT_DOUBLE_EQ(t.min_radius(), 1e-3);
  EXPECT_THROW(make_sphere_template("x", 0, 2500, 0), Error);
  EXPECT_THROW(make_sphere_template("x", 1e-3, -1, 0), Error);
  BodyTemplate b = t;
  b.spheres.clear();
  EXPECT_THROW(b.finalize(), Error);
  b = t;
  b.spheres[0].radius = -1;
  EXPECT_THROW(b.finalize(), Error);
  b = t;
  b.mass = 0;
  EXPECT_THROW(b.finalize(), Error);
  b = t;
  b.spheres.assign(256, t.spheres[0]);
  EXPECT_THROW(b.finalize(), Error);
  b = t;
  b.spheres.push_back({Vec3(3e-3, 0, 0), 0.5e-3});
  b.finalize();
  EXPECT_DOUBLE_EQ(b.bounding_radius, 3.5e-3);
  EXPECT_DOUBLE_EQ(b.min_radius(), 0.5e-3);
}

// Speed is measured in bench/, not asserted here; this checks the fast path's accuracy.
TEST(ShapesMass, FastPathAccuracy) {
  SeedSizeSampler sampler({find_variety("Z-39").size}, 99);
  double worst = 0;
  for (int i = 0; i < 6; ++i) {
    const SeedSize size = sampler.next();
    for (const auto& name : model_names()) {
      const auto m = build_model(name, size);
      if (m.ellipsoid) continue;
      const auto fast = union_mass_properties(m.spheres, MassOptions::fast());
      MassOptions fine;
      fine.single_pass = true;
      fine.initial_cells = 800;
      const auto ref = union_mass_properties(m.spheres, fine);
      worst = std::max(worst, std::abs(fast.volume / ref.volume - 1));
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, std::abs(fast.principal_moments[k] / ref.principal_moments[k] - 1));
    }
  }
  EXPECT_LT(worst, 1e-3);
}

TEST(ShapesMass, BadInputIsAnError) {
  EXPECT_THROW(union_mass_properties({}), Error);
  EXPECT_THROW(union_mass_properties({{Vec3::Zero(), 0}}), Error);
  EXPECT_THROW(union_mass_properties({{Vec3(NAN, 0, 0), 1e-3}}), Error);
  MassOptions o;
  o.max_cells = 100;
  o.rel_tolerance = 1e-12;  // cannot be met by 100 cells
  EXPECT_THROW(union_mass_properties({{Vec3::Zero(), 1e-3}}, o), Error);
}
