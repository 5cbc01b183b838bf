// Initial placement: no overlaps, inside the region, clear of walls, reproducible, uniform
// orientations, bounded failure; and zone counting.
#include "soydem/factory.hpp"
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

using namespace soydem;

namespace {

void expect_valid(const std::vector<Placement>& p, const PlacementRequest& req) {
  ASSERT_EQ(p.size(), req.radii.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = req.radii[i];
    EXPECT_TRUE(((p[i].position.array() - r) >= req.region.lo.array() - 1e-15).all());
    EXPECT_TRUE(((p[i].position.array() + r) <= req.region.hi.array() + 1e-15).all());
    EXPECT_NEAR(p[i].orientation.norm(), 1.0, 1e-12);
    for (std::size_t j = 0; j < i; ++j)
      ASSERT_GE((p[i].position - p[j].position).norm(), (r + req.radii[j]) * (1 + req.gap) - 1e-15)
          << i << " " << j;
  }
}

}  // namespace

TEST(Placement, RandomNoOverlapsClearOfWallsReproducible) {
  PlacementRequest req;
  for (int i = 0; i < 400; ++i) req.radii.push_back(i % 2 ? 0.0036 : 0.0030);
  req.region.lo = Vec3(0, 0, 0);
  req.region.hi = Vec3(0.1, 0.1, 0.15);
  // A wall group: a tilted plane cutting through the region, placed by a pose.
  std::vector<WallGroup> walls(1);
  walls[0].shapes.push_back(std::make_shared<PlaneShape>(Vec3::Zero(), Vec3::UnitZ()));
  walls[0].initial_pose.translation = Vec3(0.05, 0.05, 0.03);
  walls[0].initial_pose.rotation = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  req.walls = &walls;
  req.seed = 77;
  const auto a = place_particles(req);
  expect_valid(a, req);
  const Vec3 n = walls[0].initial_pose.rotation * Vec3::UnitZ();
  // Walls only forbid touching (the region decides on which side particles go).
  int behind = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = (a[i].position - walls[0].initial_pose.translation).dot(n);
    EXPECT_GE(std::abs(d), req.radii[i] - 1e-15);
    behind += d < 0;
  }
  EXPECT_GT(behind, 0);
  const auto b = place_particles(req);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position, b[i].position);
    EXPECT_EQ(a[i].orientation.coeffs(), b[i].orientation.coeffs());
  }
  req.seed = 78;
  const auto c = place_particles(req);
  EXPECT_NE(a[0].position, c[0].position);
}

TEST(Placement, LatticeFillsThePilingBox) {
  PlacementRequest req;
  req.radii.assign(4000, 0.0036);
  req.region.lo = Vec3(0, 0, 0);
  req.region.hi = Vec3(0.22, 0.048, 0.2);
  req.method = PlacementMethod::Lattice;
  req.seed = 5;
  const auto p = place_particles(req);
  ASSERT_EQ(p.size(), 4000u);
  // Overlap check through a coarse sort (O(N^2) is fine too but slower).
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (std::abs(p[i].position.x() - p[j].position.x()) < 0.0072)
        ASSERT_GE((p[i].position - p[j].position).norm(), 0.0072 - 1e-15);
  for (const auto& q : p) {
    EXPECT_TRUE(((q.position.array() - 0.0036) >= -1e-15).all());
    EXPECT_TRUE(((q.position.array() + 0.0036) <= req.region.hi.array() + 1e-15).all());
  }
}

// Bodies already there (a listed particle, an earlier factory's): both methods keep clear of
// them as of each other, here a large ball in the middle of the region and a row of small ones.
TEST(Placement, BothMethodsKeepClearOfTheOccupiedSpheres) {
  for (const PlacementMethod method : {PlacementMethod::Random, PlacementMethod::Lattice}) {
    PlacementRequest req;
    req.radii.assign(150, 0.003);
    req.region.lo = Vec3(0, 0, 0);
    req.region.hi = Vec3(0.06, 0.06, 0.06);
    req.method = method;
    req.gap = 0.05;
    req.occupied_centres = {Vec3(0.03, 0.03, 0.03), Vec3(0.061, 0.01, 0.01)};  // the second just outside
    req.occupied_radii = {0.012, 0.004};
    for (int k = 0; k < 6; ++k) {
      req.occupied_centres.push_back(Vec3(0.005 + 0.01 * k, 0.005, 0.055));
      req.occupied_radii.push_back(0.002);
    }
    const auto p = place_particles(req);
    expect_valid(p, req);
    double closest = 1e9;
    for (const auto& q : p)
      for (std::size_t j = 0; j < req.occupied_centres.size(); ++j) {
        const double need = (0.003 + req.occupied_radii[j]) * (1 + req.gap);
        const double d = (q.position - req.occupied_centres[j]).norm();
        ASSERT_GE(d, need - 1e-15) << (method == PlacementMethod::Random ? "random" : "lattice") << " body " << j;
        closest = std::min(closest, d - need);
      }
    // The region is full enough that some particles lie close to the occupied ones: the check
    // above is not passed by particles that all happen to be far away.
    EXPECT_LT(closest, 0.003) << (method == PlacementMethod::Random ? "random" : "lattice");
  }
  PlacementRequest bad;
  bad.radii = {0.001};
  bad.region.hi = Vec3(0.01, 0.01, 0.01);
  bad.occupied_centres = {Vec3::Zero()};
  EXPECT_THROW(place_particles(bad), Error);  // a centre without a radius
}

TEST(Placement, TooSmallRegionFailsQuicklyWithError) {
  PlacementRequest req;
  req.radii.assign(500, 0.004);
  req.region.lo = Vec3(0, 0, 0);
  req.region.hi = Vec3(0.05, 0.05, 0.05);  // the spheres would fill 107 % of it
  req.what = "charging box particles";
  const auto t0 = std::chrono::steady_clock::now();
  try {
    place_particles(req);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("charging box particles"), std::string::npos);
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
  req.method = PlacementMethod::Lattice;
  EXPECT_THROW(place_particles(req), Error);
  req.radii = {0.03};
  EXPECT_THROW(place_particles(req), Error);  // one particle bigger than the region
  req.radii = {-1.0};
  EXPECT_THROW(place_particles(req), Error);
}

// Uniform rotations (Haar measure on SO(3)): E[R] = 0, the rotation angle has density
// (1 - cos t)/pi so E[cos t] = -1/2 (variance 1/4), and a rotated axis is uniform on the
// sphere, so its z component is uniform on [-1, 1].
TEST(Placement, OrientationsAreUniform) {
  std::mt19937_64 rng(2024);
  const int n = 40000;
  Mat3 mean = Mat3::Zero();
  double mean_cos = 0;
  std::vector<int> bins(10, 0);
  for (int i = 0; i < n; ++i) {
    const Quat q = random_orientation(rng);
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    const Mat3 R = q.toRotationMatrix();
    mean += R;
    mean_cos += 0.5 * (R.trace() - 1);
    const double z = (R * Vec3::UnitX()).z();
    bins[std::min(9, static_cast<int>((z + 1) / 0.2))]++;
  }
  mean /= n;
  mean_cos /= n;
  // Each entry of R has variance 1/3.
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), 4.0 * std::sqrt(1.0 / 3.0 / n));
  EXPECT_NEAR(mean_cos, -0.5, 4.0 * 0.5 / std::sqrt(n));
  double chi2 = 0;
  for (int b : bins) chi2 += (b - n / 10.0) * (b - n / 10.0) / (n / 10.0);
  EXPECT_LT(chi2, 27.9);  // 9 degrees of freedom, p = 0.001
}

TEST(ZoneCount, FirstContainingBoxCounts) {
  std::vector<NamedBox> zones;
  for (int z = 0; z < 4; ++z) {
    NamedBox b;
    b.name = "zone " + std::to_string(z + 1);
    b.box.lo = Vec3(0.1 * z, -0.05, -0.2);
    b.box.hi = Vec3(0.1 * (z + 1), 0.05, -0.01);
    zones.push_back(b);
  }
  const std::vector<Vec3> pts = {{0.05, 0, -0.1}, {0.1, 0, -0.1},  // on the 1|2 boundary: zone 1
                                 {0.25, 0.01, -0.05}, {0.39, 0, -0.15}, {0.2, 0, 0.1}, {0.45, 0, -0.1}};
  const BoxCounts c = count_in_boxes(pts, zones);
  EXPECT_EQ(c.counts, (std::vector<std::size_t>{2, 0, 1, 1}));
  EXPECT_EQ(c.outside, 2u);
  // A tilted frame: the point is inside only after moving into the box frame.
  NamedBox tilted;
  tilted.box.lo = Vec3(0, 0, 0);
  tilted.box.hi = Vec3(1, 1, 1);
  tilted.frame.rotation = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  const BoxCounts t = count_in_boxes({Vec3(-0.5, 0.5, 0.5), Vec3(0.5, 0.5, 0.5)}, {tilted});
  EXPECT_EQ(t.counts[0], 1u);
  EXPECT_EQ(t.outside, 1u);
}

// A region that a wall passes through places particles on both sides of it (outside the
// container too): walls_cutting_region names such walls, and not the walls that only bound it.
TEST(RegionWalls, PlanesBoxFacesAndMeshesThatCutTheRegionAreNamed) {
  auto group = [](const std::string& name, std::shared_ptr<const WallShape> s, const Pose& pose = Pose{}) {
    WallGroup g;
    g.name = name;
    g.shapes.push_back(std::move(s));
    g.initial_pose = pose;
    return g;
  };
  // An open-top box x, y in [0, 0.1], z in [0, 0.2], and a floor plane at z = 0.
  const std::vector<WallGroup> walls{
      group("box", std::make_shared<BoxShape>(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.2),
                                              BoxShape::XMin | BoxShape::XMax | BoxShape::YMin | BoxShape::YMax)),
      group("floor", std::make_shared<PlaneShape>(Vec3::Zero(), Vec3::UnitZ()))};
  auto cut = [&](const Vec3& lo, const Vec3& hi) { return walls_cutting_region(Aabb{lo, hi}, walls); };
  // Inside, touching the floor and a side wall, or reaching out of the open top: nothing.
  EXPECT_TRUE(cut({0.01, 0.01, 0.0}, {0.1, 0.09, 0.15}).empty());
  EXPECT_TRUE(cut({0.01, 0.01, 0.05}, {0.09, 0.09, 0.5}).empty());
  // Through the x+ face.
  auto w = cut({0.05, 0.01, 0.05}, {0.15, 0.09, 0.1});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("x+ face of box 'box'"), std::string::npos) << w[0];
  // Through the floor plane, and wholly behind it.
  w = cut({0.01, 0.01, -0.02}, {0.09, 0.09, 0.05});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("plane 'floor'"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("cuts through"), std::string::npos) << w[0];
  w = cut({0.01, 0.01, -0.05}, {0.09, 0.09, -0.02});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("behind plane 'floor'"), std::string::npos) << w[0];
  // Two faces at once (a corner sticking out), each named once.
  EXPECT_EQ(cut({-0.05, -0.05, 0.05}, {0.05, 0.05, 0.1}).size(), 2u);

  // A posed rectangle (a gate turned 90 deg about x, so it is vertical in the world) through it.
  Pose turned;
  turned.rotation = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitX()));
  turned.translation = Vec3(0.05, 0.05, 0.1);
  const std::vector<WallGroup> gate{group(
      "gate", std::make_shared<RectangleShape>(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.02, 0.02, true), turned)};
  w = walls_cutting_region(Aabb{Vec3(0.0, 0.0, 0.0), Vec3(0.1, 0.1, 0.2)}, gate);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("wall 'gate'"), std::string::npos) << w[0];
  // Beside it (the turned gate spans y 0.05 only, z 0.08 .. 0.12): nothing.
  EXPECT_TRUE(walls_cutting_region(Aabb{Vec3(0.0, 0.06, 0.0), Vec3(0.1, 0.1, 0.2)}, gate).empty());
}
