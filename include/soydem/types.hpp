// Basic numeric types and the user-facing error type shared by every subsystem.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace soydem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

constexpr double kPi = 3.14159265358979323846;

// An error caused by the user's input (a config, a file, a command-line value).
// The message must say where (file, key or option) and what is wrong; the CLI prints
// it as "error: <message>" and exits with status 2. Never thrown for internal bugs.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Memory ran out while loading or running a scenario (std::bad_alloc, turned into a message
// saying what was being done). An Error like any other for the CLI (exit status 2); a caller
// that goes on after a failed run (a sweep's next point) stops at this one.
class OutOfMemoryError : public Error {
 public:
  using Error::Error;
};

// The length units every input takes (configs, STL meshes, sphere tables, the command line):
// metres per "m", "cm" or "mm"; nothing for any other text.
inline std::optional<double> metres_per_length_unit(std::string_view unit) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 1e-2;
  if (unit == "mm") return 1e-3;
  return std::nullopt;
}
// The same, or an Error "<where>: unknown length unit '<unit>' (use m, cm or mm)".
double length_unit_factor(const std::string& unit, const std::string& where);

// Axis-aligned bounding box.
struct Aabb {
  Vec3 lo{Vec3::Constant(1e300)};
  Vec3 hi{Vec3::Constant(-1e300)};
  void extend(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void inflate(double d) {
    lo.array() -= d;
    hi.array() += d;
  }
  bool empty() const { return (lo.array() > hi.array()).any(); }
  bool overlaps(const Aabb& o) const {
    return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all();
  }
};

}  // namespace soydem
