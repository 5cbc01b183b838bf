// Triangle-mesh walls: exact sphere-triangle contact, no double force on shared edges and
// vertices, and a uniform grid so that a query touches only nearby triangles.
#include "soydem/shapes_wall.hpp"

#include "soydem/ellipsoid.hpp"

#include "geometry/ellipsoid_internal.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace soydem {

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                        const Vec3& c) {
  // Voronoi-region walk of Ericson (2005), §5.1.5: vertex, edge and face regions in turn.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {a, TriangleRegion::VertexA};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {b, TriangleRegion::VertexB};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {a + (d1 / (d1 - d3)) * ab, TriangleRegion::EdgeAB};
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {c, TriangleRegion::VertexC};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {a + (d2 / (d2 - d6)) * ac, TriangleRegion::EdgeCA};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), TriangleRegion::EdgeBC};
  const double denom = 1.0 / (va + vb + vc);
  return {a + ab * (vb * denom) + ac * (vc * denom), TriangleRegion::Face};
}

MeshShape::MeshShape(SurfaceMesh mesh, std::string name)
    : mesh_(std::move(mesh)), name_(std::move(name)) {
  if (mesh_.triangles.empty()) throw Error(fmt::format("mesh '{}': has no triangles", name_));
  const int nv = static_cast<int>(mesh_.vertices.size());
  for (const auto& v : mesh_.vertices) {
    if (!v.allFinite()) throw Error(fmt::format("mesh '{}': a vertex is not finite", name_));
    bounds_.extend(v);
  }
  face_normals_.reserve(mesh_.triangles.size());
  for (std::size_t i = 0; i < mesh_.triangles.size(); ++i) {
    const auto& t = mesh_.triangles[i];
    for (int k : t)
      if (k < 0 || k >= nv)
        throw Error(fmt::format("mesh '{}': triangle {} refers to vertex {} (has {})", name_, i, k,
                                nv));
    const Vec3 n = (mesh_.vertices[t[1]] - mesh_.vertices[t[0]])
                       .cross(mesh_.vertices[t[2]] - mesh_.vertices[t[0]]);
    if (!(n.norm() > 0) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      throw Error(fmt::format("mesh '{}': triangle {} is degenerate (zero area)", name_, i));
    face_normals_.push_back(n.normalized());
    const detail::TriangleFace f =
        detail::triangle_face(mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
    ellipsoid_faces_.push_back(f.has_face ? f.unit_normal : Vec3::Zero());
  }
  build_topology();
  build_grid();
}

MeshShape MeshShape::from_stl(const std::string& path, const StlReadOptions& options) {
  StlMesh m = read_stl(path, options);
  return MeshShape(std::move(m.mesh), path);
}

void MeshShape::build_topology() {
  const std::size_t nt = mesh_.triangles.size();
  vertex_triangles_.assign(mesh_.vertices.size(), {});
  tri_edges_.assign(nt, {-1, -1, -1});
  std::map<std::pair<int, int>, int> edge_ids;
  for (std::size_t i = 0; i < nt; ++i) {
    const auto& t = mesh_.triangles[i];
    for (int k = 0; k < 3; ++k) {
      vertex_triangles_[t[k]].push_back(static_cast<int>(i));
      const int a = t[k], b = t[(k + 1) % 3];
      const auto key = std::minmax(a, b);
      auto [it, inserted] = edge_ids.emplace(key, static_cast<int>(edge_triangles_.size()));
      if (inserted) edge_triangles_.emplace_back();
      edge_triangles_[it->second].push_back(static_cast<int>(i));
      tri_edges_[i][k] = it->second;
    }
  }
}

void MeshShape::build_grid() {
  const std::size_t nt = mesh_.triangles.size();
  const Vec3 size = bounds_.hi - bounds_.lo;
  double mean_extent = 0;
  for (const auto& t : mesh_.triangles) {
    Aabb b;
    for (int k : t) b.extend(mesh_.vertices[k]);
    mean_extent += (b.hi - b.lo).maxCoeff();
  }
  mean_extent /= static_cast<double>(nt);
  // Cells about one triangle across; capped so the grid stays a few cells per triangle.
  cell_ = std::max(mean_extent, 1e-9 * std::max(size.maxCoeff(), 1e-300));
  auto cells_for = [&](double h) {
    double total = 1;
    for (int a = 0; a < 3; ++a) total *= std::max(1.0, std::ceil(size[a] / h));
    return total;
  };
  const double cap = std::max(64.0, 8.0 * static_cast<double>(nt));
  while (cells_for(cell_) > cap) cell_ *= 1.25;
  for (int a = 0; a < 3; ++a)
    dims_[a] = static_cast<int>(std::max(1.0, std::ceil(size[a] / cell_)));
  grid_origin_ = bounds_.lo;

  const std::size_t ncell = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  std::vector<int> count(ncell + 1, 0);
  auto cell_range = [&](const Aabb& b, std::array<int, 3>& lo, std::array<int, 3>& hi) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::clamp(static_cast<int>(std::floor((b.lo[a] - grid_origin_[a]) / cell_)), 0,
                         dims_[a] - 1);
      hi[a] = std::clamp(static_cast<int>(std::floor((b.hi[a] - grid_origin_[a]) / cell_)), 0,
                         dims_[a] - 1);
    }
  };
  auto for_cells = [&](const std::array<int, 3>& lo, const std::array<int, 3>& hi, auto&& f) {
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          f((static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x);
  };
  std::vector<std::array<int, 3>> los(nt), his(nt);
  for (std::size_t i = 0; i < nt; ++i) {
    Aabb b;
    for (int k : mesh_.triangles[i]) b.extend(mesh_.vertices[k]);
    cell_range(b, los[i], his[i]);
    for_cells(los[i], his[i], [&](std::size_t c) { ++count[c + 1]; });
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  cell_start_ = count;
  cell_items_.assign(static_cast<std::size_t>(cell_start_[ncell]), 0);
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < nt; ++i)
    for_cells(los[i], his[i], [&](std::size_t c) { cell_items_[fill[c]++] = static_cast<int>(i); });
}

std::vector<int> MeshShape::candidate_triangles(const Aabb& box) const {
  std::vector<int> out;
  gather_candidates(box, out);
  return out;
}

void MeshShape::gather_candidates(const Aabb& box, std::vector<int>& out) const {
  out.clear();
  if (!box.overlaps(bounds_)) return;
  std::array<int, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::clamp(static_cast<int>(std::floor((box.lo[a] - grid_origin_[a]) / cell_)), 0,
                       dims_[a] - 1);
    hi[a] = std::clamp(static_cast<int>(std::floor((box.hi[a] - grid_origin_[a]) / cell_)), 0,
                       dims_[a] - 1);
  }
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const std::size_t c = (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x;
        out.insert(out.end(), cell_items_.begin() + cell_start_[c],
                   cell_items_.begin() + cell_start_[c + 1]);
      }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

TrianglePoint MeshShape::closest(int tri, const Vec3& p) const {
  const auto& t = mesh_.triangles[tri];
  return closest_point_on_triangle(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]],
                                   mesh_.vertices[t[2]]);
}

void MeshShape::sphere_contacts(const Vec3& c, double r, double margin,
                                std::vector<WallContact>& out) const {
  const double reach = r + margin;  // overlap > -margin  <=>  distance < r + margin
  if (!(reach > 0)) return;
  Aabb box;
  box.extend(c);
  box.inflate(reach);
  // One buffer per thread: the engine queries from OpenMP threads, and allocating per query
  // would dominate the cost.
  thread_local std::vector<int> cand;
  gather_candidates(box, cand);
  // Two points closer than this are "the same point" (shared edges computed from either
  // triangle differ only by rounding).
  const double tol = 1e-9 * (r + (bounds_.hi - bounds_.lo).norm());
  for (int tri : cand) {
    const TrianglePoint tp = closest(tri, c);
    const Vec3 d = c - tp.point;
    const double dist = d.norm();
    if (!(dist < reach)) continue;
    const auto& t = mesh_.triangles[tri];
    const Vec3* v[3] = {&mesh_.vertices[t[0]], &mesh_.vertices[t[1]], &mesh_.vertices[t[2]]};
    // Classify the point geometrically (not by the walk's branch), so that both triangles
    // sharing an edge agree whether a point lies on it.
    int vertex = -1, edge = -1;
    for (int k = 0; k < 3 && vertex < 0; ++k)
      if ((tp.point - *v[k]).norm() <= tol) vertex = k;
    if (vertex < 0) {
      for (int k = 0; k < 3 && edge < 0; ++k) {
        const Vec3 e = *v[(k + 1) % 3] - *v[k];
        if ((tp.point - *v[k]).cross(e).norm() <= tol * e.norm()) edge = k;
      }
    }
    std::uint32_t feature = static_cast<std::uint32_t>(tri) * 8u;
    if (vertex >= 0 || edge >= 0) {
      const std::vector<int>& around =
          vertex >= 0 ? vertex_triangles_[t[vertex]] : edge_triangles_[tri_edges_[tri][edge]];
      // Kept only if it is the closest point of every triangle sharing the feature, i.e. a
      // local minimum of the distance over the mesh there; reported by the lowest index.
      bool keep = true;
      for (int other : around) {
        if (other == tri) continue;
        if ((closest(other, c).point - tp.point).norm() > tol) {
          keep = false;
          break;
        }
      }
      if (!keep) continue;
      const int owner = *std::min_element(around.begin(), around.end());
      if (owner != tri) continue;
      if (vertex >= 0) {
        feature += 4u + static_cast<std::uint32_t>(vertex);
      } else {
        feature += 1u + static_cast<std::uint32_t>(edge);
      }
    }
    WallContact wc;
    wc.point = tp.point;
    wc.overlap = r - dist;
    if (dist > 1e-14 * (r + 1)) {
      wc.normal = d / dist;
    } else {
      wc.normal = face_normals_[tri];
    }
    wc.feature = feature;
    out.push_back(wc);
  }
}

void MeshShape::ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes,
                                   double margin, std::vector<WallContact>& out) const {
  if (!(semi_axes.array() > 0).all() || !semi_axes.allFinite() || !c.allFinite())
    throw Error(fmt::format("mesh '{}': ellipsoid with invalid semi-axes or centre", name_));
  const double reach = semi_axes.maxCoeff() + margin;
  if (!(reach > 0)) return;
  Aabb box;
  box.extend(c);
  box.inflate(reach);
  thread_local std::vector<int> cand;
  gather_candidates(box, cand);
  Ellipsoid e;
  e.center = c;
  e.rotation = R;
  e.semi_axes = semi_axes;
  // Once for every triangle, and each triangle's face from the constructor (the query's answer
  // is the same; it built both anew for each triangle, a fifth of an ellipsoid piling run).
  const Mat3 covariance = e.covariance();
  auto contact_with = [&](int tri) {
    const auto& t = mesh_.triangles[tri];
    const Vec3 v[3] = {mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]};
    detail::TriangleFace face;
    face.unit_normal = ellipsoid_faces_[tri];
    face.has_face = face.unit_normal != Vec3::Zero();
    return detail::ellipsoid_triangle_contact(e, covariance, v, face, margin);
  };
  // The ellipsoid's contact points come from an iterative search: "the same point" is
  // looser than for spheres but far below any feature size.
  const double tol = 1e-7 * (semi_axes.maxCoeff() + (bounds_.hi - bounds_.lo).norm());
  for (int tri : cand) {
    const EllipsoidContact ec = contact_with(tri);
    if (!(ec.overlap > -margin)) continue;
    const auto& t = mesh_.triangles[tri];
    int vertex = -1, edge = -1;
    for (int k = 0; k < 3 && vertex < 0; ++k)
      if ((ec.point - mesh_.vertices[t[k]]).norm() <= tol) vertex = k;
    if (vertex < 0)
      for (int k = 0; k < 3 && edge < 0; ++k) {
        const Vec3 a = mesh_.vertices[t[k]], ed = mesh_.vertices[t[(k + 1) % 3]] - a;
        if ((ec.point - a).cross(ed).norm() <= tol * ed.norm()) edge = k;
      }
    std::uint32_t feature = static_cast<std::uint32_t>(tri) * 8u;
    if (vertex >= 0 || edge >= 0) {
      const std::vector<int>& around =
          vertex >= 0 ? vertex_triangles_[t[vertex]] : edge_triangles_[tri_edges_[tri][edge]];
      const int owner = *std::min_element(around.begin(), around.end());
      if (owner != tri) continue;  // cheap test first: only the owner may report it
      bool keep = true;
      for (int other : around) {
        if (other == tri) continue;
        if ((contact_with(other).point - ec.point).norm() > tol) {
          keep = false;
          break;
        }
      }
      if (!keep) continue;
      feature += vertex >= 0 ? 4u + static_cast<std::uint32_t>(vertex)
                             : 1u + static_cast<std::uint32_t>(edge);
    }
    out.push_back({ec.point, ec.normal, ec.overlap, feature});
  }
}

std::string MeshShape::describe() const {
  return fmt::format("triangle mesh '{}' ({} triangles)", name_, mesh_.triangles.size());
}

SurfaceMesh MeshShape::surface(double) const { return mesh_; }

}  // namespace soydem
