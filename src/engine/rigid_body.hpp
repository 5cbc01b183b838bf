// Rigid-body rotation: the free-rotor splitting used by the integrator (norm-preserving,
// symplectic; Dullweber, Leimkuhler & McLachlan 1997, the scheme behind LAMMPS' NO_SQUISH).
#pragma once

#include "soydem/types.hpp"

#include <cmath>

namespace soydem::engine {

// sin and cos of x; the per-step rotation angles are tiny, where a short series is exact to
// round-off and several times cheaper than the library call.
inline void sin_cos(double x, double& s, double& c) {
  if (std::abs(x) < 1e-3) {
    const double x2 = x * x;  // next terms: x^7/5040 and x^8/40320, below 1e-24 relative
    s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
    c = 1.0 - 0.5 * x2 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0));
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

// Exact rotation about body axis k by the angle h * pi_k / I_k: the body-frame angular
// momentum rotates backwards, the orientation forwards, so R(q) pi (world L) is unchanged.
[[gnu::always_inline]] inline void rotate_about_body_axis(int k, double h, const Vec3& inv_inertia, Vec3& pi, Quat& q) {
  const double angle = h * pi[k] * inv_inertia[k];
  if (angle == 0.0) return;
  double hs, hc;
  sin_cos(0.5 * angle, hs, hc);
  const double c = hc * hc - hs * hs, s = 2.0 * hs * hc;  // of the whole angle
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double pi_i = pi[i], pi_j = pi[j];
  pi[i] = c * pi_i + s * pi_j;
  pi[j] = -s * pi_i + c * pi_j;
  // q * (hc, hs e_k), written out: half the multiplications of a general product.
  const double w = q.w();
  Vec3 v = q.vec();
  const Vec3 vk = v;
  q.w() = w * hc - hs * vk[k];
  v *= hc;
  v[k] += w * hs;
  v[i] += hs * vk[j];  // e_k x-terms of v x (hs e_k)
  v[j] -= hs * vk[i];
  q.vec() = v;
}

// One free-rotation step of length dt: x(dt/2) y(dt/2) z(dt) y(dt/2) x(dt/2).
inline void free_rotation(double dt, const Vec3& inv_inertia, Vec3& pi, Quat& q) {
  rotate_about_body_axis(0, 0.5 * dt, inv_inertia, pi, q);
  rotate_about_body_axis(1, 0.5 * dt, inv_inertia, pi, q);
  rotate_about_body_axis(2, dt, inv_inertia, pi, q);
  rotate_about_body_axis(1, 0.5 * dt, inv_inertia, pi, q);
  rotate_about_body_axis(0, 0.5 * dt, inv_inertia, pi, q);
  q.normalize();  // only removes round-off drift; each factor is a unit quaternion
}

// The same step for a body whose three principal moments are equal (a sphere): the angular
// velocity pi / I is then fixed in the body frame, the exact motion is a rotation about it by
// |omega| dt and pi does not change. One factor instead of the five of the splitting.
inline void free_rotation_isotropic(double dt, double inv_inertia, const Vec3& pi, Quat& q) {
  const double n2 = pi.squaredNorm();
  if (n2 == 0.0) return;
  const double n = std::sqrt(n2);
  double hs, hc;
  sin_cos(0.5 * dt * inv_inertia * n, hs, hc);
  q = q * Quat(hc, hs * pi.x() / n, hs * pi.y() / n, hs * pi.z() / n);
  q.normalize();
}

}  // namespace soydem::engine
