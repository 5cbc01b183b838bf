#include "soydem/contact_model.hpp"
#include "soydem/io/text.hpp"

#include <fmt/core.h>

#include <cmath>

namespace soydem {

std::string to_string(NormalLaw l) { return l == NormalLaw::HertzMindlin ? "hertz" : "linear"; }
std::string to_string(RollingLaw l) {
  switch (l) {
    case RollingLaw::None: return "none";
    case RollingLaw::ConstantTorque: return "cdt";
    case RollingLaw::Epsd: return "epsd";
  }
  return "?";
}
std::string to_string(MultiContact m) { return m == MultiContact::Sum ? "sum" : "restitution"; }

NormalLaw parse_normal_law(const std::string& s, const std::string& context) {
  if (s == "hertz" || s == "hertz-mindlin" || s == "hm") return NormalLaw::HertzMindlin;
  if (s == "linear" || s == "linear-spring") return NormalLaw::Linear;
  throw Error(fmt::format("{}: unknown contact law '{}' (expected hertz or linear)", context, shown(s)));
}
RollingLaw parse_rolling_law(const std::string& s, const std::string& context) {
  if (s == "none" || s == "off") return RollingLaw::None;
  if (s == "cdt" || s == "constant-torque" || s == "standard") return RollingLaw::ConstantTorque;
  if (s == "epsd") return RollingLaw::Epsd;
  throw Error(fmt::format("{}: unknown rolling friction law '{}' (expected none, cdt or epsd)", context, shown(s)));
}
MultiContact parse_multi_contact(const std::string& s, const std::string& context) {
  if (s == "sum") return MultiContact::Sum;
  if (s == "restitution" || s == "hm-new" || s == "hm-new-restitution") return MultiContact::Restitution;
  throw Error(fmt::format("{}: unknown multi-contact option '{}' (expected sum or restitution)", context, s));
}

PairParameters derive_pair_parameters(const Material& a, const Material& b, const PairCoefficients& c) {
  PairParameters p;
  // EDEM Hertz-Mindlin: 1/E* = sum (1-nu^2)/E, 1/G* = sum 2(2-nu)(1+nu)/E.
  auto inv_e = [](const Material& m) { return (1 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus; };
  auto inv_g = [](const Material& m) {
    return 2 * (2 - m.poisson_ratio) * (1 + m.poisson_ratio) / m.youngs_modulus;
  };
  p.e_star = 1.0 / (inv_e(a) + inv_e(b));
  p.g_star = 1.0 / (inv_g(a) + inv_g(b));
  p.tangential_damping_ratio = std::sqrt(4.0 * p.g_star / p.e_star);
  const double ln_e = std::log(c.restitution);
  p.beta = ln_e / std::sqrt(ln_e * ln_e + kPi * kPi);
  p.friction = c.friction;
  p.rolling_friction = c.rolling_friction;
  p.restitution = c.restitution;
  p.kn = c.normal_stiffness;
  p.kt = c.tangential_stiffness;
  p.eta_n = c.normal_damping;
  p.eta_t = c.tangential_damping;
  p.rolling_damping = c.rolling_damping;
  return p;
}

}  // namespace soydem
