// What the normal-tangential laws share: the stiffnesses and the tangential spring.
#pragma once

#include "contact/contact_lanes.hpp"
#include "soydem/contact_model.hpp"
#include "soydem/types.hpp"

#include <algorithm>
#include <cmath>

namespace soydem::contact {

// Contact stiffnesses at the current overlap; used to rescale damping of simultaneous
// sub-contacts (MultiContact::Restitution) before the force is evaluated.
struct Stiffness {
  double normal = 0;
  double tangential = 0;
};

// Tangential spring bookkeeping shared by the laws, for lane l of a block: rotate the stored
// displacement into the current tangent plane (keeping its length), add this step's slip, apply
// Coulomb's limit; returns the tangential force. Without branches (see contact_lanes.hpp): each
// case is computed and the right one selected, with the same operations as the case alone.
[[gnu::always_inline]] inline Lane3 tangential_force_with_history(ContactLanes& c, int l, Lane3 n, Lane3 vt,
                                                                  double dt, double k_t, double c_t, double mu,
                                                                  double fn) {
  const Lane3 xi = ContactLanes::at(c.tangential, l);
  const double len2_before = dot(xi, xi);
  const bool has_spring = len2_before > 0;
  const double inv_len2 = 1.0 / (has_spring ? len2_before : 1.0);  // from the stored spring: ready early
  const double along = dot(xi, n);
  const Lane3 in_plane = xi - along * n;
  // Back to the old length: the factor is (1 - e)^(-1/2) with e = along^2 / |xi|^2. The normal
  // turns little in one step (e ~ 1e-12 in a settled bed, 1e-8 in a lively one), and below
  // 1e-6 three terms of the series are exact to round-off (the next is 5/16 e^3); above, one root.
  const double e = along * along * inv_len2;
  const double series = 1.0 + e * (0.5 + 0.375 * e);
  const double len2_after = dot(in_plane, in_plane);
  const bool has_rest = len2_after > 0;
  const double root = std::sqrt(len2_before / (has_rest ? len2_after : 1.0));
  const double factor = e < 1e-6 ? series : (has_rest ? root : 1.0);
  const Lane3 carried = pick(has_spring, factor * in_plane, xi);
  const Lane3 spring = carried + dt * vt;
  const Lane3 ft = -k_t * spring - c_t * vt;
  const double limit = mu * std::max(fn, 0.0);
  const double ft_len2 = dot(ft, ft);
  // Sliding: the force is the Coulomb limit and the spring alone is set to carry it.
  // (Rescaling so that spring + damping give the limit, as some codes do, makes the spring point
  // along the slip when the damping term exceeds the limit at first touch, and friction then
  // reverses for a while: Chung & Ooi test 6 catches that.)
  const bool sliding = ft_len2 > limit * limit;
  const Lane3 ft_limited = (limit / std::sqrt(sliding ? ft_len2 : 1.0)) * ft;
  const double minus_inv_kt = k_t > 0 ? -1.0 / (k_t > 0 ? k_t : 1.0) : 0.0;
  ContactLanes::put(c.tangential, l, pick(sliding, minus_inv_kt * ft_limited, spring));
  return pick(sliding, ft_limited, ft);
}

}  // namespace soydem::contact
