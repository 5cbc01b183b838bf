// Inputs and outputs of the rolling-resistance laws (rolling_cdt.hpp, rolling_epsd.hpp, and
// NoRolling below).
#pragma once

#include "soydem/contact_model.hpp"
#include "soydem/types.hpp"

namespace soydem::contact {

struct RollingInput {
  double fn = 0;                 // normal force magnitude of this sub-contact
  Vec3 normal{Vec3::Zero()};     // from b to a
  Vec3 omega_a{Vec3::Zero()}, omega_b{Vec3::Zero()};  // world angular velocities (wall: its own)
  // omega / |omega| of each body, zero below kSpinEpsilon: a body's, not a contact's, so the
  // engine takes the root once per body and step (spin_axis() below).
  Vec3 spin_axis_a{Vec3::Zero()}, spin_axis_b{Vec3::Zero()};
  double lever_a = 0, lever_b = 0;  // distance from each body's centre of mass to the contact point
  double r_eff = 0;
  double normal_stiffness = 0;   // tangent normal stiffness of the contact law at this overlap
  double rolling_inertia = 0;    // effective rotational inertia of the pair about the contact
  double dt = 0;
};

// Below this angular speed [rad/s] a body is taken as not rotating (avoids dividing by ~0).
constexpr double kSpinEpsilon = 1e-12;

inline Vec3 spin_axis(const Vec3& omega) {
  const double w = omega.norm();
  return w > kSpinEpsilon ? Vec3(omega / w) : Vec3::Zero();
}

struct RollingTorque {
  Vec3 on_a{Vec3::Zero()};
  Vec3 on_b{Vec3::Zero()};
};

struct NoRolling {
  static constexpr bool has_history = false;
  static constexpr bool needs_rolling_inertia = false;
  static RollingTorque evaluate(const PairParameters&, const RollingInput&, ContactHistory&) { return {}; }
};

}  // namespace soydem::contact
