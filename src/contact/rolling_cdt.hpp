// Constant directional torque (EDEM "standard" rolling friction): tau_i = -mu_r Fn R_i w_i/|w_i|,
// R_i the distance from body i's centre of mass to the contact point, w_i its own angular velocity.
#pragma once

#include "contact/rolling.hpp"

#include <algorithm>
#include <cmath>

namespace soydem::contact {

struct RollingConstantTorque {
  static constexpr bool has_history = false;
  static constexpr bool needs_spin_axes = true;
  static constexpr bool needs_rolling_inertia = false;

  // fn, the normal law's force at lane l's contact k (its stiffness and dt are not needed here).
  [[gnu::always_inline]] static LaneTorques evaluate(const PairParameters& p, const LaneContact& k, ContactLanes& c,
                                                     int l, double fn, double, double) {
    const double m = p.rolling_friction * std::max(fn, 0.0);
    const double lever_a = std::sqrt(dot(k.arm_a, k.arm_a)), lever_b = std::sqrt(dot(k.arm_b, k.arm_b));
    return {-(m * lever_a) * ContactLanes::at(c.spin_axis_a, l), -(m * lever_b) * ContactLanes::at(c.spin_axis_b, l)};
  }
};

}  // namespace soydem::contact
