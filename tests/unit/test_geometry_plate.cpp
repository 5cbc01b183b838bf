// The perforated sieve deck: lattice bookkeeping and analytical contacts vs brute force.
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace soydem;

namespace {

PerforatedPlateParams deck(HoleLattice lattice) {
  PerforatedPlateParams p;
  p.length = 0.5;
  p.width = 0.1;
  p.thickness = 0.0015;
  p.hole_diameter = 0.0078;
  p.pitch = 1.4 * 0.0078;
  p.lattice = lattice;
  p.perforated_x0 = 0.1;
  p.perforated_x1 = 0.5;
  return p;
}

std::vector<WallContact> contacts(const WallShape& s, const Vec3& c, double r, double margin = 0) {
  std::vector<WallContact> out;
  s.sphere_contacts(c, r, margin, out);
  return out;
}

// Brute-force lattice: every (j, k) in a generous range, kept by the whole-hole rule.
std::vector<Vec3> brute_holes(const PerforatedPlateParams& p) {
  const double h = p.lattice == HoleLattice::Square ? p.pitch : p.pitch * std::sqrt(3.0) / 2;
  const double x_origin = p.perforated_x0 + 0.5 * p.pitch, R = 0.5 * p.hole_diameter;
  std::vector<Vec3> out;
  for (int j = -100; j <= 100; ++j)
    for (int k = -200; k <= 200; ++k) {
      const double s = (p.lattice == HoleLattice::Staggered && std::abs(j) % 2 == 1) ? 0.5 : 0;
      const double x = x_origin + (k + s) * p.pitch, y = j * h;
      if (x - R >= p.perforated_x0 - 1e-12 && x + R <= p.perforated_x1 + 1e-12 &&
          std::abs(y) + R <= 0.5 * p.width + 1e-12)
        out.emplace_back(x, y, 0);
    }
  return out;
}

// Distance from a point above the deck to the deck's top surface (flat part and rims),
// by sampling: the flat part on a fine grid outside every hole, the rims at many angles.
double brute_distance_above(const PerforatedPlateShape& plate, const Vec3& c) {
  const auto& p = plate.params();
  const double R = 0.5 * p.hole_diameter;
  const double span = 0.012, step = 2e-5;
  std::vector<Vec3> holes;
  for (const auto& h : plate.hole_centers())
    if ((h - Vec3(c.x(), c.y(), 0)).norm() < 2 * span) holes.push_back(h);
  double best = 1e300;
  for (double x = c.x() - span; x <= c.x() + span; x += step)
    for (double y = c.y() - span; y <= c.y() + span; y += step) {
      bool in_hole = false;
      for (const auto& h : holes)
        if ((x - h.x()) * (x - h.x()) + (y - h.y()) * (y - h.y()) < R * R) in_hole = true;
      if (!in_hole) best = std::min(best, (c - Vec3(x, y, 0)).norm());
    }
  for (const auto& h : holes)
    for (int a = 0; a < 4000; ++a) {
      const double t = 2 * kPi * a / 4000;
      best = std::min(best, (c - Vec3(h.x() + R * std::cos(t), h.y() + R * std::sin(t), 0)).norm());
    }
  return best;
}

}  // namespace

TEST(PerforatedPlate, LatticeMatchesBruteForce) {
  for (HoleLattice lat : {HoleLattice::Square, HoleLattice::Staggered}) {
    const PerforatedPlateShape plate(deck(lat));
    const auto expected = brute_holes(plate.params());
    ASSERT_EQ(plate.hole_count(), expected.size());
    ASSERT_GT(plate.hole_count(), 100u);
    // Every hole is found at its centre and gives its own index.
    const auto centres = plate.hole_centers();
    std::vector<long> seen;
    for (const auto& h : centres) {
      double cx = 0, cy = 0;
      const long id = plate.hole_at(h.x() + 1e-4, h.y() - 2e-4, &cx, &cy);
      ASSERT_GE(id, 0);
      EXPECT_NEAR(cx, h.x(), 1e-15);
      EXPECT_NEAR(cy, h.y(), 1e-15);
      seen.push_back(id);
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(std::unique(seen.begin(), seen.end()) - seen.begin(), long(centres.size()));
    // Random points: inside some hole disc exactly when the brute force says so.
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> ux(0, 0.5), uy(-0.05, 0.05);
    const double R = 0.5 * plate.params().hole_diameter;
    for (int i = 0; i < 20000; ++i) {
      const double x = ux(rng), y = uy(rng);
      bool brute = false;
      for (const auto& h : expected)
        if ((x - h.x()) * (x - h.x()) + (y - h.y()) * (y - h.y()) < R * R) brute = true;
      EXPECT_EQ(plate.hole_at(x, y) >= 0, brute) << x << " " << y;
    }
  }
  // The staggered lattice is equilateral: nearest neighbours one pitch apart.
  const PerforatedPlateShape st(deck(HoleLattice::Staggered));
  const auto c = st.hole_centers();
  double nearest = 1e300;
  for (std::size_t i = 1; i < c.size(); ++i) nearest = std::min(nearest, (c[i] - c[0]).norm());
  EXPECT_NEAR(nearest, 1.4 * 0.0078, 1e-12);
}

TEST(PerforatedPlate, SmallSphereAtHoleCentreHasNoContact) {
  const PerforatedPlateShape plate(deck(HoleLattice::Staggered));
  const Vec3 h = plate.hole_centers()[10];
  const double r = 0.0035;  // smaller than D/2 = 3.9 mm
  for (double z : {0.0, -0.00075, -0.0015, 0.001, -0.0025})
    EXPECT_TRUE(contacts(plate, Vec3(h.x(), h.y(), z), r).empty()) << z;
}

TEST(PerforatedPlate, LargeSphereRestsOnRimAtPredictedHeight) {
  const PerforatedPlateShape plate(deck(HoleLattice::Staggered));
  const Vec3 h = plate.hole_centers()[20];
  const double R = 0.0039, r = 0.005;
  const double rest = std::sqrt(r * r - R * R);  // the sphere touches the whole rim
  for (double offset : {0.0, 1e-7}) {
    const Vec3 c(h.x() + offset, h.y(), rest);
    auto out = contacts(plate, c, r, 1e-6);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_NEAR(out[0].overlap, offset == 0 ? 0.0 : offset * R / r, 1e-12);
    EXPECT_NEAR(out[0].point.z(), 0, 1e-15);
    EXPECT_NEAR(std::hypot(out[0].point.x() - h.x(), out[0].point.y() - h.y()), R, 1e-15);
    // The normal points from the rim point to the sphere centre.
    EXPECT_NEAR((out[0].normal - (c - out[0].point).normalized()).norm(), 0, 1e-12);
    EXPECT_GE(out[0].feature, PerforatedPlateShape::kHoleBase);
    // Lower by 0.1 mm: overlap as the geometry says.
    out = contacts(plate, c - Vec3(0, 0, 1e-4), r);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_NEAR(out[0].overlap, r - std::hypot(R - offset, rest - 1e-4), 1e-12);
  }
}

TEST(PerforatedPlate, HoleWallAndBottomRim) {
  const PerforatedPlateShape plate(deck(HoleLattice::Square));
  const Vec3 h = plate.hole_centers()[5];
  const double r = 0.003, R = 0.0039;
  // Dropping through, pressed against the wall at mid-thickness.
  const Vec3 c(h.x(), h.y() + 0.0012, -0.00075);
  auto out = contacts(plate, c, r);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, r - (R - 0.0012), 1e-15);
  EXPECT_NEAR((out[0].normal - Vec3(0, -1, 0)).norm(), 0, 1e-15);
  const std::uint32_t wall_feature = out[0].feature;
  // Below the plate: the bottom rim, the same hole feature.
  const Vec3 below(h.x() + 0.0012, h.y(), -0.0015 - 0.001);
  out = contacts(plate, below, r);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, r - std::hypot(R - 0.0012, 0.001), 1e-15);
  EXPECT_EQ(out[0].feature, wall_feature);
  // Flat faces between holes and on the unperforated part.
  out = contacts(plate, Vec3(0.05, 0.01, 0.002), r);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, 0.001, 1e-15);
  EXPECT_EQ(out[0].feature, PerforatedPlateShape::kTopFace);
  out = contacts(plate, Vec3(0.05, 0.01, -0.0015 - 0.002), r);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, 0.001, 1e-15);
  EXPECT_EQ(out[0].feature, PerforatedPlateShape::kBottomFace);
  // The outer edge at the lower end x = length: rounded.
  out = contacts(plate, Vec3(0.5 + 0.001, 0.0, 0.001), r);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, r - std::sqrt(2e-6), 1e-15);
  EXPECT_NEAR((out[0].point - Vec3(0.5, 0, 0)).norm(), 0, 1e-15);
}

// Rolling across holes: the single contact's overlap is r minus the true distance to the
// deck surface, found by brute-force sampling, and changes continuously along the path.
TEST(PerforatedPlate, RollingAcrossHolesMatchesBruteForceDistance) {
  const PerforatedPlateShape plate(deck(HoleLattice::Staggered));
  const double r = 0.004;
  const Vec3 h = plate.hole_centers()[30];
  double previous = 0;
  for (int i = 0; i <= 60; ++i) {
    const Vec3 c(h.x() - 0.008 + 0.016 * i / 60.0, h.y() + 0.0013, 0.0025);
    const auto out = contacts(plate, c, r, 0.01);
    ASSERT_EQ(out.size(), 1u);
    const double d = brute_distance_above(plate, c);
    EXPECT_NEAR(r - out[0].overlap, d, 3e-5) << "step " << i;
    if (i > 0) EXPECT_LT(std::abs(out[0].overlap - previous), 3e-4);
    previous = out[0].overlap;
  }
}

TEST(PerforatedPlate, SurfaceHasTheOpenArea) {
  PerforatedPlateParams p = deck(HoleLattice::Staggered);
  p.hole_segments = 64;
  const PerforatedPlateShape plate(p);
  const SurfaceMesh m = plate.surface(0);
  double top = 0;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    if (std::abs(a.z()) < 1e-15 && std::abs(b.z()) < 1e-15 && std::abs(c.z()) < 1e-15)
      top += 0.5 * (b - a).cross(c - a).norm();
  }
  const double R = 0.5 * p.hole_diameter;
  const double holes = plate.hole_count() * kPi * R * R;
  EXPECT_NEAR(top, p.length * p.width - holes, 0.005 * holes);
  EXPECT_NEAR(plate.open_area_fraction(), holes / (0.4 * 0.1), 1e-12);
}

TEST(PerforatedPlate, RejectsBadParameters) {
  PerforatedPlateParams p = deck(HoleLattice::Square);
  p.pitch = p.hole_diameter;
  EXPECT_THROW(PerforatedPlateShape{p}, Error);
  p = deck(HoleLattice::Square);
  p.perforated_x1 = 0.6;
  EXPECT_THROW(PerforatedPlateShape{p}, Error);
  p = deck(HoleLattice::Square);
  p.thickness = 0;
  EXPECT_THROW(PerforatedPlateShape{p}, Error);
}

TEST(PerforatedPlate, SquareLatticeOriginAndClearance) {
  PerforatedPlateParams p;
  p.length = 0.1;
  p.width = 0.05;
  p.thickness = 0.001;
  p.hole_diameter = 0.008;
  p.pitch = 0.01;
  p.lattice = HoleLattice::Square;
  p.perforated_x0 = 0.02;
  p.perforated_x1 = 0.08;
  p.x_origin = 0.03;
  const PerforatedPlateShape a(p);
  // Columns at x = 0.03 + 0.01 k with 0.024 <= x <= 0.076: 0.03 ... 0.07 (5 columns);
  // rows at y = 0.01 j with |y| <= 0.021: j = -2..2 (5 rows).
  EXPECT_EQ(a.hole_count(), 25u);
  const auto c = a.hole_centers();
  EXPECT_NEAR(c.front().x(), 0.03, 1e-15);
  EXPECT_NEAR(c.front().y(), -0.02, 1e-15);
  EXPECT_NEAR(c.back().x(), 0.07, 1e-15);
  EXPECT_NEAR(c.back().y(), 0.02, 1e-15);
  // A 2 mm clearance to the side edges drops the outer rows (|y| + 4 mm <= 23 mm fails at 20).
  p.edge_clearance = 0.002;
  const PerforatedPlateShape b(p);
  EXPECT_EQ(b.hole_count(), 15u);
  EXPECT_EQ(b.hole_at(0.05, 0.02), -1);
  EXPECT_GE(b.hole_at(0.05, 0.01), 0);
}

// A plate with more holes than kMaxPlateHoles (200 000) is refused before anything is sized by
// it: 0.05 mm holes at 0.1 mm pitch on 0.1 x 0.05 m (500 000 holes) grew past 7 GB; a pitch of
// 0.1 um would have sized its row tables by the million.
TEST(PerforatedPlate, TooManyHolesAreRefused) {
  PerforatedPlateParams p;
  p.length = 0.1;
  p.width = 0.05;
  p.thickness = 0.001;
  p.hole_diameter = 0.05e-3;
  p.pitch = 0.1e-3;
  p.lattice = HoleLattice::Square;
  p.perforated_x0 = 0.0;
  p.perforated_x1 = 0.1;
  try {
    const PerforatedPlateShape plate(p);
    FAIL() << "no error for " << plate.hole_count() << " holes";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the 200000 a plate may have"), std::string::npos) << e.what();
  }
  p.hole_diameter = 0.05e-6;
  p.pitch = 0.1e-6;
  EXPECT_THROW(PerforatedPlateShape{p}, Error);
  // 100 000 holes (1 000 x 100 at 0.1 mm pitch on a 5 mm wide strip) are still a plate.
  p.hole_diameter = 0.05e-3;
  p.pitch = 0.1e-3;
  p.width = 0.01;
  p.thickness = 0.001;
  const PerforatedPlateShape ok(p);
  EXPECT_GT(ok.hole_count(), 50000u);
  EXPECT_LE(ok.hole_count(), 200000u);
}
