// Built-in wall primitives: finite rectangles, boxes (made of rectangles) and cylinders.
#include "soydem/shapes_wall.hpp"

#include "soydem/ellipsoid.hpp"

#include "geometry/ellipsoid_internal.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace soydem {

namespace {

using detail::RectGeometry;

void rect_contacts(const RectGeometry& g, const Vec3& c, double r, double margin,
                   std::uint32_t feature_base, std::vector<WallContact>& out) {
  const Vec3 rel = c - g.center;
  const double su = rel.dot(g.u), sv = rel.dot(g.v), sn = rel.dot(g.n);
  if (std::abs(sn) >= r + margin) return;
  const int side_u = su < -g.hu ? 0 : (su > g.hu ? 1 : -1);
  const int side_v = sv < -g.hv ? 0 : (sv > g.hv ? 1 : -1);
  if (side_u >= 0 && !(g.edges & (1u << side_u))) return;
  if (side_v >= 0 && !(g.edges & (1u << (2 + side_v)))) return;
  WallContact wc;
  wc.point = g.center + std::clamp(su, -g.hu, g.hu) * g.u + std::clamp(sv, -g.hv, g.hv) * g.v;
  if (side_u < 0 && side_v < 0) {
    if (g.two_sided && sn < 0) {
      wc.normal = -g.n;
      wc.overlap = r + sn;
      wc.feature = feature_base + 1;
    } else {
      if (sn < -r) return;  // one-sided: behind by more than r is the other side
      wc.normal = g.n;
      wc.overlap = r - sn;
      wc.feature = feature_base;
    }
  } else {
    if (!g.two_sided && sn < 0) return;
    const Vec3 d = c - wc.point;
    const double dist = d.norm();
    wc.normal = dist > 0 ? Vec3(d / dist) : g.n;
    wc.overlap = r - dist;
    if (side_u >= 0 && side_v >= 0)
      wc.feature = feature_base + 6 + side_u + 2 * side_v;
    else
      wc.feature = feature_base + 2 + (side_u >= 0 ? side_u : 2 + side_v);
  }
  if (wc.overlap > -margin) out.push_back(wc);
}

void rect_surface(const RectGeometry& g, SurfaceMesh& m) {
  const int base = static_cast<int>(m.vertices.size());
  m.vertices.push_back(g.center - g.hu * g.u - g.hv * g.v);
  m.vertices.push_back(g.center + g.hu * g.u - g.hv * g.v);
  m.vertices.push_back(g.center + g.hu * g.u + g.hv * g.v);
  m.vertices.push_back(g.center - g.hu * g.u + g.hv * g.v);
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
}

void require_positive(double v, const char* what, const std::string& shape) {
  if (!(v > 0) || !std::isfinite(v))
    throw Error(fmt::format("{}: {} must be positive and finite (got {})", shape, what, v));
}

}  // namespace

// ------------------------------------------------------------------- rectangle

RectangleShape::RectangleShape(const Vec3& center, const Vec3& u, const Vec3& v, double half_u,
                               double half_v, bool two_sided)
    : center_(center), half_u_(half_u), half_v_(half_v), two_sided_(two_sided) {
  require_positive(half_u, "half_u", "rectangle");
  require_positive(half_v, "half_v", "rectangle");
  if (!center.allFinite()) throw Error("rectangle: the centre must be finite");
  if (!(u.norm() > 0) || !u.allFinite()) throw Error("rectangle: axis u must be non-zero");
  u_ = u.normalized();
  const Vec3 v_perp = v - v.dot(u_) * u_;
  if (!(v_perp.norm() > 1e-12 * v.norm()) || !v.allFinite())
    throw Error("rectangle: axis v must be non-zero and not parallel to u");
  v_ = v_perp.normalized();
  n_ = u_.cross(v_);
  geom_ = {center_, u_, v_, n_, half_u_, half_v_, two_sided_, 15u};
  mesh_ = std::make_shared<MeshShape>(surface(0), "rectangle");
}

void RectangleShape::ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes,
                                        double margin, std::vector<WallContact>& out) const {
  mesh_->ellipsoid_contacts(c, R, semi_axes, margin, out);
}

void RectangleShape::sphere_contacts(const Vec3& c, double r, double margin,
                                     std::vector<WallContact>& out) const {
  rect_contacts(geom_, c, r, margin, 0, out);
}

Aabb RectangleShape::bounds() const {
  Aabb b;
  for (int i : {-1, 1})
    for (int j : {-1, 1}) b.extend(center_ + i * half_u_ * u_ + j * half_v_ * v_);
  return b;
}

std::string RectangleShape::describe() const {
  return fmt::format("{} rectangle {:g} x {:g} m centred at ({:g}, {:g}, {:g}), normal ({:g}, {:g}, {:g})",
                     two_sided_ ? "two-sided" : "one-sided", 2 * half_u_, 2 * half_v_, center_.x(),
                     center_.y(), center_.z(), n_.x(), n_.y(), n_.z());
}

SurfaceMesh RectangleShape::surface(double) const {
  SurfaceMesh m;
  rect_surface(geom_, m);
  return m;
}

// ------------------------------------------------------------------- box

namespace {

// Wall w of the box as a rectangle with its normal pointing inside. Edge bits follow the
// rectangle's (u-, u+, v-, v+); an edge exists only where the neighbouring wall is missing.
RectGeometry box_wall(const Vec3& lo, const Vec3& hi, int w, unsigned faces) {
  const int axis = w / 2;
  const bool upper = w % 2 == 1;
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  RectGeometry g;
  g.center = 0.5 * (lo + hi);
  g.center[axis] = upper ? hi[axis] : lo[axis];
  g.u = Vec3::Unit(a1);
  g.v = Vec3::Unit(a2);
  g.n = Vec3::Unit(axis) * (upper ? -1.0 : 1.0);
  // Keep u x v = n: swap u and v for the upper wall.
  if (upper) std::swap(g.u, g.v);
  const int au = upper ? a2 : a1, av = upper ? a1 : a2;
  g.hu = 0.5 * (hi[au] - lo[au]);
  g.hv = 0.5 * (hi[av] - lo[av]);
  g.two_sided = true;
  g.edges = 0;
  auto missing = [&](int ax, int side) { return !(faces & (1u << (2 * ax + side))); };
  if (missing(au, 0)) g.edges |= 1u;
  if (missing(au, 1)) g.edges |= 2u;
  if (missing(av, 0)) g.edges |= 4u;
  if (missing(av, 1)) g.edges |= 8u;
  return g;
}

}  // namespace

BoxShape::BoxShape(const Vec3& lo, const Vec3& hi, unsigned faces)
    : lo_(lo), hi_(hi), faces_(faces & All) {
  if (!lo.allFinite() || !hi.allFinite() || !((hi - lo).array() > 0).all())
    throw Error(fmt::format("box: needs lo < hi in every axis (lo ({:g}, {:g}, {:g}), hi ({:g}, {:g}, {:g}))",
                            lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z()));
  if (faces_ == 0) throw Error("box: no walls selected");
  for (int w = 0; w < 6; ++w) {
    walls_[w] = box_wall(lo_, hi_, w, faces_);
    plane_[w] = w % 2 == 1 ? hi_[w / 2] : lo_[w / 2];
    if (faces_ & (1u << w)) wall_ids_[wall_count_++] = w;
  }
  mesh_ = std::make_shared<MeshShape>(surface(0), "box");
}

void BoxShape::ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes,
                                  double margin, std::vector<WallContact>& out) const {
  const double reach = semi_axes.maxCoeff() + margin;
  const bool inside = (c.array() > lo_.array()).all() && (c.array() < hi_.array()).all();
  if (inside && (c.array() > lo_.array() + reach).all() && (c.array() < hi_.array() - reach).all()) return;
  // A seed inside the box whose deepest point towards each wall it may reach lies on that wall's
  // rectangle touches the faces alone: the walls' shared edges are inner corners (concave), and a
  // face's diagonal and its rims, in its plane, overlap less than the face. Those face contacts
  // are taken here, each wall's plane once (the mesh queried both triangles of a face and solved
  // the diagonal between them: the bulk of a box's ellipsoid queries). Anything else (outside,
  // or a deepest point beyond a wall's edge: a corner, a rim) is the mesh's query.
  const std::size_t first = out.size();
  if (inside) {
    Ellipsoid e;
    e.center = c;
    e.rotation = R;
    e.semi_axes = semi_axes;
    const Mat3 covariance = e.covariance();
    bool faces_only = true;
    for (int k = 0; k < wall_count_ && faces_only; ++k) {
      const int w = wall_ids_[k];
      if (std::abs(c[w / 2] - plane_[w]) >= reach) continue;
      const detail::RectGeometry& g = walls_[w];
      const EllipsoidContact pc = detail::plane_contact(e, covariance, g.center, g.n);  // n points inside
      if (!(pc.overlap > -margin)) continue;
      const Vec3 rel = pc.point - g.center;
      faces_only = std::abs(rel.dot(g.u)) <= g.hu && std::abs(rel.dot(g.v)) <= g.hv;
      if (faces_only) out.push_back({pc.point, pc.normal, pc.overlap, static_cast<std::uint32_t>(16 * w)});
    }
    if (faces_only) return;
    out.resize(first);
  }
  // The mesh's face ids become the walls' (so that a contact keeps its history when the query
  // goes from one path to the other); its edges and vertices keep theirs, above the walls' range.
  mesh_->ellipsoid_contacts(c, R, semi_axes, margin, out);
  for (std::size_t q = first; q < out.size(); ++q) {
    const std::uint32_t tri = out[q].feature / 8, k = out[q].feature % 8;
    out[q].feature = k == 0 ? static_cast<std::uint32_t>(16 * wall_ids_[tri / 2]) : kMeshFeatures + out[q].feature;
  }
  // A deepest point on a face's diagonal is in both its triangles: one contact.
  for (std::size_t q = first + 1; q < out.size(); ++q)
    for (std::size_t r = first; r < q; ++r)
      if (out[r].feature == out[q].feature) {
        out.erase(out.begin() + static_cast<std::ptrdiff_t>(q--));
        break;
      }
}

void BoxShape::sphere_contacts(const Vec3& c, double r, double margin,
                               std::vector<WallContact>& out) const {
  // Farther than r + margin inside from every wall plane: no face or edge can be reached
  // (the common case, so answer it first).
  const double reach = r + margin;
  if ((c.array() > lo_.array() + reach).all() && (c.array() < hi_.array() - reach).all()) return;
  for (int k = 0; k < wall_count_; ++k) {
    const int w = wall_ids_[k];
    if (std::abs(c[w / 2] - plane_[w]) >= reach) continue;  // what rect_contacts would find first
    rect_contacts(walls_[w], c, r, margin, static_cast<std::uint32_t>(16 * w), out);
  }
}

Aabb BoxShape::bounds() const {
  Aabb b;
  b.extend(lo_);
  b.extend(hi_);
  return b;
}

std::string BoxShape::describe() const {
  return fmt::format("box [{:g}, {:g}] x [{:g}, {:g}] x [{:g}, {:g}] m (walls mask {})", lo_.x(),
                     hi_.x(), lo_.y(), hi_.y(), lo_.z(), hi_.z(), faces_);
}

SurfaceMesh BoxShape::surface(double) const {
  SurfaceMesh m;
  for (int k = 0; k < wall_count_; ++k) rect_surface(walls_[wall_ids_[k]], m);
  return m;
}

// ------------------------------------------------------------------- cylinder

CylinderShape::CylinderShape(double radius, double z0, double z1, bool bottom, bool top)
    : radius_(radius), z0_(z0), z1_(z1), bottom_(bottom), top_(top) {
  require_positive(radius, "radius", "cylinder");
  if (!std::isfinite(z0) || !std::isfinite(z1) || !(z1 > z0))
    throw Error(fmt::format("cylinder: needs z0 < z1 (got {:g}, {:g})", z0, z1));
}

void CylinderShape::sphere_contacts(const Vec3& c, double r, double margin,
                                    std::vector<WallContact>& out) const {
  const double reach = r + margin;
  const double rho = std::hypot(c.x(), c.y());
  // Radial unit vector; on the axis any direction is as close (choose x).
  const Vec3 radial = rho > 1e-300 ? Vec3(c.x() / rho, c.y() / rho, 0) : Vec3::UnitX();
  auto push = [&](const Vec3& q, const Vec3& fallback_normal, std::uint32_t feature) {
    const Vec3 d = c - q;
    const double dist = d.norm();
    if (!(dist < reach)) return;
    out.push_back({q, dist > 0 ? Vec3(d / dist) : fallback_normal, r - dist, feature});
  };
  const bool within_z = c.z() >= z0_ && c.z() <= z1_;
  if (within_z) {
    push(Vec3(radius_ * radial.x(), radius_ * radial.y(), c.z()),
         rho <= radius_ ? Vec3(-radial) : radial, 0);
  } else {
    const bool below = c.z() < z0_;
    const bool cap = below ? bottom_ : top_;
    const double zr = below ? z0_ : z1_;
    // Beyond an end the edge circle is nearest, except over a closed end's disc (rho <= R,
    // handled below). At rho = R the disc and edge points coincide, so the hand-over is
    // continuous and only one of them ever acts; likewise with the wall at z = z0, z1.
    if (!cap || rho > radius_)
      push(Vec3(radius_ * radial.x(), radius_ * radial.y(), zr), below ? Vec3(-Vec3::UnitZ()) : Vec3(Vec3::UnitZ()),
           below ? 3u : 4u);
  }
  // Discs: inside the radius only (their edge meets the wall, an inner corner).
  if (rho <= radius_) {
    if (bottom_) push(Vec3(c.x(), c.y(), z0_), c.z() >= z0_ ? Vec3(Vec3::UnitZ()) : Vec3(-Vec3::UnitZ()), 1);
    if (top_) push(Vec3(c.x(), c.y(), z1_), c.z() <= z1_ ? Vec3(-Vec3::UnitZ()) : Vec3(Vec3::UnitZ()), 2);
  }
}

// Features as for spheres (0 wall, 1/2 bottom/top disc, 3/4 bottom/top rim), plus 5, 6, 7 for a
// second contact with the wall or a rim (an ellipsoid spanning the cylinder touches both
// sides): with two or more, those on the minus side of the long axis get the second id.
void CylinderShape::ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                                       std::vector<WallContact>& out) const {
  if (!(semi_axes.array() > 0).all() || !semi_axes.allFinite() || !c.allFinite() || !R.allFinite())
    throw Error("cylinder: ellipsoid with invalid semi-axes, centre or orientation");
  const double reach = semi_axes.maxCoeff() + margin;
  const double rho = std::hypot(c.x(), c.y());
  if (c.z() < z0_ - reach || c.z() > z1_ + reach || rho > radius_ + reach) return;
  Ellipsoid e;
  e.center = c;
  e.rotation = R;
  e.semi_axes = semi_axes;
  int long_index = 0;
  semi_axes.maxCoeff(&long_index);
  const Vec3 long_axis = R.col(long_index);
  const double eps = 1e-12;
  thread_local std::vector<EllipsoidContact> found;
  auto emit = [&](std::uint32_t feature, std::uint32_t second) {
    for (const auto& ec : found)
      out.push_back({ec.point, ec.normal, ec.overlap,
                     found.size() > 1 && (ec.point_a - c).dot(long_axis) < 0 ? second : feature});
  };

  // 1. The side wall, from inside or outside as the centre is; only where it exists in z.
  found.clear();
  if (rho <= radius_) {
    thread_local std::vector<EllipsoidContact> inner;
    inner.clear();
    ellipsoid_cylinder_inner_contacts(e, Vec3::Zero(), Vec3::UnitZ(), radius_, margin, inner);
    for (const auto& ec : inner)
      if (ec.point.z() >= z0_ && ec.point.z() <= z1_) found.push_back(ec);
  } else {
    const EllipsoidContact ec = ellipsoid_cylinder_outer_contact(e, Vec3::Zero(), Vec3::UnitZ(), radius_);
    if (ec.overlap > -margin && ec.point.z() >= z0_ && ec.point.z() <= z1_) found.push_back(ec);
  }
  emit(0, 5);

  // 2. The end discs (two-sided, like a sphere's): the deepest point's foot within the radius.
  for (int end = 0; end < 2; ++end) {
    if (!(end == 0 ? bottom_ : top_)) continue;
    const double zc = end == 0 ? z0_ : z1_;
    if (std::abs(c.z() - zc) > reach) continue;
    const Vec3 n = c.z() >= zc ? Vec3(Vec3::UnitZ()) : Vec3(-Vec3::UnitZ());
    const EllipsoidContact pc = ellipsoid_plane_contact(e, Vec3(0, 0, zc), n);
    if (pc.overlap > -margin && std::hypot(pc.point.x(), pc.point.y()) <= radius_)
      out.push_back({pc.point, pc.normal, pc.overlap, end == 0 ? 1u : 2u});
  }

  // 3. The rims, kept inside their Voronoi cones so that wall, disc and rim never act twice for
  // one touching region: the normal must point beyond the end (otherwise the side wall owns
  // it) and, at a closed end, outwards too (otherwise the disc owns it; from inside the closed
  // corner is concave and has no rim contact).
  for (int end = 0; end < 2; ++end) {
    const double zr = end == 0 ? z0_ : z1_;
    const double beyond_sign = end == 0 ? -1.0 : 1.0;
    const bool capped = end == 0 ? bottom_ : top_;
    if (std::abs(c.z() - zr) > reach) continue;
    thread_local std::vector<EllipsoidContact> rim;
    rim.clear();
    ellipsoid_circle_contacts(e, Vec3(0, 0, zr), Vec3::UnitZ(), Vec3::UnitX(), radius_, margin, rim);
    found.clear();
    for (const auto& ec : rim) {
      const Vec3 radial(ec.point.x() / radius_, ec.point.y() / radius_, 0);
      if (beyond_sign * ec.normal.z() < -eps) continue;
      if (capped && ec.normal.dot(radial) < -eps) continue;
      found.push_back(ec);
    }
    emit(end == 0 ? 3u : 4u, end == 0 ? 6u : 7u);
  }
}

Aabb CylinderShape::bounds() const {
  Aabb b;
  b.extend(Vec3(-radius_, -radius_, z0_));
  b.extend(Vec3(radius_, radius_, z1_));
  return b;
}

std::string CylinderShape::describe() const {
  return fmt::format("cylinder radius {:g} m, z in [{:g}, {:g}] m{}{}", radius_, z0_, z1_,
                     bottom_ ? ", with bottom" : "", top_ ? ", with top" : "");
}

SurfaceMesh CylinderShape::surface(double) const {
  SurfaceMesh m;
  const int n = 48;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    m.vertices.emplace_back(radius_ * std::cos(a), radius_ * std::sin(a), z0_);
    m.vertices.emplace_back(radius_ * std::cos(a), radius_ * std::sin(a), z1_);
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.push_back({2 * i, 2 * j, 2 * j + 1});
    m.triangles.push_back({2 * i, 2 * j + 1, 2 * i + 1});
  }
  for (int cap = 0; cap < 2; ++cap) {
    if (!(cap == 0 ? bottom_ : top_)) continue;
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0, 0, cap == 0 ? z0_ : z1_);
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      if (cap == 0)
        m.triangles.push_back({centre, 2 * j, 2 * i});
      else
        m.triangles.push_back({centre, 2 * i + 1, 2 * j + 1});
    }
  }
  return m;
}

}  // namespace soydem
