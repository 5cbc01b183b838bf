// What a contact law sees of one contact, and what it returns. Shared by all laws.
#pragma once

#include "soydem/contact_model.hpp"
#include "soydem/types.hpp"

#include <algorithm>
#include <cmath>

namespace soydem::contact {

// Geometry and motion of one sub-contact. "a" is the first body; for walls "b" is the wall.
struct Kinematics {
  double overlap = 0;          // > 0
  Vec3 normal{Vec3::Zero()};   // unit, from b towards a: the normal force on a is +fn * normal
  Vec3 v_rel{Vec3::Zero()};    // velocity of a's material point at the contact minus b's
  double r_eff = 0;            // R* = 1/(1/ra + 1/rb)
  double m_eff = 0;            // m* of the two whole bodies (wall: infinite mass)
  double dt = 0;
};

// Contact stiffnesses at the current overlap; used to rescale damping of simultaneous
// sub-contacts (MultiContact::Restitution) before the force is evaluated.
struct Stiffness {
  double normal = 0;
  double tangential = 0;
};

struct NormalTangentialForce {
  Vec3 force{Vec3::Zero()};  // on a (b gets -force), normal + tangential
  double fn = 0;             // signed normal force (may be < 0 only with attractive_normal_force)
  double normal_stiffness = 0;
};

// Tangential spring bookkeeping shared by the laws: rotate the stored displacement into the
// current tangent plane (keeping its length), add this step's slip, apply Coulomb's limit.
// Inlined by force: it is the hottest call of the step and GCC otherwise keeps it out of line.
[[gnu::always_inline]] inline Vec3 tangential_force_with_history(Vec3& xi, const Vec3& n, const Vec3& vt,
                                                                 double dt, double k_t, double c_t, double mu,
                                                                 double fn) {
  const double len2_before = xi.squaredNorm();
  if (len2_before > 0) {
    const double inv_len2 = 1.0 / len2_before;  // from the stored spring: ready early
    const double along = xi.dot(n);
    xi -= along * n;
    // Back to the old length: the factor is (1 - e)^(-1/2) with e = along^2 / |xi|^2. The normal
    // turns little in one step (e ~ 1e-12 in a settled bed, 1e-8 in a lively one), and below
    // 1e-6 three terms of the series are exact to round-off (the next is 5/16 e^3); this keeps a
    // division and a root off the chain that waits for the geometry.
    const double e = along * along * inv_len2;
    if (e < 1e-6) {
      xi *= 1.0 + e * (0.5 + 0.375 * e);
    } else {
      const double len2_after = xi.squaredNorm();
      if (len2_after > 0) xi *= std::sqrt(len2_before / len2_after);  // one root keeps the length
    }
  }
  xi += vt * dt;
  Vec3 ft = -k_t * xi - c_t * vt;
  const double limit = mu * std::max(fn, 0.0);
  const double ft_len2 = ft.squaredNorm();
  if (ft_len2 > limit * limit) {
    // Sliding: the force is the Coulomb limit and the spring alone is set to carry it.
    // (Rescaling so that spring + damping give the limit, as some codes do, makes the
    // spring point along the slip when the damping term exceeds the limit at first touch,
    // and friction then reverses for a while: Chung & Ooi test 6 catches that.)
    ft *= limit / std::sqrt(ft_len2);
    xi = k_t > 0 ? Vec3(-ft / k_t) : Vec3::Zero();
  }
  return ft;
}

}  // namespace soydem::contact
