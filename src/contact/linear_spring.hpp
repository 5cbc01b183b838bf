// Linear spring-dashpot (the DEMSLab model): Fn = kn d + eta_n vn, Ft = kt xi + eta_t vt,
// Coulomb limit; kn, kt, eta_n, eta_t straight from the pair's coefficients (Table 2).
#pragma once

#include "contact/kinematics.hpp"

#include <algorithm>

namespace soydem::contact {

struct LinearSpring {
  static constexpr bool has_tangential_history = true;

  static Stiffness stiffness(const PairParameters& p, double, double) { return {p.kn, p.kt}; }

  // Lane l of the block (contact_lanes.hpp): the force, and the tangential spring updated there.
  [[gnu::always_inline]] static LaneForce evaluate(const PairParameters& p, ContactLanes& c, int l, bool attractive,
                                                   double dt) {
    const Lane3 n = ContactLanes::at(c.normal, l), v = ContactLanes::at(c.v_rel, l);
    const double vn = dot(v, n);
    const Lane3 vt = v - vn * n;
    double fn = p.kn * c.overlap[l] - p.eta_n * c.scale_n[l] * vn;
    fn = attractive ? fn : std::max(fn, 0.0);
    const Lane3 ft =
        tangential_force_with_history(c, l, n, vt, dt, p.kt, p.eta_t * c.scale_t[l], p.friction, fn);
    return {fn * n + ft, fn, p.kn};
  }
};

}  // namespace soydem::contact
