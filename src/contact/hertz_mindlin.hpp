// Hertz-Mindlin (no slip), the EDEM formulation: Hertz normal spring, Mindlin no-slip
// tangential spring with history, both with restitution-derived damping, Coulomb limit.
#pragma once

#include "contact/kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace soydem::contact {

struct HertzMindlin {
  static constexpr bool has_tangential_history = true;
  static constexpr double kDampingFactor = 1.8257418583505538;  // 2 sqrt(5/6)

  static Stiffness stiffness(const PairParameters& p, double r_eff, double overlap) {
    const double s = std::sqrt(r_eff * overlap);
    return {2.0 * p.e_star * s, 8.0 * p.g_star * s};  // Sn, St
  }

  // Lane l of the block (contact_lanes.hpp): the force, and the tangential spring updated there.
  [[gnu::always_inline]] static LaneForce evaluate(const PairParameters& p, ContactLanes& c, int l, bool attractive,
                                                   double dt) {
    const double overlap = c.overlap[l];
    const Stiffness s = stiffness(p, c.r_eff[l], overlap);
    const Lane3 n = ContactLanes::at(c.normal, l), v = ContactLanes::at(c.v_rel, l);
    const double vn = dot(v, n);
    const Lane3 vt = v - vn * n;
    const double fn_elastic = (2.0 / 3.0) * s.normal * overlap;  // = 4/3 E* sqrt(R*) d^1.5
    // sqrt(St m*) = sqrt(Sn m*) sqrt(St/Sn), and St/Sn = 4 G*/E* is the pair's constant.
    const double c_base = -kDampingFactor * p.beta * std::sqrt(s.normal * c.m_eff[l]);
    double fn = fn_elastic - c_base * c.scale_n[l] * vn;
    fn = attractive ? fn : std::max(fn, 0.0);
    const double c_t = c_base * p.tangential_damping_ratio * c.scale_t[l];
    const Lane3 ft = tangential_force_with_history(c, l, n, vt, dt, s.tangential, c_t, p.friction, fn);
    return {fn * n + ft, fn, s.normal};
  }
};

}  // namespace soydem::contact
