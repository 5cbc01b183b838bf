#include "soydem/types.hpp"

#include <fmt/core.h>

namespace soydem {

double length_unit_factor(const std::string& unit, const std::string& where) {
  if (const auto f = metres_per_length_unit(unit)) return *f;
  throw Error(fmt::format("{}: unknown length unit '{}' (use m, cm or mm)", where, unit));
}

}  // namespace soydem
