// Initial placement of particles and zone counting.
#include "soydem/factory.hpp"
#include "soydem/shapes_wall.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace soydem {

Quat random_orientation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = u(rng), u3 = u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double t2 = 2 * kPi * u2, t3 = 2 * kPi * u3;
  // (w, x, y, z): a unit quaternion uniform on S^3, hence a uniform rotation.
  return Quat(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
}

namespace {

// Spatial hash of placed spheres for overlap checks.
class SphereHash {
 public:
  explicit SphereHash(double cell) : cell_(cell) {}
  void add(const Vec3& c, double r) {
    const int id = static_cast<int>(centres_.size());
    centres_.push_back(c);
    radii_.push_back(r);
    cells_[key(cell_of(c))].push_back(id);
  }
  bool free(const Vec3& c, double r, double gap) const {
    const auto k = cell_of(c);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find(key({k[0] + dx, k[1] + dy, k[2] + dz}));
          if (it == cells_.end()) continue;
          for (int id : it->second) {
            const double need = (r + radii_[id]) * (1 + gap);
            if ((centres_[id] - c).squaredNorm() < need * need) return false;
          }
        }
    return true;
  }

 private:
  std::array<long, 3> cell_of(const Vec3& c) const {
    return {static_cast<long>(std::floor(c.x() / cell_)), static_cast<long>(std::floor(c.y() / cell_)),
            static_cast<long>(std::floor(c.z() / cell_))};
  }
  static std::uint64_t key(const std::array<long, 3>& k) {
    return (static_cast<std::uint64_t>(k[0] & 0x1FFFFF) << 42) |
           (static_cast<std::uint64_t>(k[1] & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(k[2] & 0x1FFFFF);
  }
  double cell_;
  std::vector<Vec3> centres_;
  std::vector<double> radii_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

bool clear_of_walls(const std::vector<WallGroup>* walls, const Vec3& c, double r, double gap,
                    std::vector<WallContact>& scratch, bool current_pose = false) {
  if (!walls) return true;
  for (const auto& g : *walls) {
    const Vec3 local = (current_pose ? g.pose : g.initial_pose).to_local(c);
    for (const auto& s : g.shapes) {
      scratch.clear();
      s->sphere_contacts(local, r * (1 + gap), 0.0, scratch);
      for (const auto& wc : scratch)
        if (wc.overlap > 0) return false;
    }
  }
  return true;
}

// Whether triangle (a, b, c) meets the box of centre `centre` and half extents `half`
// (separating axis test: the box axes, the triangle normal and the nine edge cross products;
// Akenine-Moeller, "Fast 3D triangle-box overlap testing", 2001).
bool triangle_meets_box(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& centre, const Vec3& half) {
  const Vec3 v[3] = {a - centre, b - centre, c - centre};
  const Vec3 e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  auto separated = [&](const Vec3& axis) {
    if (axis.squaredNorm() < 1e-300) return false;  // parallel edges: no axis
    const double p0 = v[0].dot(axis), p1 = v[1].dot(axis), p2 = v[2].dot(axis);
    const double r = half.x() * std::abs(axis.x()) + half.y() * std::abs(axis.y()) + half.z() * std::abs(axis.z());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (int k = 0; k < 3; ++k)
    if (separated(Vec3::Unit(k))) return false;
  if (separated(e[0].cross(e[1]))) return false;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      if (separated(Vec3::Unit(k).cross(e[i]))) return false;
  return true;
}

}  // namespace

std::vector<std::string> walls_cutting_region(const Aabb& region, const std::vector<WallGroup>& walls) {
  std::vector<std::string> out;
  const Vec3 centre = 0.5 * (region.lo + region.hi);
  // The interior only: a wall on the region's boundary (a fill resting on the floor) is fine.
  const Vec3 half = (0.5 * (region.hi - region.lo)).cwiseMax(0.0) * (1 - 1e-9);
  static const char* kFace[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};
  for (const WallGroup& g : walls) {
    const Pose& pose = g.initial_pose;
    for (const auto& shape : g.shapes) {
      if (const auto* plane = dynamic_cast<const PlaneShape*>(shape.get())) {
        const Vec3 p = pose.to_world(plane->point()), n = pose.rotation * plane->normal();
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (int k = 0; k < 8; ++k) {
          const Vec3 corner(k & 1 ? region.hi.x() : region.lo.x(), k & 2 ? region.hi.y() : region.lo.y(),
                            k & 4 ? region.hi.z() : region.lo.z());
          const double d = (corner - p).dot(n);
          lo = std::min(lo, d), hi = std::max(hi, d);
        }
        const double tol = 1e-9 * (region.hi - region.lo).norm();
        if (lo < -tol && hi > tol)
          out.push_back(fmt::format("plane '{}' (through ({:g}, {:g}, {:g}) m) cuts through it", g.name, p.x(), p.y(),
                                    p.z()));
        else if (hi <= tol)
          out.push_back(fmt::format("it lies behind plane '{}' (through ({:g}, {:g}, {:g}) m, on the side away from "
                                    "its normal)",
                                    g.name, p.x(), p.y(), p.z()));
        continue;
      }
      const SurfaceMesh m = shape->surface(0);
      const bool box = dynamic_cast<const BoxShape*>(shape.get()) != nullptr;
      std::vector<bool> reported(6, false);
      for (const auto& t : m.triangles) {
        const Vec3 a = pose.to_world(m.vertices[t[0]]), b = pose.to_world(m.vertices[t[1]]),
                   c = pose.to_world(m.vertices[t[2]]);
        if (!triangle_meets_box(a, b, c, centre, half)) continue;
        if (!box) {
          out.push_back(fmt::format("wall '{}' ({}) passes through it", g.name, shape->describe()));
          break;
        }
        // A box face: the axis along which the (local) triangle is flat, and which end.
        const Vec3& la = m.vertices[t[0]];
        const Aabb bb = shape->bounds();
        for (int k = 0; k < 3; ++k) {
          const double span = std::max({std::abs(m.vertices[t[1]][k] - la[k]), std::abs(m.vertices[t[2]][k] - la[k])});
          if (span > 1e-12 * (bb.hi - bb.lo).norm()) continue;
          const int face = 2 * k + (std::abs(la[k] - bb.hi[k]) < std::abs(la[k] - bb.lo[k]) ? 1 : 0);
          if (reported[face]) break;
          reported[face] = true;
          out.push_back(fmt::format("the {} face of box '{}' ({} = {:g} m in its frame) passes through it",
                                    kFace[face], g.name, "xyz"[k], la[k]));
          break;
        }
      }
    }
  }
  return out;
}

std::vector<Placement> place_particles(const PlacementRequest& req) {
  const std::size_t n = req.radii.size();
  std::vector<Placement> out;
  if (n == 0) return out;
  double r_max = 0;
  for (double r : req.radii) {
    if (!(r > 0) || !std::isfinite(r))
      throw Error(fmt::format("placing {}: every bounding radius must be positive (got {})", req.what, r));
    r_max = std::max(r_max, r);
  }
  if (!(req.gap >= 0) || !std::isfinite(req.gap))
    throw Error(fmt::format("placing {}: the gap must be >= 0", req.what));
  if (req.occupied_radii.size() != req.occupied_centres.size())
    throw Error(fmt::format("placing {}: {} occupied centres but {} radii", req.what, req.occupied_centres.size(),
                            req.occupied_radii.size()));
  double occupied_r_max = 0;
  for (double r : req.occupied_radii) occupied_r_max = std::max(occupied_r_max, r);
  if (req.region.empty() || !req.region.lo.allFinite() || !req.region.hi.allFinite())
    throw Error(fmt::format("placing {}: the region is empty or not finite", req.what));
  const Vec3 size = req.region.hi - req.region.lo;
  if ((size.array() < 2 * r_max).any())
    throw Error(fmt::format(
        "placing {}: the region ({:g} x {:g} x {:g} m) is smaller than one particle (diameter {:g} m)",
        req.what, size.x(), size.y(), size.z(), 2 * r_max));
  double volume = 0;
  for (double r : req.radii) volume += 4.0 / 3.0 * kPi * r * r * r;
  const double fraction = volume / size.prod();

  std::mt19937_64 rng(req.seed);
  // A cell as wide as the farthest two spheres can be and still be too close, so that the
  // neighbouring cells hold every sphere in the way.
  SphereHash hash((r_max + std::max(r_max, occupied_r_max)) * (1 + req.gap));
  // Only the occupied bodies near the region can be in the way.
  const double reach = (r_max + occupied_r_max) * (1 + req.gap);
  std::size_t in_the_way = 0;
  for (std::size_t i = 0; i < req.occupied_centres.size(); ++i) {
    const Vec3& c = req.occupied_centres[i];
    if ((c.array() >= req.region.lo.array() - reach).all() && (c.array() <= req.region.hi.array() + reach).all()) {
      hash.add(c, req.occupied_radii[i]);
      ++in_the_way;
    }
  }
  std::vector<WallContact> scratch;
  out.reserve(n);

  if (req.method == PlacementMethod::Random) {
    if (req.attempts_per_particle < 1)
      throw Error(fmt::format("placing {}: attempts_per_particle must be >= 1", req.what));
    for (std::size_t i = 0; i < n; ++i) {
      const double r = req.radii[i];
      std::uniform_real_distribution<double> ux(req.region.lo.x() + r, req.region.hi.x() - r),
          uy(req.region.lo.y() + r, req.region.hi.y() - r), uz(req.region.lo.z() + r, req.region.hi.z() - r);
      bool placed = false;
      for (int a = 0; a < req.attempts_per_particle && !placed; ++a) {
        const Vec3 c(ux(rng), uy(rng), uz(rng));
        if (!hash.free(c, r, req.gap) || !clear_of_walls(req.walls, c, r, req.gap, scratch)) continue;
        hash.add(c, r);
        out.push_back({c, random_orientation(rng)});
        placed = true;
      }
      if (!placed)
        throw Error(fmt::format(
            "placing {}: no free place for particle {} of {} after {} random attempts (the "
            "bounding spheres would fill {:.0f} % of the region{}; random placement jams near "
            "35 %): enlarge the region, place fewer particles or use the lattice method",
            req.what, i + 1, n, req.attempts_per_particle, 100 * fraction,
            in_the_way > 0 ? fmt::format(", and {} particles placed before are in or near it", in_the_way) : ""));
    }
    return out;
  }

  // Lattice: every site of a cubic lattice that fits, taken in a random order; each particle
  // is jittered within the room its site leaves.
  const double spacing = 2 * r_max * (1 + req.gap);
  std::array<long, 3> count{};
  for (int a = 0; a < 3; ++a)
    count[a] = static_cast<long>(std::floor((size[a] - 2 * r_max) / spacing + 1e-9)) + 1;
  const double sites_total = static_cast<double>(count[0]) * count[1] * count[2];
  if (sites_total < static_cast<double>(n))
    throw Error(fmt::format(
        "placing {}: the region holds only {:.0f} lattice sites of spacing {:g} m for {} particles: "
        "enlarge the region or place fewer particles",
        req.what, sites_total, spacing, n));
  if (sites_total > 5e7)
    throw Error(fmt::format("placing {}: the region is too large for lattice placement ({:.0f} sites)",
                            req.what, sites_total));
  std::vector<long> order(static_cast<std::size_t>(sites_total));
  std::iota(order.begin(), order.end(), 0L);
  std::shuffle(order.begin(), order.end(), rng);
  // Centre the lattice in the region.
  Vec3 first;
  for (int a = 0; a < 3; ++a)
    first[a] = req.region.lo[a] + r_max + 0.5 * (size[a] - 2 * r_max - (count[a] - 1) * spacing);
  std::size_t next = 0;
  for (long site : order) {
    if (next == n) break;
    const long ix = site % count[0], iy = (site / count[0]) % count[1], iz = site / (count[0] * count[1]);
    const double r = req.radii[next];
    const double room = 0.5 * (spacing - 2 * r * (1 + req.gap));
    std::uniform_real_distribution<double> jitter(-room, room);
    Vec3 c = first + spacing * Vec3(ix, iy, iz);
    if (room > 0) c += Vec3(jitter(rng), jitter(rng), jitter(rng));
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(c[a], req.region.lo[a] + r, req.region.hi[a] - r);
    if ((in_the_way > 0 && !hash.free(c, r, req.gap)) || !clear_of_walls(req.walls, c, r, req.gap, scratch)) continue;
    out.push_back({c, random_orientation(rng)});
    ++next;
  }
  if (next < n)
    throw Error(fmt::format(
        "placing {}: only {} of {} particles fit on the lattice clear of the walls{}: enlarge the "
        "region or place fewer particles",
        req.what, next, n,
        in_the_way > 0 ? fmt::format(" and of the {} particles placed before in or near the region", in_the_way) : ""));
  return out;
}

std::optional<Placement> place_one(const Aabb& region, double r, const std::vector<Vec3>& centres,
                                   const std::vector<double>& radii, const std::vector<WallGroup>* walls, double gap,
                                   std::mt19937_64& rng, int attempts) {
  Vec3 lo = region.lo + Vec3::Constant(r), hi = region.hi - Vec3::Constant(r);
  if (!((hi - lo).array() >= 0).all()) return std::nullopt;
  // Only the bodies near the region can be in the way.
  std::vector<int> near;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const double reach = (radii[i] + r) * (1 + gap);
    if ((centres[i].array() >= lo.array() - reach).all() && (centres[i].array() <= hi.array() + reach).all())
      near.push_back(static_cast<int>(i));
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<WallContact> scratch;
  for (int a = 0; a < attempts; ++a) {
    const Vec3 c(lo.x() + u(rng) * (hi.x() - lo.x()), lo.y() + u(rng) * (hi.y() - lo.y()),
                 lo.z() + u(rng) * (hi.z() - lo.z()));
    bool ok = true;
    for (int i : near) {
      const double need = (r + radii[i]) * (1 + gap);
      if ((centres[i] - c).squaredNorm() < need * need) {
        ok = false;
        break;
      }
    }
    if (ok && clear_of_walls(walls, c, r, gap, scratch, true)) return Placement{c, random_orientation(rng)};
  }
  return std::nullopt;
}

bool NamedBox::contains(const Vec3& world_point) const {
  const Vec3 q = frame.to_local(world_point);
  return (q.array() >= box.lo.array()).all() && (q.array() <= box.hi.array()).all();
}

BoxCounts count_in_boxes(const std::vector<Vec3>& points, const std::vector<NamedBox>& boxes) {
  BoxCounts bc;
  bc.counts.assign(boxes.size(), 0);
  for (const auto& p : points) {
    bool found = false;
    for (std::size_t b = 0; b < boxes.size() && !found; ++b) {
      if (boxes[b].contains(p)) {
        ++bc.counts[b];
        found = true;
      }
    }
    if (!found) ++bc.outside;
  }
  return bc;
}

std::vector<std::size_t> count_in_each_box(const std::vector<Vec3>& points, const std::vector<NamedBox>& boxes) {
  std::vector<std::size_t> counts(boxes.size(), 0);
  for (const auto& p : points)
    for (std::size_t b = 0; b < boxes.size(); ++b) counts[b] += boxes[b].contains(p) ? 1 : 0;
  return counts;
}

bool Sink::contains(const Vec3& x) const {
  if (kind == Kind::Box) return box.contains(x);
  return (x - point).dot(normal) < 0;
}

}  // namespace soydem
