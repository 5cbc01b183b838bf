// Ellipsoid against a line and a triangle (face / edge / vertex), exact up to the 1-D roots
// of Eberly's point-to-ellipse(oid) solver. See docs/ellipsoid.md.
#include "soydem/ellipsoid.hpp"

#include "geometry/ellipsoid_internal.hpp"

#include <cmath>
#include <limits>

namespace soydem {

namespace {

// Wall contact whose ellipsoid surface point has outward normal `outward`.
void finish_wall_contact(const Ellipsoid& a, const Vec3& outward, const Vec3& wall_point,
                         const Vec3& ellipsoid_point, double overlap, EllipsoidContact& r) {
  r.overlap = overlap;
  r.normal = -outward;
  r.point = wall_point;
  r.point_b = wall_point;
  r.point_a = ellipsoid_point;
  r.radius = ellipsoid_gaussian_radius(a, outward);
  r.touching = overlap > 0;
}

}  // namespace

EllipsoidContact ellipsoid_line_contact(const Ellipsoid& a, const Vec3& point,
                                        const Vec3& direction, double* line_parameter) {
  // Seen along the line, the ellipsoid's shadow is the ellipse with covariance P M P and the
  // line is a point: the 2-D point-to-ellipse distance gives the common normal exactly.
  const Vec3 e = direction.normalized();
  const detail::Shadow sh = detail::shadow_along(a, e, point);
  const EllipseClosestPoint cp = closest_point_on_ellipse(sh.sigma[0], sh.sigma[1], sh.y);
  const Vec3 outward = sh.lift(cp.normal).normalized();
  const Vec3 ellipsoid_point = ellipsoid_support_point(a, outward);
  const double s = (ellipsoid_point - point).dot(e);
  if (line_parameter) *line_parameter = s;
  EllipsoidContact r;
  finish_wall_contact(a, outward, point + s * e, ellipsoid_point, -cp.signed_distance, r);
  r.parameter = s;
  return r;
}

namespace detail {

TriangleFace triangle_face(const Vec3& v0, const Vec3& v1, const Vec3& v2) {
  Vec3 n = (v1 - v0).cross(v2 - v0);
  const double twice_area = n.norm();
  const double longest = std::max({(v1 - v0).norm(), (v2 - v1).norm(), (v0 - v2).norm()});
  TriangleFace f;
  f.has_face = twice_area > 1e-12 * longest * longest;
  if (f.has_face) f.unit_normal = n / twice_area;
  return f;
}

EllipsoidContact ellipsoid_triangle_contact(const Ellipsoid& a, const Mat3& covariance, const Vec3 (&v)[3],
                                            const TriangleFace& face_of, double margin) {
  EllipsoidContact best;
  best.overlap = -std::numeric_limits<double>::infinity();

  // Face: the deepest point of the ellipsoid towards the plane, if it projects inside.
  if (face_of.has_face) {
    const Vec3& n = face_of.unit_normal;
    const Vec3 towards_centre = (a.center - v[0]).dot(n) < 0 ? Vec3(-n) : n;
    const EllipsoidContact face = plane_contact(a, covariance, v[0], towards_centre);
    // Every point of the triangle lies in the plane, so no feature of it overlaps more than the
    // plane does (each overlap is the shortest translation that frees the ellipsoid from that
    // feature, and the plane's frees it from all of them). Tested before the projection: the
    // answer is the plane's either way (touching false, feature 0).
    if (face.overlap <= -margin) {
      best = face;
      best.touching = false;
      return best;
    }
    const Vec3& x = face.point;
    bool inside = true;
    for (int i = 0; i < 3 && inside; ++i) {
      const Vec3& p = v[i];
      const Vec3& q = v[(i + 1) % 3];
      inside = (q - p).cross(x - p).dot(n) >= 0;  // winding normal, not the flipped one
    }
    if (inside) {
      best = face;
      best.touching = face.overlap > 0;
      best.feature = 0;
      return best;
    }
  }
  // The ellipsoid lies inside its bounding sphere, so an edge's line (and its end points) can
  // overlap it by no more than the sphere's overlap with the line: a line farther than
  // `reach` from the centre needs no solve (two of a face's three edges, mostly).
  const double reach = a.max_semi_axis() + margin;
  // Otherwise the minimum of the (convex) signed distance lies on the boundary: on an edge
  // interior, or else at the end point nearest to the line's minimum.
  for (int i = 0; i < 3; ++i) {
    const Vec3& p = v[i];
    const Vec3& q = v[(i + 1) % 3];
    const double len = (q - p).norm();
    EllipsoidContact c;
    double s = 0;
    bool at_vertex = len <= 0;
    int vertex = i;
    if (!at_vertex) {
      const Vec3 dir = (q - p) / len;
      const Vec3 off = a.center - p;
      const double line_distance2 = (off - off.dot(dir) * dir).squaredNorm();
      if (line_distance2 >= reach * reach) {
        const double bound = a.max_semi_axis() - std::sqrt(line_distance2);  // <= -margin
        if (bound > best.overlap) {
          best = EllipsoidContact{};
          best.overlap = bound;
          best.feature = 1 + i;
        }
        continue;
      }
      c = ellipsoid_line_contact(a, p, dir, &s);
      c.feature = 1 + i;
      if (s < 0 || s > len) {
        at_vertex = true;
        vertex = s < 0 ? i : (i + 1) % 3;
      }
    }
    if (at_vertex) {
      const EllipsoidClosestPoint cp = closest_point_on_ellipsoid(a, v[vertex]);
      finish_wall_contact(a, cp.normal, v[vertex], cp.point, -cp.signed_distance, c);
      c.feature = 4 + vertex;
    }
    if (c.overlap > best.overlap) best = c;
  }
  return best;
}

}  // namespace detail

EllipsoidContact ellipsoid_triangle_contact(const Ellipsoid& a, const Vec3& v0, const Vec3& v1,
                                            const Vec3& v2, double margin) {
  const Vec3 v[3] = {v0, v1, v2};
  return detail::ellipsoid_triangle_contact(a, a.covariance(), v, detail::triangle_face(v0, v1, v2), margin);
}

}  // namespace soydem
