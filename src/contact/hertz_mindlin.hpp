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

  // Lane l's contact k: the force, and the tangential spring updated in the block.
  [[gnu::always_inline]] static LaneForce evaluate(const PairParameters& p, const LaneContact& k, ContactLanes& c,
                                                   int l, bool attractive, double dt) {
    const Stiffness s = stiffness(p, k.r_eff, k.overlap);
    const double vn = dot(k.v_rel, k.normal);
    const Lane3 vt = k.v_rel - vn * k.normal;
    const double fn_elastic = (2.0 / 3.0) * s.normal * k.overlap;  // = 4/3 E* sqrt(R*) d^1.5
    // sqrt(St m*) = sqrt(Sn m*) sqrt(St/Sn), and St/Sn = 4 G*/E* is the pair's constant.
    const double c_base = -kDampingFactor * p.beta * std::sqrt(s.normal * k.m_eff);
    double fn = fn_elastic - c_base * k.scale_n * vn;
    fn = attractive ? fn : std::max(fn, 0.0);
    const double c_t = c_base * p.tangential_damping_ratio * k.scale_t;
    const Lane3 ft = tangential_force_with_history(c, l, k.normal, vt, dt, s.tangential, c_t, p.friction, fn);
    return {fn * k.normal + ft, fn, s.normal};
  }
};

}  // namespace soydem::contact
