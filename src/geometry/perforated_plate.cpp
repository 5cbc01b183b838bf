// The perforated sieve deck: a finite slab with circular apertures on a lattice. Contact is
// analytical: the flat faces, the outer box-like edges, and for the hole under the sphere
// centre its top rim, its cylindrical wall and its bottom rim. The hole is found by lattice
// arithmetic, so a query costs the same for ten holes or a million.
#include "soydem/shapes_wall.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>

namespace soydem {

namespace {
constexpr std::size_t kMaxPlateHoles = 200000;  // docs/geometry.md
constexpr double kEps = 1e-9;  // relative slack for "the hole fits" decisions
}

PerforatedPlateShape::PerforatedPlateShape(const PerforatedPlateParams& params) : p_(params) {
  auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v))
      throw Error(fmt::format("perforated plate: {} must be positive and finite (got {})", what, v));
  };
  positive(p_.length, "length");
  positive(p_.width, "width");
  positive(p_.thickness, "thickness");
  positive(p_.hole_diameter, "hole_diameter");
  positive(p_.pitch, "pitch");
  if (!(p_.pitch > p_.hole_diameter))
    throw Error(fmt::format(
        "perforated plate: the pitch ({:g} m) must exceed the hole diameter ({:g} m) so that "
        "neighbouring holes do not merge",
        p_.pitch, p_.hole_diameter));
  if (!(p_.perforated_x0 >= 0) || !(p_.perforated_x1 <= p_.length) ||
      !(p_.perforated_x0 < p_.perforated_x1))
    throw Error(fmt::format(
        "perforated plate: the perforated region [{:g}, {:g}] m must lie within [0, length = {:g}] m",
        p_.perforated_x0, p_.perforated_x1, p_.length));
  if (!(p_.edge_clearance >= 0) || !std::isfinite(p_.edge_clearance))
    throw Error("perforated plate: edge_clearance must be >= 0");
  if (p_.hole_segments < 8) throw Error("perforated plate: hole_segments must be at least 8");
  if (p_.x_origin < 0) p_.x_origin = p_.perforated_x0 + 0.5 * p_.pitch;
  if (!std::isfinite(p_.x_origin)) throw Error("perforated plate: x_origin must be finite");

  row_spacing_ = p_.lattice == HoleLattice::Square ? p_.pitch : p_.pitch * std::sqrt(3.0) / 2.0;
  const double R = 0.5 * p_.hole_diameter;
  const double y_room = 0.5 * p_.width - p_.edge_clearance - R;
  row_max_ = y_room >= -kEps * p_.width
                 ? static_cast<long>(std::floor(std::max(y_room, 0.0) / row_spacing_ + kEps))
                 : -1;
  // Refused before anything is sized by it (docs/geometry.md): a plate of a million holes
  // grew past 7 GB in its surface and outputs; the rigs' plates have a few hundred to a few
  // thousand.
  const double rows_d = row_max_ >= 0 ? 2.0 * static_cast<double>(row_max_) + 1 : 0;
  const double per_row_d = std::floor((p_.perforated_x1 - p_.perforated_x0) / p_.pitch) + 1;
  if (rows_d > static_cast<double>(kMaxPlateHoles) ||
      (p_.perforated_x1 - p_.perforated_x0 >= p_.hole_diameter && rows_d * per_row_d > 2.0 * kMaxPlateHoles))
    throw Error(fmt::format(
        "perforated plate: about {:.3g} holes ({:.3g} rows of up to {:.3g}), more than the {} a plate may have "
        "(hole diameter {:g} m, pitch {:g} m on {:g} x {:g} m: check the units)",
        rows_d * per_row_d, rows_d, per_row_d, kMaxPlateHoles, p_.hole_diameter, p_.pitch,
        p_.perforated_x1 - p_.perforated_x0, p_.width));
  const long rows = row_max_ >= 0 ? 2 * row_max_ + 1 : 0;
  k_min_.assign(rows, 0);
  k_max_.assign(rows, -1);
  row_offset_.assign(rows, 0);
  std::size_t total = 0;
  for (long j = -row_max_; j <= row_max_ && rows > 0; ++j) {
    const long i = j + row_max_;
    const double s = row_shift(j);
    k_min_[i] = static_cast<long>(
        std::ceil((p_.perforated_x0 + R - p_.x_origin) / p_.pitch - s - kEps));
    k_max_[i] = static_cast<long>(
        std::floor((p_.perforated_x1 - R - p_.x_origin) / p_.pitch - s + kEps));
    row_offset_[i] = static_cast<long>(total);
    if (k_max_[i] >= k_min_[i]) total += static_cast<std::size_t>(k_max_[i] - k_min_[i] + 1);
  }
  hole_count_ = total;
  if (hole_count_ > kMaxPlateHoles)
    throw Error(fmt::format(
        "perforated plate: {} holes, more than the {} a plate may have (hole diameter {:g} m, pitch {:g} m on "
        "{:g} x {:g} m: check the units)",
        hole_count_, kMaxPlateHoles, p_.hole_diameter, p_.pitch, p_.perforated_x1 - p_.perforated_x0, p_.width));
  if (hole_count_ > (0x7FFFFFFFull - kHoleBase) / 8)
    throw Error("perforated plate: too many holes for 32-bit feature ids");
  // The closed slab as 12 triangles: only its side faces, edges and corners are used.
  SurfaceMesh slab;
  for (int i = 0; i < 8; ++i)
    slab.vertices.emplace_back(i & 1 ? p_.length : 0.0, i & 2 ? 0.5 * p_.width : -0.5 * p_.width,
                               i & 4 ? 0.0 : -p_.thickness);
  slab.triangles = {{4, 5, 7}, {4, 7, 6},   // top (z = 0): triangles 0, 1
                    {0, 2, 3}, {0, 3, 1},   // bottom: triangles 2, 3
                    {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},
                    {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  outline_ = std::make_shared<MeshShape>(std::move(slab), "perforated plate outline");
}

bool PerforatedPlateShape::row_exists(long j) const { return row_max_ >= 0 && std::labs(j) <= row_max_; }

double PerforatedPlateShape::row_shift(long j) const {
  return (p_.lattice == HoleLattice::Staggered && (std::labs(j) % 2 == 1)) ? 0.5 : 0.0;
}

long PerforatedPlateShape::hole_at(double x, double y, double* cx, double* cy) const {
  if (hole_count_ == 0) return -1;
  const double R = 0.5 * p_.hole_diameter;
  const long j0 = std::lround(y / row_spacing_);
  for (long j = j0 - 1; j <= j0 + 1; ++j) {
    if (!row_exists(j)) continue;
    const long i = j + row_max_;
    const double s = row_shift(j);
    const long k = std::lround((x - p_.x_origin) / p_.pitch - s);
    if (k < k_min_[i] || k > k_max_[i]) continue;
    const double hx = p_.x_origin + (static_cast<double>(k) + s) * p_.pitch;
    const double hy = static_cast<double>(j) * row_spacing_;
    if ((x - hx) * (x - hx) + (y - hy) * (y - hy) < R * R) {
      if (cx) *cx = hx;
      if (cy) *cy = hy;
      return row_offset_[i] + (k - k_min_[i]);
    }
  }
  return -1;
}

std::vector<Vec3> PerforatedPlateShape::hole_centers() const {
  std::vector<Vec3> out;
  out.reserve(hole_count_);
  for (long j = -row_max_; j <= row_max_; ++j) {
    const long i = j + row_max_;
    for (long k = k_min_[i]; k <= k_max_[i]; ++k)
      out.emplace_back(p_.x_origin + (static_cast<double>(k) + row_shift(j)) * p_.pitch,
                       static_cast<double>(j) * row_spacing_, 0.0);
  }
  return out;
}

double PerforatedPlateShape::open_area_fraction() const {
  const double R = 0.5 * p_.hole_diameter;
  return static_cast<double>(hole_count_) * kPi * R * R /
         ((p_.perforated_x1 - p_.perforated_x0) * p_.width);
}

void PerforatedPlateShape::sphere_contacts(const Vec3& c, double r, double margin,
                                           std::vector<WallContact>& out) const {
  const double reach = r + margin;
  if (!(reach > 0)) return;
  const double t = p_.thickness, hw = 0.5 * p_.width, R = 0.5 * p_.hole_diameter;
  if (c.z() > reach || c.z() < -t - reach) return;
  auto push = [&](const Vec3& q, const Vec3& fallback_normal, std::uint32_t feature) {
    const Vec3 d = c - q;
    const double dist = d.norm();
    if (!(dist < reach)) return;
    out.push_back({q, dist > 0 ? Vec3(d / dist) : fallback_normal, r - dist, feature});
  };

  const bool inside_xy = c.x() >= 0 && c.x() <= p_.length && std::abs(c.y()) <= hw;
  if (!inside_xy) {
    // Outside the outline the slab is a convex box: the clamped point is the closest.
    const Vec3 q(std::clamp(c.x(), 0.0, p_.length), std::clamp(c.y(), -hw, hw),
                 std::clamp(c.z(), -t, 0.0));
    auto code = [](double v, double lo, double hi) { return v < lo ? 0u : (v > hi ? 2u : 1u); };
    const std::uint32_t feature = code(c.x(), 0, p_.length) + 3 * code(c.y(), -hw, hw) +
                                  9 * code(c.z(), -t, 0.0);
    push(q, Vec3::UnitZ(), feature);
    return;
  }
  double hx = 0, hy = 0;
  const long hole = hole_at(c.x(), c.y(), &hx, &hy);
  if (hole >= 0) {
    // Over a hole the nearest solid point is on its circle, at the height of the centre
    // clamped to the plate: the top rim, the wall, or the bottom rim.
    const double ex = c.x() - hx, ey = c.y() - hy, rho = std::hypot(ex, ey);
    const Vec3 dir = rho > 0 ? Vec3(ex / rho, ey / rho, 0) : Vec3::UnitX();
    const Vec3 q(hx + R * dir.x(), hy + R * dir.y(), std::clamp(c.z(), -t, 0.0));
    push(q, -dir, kHoleBase + 4 * static_cast<std::uint32_t>(hole));
    return;
  }
  // On the flat part: the top face above the mid-plane, the bottom face below it.
  WallContact wc;
  if (c.z() >= -0.5 * t) {
    wc = {Vec3(c.x(), c.y(), 0), Vec3::UnitZ(), r - c.z(), kTopFace};
  } else {
    wc = {Vec3(c.x(), c.y(), -t), -Vec3::UnitZ(), r - (-t - c.z()), kBottomFace};
  }
  if (wc.overlap > -margin) out.push_back(wc);
}

Aabb PerforatedPlateShape::bounds() const {
  Aabb b;
  b.extend(Vec3(0, -0.5 * p_.width, -p_.thickness));
  b.extend(Vec3(p_.length, 0.5 * p_.width, 0));
  return b;
}

std::string PerforatedPlateShape::describe() const {
  return fmt::format(
      "perforated plate {:g} x {:g} x {:g} m, {} holes of diameter {:g} m on a {} lattice of pitch "
      "{:g} m over x in [{:g}, {:g}] m",
      p_.length, p_.width, p_.thickness, hole_count_, p_.hole_diameter,
      p_.lattice == HoleLattice::Square ? "square" : "staggered (60 deg)", p_.pitch,
      p_.perforated_x0, p_.perforated_x1);
}

namespace {

// Appends the quad a-b-c-d (counter-clockwise seen from the side `up` points to) at z and
// its mirror for the bottom face.
void add_quad(SurfaceMesh& m, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const int i = static_cast<int>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), {a, b, c, d});
  m.triangles.push_back({i, i + 1, i + 2});
  m.triangles.push_back({i, i + 2, i + 3});
}

void add_rect_xy(SurfaceMesh& m, double x0, double x1, double y0, double y1, double z, bool up) {
  if (!(x1 > x0) || !(y1 > y0)) return;
  if (up)
    add_quad(m, {x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z});
  else
    add_quad(m, {x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z});
}

}  // namespace

SurfaceMesh PerforatedPlateShape::surface(double) const {
  SurfaceMesh m;
  const double t = p_.thickness, hw = 0.5 * p_.width, R = 0.5 * p_.hole_diameter, L = p_.length;
  const double h = row_spacing_, P = p_.pitch;
  for (int face = 0; face < 2; ++face) {
    const double z = face == 0 ? 0.0 : -t;
    const bool up = face == 0;
    if (row_max_ < 0) {
      add_rect_xy(m, 0, L, -hw, hw, z, up);
      continue;
    }
    const double band_lo = std::max(-hw, -(row_max_ + 0.5) * h);
    const double band_hi = std::min(hw, (row_max_ + 0.5) * h);
    add_rect_xy(m, 0, L, -hw, band_lo, z, up);
    add_rect_xy(m, 0, L, band_hi, hw, z, up);
    for (long j = -row_max_; j <= row_max_; ++j) {
      const long i = j + row_max_;
      const double y0 = std::max(-hw, (j - 0.5) * h), y1 = std::min(hw, (j + 0.5) * h);
      if (k_max_[i] < k_min_[i]) {
        add_rect_xy(m, 0, L, y0, y1, z, up);
        continue;
      }
      const double s = row_shift(j);
      const double xa = std::max(0.0, p_.x_origin + (k_min_[i] + s - 0.5) * P);
      const double xb = std::min(L, p_.x_origin + (k_max_[i] + s + 0.5) * P);
      add_rect_xy(m, 0, xa, y0, y1, z, up);
      add_rect_xy(m, xb, L, y0, y1, z, up);
      for (long k = k_min_[i]; k <= k_max_[i]; ++k) {
        const double cx = p_.x_origin + (k + s) * P, cy = j * h;
        const double cl = std::max(xa, cx - 0.5 * P), cr = std::min(xb, cx + 0.5 * P);
        // Angles: a regular polygon plus the cell's corners, so the annulus covers the cell.
        std::vector<double> angles;
        for (int a = 0; a < p_.hole_segments; ++a) angles.push_back(2 * kPi * a / p_.hole_segments);
        for (double px : {cl, cr})
          for (double py : {y0, y1}) {
            double a = std::atan2(py - cy, px - cx);
            if (a < 0) a += 2 * kPi;
            angles.push_back(a);
          }
        std::sort(angles.begin(), angles.end());
        const std::size_t n = angles.size();
        for (std::size_t q = 0; q < n; ++q) {
          const double a0 = angles[q], a1 = angles[(q + 1) % n];
          auto inner = [&](double a) { return Vec3(cx + R * std::cos(a), cy + R * std::sin(a), z); };
          auto outer = [&](double a) {
            const double dx = std::cos(a), dy = std::sin(a);
            double s_hit = 1e300;
            if (dx > 1e-15) s_hit = std::min(s_hit, (cr - cx) / dx);
            if (dx < -1e-15) s_hit = std::min(s_hit, (cl - cx) / dx);
            if (dy > 1e-15) s_hit = std::min(s_hit, (y1 - cy) / dy);
            if (dy < -1e-15) s_hit = std::min(s_hit, (y0 - cy) / dy);
            s_hit = std::max(s_hit, R);
            return Vec3(cx + s_hit * dx, cy + s_hit * dy, z);
          };
          if (up)
            add_quad(m, inner(a0), outer(a0), outer(a1), inner(a1));
          else
            add_quad(m, inner(a0), inner(a1), outer(a1), outer(a0));
        }
        if (face == 0) {
          // Hole wall (normals towards the axis).
          const int segs = p_.hole_segments;
          for (int a = 0; a < segs; ++a) {
            const double a0 = 2 * kPi * a / segs, a1 = 2 * kPi * (a + 1) / segs;
            add_quad(m, {cx + R * std::cos(a0), cy + R * std::sin(a0), 0},
                     {cx + R * std::cos(a1), cy + R * std::sin(a1), 0},
                     {cx + R * std::cos(a1), cy + R * std::sin(a1), -t},
                     {cx + R * std::cos(a0), cy + R * std::sin(a0), -t});
          }
        }
      }
    }
  }
  // The four side faces.
  add_quad(m, {0, -hw, 0}, {0, -hw, -t}, {L, -hw, -t}, {L, -hw, 0});
  add_quad(m, {0, hw, 0}, {L, hw, 0}, {L, hw, -t}, {0, hw, -t});
  add_quad(m, {0, -hw, 0}, {0, hw, 0}, {0, hw, -t}, {0, -hw, -t});
  add_quad(m, {L, -hw, 0}, {L, -hw, -t}, {L, hw, -t}, {L, hw, 0});
  return m;
}

}  // namespace soydem
