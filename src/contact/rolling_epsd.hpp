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
  static constexpr bool needs_rolling_inertia = true;

  static RollingTorque evaluate(const PairParameters& p, const RollingInput& in, ContactHistory& h) {
    const Vec3& n = in.normal;
    Vec3 w_rel = in.omega_a - in.omega_b;
    w_rel -= w_rel.dot(n) * n;  // rolling only; twisting is not resisted
    const double k_r = 2.25 * in.normal_stiffness * p.rolling_friction * p.rolling_friction * in.r_eff * in.r_eff;
    // Keep the stored torque in the current tangent plane.
    Vec3& m = h.rolling;
    const double len = m.norm();
    if (len > 0) {
      m -= m.dot(n) * n;
      const double len2 = m.norm();
      if (len2 > 0) m *= len / len2;
    }
    m -= k_r * w_rel * in.dt;
    const double cap = p.rolling_friction * in.r_eff * std::max(in.fn, 0.0);
    Vec3 total = m;
    const double mlen = m.norm();
    if (mlen > cap) {
      m *= cap / mlen;  // fully mobilised: plastic rolling, no damping
      total = m;
    } else {
      const double c_r = p.rolling_damping * 2.0 * std::sqrt(in.rolling_inertia * k_r);
      total = m - c_r * w_rel;
    }
    return {total, -total};
  }
};

}  // namespace soydem::contact
