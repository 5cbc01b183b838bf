// Mass properties of a union of overlapping spheres and of an ellipsoid.
//
// The union is integrated column by column: for each cell of an x-y grid the union of the
// spheres' z-intervals on the cell's centre line is merged exactly and its moments in z are
// integrated in closed form; the x-y sum is a midpoint rule on a grid centred on the bounding
// box (symmetric bodies stay exactly symmetric). The grid is refined by 2 until two grids agree.
#include "soydem/shapes.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace soydem {

namespace {

struct Moments {
  double v = 0;
  Vec3 first{Vec3::Zero()};
  Mat3 second{Mat3::Zero()};  // integral of p p^T
};

struct Interval {
  double lo, hi;
};

// Integrals over the union on a grid with `cells` along the longer of the x and y extents.
// Coordinates relative to `origin` to keep the sums well conditioned.
Moments integrate_grid(const std::vector<SubSphere>& spheres, const Vec3& origin,
                       const Vec3& half_extent, int cells) {
  const double h = 2 * std::max(half_extent.x(), half_extent.y()) / cells;
  const int nx = std::max(1, static_cast<int>(std::ceil(2 * half_extent.x() / h)));
  const int ny = std::max(1, static_cast<int>(std::ceil(2 * half_extent.y() / h)));
  const double x0 = -0.5 * nx * h, y0 = -0.5 * ny * h;

  struct Local {
    double x, y, z, r2;
  };
  std::vector<Local> rel;
  rel.reserve(spheres.size());
  for (const auto& s : spheres) {
    const Vec3 c = s.center - origin;
    rel.push_back({c.x(), c.y(), c.z(), s.radius * s.radius});
  }
  std::vector<std::pair<double, double>> row;  // (y, remaining r^2) per sphere crossing the row
  std::vector<double> row_z;
  std::vector<Interval> iv;
  row.reserve(spheres.size());
  row_z.reserve(spheres.size());
  iv.reserve(spheres.size());

  double V = 0, Sx = 0, Sy = 0, Sz = 0, Sxx = 0, Syy = 0, Szz = 0, Sxy = 0, Sxz = 0, Syz = 0;
  const double cell_var = h * h / 12;  // exact x^2 over a cell = (xc^2 + h^2/12) h
  for (int i = 0; i < nx; ++i) {
    const double x = x0 + (i + 0.5) * h;
    row.clear();
    row_z.clear();
    for (const auto& s : rel) {
      const double q = s.r2 - (x - s.x) * (x - s.x);
      if (q > 0) {
        row.push_back({s.y, q});
        row_z.push_back(s.z);
      }
    }
    if (row.empty()) continue;
    double rV = 0, rSy = 0, rSz = 0, rSyy = 0, rSzz = 0, rSyz = 0;
    for (int j = 0; j < ny; ++j) {
      const double y = y0 + (j + 0.5) * h;
      iv.clear();
      for (std::size_t k = 0; k < row.size(); ++k) {
        const double q = row[k].second - (y - row[k].first) * (y - row[k].first);
        if (q > 0) {
          const double half = std::sqrt(q);
          iv.push_back({row_z[k] - half, row_z[k] + half});
        }
      }
      if (iv.empty()) continue;
      std::sort(iv.begin(), iv.end(), [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
      double len = 0, m1 = 0, m2 = 0;
      double lo = iv[0].lo, hi = iv[0].hi;
      auto flush = [&] {
        len += hi - lo;
        m1 += 0.5 * (hi * hi - lo * lo);
        m2 += (hi * hi * hi - lo * lo * lo) / 3;
      };
      for (std::size_t k = 1; k < iv.size(); ++k) {
        if (iv[k].lo > hi) {
          flush();
          lo = iv[k].lo;
          hi = iv[k].hi;
        } else {
          hi = std::max(hi, iv[k].hi);
        }
      }
      flush();
      rV += len;
      rSy += y * len;
      rSz += m1;
      rSyy += (y * y + cell_var) * len;
      rSzz += m2;
      rSyz += y * m1;
    }
    V += rV;
    Sx += x * rV;
    Sy += rSy;
    Sz += rSz;
    Sxx += (x * x + cell_var) * rV;
    Syy += rSyy;
    Szz += rSzz;
    Sxy += x * rSy;
    Sxz += x * rSz;
    Syz += rSyz;
  }
  const double a = h * h;
  Moments m;
  m.v = V * a;
  m.first = Vec3(Sx, Sy, Sz) * a;
  m.second << Sxx, Sxy, Sxz, Sxy, Syy, Syz, Sxz, Syz, Szz;
  m.second *= a;
  return m;
}

MassProperties from_moments(const Moments& m, const Vec3& origin) {
  MassProperties p;
  p.volume = m.v;
  const Vec3 c = m.first / m.v;  // relative to origin
  const Mat3 second_about_c = m.second - m.v * c * c.transpose();
  p.inertia = second_about_c.trace() * Mat3::Identity() - second_about_c;
  p.inertia = 0.5 * (p.inertia + p.inertia.transpose()).eval();
  p.centroid = origin + c;
  principal_frame(p.inertia, p.principal_moments, p.principal_axes);
  return p;
}

double relative_difference(const MassProperties& a, const MassProperties& b, double size) {
  double d = std::abs(a.volume - b.volume) / b.volume;
  const double scale = b.principal_moments.maxCoeff();
  for (int i = 0; i < 3; ++i)
    d = std::max(d, std::abs(a.principal_moments[i] - b.principal_moments[i]) / scale);
  d = std::max(d, (a.centroid - b.centroid).norm() / size);
  return d;
}

}  // namespace

void principal_frame(const Mat3& inertia, Vec3& moments, Mat3& axes) {
  const double scale = inertia.diagonal().cwiseAbs().maxCoeff();
  const double off = std::max({std::abs(inertia(0, 1)), std::abs(inertia(0, 2)),
                               std::abs(inertia(1, 2))});
  if (!(scale > 0) || off <= 1e-12 * scale) {
    moments = inertia.diagonal();
    axes = Mat3::Identity();
    return;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(inertia);
  const Mat3 v = es.eigenvectors();
  // Order the axes to follow x, y, z as closely as possible (the best of the 6 permutations).
  static const std::array<std::array<int, 3>, 6> perms{
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  double best = -1;
  std::array<int, 3> chosen = perms[0];
  for (const auto& p : perms) {
    const double score = std::abs(v(0, p[0])) + std::abs(v(1, p[1])) + std::abs(v(2, p[2]));
    if (score > best + 1e-12) {
      best = score;
      chosen = p;
    }
  }
  for (int i = 0; i < 3; ++i) {
    axes.col(i) = v.col(chosen[i]);
    if (axes(i, i) < 0) axes.col(i) = -axes.col(i);
    moments[i] = es.eigenvalues()[chosen[i]];
  }
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
}

namespace {

// The grid's "did not converge": union_mass_properties tries again in another frame.
struct NotConverged : Error {
  using Error::Error;
};

MassProperties grid_union(const std::vector<SubSphere>& spheres, const MassOptions& opt) {
  if (spheres.empty()) throw Error("mass properties: no spheres");
  for (const auto& s : spheres) {
    if (!(s.radius > 0) || !s.center.allFinite() || !std::isfinite(s.radius))
      throw Error("mass properties: every sphere needs a finite centre and a radius > 0");
  }
  if (opt.initial_cells < 4 || opt.max_cells < opt.initial_cells || !(opt.rel_tolerance > 0))
    throw Error("mass properties: invalid options (initial_cells >= 4, max_cells >= "
                "initial_cells, rel_tolerance > 0)");
  Aabb box;
  for (const auto& s : spheres) {
    box.extend(s.center - Vec3::Constant(s.radius));
    box.extend(s.center + Vec3::Constant(s.radius));
  }
  const Vec3 origin = 0.5 * (box.lo + box.hi), half = 0.5 * (box.hi - box.lo);
  const double size = 2 * half.maxCoeff();
  // What the sizes are, for the messages: a table in a wrong unit or a number mistyped by many
  // orders of magnitude gave "did not converge" or "moments of inertia must be > 0", no more.
  double r_min = spheres.front().radius, r_max = r_min, reach = 0;
  for (const auto& s : spheres) {
    r_min = std::min(r_min, s.radius);
    r_max = std::max(r_max, s.radius);
    reach = std::max(reach, s.center.cwiseAbs().maxCoeff());
  }
  const auto sizes = [&] {
    return fmt::format("{} sphere(s), radii {:.4g} to {:.4g} m, centres up to {:.4g} m from the origin, the union "
                       "{:.4g} m across",
                       spheres.size(), r_min, r_max, reach, size);
  };
  // The moments go as size^5 and the cells' volumes as (size / cells)^3; a centre far from the
  // origin against the radii leaves the spheres unresolved in floating point.
  const double cell = size / opt.max_cells;
  if (!std::isfinite(std::pow(size, 5)) || !(cell * cell * cell * cell * cell > 0) || !(reach <= 1e12 * r_min))
    throw Error(fmt::format("mass properties: the sizes are beyond what can be computed ({}): a table in the wrong "
                            "unit, or a number mistyped?",
                            sizes()));

  // A long thin body (a straw or stalk as a chain of small spheres) needs cells small against
  // its spheres, not against its length: the limit grows with length / smallest radius, as far
  // as the grid's columns stay few enough to integrate in about a second.
  const double aspect = std::max(half.x(), half.y()) / std::max(std::min(half.x(), half.y()), 1e-300);
  const double by_radius = 128.0 * size / r_min, by_columns = std::sqrt(4e7 * aspect);
  const int max_cells =
      std::max(opt.max_cells, static_cast<int>(std::min({by_radius, by_columns, static_cast<double>(1 << 17)})));
  int cells = opt.initial_cells;
  MassProperties prev = from_moments(integrate_grid(spheres, origin, half, cells), origin);
  prev.cells = cells;
  prev.grids = 1;
  if (opt.single_pass) {
    prev.estimated_rel_error = -1;  // not estimated
    return prev;
  }
  while (true) {
    const int next_cells = cells * 2;
    if (next_cells > max_cells) {
      throw NotConverged(fmt::format("mass properties did not converge to {:.2g} by {} cells ({}): spheres too "
                                     "small against the size of the body for the grid",
                                     opt.rel_tolerance, cells, sizes()));
    }
    MassProperties cur = from_moments(integrate_grid(spheres, origin, half, next_cells), origin);
    cur.cells = next_cells;
    cur.grids = prev.grids + 1;
    cur.estimated_rel_error = relative_difference(prev, cur, size);
    cells = next_cells;
    if (cur.estimated_rel_error <= opt.rel_tolerance) return cur;
    prev = cur;
  }
}

}  // namespace

MassProperties union_mass_properties(const std::vector<SubSphere>& spheres, const MassOptions& opt) {
  try {
    return grid_union(spheres, opt);
  } catch (const NotConverged& first) {
    // A long body laid along no axis (a straw diagonal in x-y) fills a small part of its box, and
    // the grid's limit follows the box: the spheres are integrated again turned into the frame of
    // their centres' principal axes (where the box is the body's own), and the result turned back.
    // Only then: a body that converged in its own frame keeps its bits.
    Vec3 mean = Vec3::Zero();
    for (const auto& sp : spheres) mean += sp.center / static_cast<double>(spheres.size());
    Mat3 spread = Mat3::Zero();
    for (const auto& sp : spheres) spread += (sp.center - mean) * (sp.center - mean).transpose();
    const Mat3 axes = Eigen::SelfAdjointEigenSolver<Mat3>(spread).eigenvectors();
    // Each axis already along x, y or z: the box is the body's own, nothing to gain.
    if (!axes.allFinite() || axes.cwiseAbs().colwise().maxCoeff().minCoeff() > 1 - 1e-9) throw;
    std::vector<SubSphere> turned(spheres.size());
    for (std::size_t i = 0; i < spheres.size(); ++i)
      turned[i] = {axes.transpose() * (spheres[i].center - mean), spheres[i].radius};
    MassProperties p;
    try {
      p = grid_union(turned, opt);
    } catch (const NotConverged&) {
      throw first;
    }
    p.centroid = axes * p.centroid + mean;
    p.inertia = axes * p.inertia * axes.transpose();
    p.inertia = 0.5 * (p.inertia + p.inertia.transpose()).eval();
    principal_frame(p.inertia, p.principal_moments, p.principal_axes);
    return p;
  }
}

MassProperties ellipsoid_mass_properties(const Vec3& e) {
  for (int i = 0; i < 3; ++i)
    if (!(e[i] > 0) || !std::isfinite(e[i]))
      throw Error(fmt::format("ellipsoid: semi-axis {} is {:g}; it must be positive and finite", i, e[i]));
  MassProperties p;
  p.volume = ellipsoid_volume(e);
  const double a2 = e.x() * e.x(), b2 = e.y() * e.y(), c2 = e.z() * e.z();
  p.principal_moments = Vec3(b2 + c2, a2 + c2, a2 + b2) * (p.volume / 5);
  p.inertia = p.principal_moments.asDiagonal();
  p.estimated_rel_error = 0;
  return p;
}

MassConvention parse_mass_convention(const std::string& text, const std::string& context) {
  if (text == "union") return MassConvention::Union;
  if (text == "ellipsoid") return MassConvention::Ellipsoid;
  throw Error(fmt::format("{}: unknown mass convention '{}' (use union or ellipsoid)", context, text));
}

std::string to_string(MassConvention c) { return c == MassConvention::Union ? "union" : "ellipsoid"; }

PhysicalProperties physical_properties(const ParticleModel& model, double density,
                                       MassConvention convention, const MassOptions& options) {
  if (!(density > 0) || !std::isfinite(density))
    throw Error(fmt::format("model {}: density must be > 0 kg/m^3 (got {})", model.label, density));
  PhysicalProperties p;
  p.density = density;
  p.convention = convention;
  p.ellipsoid_volume = ellipsoid_volume(model.semi_axes());
  if (model.ellipsoid) {
    p.geometry = ellipsoid_mass_properties(model.semi_axes());
    p.mass = density * p.geometry.volume;
    p.principal_moments = density * p.geometry.principal_moments;
    return p;
  }
  p.geometry = union_mass_properties(model.spheres, options);
  // The ellipsoid convention keeps the union's mass distribution, scaled to the seed's mass.
  const double scale = convention == MassConvention::Union ? 1.0 : p.ellipsoid_volume / p.geometry.volume;
  p.mass = density * p.geometry.volume * scale;
  p.principal_moments = density * scale * p.geometry.principal_moments;
  return p;
}

BodyTemplate make_body_template(const ParticleModel& model, const PhysicalProperties& props,
                                int material) {
  BodyTemplate t;
  t.name = model.variety.empty() ? model.label : model.variety + " " + model.label;
  t.material = material;
  t.mass = props.mass;
  t.principal_inertia = props.principal_moments;
  if (model.ellipsoid) {
    t.kind = ShapeKind::Ellipsoid;
    t.semi_axes = model.semi_axes();
  } else {
    t.kind = ShapeKind::Spheres;
    const Mat3 to_principal = props.geometry.principal_axes.transpose();
    t.shape_to_principal = Quat(to_principal).normalized();
    t.com_in_shape_frame = props.geometry.centroid;
    for (const auto& s : model.spheres)
      t.spheres.push_back({to_principal * (s.center - props.geometry.centroid), s.radius});
  }
  t.finalize();
  return t;
}

BodyTemplate make_body_template(const ParticleModel& model, double density, int material,
                                MassConvention convention, const MassOptions& options) {
  return make_body_template(model, physical_properties(model, density, convention, options),
                            material);
}

}  // namespace soydem
