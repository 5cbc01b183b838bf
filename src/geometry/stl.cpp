// STL reading and writing (ASCII and binary), units and placement of CAD meshes.
#include "soydem/io/file_input.hpp"
#include "soydem/shapes_wall.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <unordered_map>

namespace soydem {

Quat MeshTransform::rotation_axis_angle_deg(const Vec3& axis, double degrees) {
  const double n = axis.norm();
  if (!(n > 0) || !std::isfinite(n) || !std::isfinite(degrees))
    throw Error("rotation: the axis must be a non-zero finite vector and the angle finite");
  return Quat(Eigen::AngleAxisd(degrees * kPi / 180.0, axis / n));
}

Quat MeshTransform::rotation_euler_xyz_deg(const Vec3& degrees) {
  if (!degrees.allFinite()) throw Error("rotation: Euler angles must be finite");
  const Vec3 rad = degrees * (kPi / 180.0);
  return (Quat(Eigen::AngleAxisd(rad.z(), Vec3::UnitZ())) *
          Quat(Eigen::AngleAxisd(rad.y(), Vec3::UnitY())) *
          Quat(Eigen::AngleAxisd(rad.x(), Vec3::UnitX())))
      .normalized();
}

namespace {

using Triangle = std::array<Vec3, 3>;

bool degenerate(const Triangle& t) {
  const Vec3 e0 = t[1] - t[0], e1 = t[2] - t[0], e2 = t[2] - t[1];
  const double longest2 = std::max({e0.squaredNorm(), e1.squaredNorm(), e2.squaredNorm()});
  // Twice the area against the longest edge squared: catches zero-area and needle-thin slivers
  // whose normal would be numerically meaningless.
  return !(e0.cross(e1).norm() > 1e-12 * longest2) || longest2 == 0;
}

// Larger STL files are refused before they are read (docs/geometry.md): 1 GiB is about
// 21 million binary triangles, far beyond a wall mesh the contact search can use.
constexpr std::uintmax_t kMaxStlBytes = std::uintmax_t(1) << 30;

// The options' checks, before a file is read or parsed.
void check_read_options(const std::string& path, const StlReadOptions& options) {
  if (!(options.unit > 0) || !std::isfinite(options.unit))
    throw Error(fmt::format("STL file '{}': the unit factor must be positive", path));
  if (!(options.transform.scale > 0) || !std::isfinite(options.transform.scale))
    throw Error(fmt::format("STL file '{}': the scale must be positive and finite", path));
  if (!(options.weld_tolerance > 0) || !(options.weld_tolerance <= 1e-3))
    throw Error(fmt::format("STL file '{}': the weld tolerance must be in (0, 1e-3]", path));
}

// Whitespace tokenizer that remembers line numbers for messages.
class Tokens {
 public:
  explicit Tokens(const std::string& s) : s_(s) {}
  bool next(std::string_view& tok) {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= s_.size()) return false;
    const std::size_t b = pos_;
    while (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    tok = std::string_view(s_).substr(b, pos_ - b);
    return true;
  }
  void skip_line() {
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
  }
  int line() const { return line_; }

 private:
  const std::string& s_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != b[i]) return false;
  return true;
}

std::vector<Triangle> parse_ascii(const std::string& data, const std::string& path) {
  Tokens tk(data);
  std::vector<Triangle> tris;
  std::string_view tok;
  auto fail = [&](const std::string& what) -> Error {
    return Error(fmt::format("STL file '{}' (ASCII), line {}: {}", path, tk.line(), what));
  };
  auto expect = [&](std::string_view word) {
    if (!tk.next(tok)) throw fail(fmt::format("file ends early (truncated?): expected '{}'", word));
    if (!iequals(tok, word))
      throw fail(fmt::format("expected '{}', found '{}'", word, std::string(tok.substr(0, 40))));
  };
  auto number = [&](const char* what) {
    if (!tk.next(tok)) throw fail(fmt::format("file ends early (truncated?) in a {}", what));
    double v = 0;
    const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (res.ec != std::errc() || res.ptr != tok.data() + tok.size())
      throw fail(fmt::format("'{}' is not a number ({})", std::string(tok.substr(0, 40)), what));
    if (!std::isfinite(v))
      throw fail(fmt::format("non-finite value '{}' in a {} of triangle {}",
                             std::string(tok.substr(0, 40)), what, tris.size() + 1));
    return v;
  };

  expect("solid");
  tk.skip_line();  // the solid's name
  bool in_solid = true;
  while (true) {
    if (!tk.next(tok)) {
      if (in_solid) throw fail("file ends early (truncated?): missing 'endsolid'");
      break;
    }
    if (in_solid && iequals(tok, "facet")) {
      expect("normal");
      for (int i = 0; i < 3; ++i) number("facet normal");
      expect("outer");
      expect("loop");
      Triangle t;
      for (int k = 0; k < 3; ++k) {
        expect("vertex");
        for (int i = 0; i < 3; ++i) t[k][i] = number("vertex");
      }
      expect("endloop");
      expect("endfacet");
      tris.push_back(t);
    } else if (in_solid && iequals(tok, "endsolid")) {
      tk.skip_line();
      in_solid = false;
    } else if (!in_solid && iequals(tok, "solid")) {
      tk.skip_line();
      in_solid = true;
    } else {
      throw fail(fmt::format("unexpected '{}'", std::string(tok.substr(0, 40))));
    }
  }
  return tris;
}

std::vector<Triangle> parse_binary(const std::string& data, const std::string& path) {
  std::uint32_t n = 0;
  std::memcpy(&n, data.data() + 80, 4);
  std::vector<Triangle> tris;
  tris.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const char* rec = data.data() + 84 + 50 * static_cast<std::size_t>(i);
    float f[12];
    std::memcpy(f, rec, sizeof f);
    Triangle t;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) {
        const float v = f[3 + 3 * k + a];
        if (!std::isfinite(v))
          throw Error(fmt::format("STL file '{}' (binary): non-finite vertex coordinate in triangle {}",
                                  path, i + 1));
        t[k][a] = v;
      }
    tris.push_back(t);
  }
  return tris;
}

bool looks_like_text(const std::string& data) {
  for (unsigned char ch : data)
    if (ch == 0 || (ch < 32 && ch != '\n' && ch != '\r' && ch != '\t' && ch != '\f' && ch != '\v'))
      return false;
  return true;
}

}  // namespace

std::string read_stl_bytes(const std::string& path) {
  // A pipe is refused too: binary or ASCII is told from the whole file's size.
  return io::read_whole_file(path, "STL file", {true, kMaxStlBytes, "(1 GiB) a wall mesh may have"});
}

StlMesh read_stl(const std::string& path, const StlReadOptions& options) {
  check_read_options(path, options);
  return parse_stl(read_stl_bytes(path), path, options);
}

StlMesh parse_stl(const std::string& data, const std::string& path, const StlReadOptions& options) {
  check_read_options(path, options);
  StlMesh out;
  out.path = path;

  // A binary file's size is fixed by its triangle count; that decides even when the
  // 80-byte header happens to start with "solid" (several CAD exporters do that).
  bool binary = false;
  std::uint64_t expected = 0;
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    expected = 84 + 50ull * n;
    binary = expected == data.size();
  }
  const std::size_t first = data.find_first_not_of(" \t\r\n");
  const bool says_solid = first != std::string::npos && data.size() - first >= 5 &&
                          iequals(std::string_view(data).substr(first, 5), "solid");
  std::vector<Triangle> tris;
  if (binary) {
    out.format = StlFormat::Binary;
    tris = parse_binary(data, path);
  } else if (says_solid && looks_like_text(data)) {
    out.format = StlFormat::Ascii;
    tris = parse_ascii(data, path);
  } else if (data.size() >= 84) {
    throw Error(fmt::format(
        "STL file '{}': not a valid STL: as binary its header announces {} triangles ({} bytes) "
        "but the file has {} bytes (truncated?), and it is not ASCII STL",
        path, (expected - 84) / 50, expected, data.size()));
  } else {
    throw Error(fmt::format("STL file '{}': too short ({} bytes) to be an STL file", path,
                            data.size()));
  }
  out.triangles_in_file = tris.size();
  if (tris.empty()) throw Error(fmt::format("STL file '{}': contains no triangles", path));

  const double s = options.unit;
  std::vector<Triangle> good;
  good.reserve(tris.size());
  for (auto& t : tris) {
    for (auto& p : t) p = options.transform.apply(s * p);
    if (degenerate(t))
      ++out.skipped_degenerate;
    else
      good.push_back(t);
  }
  if (good.empty())
    throw Error(fmt::format("STL file '{}': all {} triangles are degenerate (zero area)", path,
                            tris.size()));

  // Weld vertices on a grid of the tolerance: STL repeats each shared vertex bit for bit.
  Aabb box;
  for (const auto& t : good)
    for (const auto& p : t) box.extend(p);
  const double diag = (box.hi - box.lo).norm();
  const double tol = std::max(options.weld_tolerance * diag, 1e-300);
  struct KeyHash {
    std::size_t operator()(const std::array<long long, 3>& k) const {
      std::size_t h = 1469598103934665603ull;
      for (long long v : k) h = (h ^ static_cast<std::size_t>(v)) * 1099511628211ull;
      return h;
    }
  };
  std::unordered_map<std::array<long long, 3>, int, KeyHash> index;
  index.reserve(good.size() * 2);
  for (const auto& t : good) {
    std::array<int, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      const Vec3 q = (t[k] - box.lo) / tol;
      const std::array<long long, 3> key{std::llround(q.x()), std::llround(q.y()),
                                         std::llround(q.z())};
      auto [it, inserted] = index.emplace(key, static_cast<int>(out.mesh.vertices.size()));
      if (inserted) out.mesh.vertices.push_back(t[k]);
      tri[k] = it->second;
    }
    // Welding can collapse a tiny triangle onto an edge: drop it like a degenerate one.
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      ++out.skipped_degenerate;
      continue;
    }
    out.mesh.triangles.push_back(tri);
  }
  // Triangles of a real size that the weld merged because the mesh spans vastly more than they
  // do (a stray vertex far away, or a wrong coordinate) were "degenerate (zero area)".
  if (out.mesh.triangles.empty())
    throw Error(fmt::format(
        "STL file '{}': all {} triangles collapse when vertices closer than {:.3g} m are merged ({:g} of "
        "the mesh's {:.3g} m bounding-box diagonal): the mesh spans far more than its triangles (a stray "
        "vertex far away, or a wrong coordinate?)",
        path, tris.size(), tol, options.weld_tolerance, diag));
  return out;
}

void write_stl(const std::string& path, const SurfaceMesh& mesh, StlFormat format,
               const std::string& solid_name) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(fmt::format("cannot write STL file '{}'", path));
  auto normal_of = [&](const std::array<int, 3>& t) {
    const Vec3& a = mesh.vertices.at(t[0]);
    Vec3 n = (mesh.vertices.at(t[1]) - a).cross(mesh.vertices.at(t[2]) - a);
    const double l = n.norm();
    return l > 0 ? Vec3(n / l) : Vec3(Vec3::Zero());
  };
  if (format == StlFormat::Ascii) {
    out << "solid " << solid_name << "\n";
    for (const auto& t : mesh.triangles) {
      const Vec3 n = normal_of(t);
      out << fmt::format("  facet normal {:.17g} {:.17g} {:.17g}\n    outer loop\n", n.x(), n.y(),
                         n.z());
      for (int k = 0; k < 3; ++k) {
        const Vec3& p = mesh.vertices.at(t[k]);
        out << fmt::format("      vertex {:.17g} {:.17g} {:.17g}\n", p.x(), p.y(), p.z());
      }
      out << "    endloop\n  endfacet\n";
    }
    out << "endsolid " << solid_name << "\n";
  } else {
    char header[80] = {};
    const std::string h = "binary STL written by soydem: " + solid_name;
    std::memcpy(header, h.data(), std::min<std::size_t>(h.size(), 80));
    out.write(header, 80);
    const std::uint32_t n = static_cast<std::uint32_t>(mesh.triangles.size());
    out.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : mesh.triangles) {
      float f[12];
      const Vec3 nn = normal_of(t);
      for (int a = 0; a < 3; ++a) f[a] = static_cast<float>(nn[a]);
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) f[3 + 3 * k + a] = static_cast<float>(mesh.vertices.at(t[k])[a]);
      out.write(reinterpret_cast<const char*>(f), sizeof f);
      const std::uint16_t attr = 0;
      out.write(reinterpret_cast<const char*>(&attr), 2);
    }
  }
  if (!out) throw Error(fmt::format("error while writing STL file '{}'", path));
}

}  // namespace soydem
