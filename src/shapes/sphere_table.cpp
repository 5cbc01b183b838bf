// User sub-sphere tables: parsing with errors that name the file and line, connectivity,
// and writing a table in mm for other DEM codes.
#include "soydem/io/file_input.hpp"
#include "soydem/io/text.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace soydem {

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

// Whole string is one finite number.
bool parse_number(const std::string& text, double& value) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const char* first = t.data();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), value);
  return ec == std::errc() && ptr == t.data() + t.size() && std::isfinite(value);
}

// Written as a number, finite or not ("nan", "inf", "1e999" included): such a field is a value
// that is wrong, never a column name.
bool looks_like_a_number(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const char* first = t.data();
  if (*first == '+' || *first == '-') ++first;
  double value = 0;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), value);
  return (ec == std::errc() || ec == std::errc::result_out_of_range) && ptr == t.data() + t.size();
}

// A field as a message quotes it: a field of 100 000 characters made a 100 KB line of error.
std::string shown_field(const std::string& f) {
  if (f.size() <= 80) return f;
  std::size_t cut = 60;
  while (cut > 0 && (static_cast<unsigned char>(f[cut]) & 0xC0) == 0x80) --cut;
  return fmt::format("{}... ({} characters)", f.substr(0, cut), f.size());
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> fields;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      fields.push_back(trim(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  fields.push_back(trim(cur));
  return fields;
}

}  // namespace

double parse_length_with_unit(const std::string& text, const std::string& context) {
  const std::string t = trim(text);
  std::size_t end = t.size();
  while (end > 0 && std::isalpha(static_cast<unsigned char>(t[end - 1]))) --end;
  const std::string number = trim(t.substr(0, end)), unit = t.substr(end);
  double value = 0;
  if (unit.empty())
    throw Error(fmt::format("{}: '{}' needs a unit, e.g. 7.6mm or 0.0076m", context, shown(text)));
  if (!parse_number(number, value))
    throw Error(fmt::format("{}: '{}' is not a length (e.g. 7.6mm or 0.0076m)", context, shown(text)));
  const auto metres = metres_per_length_unit(unit);
  if (!metres) throw Error(fmt::format("{}: unknown unit '{}' in '{}' (use m, cm or mm)", context, shown(unit), shown(text)));
  return value * *metres;
}

int first_disconnected_sphere(const std::vector<SubSphere>& s) {
  if (s.empty()) return -1;
  std::vector<char> reached(s.size(), 0);
  std::vector<std::size_t> stack{0};
  reached[0] = 1;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (reached[j]) continue;
      if ((s[i].center - s[j].center).norm() < s[i].radius + s[j].radius) {
        reached[j] = 1;
        stack.push_back(j);
      }
    }
  }
  for (std::size_t j = 0; j < s.size(); ++j)
    if (!reached[j]) return static_cast<int>(j);
  return -1;
}

std::vector<SubSphere> parse_sphere_table(std::istream& in, const std::string& source,
                                          double metres_per_unit) {
  const double scale = metres_per_unit;
  std::vector<SubSphere> spheres;
  std::vector<int> lines;
  std::string raw;
  int line_no = 0;
  bool seen_row = false;
  while (std::getline(in, raw)) {
    ++line_no;
    std::string line = raw;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    line = trim(line);
    if (line.empty()) continue;
    const auto fields = split_commas(line);
    double v[4];
    // A first row without anything written as a number is a header ("x,y,z,r"); a row of
    // "nan" or "1e999" values was taken for one too and silently dropped.
    int numeric = 0;
    for (std::size_t i = 0; i < fields.size() && i < 4; ++i) numeric += looks_like_a_number(fields[i]);
    if (!seen_row && numeric == 0) {
      seen_row = true;
      continue;
    }
    seen_row = true;
    if (fields.size() != 4)
      throw Error(fmt::format("{} line {}: expected 4 columns x,y,z,r, found {}", source, line_no,
                              fields.size()));
    for (int i = 0; i < 4; ++i) {
      if (!parse_number(fields[i], v[i]))
        throw Error(fmt::format("{} line {}: column {} ('{}') is not a finite number", source,
                                line_no, "xyzr"[i], shown_field(fields[i])));
    }
    if (!(v[3] > 0))
      throw Error(fmt::format("{} line {}: radius must be > 0 (got {})", source, line_no, shown_field(fields[3])));
    spheres.push_back({Vec3(v[0], v[1], v[2]) * scale, v[3] * scale});
    lines.push_back(line_no);
  }
  if (spheres.empty()) throw Error(fmt::format("{}: no spheres (expected rows x,y,z,r)", source));
  if (spheres.size() > 255)
    throw Error(fmt::format("{}: {} spheres, at most 255 per particle", source, spheres.size()));
  if (const int j = first_disconnected_sphere(spheres); j >= 0) {
    throw Error(fmt::format(
        "{} line {}: the sphere at ({}, {}, {}) r {} does not overlap the body formed from line "
        "{}; the spheres must form one connected, overlapping set",
        source, lines[j], spheres[j].center.x() / scale, spheres[j].center.y() / scale,
        spheres[j].center.z() / scale, spheres[j].radius / scale, lines[0]));
  }
  return spheres;
}

std::vector<SubSphere> read_sphere_table(const std::string& path, double metres_per_unit) {
  std::istringstream in(io::read_whole_file(path, "sphere table"));
  return parse_sphere_table(in, path, metres_per_unit);
}

ParticleModel model_from_sphere_table(const std::vector<SubSphere>& spheres,
                                      const std::string& source) {
  if (spheres.empty()) throw Error(fmt::format("{}: no spheres", source));
  ParticleModel m;
  m.name = "user";
  // Named by its table, so two user tables side by side in a figure or a table are told apart.
  m.label = fmt::format("User ({})", std::filesystem::path(source).filename().string());
  m.spheres = spheres;
  const Aabb box = m.extents();
  const Vec3 ext = box.hi - box.lo;
  m.L = ext.x();
  m.W = ext.y();
  m.T = ext.z();
  m.rule = "user sub-sphere table " + source;
  const Vec3 mid = 0.5 * (box.lo + box.hi);
  if (mid.norm() > 1e-6 * ext.maxCoeff())
    m.warnings.push_back(fmt::format(
        "the table is not centred on the origin (box centre {:.4f}, {:.4f}, {:.4f} mm)",
        mid.x() * 1e3, mid.y() * 1e3, mid.z() * 1e3));
  if (!(m.L >= m.W && m.W >= m.T))
    m.warnings.push_back("the extents are not ordered x >= y >= z (length, width, thickness)");
  return m;
}

void write_sphere_table_mm(const std::vector<SubSphere>& spheres, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw Error(fmt::format("{}: cannot write the sphere table", path));
  out << "x,y,z,r\n";
  for (const auto& s : spheres)
    out << fmt::format("{:.6f},{:.6f},{:.6f},{:.6f}\n", s.center.x() * 1e3, s.center.y() * 1e3,
                       s.center.z() * 1e3, s.radius * 1e3);
  if (!out) throw Error(fmt::format("{}: writing the sphere table failed", path));
}

}  // namespace soydem
