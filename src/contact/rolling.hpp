// What the rolling-resistance laws share (rolling_cdt.hpp, rolling_epsd.hpp, and NoRolling
// below). A rolling law reads lane l of a ContactLanes block (contact_lanes.hpp), given the
// normal law's force and stiffness there, and returns the torques on the two bodies; it says
// which of the block's optional inputs it reads.
#pragma once

#include "contact/contact_lanes.hpp"
#include "soydem/contact_model.hpp"
#include "soydem/types.hpp"

namespace soydem::contact {

// Below this angular speed [rad/s] a body is taken as not rotating (avoids dividing by ~0).
constexpr double kSpinEpsilon = 1e-12;

// omega / |omega|, zero below kSpinEpsilon: a body's, not a contact's, so the engine takes the
// root once per body and step.
inline Vec3 spin_axis(const Vec3& omega) {
  const double w = omega.norm();
  return w > kSpinEpsilon ? Vec3(omega / w) : Vec3::Zero();
}

struct NoRolling {
  static constexpr bool has_history = false;
  static constexpr bool needs_spin_axes = false;
  static constexpr bool needs_rolling_inertia = false;
  [[gnu::always_inline]] static LaneTorques evaluate(const PairParameters&, const LaneContact&, ContactLanes&, int,
                                                     double, double, double) {
    return {{0, 0, 0}, {0, 0, 0}};
  }
};

}  // namespace soydem::contact
