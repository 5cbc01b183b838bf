// BodyTemplate validation and the single-sphere template.
#include "soydem/body_template.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace soydem {

double BodyTemplate::min_radius() const {
  if (kind == ShapeKind::Ellipsoid) return semi_axes.minCoeff();
  double r = spheres.empty() ? 0.0 : spheres.front().radius;
  for (const auto& s : spheres) r = std::min(r, s.radius);
  return r;
}

void BodyTemplate::finalize() {
  const std::string who = fmt::format("body template '{}'", name);
  if (mass > 0 && !std::isfinite(mass))
    throw Error(fmt::format("{}: its mass is infinite (density x volume is beyond the largest floating-point "
                            "number): the particle is far too large or too dense",
                            who));
  if (!(mass > 0) || !std::isfinite(mass))
    throw Error(fmt::format("{}: mass must be > 0 (got {})", who, mass));
  if (principal_inertia.array().isInf().any())
    throw Error(fmt::format("{}: its moments of inertia are infinite (beyond the largest floating-point number): "
                            "the particle is far too large",
                            who));
  if (!principal_inertia.allFinite() || !(principal_inertia.minCoeff() > 0))
    throw Error(fmt::format("{}: principal moments of inertia must be > 0", who));
  if (!com_in_shape_frame.allFinite() || !shape_to_principal.coeffs().allFinite())
    throw Error(fmt::format("{}: non-finite frame", who));
  shape_to_principal.normalize();
  if (kind == ShapeKind::Ellipsoid) {
    if (!semi_axes.allFinite() || !(semi_axes.minCoeff() > 0))
      throw Error(fmt::format("{}: ellipsoid semi-axes must be > 0", who));
    bounding_radius = semi_axes.maxCoeff();
    return;
  }
  if (spheres.empty()) throw Error(fmt::format("{}: no sub-spheres", who));
  if (spheres.size() > 255)
    throw Error(fmt::format("{}: {} sub-spheres, at most 255", who, spheres.size()));
  double reach = 0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const auto& s = spheres[i];
    if (!(s.radius > 0) || !std::isfinite(s.radius) || !s.center.allFinite())
      throw Error(fmt::format("{}: sub-sphere {} needs a finite centre and a radius > 0", who, i + 1));
    reach = std::max(reach, s.center.norm() + s.radius);
  }
  bounding_radius = reach;
}

BodyTemplate scaled_template(const BodyTemplate& t, double factor) {
  if (!(factor > 0) || !std::isfinite(factor))
    throw Error(fmt::format("body template '{}': a scale factor must be > 0 (got {})", t.name, factor));
  BodyTemplate s = t;
  for (auto& sphere : s.spheres) {
    sphere.center *= factor;
    sphere.radius *= factor;
  }
  s.semi_axes *= factor;
  s.com_in_shape_frame *= factor;
  const double f2 = factor * factor, f3 = f2 * factor;
  s.mass = t.mass * f3;
  s.principal_inertia = t.principal_inertia * (f3 * f2);
  s.finalize();
  return s;
}

BodyTemplate make_sphere_template(const std::string& name, double radius, double density,
                                  int material) {
  if (!(radius > 0) || !std::isfinite(radius))
    throw Error(fmt::format("sphere '{}': radius must be > 0 (got {})", name, radius));
  if (!(density > 0) || !std::isfinite(density))
    throw Error(fmt::format("sphere '{}': density must be > 0 (got {})", name, density));
  BodyTemplate t;
  t.name = name;
  t.kind = ShapeKind::Spheres;
  t.spheres = {{Vec3::Zero(), radius}};
  t.material = material;
  t.mass = density * 4.0 / 3.0 * kPi * radius * radius * radius;
  t.principal_inertia = Vec3::Constant(0.4 * t.mass * radius * radius);
  t.finalize();
  return t;
}

}  // namespace soydem
