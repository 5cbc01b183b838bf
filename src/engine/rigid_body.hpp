// Rigid-body rotation: the free-rotor splitting used by the integrator (norm-preserving,
// symplectic; Dullweber, Leimkuhler & McLachlan 1997, the scheme behind LAMMPS' NO_SQUISH).
#pragma once

#include "soydem/types.hpp"

#include <cmath>

namespace soydem::engine {

// The series for |x| < 1e-3 (next terms: x^7/5040 and x^8/40320, below 1e-24 relative), with
// products by the reciprocals, not divisions (a division costs ~10 multiplications).
[[gnu::always_inline]] inline void sin_cos_series(double x, double& s, double& c) {
  const double x2 = x * x;
  s = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0)));
  c = 1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0)));
}

// sin and cos of x; the per-step rotation angles are tiny, where a short series is exact to
// round-off and several times cheaper than the library call.
inline void sin_cos(double x, double& s, double& c) {
  if (std::abs(x) < 1e-3) {
    sin_cos_series(x, s, c);
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

// The state of N bodies' free rotation, one array per component: written so that the compiler
// turns each line of the splitting into one SIMD operation over the N bodies. Every lane does
// exactly the operations of the one-body step (N = 1), so a body's result is the same bits
// whether it went through a batch or alone (tests/verification/test_engine_rigid_body.cpp).
template <int N>
struct RotorBatch {
  double pi[3][N];   // body-frame angular momentum
  double q[4][N];    // orientation w, x, y, z
  double inv[3][N];  // principal inverse moments
};

// Exact rotation about body axis K by the angle h * pi_K / I_K: the body-frame angular
// momentum rotates backwards, the orientation forwards, so R(q) pi (world L) is unchanged.
template <int K, int N>
[[gnu::always_inline]] inline void rotate_about_body_axis(double h, RotorBatch<N>& b) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  // Half angles, their sines and cosines by sin_cos's series, and the test of the series'
  // range, each in its own loop over the lanes: one loop doing all three (with a short-circuit
  // test) kept them to one lane at a time, and the free rotation ran twice as long.
  double x[N], hs[N], hc[N];
  for (int l = 0; l < N; ++l) x[l] = 0.5 * (h * b.pi[K][l] * b.inv[K][l]);
  for (int l = 0; l < N; ++l) sin_cos_series(x[l], hs[l], hc[l]);
  bool all_small = true;
  for (int l = 0; l < N; ++l) all_small &= std::abs(x[l]) < 1e-3;
  if (!all_small)
    for (int l = 0; l < N; ++l) sin_cos(x[l], hs[l], hc[l]);
  for (int l = 0; l < N; ++l) {
    const double c = hc[l] * hc[l] - hs[l] * hs[l], s = 2.0 * hs[l] * hc[l];  // of the whole angle
    const double pi_i = b.pi[I][l], pi_j = b.pi[J][l];
    b.pi[I][l] = c * pi_i + s * pi_j;
    b.pi[J][l] = -s * pi_i + c * pi_j;
    // q * (hc, hs e_K), written out: half the multiplications of a general product.
    const double w = b.q[0][l], vk = b.q[1 + K][l], vi = b.q[1 + I][l], vj = b.q[1 + J][l];
    b.q[0][l] = w * hc[l] - hs[l] * vk;
    b.q[1 + K][l] = vk * hc[l] + w * hs[l];
    b.q[1 + I][l] = vi * hc[l] + hs[l] * vj;  // e_K x-terms of v x (hs e_K)
    b.q[1 + J][l] = vj * hc[l] - hs[l] * vi;
  }
}

// One free-rotation step of length dt: x(dt/2) y(dt/2) z(dt) y(dt/2) x(dt/2), then the norm of
// q reset (only round-off drift: each factor is a unit quaternion).
template <int N>
inline void free_rotation(double dt, RotorBatch<N>& b) {
  rotate_about_body_axis<0>(0.5 * dt, b);
  rotate_about_body_axis<1>(0.5 * dt, b);
  rotate_about_body_axis<2>(dt, b);
  rotate_about_body_axis<1>(0.5 * dt, b);
  rotate_about_body_axis<0>(0.5 * dt, b);
  double inv_n[N];
  for (int l = 0; l < N; ++l)
    inv_n[l] = b.q[0][l] * b.q[0][l] + b.q[1][l] * b.q[1][l] + b.q[2][l] * b.q[2][l] + b.q[3][l] * b.q[3][l];
  // Plain roots and divisions, which the compiler vectorises exactly: Eigen's 8-wide packet root
  // (AVX-512, EIGEN_FAST_MATH) is an rsqrt approximation refined by Newton steps, not the
  // correctly rounded root, and a batch would then differ from one body alone in the last bits.
  for (int l = 0; l < N; ++l) inv_n[l] = 1.0 / std::sqrt(inv_n[l]);
  for (int c = 0; c < 4; ++c)
    for (int l = 0; l < N; ++l) b.q[c][l] *= inv_n[l];
}

// The batch's lane l from / to the body's own records.
template <int N>
inline void load_rotor(RotorBatch<N>& b, int l, const Vec3& inv_inertia, const Vec3& pi, const Quat& q) {
  for (int c = 0; c < 3; ++c) {
    b.pi[c][l] = pi[c];
    b.inv[c][l] = inv_inertia[c];
  }
  b.q[0][l] = q.w();
  b.q[1][l] = q.x();
  b.q[2][l] = q.y();
  b.q[3][l] = q.z();
}

template <int N>
inline void store_rotor(const RotorBatch<N>& b, int l, Vec3& pi, Quat& q) {
  for (int c = 0; c < 3; ++c) pi[c] = b.pi[c][l];
  q = Quat(b.q[0][l], b.q[1][l], b.q[2][l], b.q[3][l]);
}

// One body.
inline void free_rotation(double dt, const Vec3& inv_inertia, Vec3& pi, Quat& q) {
  RotorBatch<1> b;
  load_rotor(b, 0, inv_inertia, pi, q);
  free_rotation(dt, b);
  store_rotor(b, 0, pi, q);
}

// The same step for N bodies whose three principal moments are equal (spheres; the moment in
// inv[0]): the angular velocity pi / I is then fixed in the body frame, the exact motion is a
// rotation about it by |omega| dt and pi does not change. One factor instead of the five of the
// splitting. A body that does not turn keeps its orientation untouched (no renormalisation).
// Not inlined, and a lone body goes through a batch of kRotorLanes too: one compiled copy,
// so a body gets the same bits wherever it falls (the compiler may fuse the products of an
// inlined copy differently).
// Eight lanes (one AVX-512 register of doubles): each body's splitting is one long chain of
// dependent operations, and eight chains side by side hide more of its latency than four
// (the bench bed's step +2-3 %, single spheres +3 %; bench/RESULTS.md, 2026-12-24).
constexpr int kRotorLanes = 8;
template <int N>
[[gnu::noinline]] inline void free_rotation_isotropic(double dt, RotorBatch<N>& b) {
  double n2[N], n[N], x[N], hs[N], hc[N];
  for (int l = 0; l < N; ++l) n2[l] = b.pi[0][l] * b.pi[0][l] + b.pi[1][l] * b.pi[1][l] + b.pi[2][l] * b.pi[2][l];
  for (int l = 0; l < N; ++l) n[l] = std::sqrt(n2[l]);  // not Eigen's packet root (see free_rotation)
  for (int l = 0; l < N; ++l) x[l] = 0.5 * dt * b.inv[0][l] * n[l];
  for (int l = 0; l < N; ++l) sin_cos_series(x[l], hs[l], hc[l]);
  bool all_small = true;
  for (int l = 0; l < N; ++l) all_small &= std::abs(x[l]) < 1e-3;
  if (!all_small)
    for (int l = 0; l < N; ++l) sin_cos(x[l], hs[l], hc[l]);
  double q[4][N], inv_norm[N];
  for (int l = 0; l < N; ++l) {
    // q * (hc, hs pi / |pi|), written out.
    const double ex = n2[l] > 0 ? hs[l] * b.pi[0][l] / n[l] : 0.0, ey = n2[l] > 0 ? hs[l] * b.pi[1][l] / n[l] : 0.0,
                 ez = n2[l] > 0 ? hs[l] * b.pi[2][l] / n[l] : 0.0;
    const double w = b.q[0][l], vx = b.q[1][l], vy = b.q[2][l], vz = b.q[3][l];
    q[0][l] = w * hc[l] - (vx * ex + vy * ey + vz * ez);
    q[1][l] = w * ex + hc[l] * vx + (vy * ez - vz * ey);
    q[2][l] = w * ey + hc[l] * vy + (vz * ex - vx * ez);
    q[3][l] = w * ez + hc[l] * vz + (vx * ey - vy * ex);
    inv_norm[l] = q[0][l] * q[0][l] + q[1][l] * q[1][l] + q[2][l] * q[2][l] + q[3][l] * q[3][l];
  }
  for (int l = 0; l < N; ++l) inv_norm[l] = 1.0 / std::sqrt(inv_norm[l]);
  for (int c = 0; c < 4; ++c)
    for (int l = 0; l < N; ++l) b.q[c][l] = n2[l] > 0 ? q[c][l] * inv_norm[l] : b.q[c][l];
}

// One body (the other lanes do not turn).
inline void free_rotation_isotropic(double dt, double inv_inertia, const Vec3& pi, Quat& q) {
  RotorBatch<kRotorLanes> b;
  load_rotor(b, 0, Vec3::Constant(inv_inertia), pi, q);
  for (int l = 1; l < kRotorLanes; ++l) load_rotor(b, l, Vec3::Constant(inv_inertia), Vec3::Zero(), q);
  free_rotation_isotropic(dt, b);
  Vec3 pi_unchanged;
  store_rotor(b, 0, pi_unchanged, q);
}

}  // namespace soydem::engine
