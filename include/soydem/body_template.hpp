// The rigid-body description the engine integrates: what the shape module produces
// from a particle model and what every body of one kind shares.
#pragma once

#include "soydem/types.hpp"

#include <string>
#include <vector>

namespace soydem {

struct SubSphere {
  Vec3 center{Vec3::Zero()};
  double radius = 0;
};

enum class ShapeKind : unsigned char {
  Spheres,    // one sphere or a rigid clump of overlapping spheres
  Ellipsoid,  // a true ellipsoid (semi_axes), with its own contact detection
};

// A body template, in its principal frame: centre of mass at the origin, the inertia
// tensor diagonal. `shape_to_principal` rotates vectors given in the frame the model was
// defined in (the seed frame: x length, y width, z thickness) into the principal frame,
// so an orientation given for the seed frame is q_world_principal = q_seed * shape_to_principal^-1
// and a seed-frame point p maps to principal coordinates shape_to_principal * (p - com_in_shape_frame).
struct BodyTemplate {
  std::string name;
  ShapeKind kind = ShapeKind::Spheres;
  std::vector<SubSphere> spheres;     // principal frame (Spheres kind)
  Vec3 semi_axes{Vec3::Zero()};       // principal frame (Ellipsoid kind)
  double mass = 0;                    // kg
  Vec3 principal_inertia{Vec3::Zero()};  // kg m^2, about the principal axes
  int material = 0;                   // index into the MaterialTable
  Quat shape_to_principal{Quat::Identity()};
  Vec3 com_in_shape_frame{Vec3::Zero()};
  double bounding_radius = 0;         // from the centre of mass, covers the whole shape

  double min_radius() const;          // smallest sub-sphere (or smallest semi-axis)
  // Fills bounding_radius from the shape; throws Error when the template is invalid
  // (no spheres, non-positive radius or mass, more than 255 sub-spheres).
  void finalize();
};

// The template grown uniformly by `factor` about its centre of mass (EDEM's "scale" size
// distribution): every length times factor, the mass times factor^3 and the moments of inertia
// times factor^5 (exact for a body of uniform density), the same material and frames.
BodyTemplate scaled_template(const BodyTemplate& t, double factor);

// A single solid sphere of radius r and density rho.
BodyTemplate make_sphere_template(const std::string& name, double radius, double density,
                                  int material);

}  // namespace soydem
