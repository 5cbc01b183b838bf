// Geometry of true (triaxial) ellipsoid particles: mass properties and contact detection
// against ellipsoids, spheres, planes and triangles. Pure functions, no allocation.
// Definitions, method and accuracy: docs/ellipsoid.md.
#pragma once

#include "soydem/types.hpp"

#include <cstdint>
#include <limits>
#include <vector>

namespace soydem {

// An ellipsoid {x : (x-c)^T R diag(a^-2) R^T (x-c) <= 1}. `rotation` maps principal
// (body) coordinates to world: its columns are the principal axes in world axes.
struct Ellipsoid {
  Vec3 center{Vec3::Zero()};
  Mat3 rotation{Mat3::Identity()};
  Vec3 semi_axes{Vec3::Ones()};

  // R diag(a^2) R^T: the support function is h(u) = c.u + sqrt(u^T M u).
  Mat3 covariance() const;
  // R diag(a^-2) R^T: the implicit form, inside when (x-c)^T Q (x-c) < 1.
  Mat3 shape_matrix() const;
  double max_semi_axis() const { return semi_axes.maxCoeff(); }
  double min_semi_axis() const { return semi_axes.minCoeff(); }
};

// Mass properties of the solid ellipsoid: ellipsoid_mass_properties(semi_axes) in
// soydem/shapes.hpp (per unit density, as for sphere unions).

// Pass as `warm_start` when there is no previous solution.
constexpr double kEllipsoidColdStart = -1.0;

// The result of every ellipsoid contact query. Body A is always the ellipsoid argument
// (the first one for a pair); body B is the other ellipsoid, the sphere or the wall.
struct EllipsoidContact {
  bool touching = false;       // overlap > 0
  // Signed overlap [m]: > 0 penetration depth (the shortest translation that separates
  // the bodies, see docs), < 0 minus the gap. Exact only when overlap > -margin; when
  // the pair is rejected earlier it is an upper bound that is <= -margin.
  double overlap = 0;
  Vec3 normal{Vec3::Zero()};   // unit, from B towards A (for walls: from the wall to the particle)
  Vec3 point{Vec3::Zero()};    // contact point, world: the midpoint of point_a and point_b for
                               // particle pairs, the point on the wall surface for walls
  Vec3 point_a{Vec3::Zero()};  // deepest point of A's surface (towards B)
  Vec3 point_b{Vec3::Zero()};  // deepest point of B's surface (towards A)
  // Effective Hertz radius R = 1/sqrt(det(K_A + K_B)), K the surfaces' curvature tensors
  // at point_a and point_b in the common tangent plane (walls: K_B = 0). Equals
  // R_A R_B/(R_A + R_B) for spheres.
  double radius = 0;
  double warm_start = kEllipsoidColdStart;  // pair: the Perram-Wertheim lambda, pass it back next step
  std::uint32_t feature = 0;   // triangle: 0 face, 1..3 edge (v_i, v_i+1), 4..6 vertex v_i
  double parameter = 0;        // line: (point - line point).direction; circle: the angle of
                               // the contact; cylinder: axial coordinate of point_a
  double pw_scale = 0;         // pair: Perram-Wertheim scale mu = sqrt(F) (< 1 overlapping)
  int iterations = 0;          // pair: Newton iterations of the common-normal refinement
};

// Perram-Wertheim contact function F(A,B) = max over lambda in (0,1) of
// lambda (1-lambda) r^T [(1-lambda) M_A + lambda M_B]^-1 r, r = c_B - c_A.
// F < 1 overlapping, F = 1 touching, F > 1 apart; sqrt(F) is the factor by which both
// ellipsoids, scaled about their centres, just touch. Returns F and the maximising lambda.
struct PerramWertheimResult {
  double contact_function = 0;
  double lambda = 0.5;
  Vec3 normal_guess{Vec3::UnitX()};  // unit, from A towards B: normal of the scaled pair at contact
  int iterations = 0;                 // of the safeguarded Newton solve for lambda
};
PerramWertheimResult perram_wertheim(const Ellipsoid& a, const Ellipsoid& b,
                                     double warm_start = kEllipsoidColdStart);

// Ellipsoid A against ellipsoid B. Pairs further apart than `margin` are rejected cheaply
// (bounding spheres, the slab across the centre line, then the PW scale); otherwise every
// field is exact to ~1e-12 relative. `last_normal`: for a pair that touched at the last step,
// that step's `normal` (unit); the common normal is then sought from it, without the slab and
// Perram-Wertheim (and the pair is rejected when it is apart along it by more than the margin).
// Zero (the default) for any other pair.
EllipsoidContact ellipsoid_ellipsoid_contact(const Ellipsoid& a, const Ellipsoid& b,
                                             double margin = 0,
                                             double warm_start = kEllipsoidColdStart,
                                             const Vec3& last_normal = Vec3::Zero());

// Ellipsoid A against a sphere B (centre, radius). Closed form up to one 1-D root.
EllipsoidContact ellipsoid_sphere_contact(const Ellipsoid& a, const Vec3& center, double radius);

// Ellipsoid against the plane through `plane_point` with unit normal `plane_normal`
// (towards the particle side). Closed form; `touching` is false when the whole
// ellipsoid is behind the plane (the sphere-wall convention).
EllipsoidContact ellipsoid_plane_contact(const Ellipsoid& a, const Vec3& plane_point,
                                         const Vec3& plane_normal);

// Ellipsoid against the triangle (v0, v1, v2), two-sided: the face normal is taken on the
// side of the ellipsoid centre. Overlap = -min over the triangle of the signed distance to
// the ellipsoid; the minimising feature is reported in `feature`. As for the pairs, the
// result is exact only when overlap > -margin: features that cannot reach that (the plane,
// or an edge's line, too far from the ellipsoid) are not solved, and the overlap is then an
// upper bound that is <= -margin.
EllipsoidContact ellipsoid_triangle_contact(const Ellipsoid& a, const Vec3& v0, const Vec3& v1,
                                            const Vec3& v2,
                                            double margin = std::numeric_limits<double>::infinity());

// Ellipsoid against the straight line through `point` with unit `direction`
// (an edge without end points): the exact common normal via the ellipsoid's shadow.
// `line_parameter` receives (contact point - point).direction.
EllipsoidContact ellipsoid_line_contact(const Ellipsoid& a, const Vec3& point,
                                        const Vec3& direction, double* line_parameter = nullptr);

// Ellipsoid against a circle (a hole's rim): centre, unit axis, unit reference direction
// e1 (orthogonal to the axis; angles are measured from it towards axis x e1) and radius.
// Appends one contact per local minimum, along the circle, of the signed distance to the
// ellipsoid whose overlap is > -margin (an ellipsoid lying across a hole touches the rim
// twice). `parameter` is the angle in [0, 2 pi), `feature` the index in the list.
void ellipsoid_circle_contacts(const Ellipsoid& a, const Vec3& center, const Vec3& axis,
                               const Vec3& e1, double radius, double margin,
                               std::vector<EllipsoidContact>& out);

// Ellipsoid inside an infinite cylinder (a hole's wall, touched from the inside): one contact
// per local maximum of the distance from the axis over the ellipsoid whose overlap
// (that distance minus the radius) is > -margin. `parameter` is the axial coordinate of the
// ellipsoid's contact point relative to `axis_point`, so the caller can keep only those
// within the wall's extent.
void ellipsoid_cylinder_inner_contacts(const Ellipsoid& a, const Vec3& axis_point,
                                       const Vec3& axis, double radius, double margin,
                                       std::vector<EllipsoidContact>& out);

// Ellipsoid outside an infinite solid cylinder (a post, a tube seen from outside): the exact
// signed overlap = radius - (signed distance from the axis to the ellipsoid's shadow across
// the axis), one contact (the body pair is convex). `parameter` as for the inner wall.
EllipsoidContact ellipsoid_cylinder_outer_contact(const Ellipsoid& a, const Vec3& axis_point,
                                                  const Vec3& axis, double radius);

// Closest point of the ellipsoid surface to p (Eberly's robust root-finding method).
struct EllipsoidClosestPoint {
  Vec3 point{Vec3::Zero()};   // on the surface, world
  Vec3 normal{Vec3::Zero()};  // unit outward surface normal at `point`
  double signed_distance = 0; // |p - point|, negative when p is inside
};
EllipsoidClosestPoint closest_point_on_ellipsoid(const Ellipsoid& a, const Vec3& p);

// Same in 2-D for the ellipse x^2/e0^2 + y^2/e1^2 = 1 (any e0, e1 > 0), query y.
struct EllipseClosestPoint {
  Eigen::Vector2d point{Eigen::Vector2d::Zero()};
  Eigen::Vector2d normal{Eigen::Vector2d::Zero()};
  double signed_distance = 0;
};
EllipseClosestPoint closest_point_on_ellipse(double e0, double e1, const Eigen::Vector2d& y);

// The surface point with outward unit normal n (the support point in direction n).
Vec3 ellipsoid_support_point(const Ellipsoid& a, const Vec3& unit_normal);
// The farthest that a support point in a direction across the unit axis e lies from the centre
// along e: max over unit r with r.e = 0 of e.(ellipsoid_support_point(a, r) - center). Zero
// when e is a principal axis. (A hole wall's contact point is such a support point.)
double ellipsoid_support_height_across(const Ellipsoid& a, const Vec3& unit_axis);
// Radius from the Gaussian curvature at the surface point with outward normal n:
// 1/sqrt(K) = a b c / (n^T M n).
double ellipsoid_gaussian_radius(const Ellipsoid& a, const Vec3& unit_normal);
// Curvature tensor (second fundamental form) at the surface point with outward normal n,
// in the tangent basis (t1, t2) (both unit, orthogonal to n and to each other).
Eigen::Matrix2d ellipsoid_curvature_tensor(const Ellipsoid& a, const Vec3& unit_normal,
                                           const Vec3& t1, const Vec3& t2);

}  // namespace soydem
