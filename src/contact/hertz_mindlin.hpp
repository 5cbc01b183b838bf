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

  static Stiffness stiffness(const PairParameters& p, const Kinematics& k) {
    const double s = std::sqrt(k.r_eff * k.overlap);
    return {2.0 * p.e_star * s, 8.0 * p.g_star * s};  // Sn, St
  }

  // damping_scale_{n,t} are 1 for a lone contact (MultiContact::Sum).
  [[gnu::always_inline]] static NormalTangentialForce evaluate(const PairParameters& p, const Kinematics& k,
                                        const Stiffness& s, double damping_scale_n,
                                        double damping_scale_t, bool attractive,
                                        ContactHistory& h) {
    const double vn = k.v_rel.dot(k.normal);
    const Vec3 vt = k.v_rel - vn * k.normal;
    const double fn_elastic = (2.0 / 3.0) * s.normal * k.overlap;  // = 4/3 E* sqrt(R*) d^1.5
    // sqrt(St m*) = sqrt(Sn m*) sqrt(St/Sn), and St/Sn = 4 G*/E* is the pair's constant.
    const double c_base = -kDampingFactor * p.beta * std::sqrt(s.normal * k.m_eff);
    const double c_n = c_base * damping_scale_n;
    double fn = fn_elastic - c_n * vn;
    if (!attractive) fn = std::max(fn, 0.0);
    const double c_t = c_base * p.tangential_damping_ratio * damping_scale_t;
    const Vec3 ft =
        tangential_force_with_history(h.tangential, k.normal, vt, k.dt, s.tangential, c_t, p.friction, fn);
    return {fn * k.normal + ft, fn, s.normal};
  }
};

}  // namespace soydem::contact
