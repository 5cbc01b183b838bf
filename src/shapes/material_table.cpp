// MaterialTable: materials by index and their symmetric pair coefficients.
#include "soydem/material.hpp"
#include "soydem/io/text.hpp"

#include <fmt/core.h>

#include <cmath>

namespace soydem {

namespace {

void check_material(const Material& m) {
  if (m.name.empty()) throw Error("material: a material needs a name");
  auto bad = [](double v) { return !std::isfinite(v) || v < 0; };
  if (bad(m.density) || bad(m.youngs_modulus))
    throw Error(fmt::format("material '{}': density and Young's modulus must be finite and >= 0",
                            m.name));
  if (!std::isfinite(m.poisson_ratio) || m.poisson_ratio <= -1 || m.poisson_ratio >= 0.5)
    throw Error(fmt::format("material '{}': Poisson's ratio must be in (-1, 0.5), got {}", m.name,
                            m.poisson_ratio));
}

void check_pair(const PairCoefficients& c, const std::string& who) {
  auto bad = [](double v) { return !std::isfinite(v) || v < 0; };
  if (bad(c.friction)) throw Error(fmt::format("{}: friction must be >= 0", who));
  if (bad(c.rolling_friction)) throw Error(fmt::format("{}: rolling friction must be >= 0", who));
  if (!std::isfinite(c.restitution) || !(c.restitution > 0) || c.restitution > 1)
    throw Error(fmt::format("{}: restitution must be in (0, 1], got {}", who, c.restitution));
  if (bad(c.normal_stiffness) || bad(c.tangential_stiffness) || bad(c.normal_damping) ||
      bad(c.tangential_damping) || bad(c.rolling_damping))
    throw Error(fmt::format("{}: stiffness and damping must be finite and >= 0", who));
}

}  // namespace

void MaterialTable::grow() {
  const std::size_t n = materials_.size(), old = n - 1;
  std::vector<std::optional<PairCoefficients>> next(n * n);
  for (std::size_t a = 0; a < old; ++a)
    for (std::size_t b = 0; b < old; ++b) next[a * n + b] = pairs_[a * old + b];
  pairs_ = std::move(next);
}

int MaterialTable::add(const Material& m) {
  check_material(m);
  if (find(m.name)) throw Error(fmt::format("material '{}' is defined twice", m.name));
  materials_.push_back(m);
  grow();
  return size() - 1;
}

std::optional<int> MaterialTable::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (materials_[i].name == name) return i;
  return std::nullopt;
}

int MaterialTable::require(const std::string& name, const std::string& context) const {
  if (auto i = find(name)) return *i;
  std::string known;
  for (const auto& m : materials_) known += (known.empty() ? "" : ", ") + m.name;
  throw Error(fmt::format("{}: unknown material '{}' (defined: {})", context, shown(name),
                          known.empty() ? "none" : known));
}

void MaterialTable::set_pair(int a, int b, const PairCoefficients& c) {
  const int n = size();
  if (a < 0 || b < 0 || a >= n || b >= n)
    throw Error(fmt::format("material pair ({}, {}): index out of range (0..{})", a, b, n - 1));
  check_pair(c, fmt::format("pair {}-{}", materials_[a].name, materials_[b].name));
  pairs_[a * n + b] = c;
  pairs_[b * n + a] = c;
}

bool MaterialTable::has_pair(int a, int b) const {
  const int n = size();
  if (a < 0 || b < 0 || a >= n || b >= n) return false;
  return pairs_[a * n + b].has_value();
}

const PairCoefficients& MaterialTable::pair(int a, int b) const {
  const int n = size();
  if (a < 0 || b < 0 || a >= n || b >= n)
    throw Error(fmt::format("material pair ({}, {}): index out of range (0..{})", a, b, n - 1));
  const auto& c = pairs_[a * n + b];
  if (!c)
    throw Error(fmt::format("no interaction coefficients for the material pair {} - {}",
                            materials_[a].name, materials_[b].name));
  return *c;
}

}  // namespace soydem
