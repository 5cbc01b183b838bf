// Constant directional torque (EDEM "standard" rolling friction): tau_i = -mu_r Fn R_i w_i/|w_i|,
// R_i the distance from body i's centre of mass to the contact point, w_i its own angular velocity.
#pragma once

#include "contact/rolling.hpp"

#include <algorithm>

namespace soydem::contact {

struct RollingConstantTorque {
  static constexpr bool has_history = false;
  static constexpr bool needs_rolling_inertia = false;

  static RollingTorque evaluate(const PairParameters& p, const RollingInput& in, ContactHistory&) {
    const double m = p.rolling_friction * std::max(in.fn, 0.0);
    return {-(m * in.lever_a) * in.spin_axis_a, -(m * in.lever_b) * in.spin_axis_b};
  }
};

}  // namespace soydem::contact
