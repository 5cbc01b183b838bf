// Sub-contacts laid out for the laws' SIMD evaluation: one array per quantity, kLanes contacts
// at a time. A law's evaluate() reads and writes one lane l of the block with plain scalar code
// and no branch (every case computed, the right one selected), so that the engine's loop over the
// lanes (ForceKernel::evaluate_lanes) becomes vector instructions: four to eight contacts per root and
// division instead of one (bench/RESULTS.md, 2026-12-17 fifth session).
#pragma once

#include "soydem/contact_model.hpp"
#include "soydem/types.hpp"

#include <cmath>

namespace soydem::contact {

// A vector of one lane, by value: a plain struct (not an Eigen type, whose aggregate copies keep
// GCC from vectorising the lane loop).
struct Lane3 {
  double x, y, z;
};
[[gnu::always_inline]] inline Lane3 operator+(Lane3 a, Lane3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
[[gnu::always_inline]] inline Lane3 operator-(Lane3 a, Lane3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
[[gnu::always_inline]] inline Lane3 operator-(Lane3 a) { return {-a.x, -a.y, -a.z}; }
[[gnu::always_inline]] inline Lane3 operator*(double s, Lane3 a) { return {s * a.x, s * a.y, s * a.z}; }
[[gnu::always_inline]] inline double dot(Lane3 a, Lane3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
[[gnu::always_inline]] inline Lane3 cross(Lane3 a, Lane3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// c ? a : b, per component (a select, not a branch).
[[gnu::always_inline]] inline Lane3 pick(bool c, Lane3 a, Lane3 b) {
  return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}

struct ContactLanes {
  // 32 lanes: four AVX-512 or eight AVX2 vectors, and a block (~12 KB) that stays in L1.
  static constexpr int kLanes = 32;
  using Scalars = double[kLanes];
  using Vectors = double[3][kLanes];

  // In: the contact, from the engine. A lane is either a contact's geometry as it is (a wall
  // contact, an ellipsoid pair) or, with sphere_pair = 1, two spheres' raw geometry that the lane
  // loop completes (contact_geometry below): then `normal` holds pa - pb, `overlap` and `r_eff`
  // the radii ra and rb, and the arms run from each body's centre of mass to sphere b's centre.
  Scalars sphere_pair;
  int pair[kLanes];  // the material pair: its index in the parameter table of the evaluation
  Scalars overlap;  // > 0 (a padding lane may hold anything finite)
  Scalars r_eff;    // R*
  Scalars m_eff;    // m* of the two bodies (wall: the body's mass)
  Scalars scale_n;  // damping rescales of simultaneous sub-contacts (1 for a lone one)
  Scalars scale_t;
  Vectors normal;   // unit, from b towards a
  Vectors arm_a;    // from each body's centre of mass to the contact point (wall: 0)
  Vectors arm_b;
  Vectors dv;       // velocity of a's centre of mass minus b's (wall: minus the wall's at the point)
  Vectors omega_a;  // angular velocities (wall: the wall's)
  Vectors omega_b;
  // In, for the rolling laws that need them (ForceKernel fills only those).
  Vectors spin_axis_a;  // omega / |omega| of each body (rolling_cdt.hpp)
  Vectors spin_axis_b;
  Scalars rolling_inertia;  // rolling_epsd.hpp
  // In and out: the contact's history.
  Vectors tangential;   // ContactHistory::tangential
  Vectors rolling;      // ContactHistory::rolling
  // Out: force on a (b gets minus it) and the torques about each body's centre of mass.
  Vectors force;
  Vectors torque_a;
  Vectors torque_b;

  // Lane l of a vector array. Through the array's first row: GCC does not vectorise loads and
  // stores through a reference to the whole double[3][kLanes].
  [[gnu::always_inline]] static Lane3 at(const Vectors& v, int l) {
    const double* p = v[0];
    return {p[l], p[kLanes + l], p[2 * kLanes + l]};
  }
  [[gnu::always_inline]] static void put(Vectors& v, int l, Lane3 a) {
    double* p = v[0];
    p[l] = a.x;
    p[kLanes + l] = a.y;
    p[2 * kLanes + l] = a.z;
  }
  [[gnu::always_inline]] static void put(Vectors& v, int l, const Vec3& a) { put(v, l, Lane3{a.x(), a.y(), a.z()}); }
  [[gnu::always_inline]] static Vec3 vec(const Vectors& v, int l) {
    const Lane3 a = at(v, l);
    return {a.x, a.y, a.z};
  }
};

// Lane l's contact as the laws see it, completed by contact_geometry().
struct LaneContact {
  double overlap, r_eff, m_eff, scale_n, scale_t;
  Lane3 normal, arm_a, arm_b, v_rel;  // v_rel: a's material point at the contact minus b's
};

// Two spheres' closed form for a sphere_pair lane (the normal from b to a, the point midway
// through the overlap), the lane as it is otherwise; then the relative velocity at the point.
[[gnu::always_inline]] inline LaneContact contact_geometry(const ContactLanes& c, int l) {
  const bool raw = c.sphere_pair[l] != 0;
  const Lane3 d = ContactLanes::at(c.normal, l);
  const double dist2 = dot(d, d);
  const double dist = std::sqrt(dist2 > 0 ? dist2 : 1.0);
  const double ra = c.overlap[l], rb = c.r_eff[l], reach = ra + rb;
  const double overlap = reach - dist;
  const Lane3 n = {d.x / dist, d.y / dist, d.z / dist};
  const double lift = rb - 0.5 * overlap;  // from sphere b's centre to the point, along n
  const Lane3 arm_a = ContactLanes::at(c.arm_a, l), arm_b = ContactLanes::at(c.arm_b, l);
  LaneContact k;
  k.overlap = raw ? overlap : c.overlap[l];
  k.r_eff = raw ? ra * rb / (reach != 0 ? reach : 1.0) : c.r_eff[l];
  k.m_eff = c.m_eff[l];
  k.scale_n = c.scale_n[l];
  k.scale_t = c.scale_t[l];
  k.normal = pick(raw, n, d);
  k.arm_a = pick(raw, arm_a + lift * n, arm_a);
  k.arm_b = pick(raw, arm_b + lift * n, arm_b);
  k.v_rel = ContactLanes::at(c.dv, l) + cross(ContactLanes::at(c.omega_a, l), k.arm_a) -
            cross(ContactLanes::at(c.omega_b, l), k.arm_b);
  return k;
}

// What a normal-tangential law returns for its lane (its history it writes into the block).
struct LaneForce {
  Lane3 force;             // on a: normal + tangential
  double fn;               // signed normal force (may be < 0 only with attractive_normal_force)
  double normal_stiffness; // tangent normal stiffness at this overlap (for the rolling laws)
};

// And a rolling law.
struct LaneTorques {
  Lane3 on_a, on_b;
};

}  // namespace soydem::contact
