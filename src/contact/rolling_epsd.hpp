// Elastic-plastic spring-dashpot rolling resistance (Ai, Chen, Rotter & Ooi 2011, model C;
// LIGGGHTS "epsd"): a rolling spring k_r = 2.25 kn mu_r^2 R*^2 on the relative rolling
// rotation, capped at mu_r R* Fn (full mobilisation), with viscous damping
// C_r = eta_r 2 sqrt(I_r k_r) while the spring is below its cap. Gives static piles.
#pragma once

#include "contact/rolling.hpp"

#include <algorithm>

#include <cmath>

namespace soydem::contact {

struct RollingEpsd {
  static constexpr bool has_history = true;
  static constexpr bool needs_spin_axes = false;
  static constexpr bool needs_rolling_inertia = true;

  // fn and normal_stiffness, the normal law's at lane l's contact k; the stored torque is updated
  // in the block. Without branches (contact_lanes.hpp).
  [[gnu::always_inline]] static LaneTorques evaluate(const PairParameters& p, const LaneContact& k, ContactLanes& c,
                                                     int l, double fn, double normal_stiffness, double dt) {
    const Lane3 n = k.normal;
    Lane3 w_rel = ContactLanes::at(c.omega_a, l) - ContactLanes::at(c.omega_b, l);
    w_rel = w_rel - dot(w_rel, n) * n;  // rolling only; twisting is not resisted
    const double r_eff = k.r_eff;
    const double k_r = 2.25 * normal_stiffness * p.rolling_friction * p.rolling_friction * r_eff * r_eff;
    // Keep the stored torque in the current tangent plane, at its length.
    const Lane3 m0 = ContactLanes::at(c.rolling, l);
    const double len = std::sqrt(dot(m0, m0));
    const Lane3 in_plane = m0 - dot(m0, n) * n;
    const double len2 = std::sqrt(dot(in_plane, in_plane));
    const Lane3 carried = pick(len > 0, pick(len2 > 0, (len / (len2 > 0 ? len2 : 1.0)) * in_plane, in_plane), m0);
    const Lane3 m = carried - (k_r * dt) * w_rel;
    const double cap = p.rolling_friction * r_eff * std::max(fn, 0.0);
    const double mlen = std::sqrt(dot(m, m));
    const bool mobilised = mlen > cap;  // fully: plastic rolling, no damping
    const Lane3 m_capped = (cap / (mobilised ? mlen : 1.0)) * m;
    const double c_r = p.rolling_damping * 2.0 * std::sqrt(c.rolling_inertia[l] * k_r);
    ContactLanes::put(c.rolling, l, pick(mobilised, m_capped, m));
    const Lane3 total = pick(mobilised, m_capped, m - c_r * w_rel);
    return {total, -total};
  }
};

}  // namespace soydem::contact
