// Linear spring-dashpot (the DEMSLab model): Fn = kn d + eta_n vn, Ft = kt xi + eta_t vt,
// Coulomb limit; kn, kt, eta_n, eta_t straight from the pair's coefficients (Table 2).
#pragma once

#include "contact/kinematics.hpp"

#include <algorithm>

namespace soydem::contact {

struct LinearSpring {
  static constexpr bool has_tangential_history = true;

  static Stiffness stiffness(const PairParameters& p, double, double) { return {p.kn, p.kt}; }

  // Lane l's contact k: the force, and the tangential spring updated in the block.
  [[gnu::always_inline]] static LaneForce evaluate(const PairParameters& p, const LaneContact& k, ContactLanes& c,
                                                   int l, bool attractive, double dt) {
    const double vn = dot(k.v_rel, k.normal);
    const Lane3 vt = k.v_rel - vn * k.normal;
    double fn = p.kn * k.overlap - p.eta_n * k.scale_n * vn;
    fn = attractive ? fn : std::max(fn, 0.0);
    const Lane3 ft =
        tangential_force_with_history(c, l, k.normal, vt, dt, p.kt, p.eta_t * k.scale_t, p.friction, fn);
    return {fn * k.normal + ft, fn, p.kn};
  }
};

}  // namespace soydem::contact
