// Ellipsoid particles against mesh, box and rectangle walls: the shared-edge rule with the
// exact ellipsoid-triangle contact.
#include "soydem/ellipsoid.hpp"
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace soydem;

namespace {
SurfaceMesh jittered_square(int n, double h, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  SurfaceMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = i * h, y = j * h;
      if (i > 0 && i < n && j > 0 && j < n) x += u(rng) * h, y += u(rng) * h;
      m.vertices.emplace_back(x, y, 0);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  return m;
}
}  // namespace

// On a flat but irregular triangulation an ellipsoid feels exactly the plane, everywhere.
TEST(EllipsoidWalls, FlatMeshEqualsPlane) {
  const MeshShape mesh(jittered_square(6, 0.004, 3), "flat");
  const Vec3 axes(0.0041, 0.0034, 0.0028);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.006, 0.018), ang(-kPi, kPi);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const Mat3 R = (Eigen::AngleAxisd(ang(rng), Vec3::UnitZ()) *
                    Eigen::AngleAxisd(0.5 * ang(rng), Vec3(1, 1, 0).normalized()))
                       .toRotationMatrix();
    Ellipsoid e;
    e.rotation = R;
    e.semi_axes = axes;
    e.center = Vec3(u(rng), u(rng), 0);
    // Lower it so that it penetrates the plane by 0.1 mm.
    const double support = std::sqrt(Vec3::UnitZ().dot(e.covariance() * Vec3::UnitZ()));
    e.center.z() = support - 1e-4;
    const EllipsoidContact ref = ellipsoid_plane_contact(e, Vec3::Zero(), Vec3::UnitZ());
    std::vector<WallContact> out;
    mesh.ellipsoid_contacts(e.center, R, axes, 0, out);
    ASSERT_EQ(out.size(), 1u) << "sample " << i;
    EXPECT_NEAR(out[0].overlap, ref.overlap, 1e-10);
    EXPECT_NEAR(out[0].overlap, 1e-4, 1e-10);
    EXPECT_NEAR((out[0].normal - Vec3::UnitZ()).norm(), 0, 1e-8);
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

TEST(EllipsoidWalls, BoxCornerAndRectangle) {
  const BoxShape box(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.1));
  const Vec3 axes(0.004, 0.003, 0.002);
  // Axis-aligned ellipsoid in the corner, overlapping each wall by 0.5 mm.
  const Vec3 c(0.0035, 0.0025, 0.0015);
  std::vector<WallContact> out;
  box.ellipsoid_contacts(c, Mat3::Identity(), axes, 0, out);
  ASSERT_EQ(out.size(), 3u);
  Vec3 sum = Vec3::Zero();
  for (const auto& wc : out) sum += wc.overlap * wc.normal;
  EXPECT_NEAR((sum - Vec3(0.0005, 0.0005, 0.0005)).norm(), 0, 1e-10);
  // Middle of the floor: one contact only, although the floor is two triangles.
  out.clear();
  box.ellipsoid_contacts(Vec3(0.05, 0.05, 0.0019), Mat3::Identity(), axes, 0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, 1e-4, 1e-10);
  // A rectangle's rounded edge: an ellipsoid beyond its end touches the edge line.
  const RectangleShape plate(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.05, 0.05, true);
  out.clear();
  plate.ellipsoid_contacts(Vec3(0.05 + 0.0035, 0, 0), Mat3::Identity(), axes, 0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, 0.0005, 1e-10);
  EXPECT_NEAR((out[0].normal - Vec3::UnitX()).norm(), 0, 1e-8);
}

// The mesh keeps each triangle's face and computes the ellipsoid's covariance once per query:
// what it reports must be, to the bit, what the public triangle query answers for that triangle.
// A bumpy triangulation, so that neighbouring faces differ, and ellipsoids near it at any angle.
TEST(EllipsoidWalls, MeshAnswersExactlyAsItsTrianglesDo) {
  SurfaceMesh m = jittered_square(5, 0.004, 11);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> bump(-0.0008, 0.0008);
  for (auto& v : m.vertices) v.z() += bump(rng);
  const MeshShape mesh(m, "bumpy");
  const Vec3 axes(0.0041, 0.0034, 0.0028);
  std::uniform_real_distribution<double> u(0.002, 0.018), h(-0.002, 0.003), ang(-kPi, kPi);
  int reported = 0, faces = 0;
  for (int i = 0; i < 400; ++i) {
    const Mat3 R = (Eigen::AngleAxisd(ang(rng), Vec3::UnitZ()) *
                    Eigen::AngleAxisd(0.5 * ang(rng), Vec3(1, 0.3, 0).normalized()))
                       .toRotationMatrix();
    Ellipsoid e;
    e.rotation = R;
    e.semi_axes = axes;
    e.center = Vec3(u(rng), u(rng), 0.0028 + h(rng));
    const double margin = i % 2 ? 0.0 : 0.0005;
    std::vector<WallContact> out;
    mesh.ellipsoid_contacts(e.center, R, axes, margin, out);
    for (const WallContact& wc : out) {
      const auto& t = m.triangles[wc.feature / 8];
      const EllipsoidContact ref =
          ellipsoid_triangle_contact(e, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], margin);
      ASSERT_EQ(wc.feature % 8, ref.feature) << "sample " << i;
      EXPECT_EQ(wc.overlap, ref.overlap) << "sample " << i;
      EXPECT_EQ(wc.point, ref.point) << "sample " << i;
      EXPECT_EQ(wc.normal, ref.normal) << "sample " << i;
      ++reported;
    }
    // Faces are never shared: every triangle whose answer is its face within the margin is reported.
    for (std::size_t tri = 0; tri < m.triangles.size(); ++tri) {
      const auto& t = m.triangles[tri];
      const EllipsoidContact ref =
          ellipsoid_triangle_contact(e, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], margin);
      if (ref.feature != 0 || !(ref.overlap > -margin)) continue;
      ++faces;
      const bool found = std::any_of(out.begin(), out.end(), [&](const WallContact& wc) {
        return wc.feature == static_cast<std::uint32_t>(tri) * 8u;
      });
      EXPECT_TRUE(found) << "sample " << i << ", triangle " << tri;
    }
  }
  EXPECT_GT(reported, 250);
  EXPECT_GT(faces, 150);
}

// BoxShape answers a seed inside it from its walls' planes when every deepest point lies on its
// wall, and from its triangle mesh otherwise: either way what the mesh of its walls answers
// (face ids mapped to the walls'), for seeds at any angle near faces, edges, corners and the
// rim of an open top, inside and outside.
TEST(EllipsoidWalls, BoxAnswersAsTheMeshOfItsWalls) {
  const Vec3 axes(0.0038, 0.0034, 0.0028);
  int faces_only = 0, checked = 0;
  for (unsigned faces : {unsigned{BoxShape::All}, unsigned{BoxShape::All & ~BoxShape::ZMax}}) {
    const BoxShape box(Vec3(0, 0, 0), Vec3(0.03, 0.02, 0.025), faces);
    const MeshShape mesh(box.surface(0), "box walls");
    std::vector<int> wall_of_triangle;
    for (int w = 0; w < 6; ++w)
      if (faces & (1u << w)) wall_of_triangle.insert(wall_of_triangle.end(), {w, w});
    std::mt19937_64 rng(faces);
    std::uniform_real_distribution<double> u(-0.004, 0.034), ang(-kPi, kPi);
    for (int i = 0; i < 3000; ++i) {
      const Mat3 R = (Eigen::AngleAxisd(ang(rng), Vec3::UnitZ()) *
                      Eigen::AngleAxisd(0.5 * ang(rng), Vec3(1, 0.4, 0.2).normalized()))
                         .toRotationMatrix();
      const Vec3 c(u(rng), u(rng) * 0.7, u(rng) * 0.8);
      const double margin = i % 3 == 0 ? 0.0005 : 0.0;
      std::vector<WallContact> got, want;
      box.ellipsoid_contacts(c, R, axes, margin, got);
      mesh.ellipsoid_contacts(c, R, axes, margin, want);
      for (WallContact& wc : want) {
        const std::uint32_t tri = wc.feature / 8;
        wc.feature = wc.feature % 8 == 0 ? 16u * static_cast<std::uint32_t>(wall_of_triangle[tri])
                                         : BoxShape::kMeshFeatures + wc.feature;
      }
      // A deepest point on a face's diagonal: the mesh reports it from both triangles.
      for (std::size_t q = 1; q < want.size(); ++q)
        for (std::size_t r = 0; r < q; ++r)
          if (want[r].feature == want[q].feature) {
            want.erase(want.begin() + static_cast<std::ptrdiff_t>(q--));
            break;
          }
      ASSERT_EQ(got.size(), want.size()) << "sample " << i << " faces " << faces;
      bool all_faces = !got.empty();
      for (const WallContact& w : want) {
        const auto it = std::find_if(got.begin(), got.end(), [&](const WallContact& g) { return g.feature == w.feature; });
        ASSERT_NE(it, got.end()) << "sample " << i << ", feature " << w.feature;
        EXPECT_NEAR(it->overlap, w.overlap, 1e-12) << "sample " << i;
        EXPECT_NEAR((it->point - w.point).norm(), 0.0, 1e-12) << "sample " << i;
        EXPECT_NEAR((it->normal - w.normal).norm(), 0.0, 1e-12) << "sample " << i;
        all_faces = all_faces && w.feature < BoxShape::kMeshFeatures;
        ++checked;
      }
      faces_only += all_faces;
    }
  }
  EXPECT_GT(checked, 1500);
  EXPECT_GT(faces_only, 800);
}
