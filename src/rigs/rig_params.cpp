// Named rig parameters with units, parsed from option text ("7.8mm", "11deg", "0.1m/s").
#include "soydem/rigs.hpp"
#include "soydem/io/text.hpp"

#include <fmt/core.h>

#include <cctype>
#include <cmath>
#include <stdexcept>

namespace soydem::rigs {

namespace {

struct UnitFactor {
  const char* suffix;
  double factor;
};

}  // namespace

double parse_param_value(const std::string& text, const std::string& unit, const std::string& what) {
  std::string s;
  for (char ch : text)
    if (!std::isspace(static_cast<unsigned char>(ch))) s += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (s.empty()) throw Error(fmt::format("{}: empty value", what));
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::out_of_range&) {
    // "1e400", and "1e-320" (below the smallest normal number) too: they are numbers.
    throw Error(fmt::format("{}: '{}' is beyond the range of a floating-point number", what, shown(text)));
  } catch (...) {
    throw Error(fmt::format("{}: '{}' is not a number", what, shown(text)));
  }
  const std::string suffix = s.substr(used);
  double factor = 1;
  if (!suffix.empty()) {
    static const std::vector<UnitFactor> lengths{{"mm", 1e-3}, {"cm", 1e-2}, {"m", 1}};
    static const std::vector<UnitFactor> angles{{"deg", 1}, {"°", 1}, {"rad", 180 / kPi}};
    static const std::vector<UnitFactor> speeds{{"mm/s", 1e-3}, {"m/s", 1}};
    static const std::vector<UnitFactor> times{{"ms", 1e-3}, {"s", 1}};
    const std::vector<UnitFactor>* table = nullptr;
    if (unit == "m") table = &lengths;
    else if (unit == "deg") table = &angles;
    else if (unit == "m/s") table = &speeds;
    else if (unit == "s") table = &times;
    bool found = false;
    if (table)
      for (const auto& u : *table)
        if (suffix == u.suffix) {
          factor = u.factor;
          found = true;
        }
    if (!found)
      throw Error(fmt::format("{}: unknown unit '{}' in '{}' (this value is in {}{})", what, shown(suffix), shown(text), unit,
                              unit == "m" ? "; mm and cm are accepted" : ""));
  }
  v *= factor;
  if (!std::isfinite(v)) throw Error(fmt::format("{}: '{}' is not a finite number", what, text));
  return v;
}

std::string format_param_value(double value, const std::string& unit) {
  return unit == "m" ? fmt::format("{:g} mm", value * 1e3) : fmt::format("{:g}", value);
}

ShownUnit shown_unit(const std::string& unit) {
  if (unit == "m") return {1e3, "mm"};
  return {1.0, unit == "1" ? "" : unit};
}

void RigParams::add(RigParam p) {
  if (has(p.name)) throw Error(fmt::format("rig parameter '{}' defined twice", p.name));
  params_.push_back(std::move(p));
}

bool RigParams::has(const std::string& name) const {
  for (const auto& p : params_)
    if (p.name == name) return true;
  return false;
}

RigParam& RigParams::find(const std::string& name) {
  for (auto& p : params_)
    if (p.name == name) return p;
  std::string names;
  for (const auto& p : params_) names += (names.empty() ? "" : ", ") + p.name;
  throw Error(fmt::format("unknown rig parameter '{}' (known: {})", name, names));
}

const RigParam& RigParams::find(const std::string& name) const { return const_cast<RigParams*>(this)->find(name); }

double RigParams::get(const std::string& name) const { return find(name).value; }

void RigParams::set_value(const std::string& name, double value) {
  RigParam& p = find(name);
  if (!std::isfinite(value)) throw Error(fmt::format("--{}: the value must be finite", name));
  if (p.unit == "1" && (value < 0 || std::floor(value) != value) && p.name == "particles")
    throw Error(fmt::format("--{}: expected a whole number, got {}", name, value));
  p.value = value;
}

void RigParams::set(const std::string& name, const std::string& text) {
  const RigParam& p = find(name);
  set_value(name, parse_param_value(text, p.unit, "--" + name));
}

nlohmann::json RigParams::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& p : params_) j[p.name] = {{"value", p.value}, {"unit", p.unit}, {"assumed", p.assumed}};
  return j;
}

void CollisionCounter::observe(int touching) {
  if (touching > 0) {
    if (!in_contact_) {
      in_contact_ = true;
      peak_ = 0;
    }
    peak_ = std::max(peak_, touching);
  } else if (in_contact_) {
    in_contact_ = false;
    peaks_.push_back(peak_);
  }
}

void CollisionCounter::finish() { observe(0); }

}  // namespace soydem::rigs
