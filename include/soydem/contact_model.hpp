// Choice of contact laws, their per-material-pair parameters and per-contact history.
// The laws themselves are small structs in src/contact/ (one per slot: normal+tangential,
// rolling), each with one evaluate(); the engine instantiates its force loop once per
// combination, so a law costs no virtual call per contact.
#pragma once

#include "soydem/material.hpp"
#include "soydem/types.hpp"

#include <string>

namespace soydem {

enum class NormalLaw : unsigned char {
  HertzMindlin,  // EDEM "Hertz-Mindlin (no slip)"
  Linear,        // DEMSLab linear spring-dashpot (kn, kt, eta_n, eta_t from Table 2)
};
enum class RollingLaw : unsigned char {
  None,
  ConstantTorque,  // EDEM "standard" constant directional torque
  Epsd,            // elastic-plastic spring-dashpot (Ai et al. 2011, model C)
};
enum class MultiContact : unsigned char {
  Sum,          // every sub-sphere contact with its own law and history, summed
  Restitution,  // damping of simultaneous sub-contacts of one body pair rescaled so the
                // pair keeps the input restitution (EDEM "HM-new-restitution" idea)
};

struct ContactModelChoice {
  NormalLaw normal = NormalLaw::HertzMindlin;
  RollingLaw rolling = RollingLaw::ConstantTorque;
  MultiContact multi_contact = MultiContact::Sum;
  // EDEM's formulation (default, true): the damped normal force may turn slightly
  // attractive at the end of a rebound; the contact ends when the overlap is zero. With it
  // the rebound restitution equals the input e exactly (tests/verification). If false the
  // total normal force is clamped at zero, which raises the effective restitution
  // (e = 0.1 gives about 0.25). Friction and rolling limits always use max(Fn, 0).
  bool attractive_normal_force = true;
};

std::string to_string(NormalLaw);
std::string to_string(RollingLaw);
std::string to_string(MultiContact);
// Parse "hertz"/"linear", "none"/"cdt"/"epsd", "sum"/"restitution"; Error naming `context`.
NormalLaw parse_normal_law(const std::string& s, const std::string& context);
RollingLaw parse_rolling_law(const std::string& s, const std::string& context);
MultiContact parse_multi_contact(const std::string& s, const std::string& context);

// History carried by one contact between steps.
struct ContactHistory {
  Vec3 tangential{Vec3::Zero()};  // accumulated tangential spring displacement [m]
  Vec3 rolling{Vec3::Zero()};     // EPSD spring torque [N m]
};

// Parameters of one material pair, derived once from Material and PairCoefficients.
struct PairParameters {
  double e_star = 0;   // effective Young's modulus E*
  double g_star = 0;   // effective shear modulus G*
  double beta = 0;     // ln e / sqrt(ln^2 e + pi^2)  (negative)
  double tangential_damping_ratio = 0;  // sqrt(4 G* / E*) = sqrt(St / Sn) of Hertz-Mindlin
  double friction = 0, rolling_friction = 0, restitution = 1;
  double kn = 0, kt = 0, eta_n = 0, eta_t = 0;  // linear law
  double rolling_damping = 0;
};

PairParameters derive_pair_parameters(const Material& a, const Material& b,
                                      const PairCoefficients& c);

}  // namespace soydem
