// Building a Simulation from a scenario config. Schema: docs/config.md.
#include "soydem/config.hpp"
#include "soydem/io/text.hpp"
#include "soydem/io/file_input.hpp"
#include "soydem/shapes.hpp"
#include "soydem/shapes_wall.hpp"
#include "rigs/config_sections.hpp"
#include "engine/contact_key.hpp"

#include <fmt/core.h>
#if __has_include(<yaml-cpp/depthguard.h>)
#include <yaml-cpp/depthguard.h>  // YAML::DeepRecursion (yaml-cpp 0.7)
#define SOYDEM_YAML_DEPTH_GUARD 1
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <new>
#include <sstream>

#include <sys/resource.h>
#include <unistd.h>

namespace soydem {

namespace {

// The most steps a run may take (docs/config.md): 1e10 steps of a single particle are hours;
// more means a time step or duration in the wrong unit, or a run that would never end.
constexpr double kMaxRunSteps = 1e10;
// The farthest a particle given a start velocity may move in one step, as a share of its smallest
// radius (docs/config.md).
constexpr double kMaxStartTravelPerStep = 0.25;

// Memory a run needs, roughly, from bench/RESULTS.md (2026-12-16, settled beds, contacts and
// neighbour lists included): 1.88 KB a single-sphere body, 7.1 KB a 13-sphere clump; so about
// 1.45 KB a body and 0.43 KB a sphere (docs/running.md).
constexpr double kBytesPerBody = 1.45 * 1024, kBytesPerSphere = 0.43 * 1024;

double estimated_memory(std::uint64_t bodies, std::uint64_t spheres) {
  return kBytesPerBody * static_cast<double>(bodies) + kBytesPerSphere * static_cast<double>(spheres);
}

// The memory a run may use, bytes (0: unknown): the physical memory, or less when a limit of the
// process (ulimit -v, ulimit -d) or of its control group (a container's memory.max) says so.
// memory_limit_source() names the smallest one, for the message.
std::string& limit_source() {
  static std::string s;
  return s;
}
std::uint64_t memory_available() {
  std::uint64_t best = 0;
  auto consider = [&](std::uint64_t v, const char* what) {
    if (v == 0 || (best != 0 && v >= best)) return;
    best = v;
    limit_source() = what;
  };
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) consider(static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page), "this machine has");
  for (int which : {RLIMIT_AS, RLIMIT_DATA}) {
    struct rlimit rl {};
    if (::getrlimit(which, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
      consider(static_cast<std::uint64_t>(rl.rlim_cur),
               which == RLIMIT_AS ? "the process may use (ulimit -v)" : "the process may use (ulimit -d)");
  }
  for (const char* cg : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(cg);
    unsigned long long v = 0;
    if (in >> v) consider(v, "its control group (container) allows");
  }
  return best;
}
const std::string& memory_limit_source() { return limit_source(); }

std::map<std::string, WallTypeParser>& wall_types() {
  static std::map<std::string, WallTypeParser> m;
  return m;
}
std::map<std::string, TemplateParser>& template_sources() {
  static std::map<std::string, TemplateParser> m;
  return m;
}

// yaml-cpp keeps both entries of a key written twice in one map and finds the first: a
// second `duration:` or a second `contact:` section had no effect. Refused with both lines.
// A map or a list reached twice through an alias is checked once (by its position in the file):
// lists of aliases of lists, each ten times the last ("billion laughs"), were walked alias by
// alias, 10^24 visits for 25 lines, and the load never ended.
// `file` begins the message: "FILE:LINE: ..." for a file, or as it is (no line) for a --set value
// (`in_file` false), whose place is its columns.
void check_duplicate_keys(const YAML::Node& node, const std::string& path, const std::string& file,
                          std::set<std::pair<int, int>>& seen_maps, bool in_file = true) {
  if (node.IsSequence()) {
    // Negative positions keep lists apart from maps in the one set.
    const YAML::Mark mark = node.Mark();
    if (mark.line >= 0 && !seen_maps.insert({-1 - mark.pos, mark.line}).second) return;
    for (std::size_t i = 0; i < node.size(); ++i)
      check_duplicate_keys(node[i], path.empty() ? std::to_string(i) : fmt::format("{}.{}", path, i), file, seen_maps,
                           in_file);
    return;
  }
  if (!node.IsMap()) return;
  const YAML::Mark mark = node.Mark();
  if (mark.line >= 0 && !seen_maps.insert({mark.pos, mark.line}).second) return;
  std::map<std::string, std::pair<int, int>> first_at;  // key -> line, column (from 1)
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar()) continue;
    const std::string key = it->first.Scalar();
    const std::string at = path.empty() ? key : path + "." + key;
    const int line = it->first.Mark().line + 1, column = it->first.Mark().column + 1;
    auto [prev, fresh] = first_at.emplace(key, std::make_pair(line, column));
    if (!fresh) {
      // Both on one line (a flow map {r: 1, r: 2}): "lines 18 and 18" said nothing; the columns do.
      const std::string where =
          prev->second.first == line
              ? fmt::format("{}at columns {} and {}", in_file ? fmt::format("twice on line {}, ", line) : "",
                            prev->second.second, column)
              : fmt::format("lines {} and {}", prev->second.first, line);
      throw Error(fmt::format("{}: '{}': the key '{}' is given twice in the same map ({}); remove one",
                              in_file ? fmt::format("{}:{}", file, line) : file, at, key, where));
    }
    check_duplicate_keys(it->second, at, file, seen_maps, in_file);
  }
}

// Sets node[path] = value (YAML text), creating maps on the way; list indices by number.
// Errors name the override as where() does ("FILE, --set KEY=VALUE: 'key': message").
void apply_override(YAML::Node root, const std::string& path, const std::string& value, const std::string& file) {
  auto fail = [&](const std::string& key, const std::string& message) -> Error {
    return Error(fmt::format("{}, --set {}={}: '{}': {}", file, path, value, key.empty() ? path : key, message));
  };
  std::vector<std::string> parts;
  {
    std::size_t b = 0;
    for (;;) {
      const std::size_t e = path.find('.', b);
      parts.push_back(path.substr(b, e == std::string::npos ? std::string::npos : e - b));
      if (e == std::string::npos) break;
      b = e + 1;
    }
  }
  for (const auto& p : parts)
    if (p.empty()) throw fail(path, "empty key in the dotted path (two dots, or a dot at an end)");
  YAML::Node value_node;
  try {
    value_node = YAML::Load(value);
#ifdef SOYDEM_YAML_DEPTH_GUARD
  } catch (const YAML::DeepRecursion&) {
    throw fail(path, "the value is nested too deeply (lists and maps inside one another)");
#endif
  } catch (const YAML::Exception& e) {
    throw fail(path, fmt::format("the value is not valid YAML: {}", e.msg));
  }
  // An empty value would read as an absent key ("missing required key", at a line of the file).
  if (!value_node.IsDefined() || value_node.IsNull())
    throw fail(path, "the value is empty (write KEY=VALUE with a value; '' for an empty text)");
  // A key twice in the value ({radius: 2 mm, radius: 3 mm}) kept the first, as in a file.
  {
    std::set<std::pair<int, int>> seen_maps;
    check_duplicate_keys(value_node, path, fmt::format("{}, --set {}={}", file, path, value), seen_maps, false);
  }
  // A list index: digits only (stoul took "-1" for 18446744073709551615).
  auto index_of = [&](const YAML::Node& list, const std::string& key, const std::string& at) {
    const bool digits = !key.empty() && key.size() < 10 &&
                        std::all_of(key.begin(), key.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits)
      throw fail(at, fmt::format("'{}' is a list: '{}' is not an index (use 0 to {})", at.substr(0, at.rfind('.')),
                                 key, list.size() == 0 ? 0 : list.size() - 1));
    const std::size_t idx = std::stoul(key);
    if (idx >= list.size())
      throw fail(at, fmt::format("index {} is beyond the list '{}' of {} item(s)", idx, at.substr(0, at.rfind('.')),
                                 list.size()));
    return idx;
  };
  std::vector<YAML::Node> chain{root};
  std::string at;  // dotted path of the node reached
  for (std::size_t i = 0; i < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    const std::string& key = parts[i];
    const std::string parent_at = at;
    at = at.empty() ? key : at + "." + key;
    if (cur.IsScalar())
      throw fail(at, fmt::format("'{}' is a single value, not a section: it has no key '{}'", parent_at, key));
    const bool last = i + 1 == parts.size();
    if (cur.IsSequence()) {
      const std::size_t idx = index_of(cur, key, at);
      if (last) cur[idx] = value_node;
      else chain.push_back(cur[idx]);
    } else {
      const std::string& next = last ? key : parts[i + 1];
      // A list item of a section the config does not have (`particles.0.velocity` without
      // `particles:`): a map {0: ...} was made, and the loader said "'particles': expected a
      // list" without naming the override.
      if (!last && !cur[key].IsDefined() && !next.empty() &&
          std::all_of(next.begin(), next.end(), [](char c) { return c >= '0' && c <= '9'; }))
        throw fail(at + "." + next, fmt::format("the config has no '{}', so it has no item {}: add the list to the file "
                                                "(--set adds keys of sections, not list items)",
                                                at, next));
      if (last) cur[key] = value_node;
      else chain.push_back(cur[key]);
    }
  }
}

// A value far outside what any grain or machine material has is most likely a unit slip or a
// typo (1.2 for 1200 kg/m^3, 30 for 0.30): a load warning, since the engine can run it. No upper
// bound for densities and moduli: a "rigid" wall of E = 1e20 Pa or a heavy ball is a DEM device.
void warn_if_outside(const ConfigNode& n, const char* key, double v, double lo, double hi, const char* hint,
                     std::vector<std::string>& warnings) {
  if (v >= lo && v <= hi) return;
  const ConfigNode k = n.at(key);
  warnings.push_back(fmt::format("{}: '{}': {:g} is {} {:g}, beyond real materials: {}; it is used as given", k.where(),
                                 k.path(), v, v < lo ? "below" : "above", v < lo ? lo : hi, hint));
}

void check_material(const ConfigNode& n, Material& m, std::vector<std::string>& warnings) {
  n.check_keys({"density", "youngs_modulus", "poisson_ratio"});
  m.density = n.positive("density");
  m.youngs_modulus = n.positive("youngs_modulus");
  m.poisson_ratio = n.number("poisson_ratio");
  if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5))
    n.at("poisson_ratio").fail(fmt::format("Poisson's ratio must lie in (-1, 0.5), got {}", m.poisson_ratio));
  constexpr double kNoBound = std::numeric_limits<double>::infinity();
  warn_if_outside(n, "density", m.density, 50, kNoBound,
                  "the density is in kg/m^3 (soybean about 1200, steel 7850), not g/cm^3", warnings);
  warn_if_outside(n, "youngs_modulus", m.youngs_modulus, 1e4, kNoBound,
                  "Young's modulus is in Pa (DEM grains 1e6 to 1e9, steel 2e11), not MPa", warnings);
}

PairCoefficients read_pair(const ConfigNode& n, PairCoefficients c, bool linear, std::vector<std::string>& warnings) {
  c.restitution = n.number("restitution", c.restitution);
  if (!(c.restitution > 0 && c.restitution <= 1))
    (n.has("restitution") ? n.at("restitution") : n).fail(
        fmt::format("restitution must lie in (0, 1], got {}", c.restitution));
  auto nonneg = [&](const char* key, double& v) {
    if (!n.has(key)) {
      n.record(key, v);
      return;
    }
    v = n.number(key);
    if (v < 0) n.at(key).fail(fmt::format("must not be negative, got {}", v));
  };
  nonneg("friction", c.friction);
  nonneg("rolling_friction", c.rolling_friction);
  nonneg("normal_stiffness", c.normal_stiffness);
  nonneg("tangential_stiffness", c.tangential_stiffness);
  nonneg("normal_damping", c.normal_damping);
  nonneg("tangential_damping", c.tangential_damping);
  nonneg("rolling_damping", c.rolling_damping);
  if (linear && !(c.normal_stiffness > 0))
    n.fail("the linear contact law needs normal_stiffness > 0 for this pair");
  if (n.has("friction"))
    warn_if_outside(n, "friction", c.friction, 0, 2, "grains on grains or walls have 0.1 to 1", warnings);
  if (n.has("rolling_friction"))
    warn_if_outside(n, "rolling_friction", c.rolling_friction, 0, 1,
                    "the rolling friction coefficient is dimensionless, 0.001 to 0.3 for grains", warnings);
  return c;
}

Quat read_orientation(const ConfigNode& n) {
  if (n.is_sequence()) {
    const auto it = n.items();
    if (it.size() != 4) n.fail("expected a quaternion [w, x, y, z] or {axis: [x, y, z], angle_deg: a}");
    Quat q(it[0].as_number(), it[1].as_number(), it[2].as_number(), it[3].as_number());
    if (!(q.norm() > 1e-12)) n.fail("the quaternion must not be zero");
    return q.normalized();
  }
  n.check_keys({"axis", "angle_deg"});
  const Vec3 axis = n.vec3("axis");
  if (!(axis.norm() > 0)) n.at("axis").fail("the rotation axis must not be zero");
  return Quat(Eigen::AngleAxisd(n.at("angle_deg").as_angle_deg() * kPi / 180, axis.normalized()));
}

nlohmann::ordered_json quat_json(const Quat& q) { return nlohmann::ordered_json::array({q.w(), q.x(), q.y(), q.z()}); }

Pose read_pose(const ConfigNode& n) {
  n.check_keys({"translation", "rotation"});
  Pose p;
  p.translation = n.vec3("translation", Vec3::Zero());
  if (n.has("rotation")) p.rotation = read_orientation(n.at("rotation"));
  else n.record("rotation", quat_json(p.rotation));
  return p;
}

// The optional `pose` of a node (identity when absent, recorded as such).
Pose read_optional_pose(const ConfigNode& n) {
  if (n.has("pose")) return read_pose(n.at("pose"));
  n.record("pose", {{"translation", {0.0, 0.0, 0.0}}, {"rotation", quat_json(Quat::Identity())}});
  return Pose{};
}

// Absolute, normalised path as the loader used it (recorded so the resolved config can be
// loaded from anywhere).
std::string absolute_path(const std::string& p) {
  std::error_code ec;
  const std::filesystem::path a = std::filesystem::absolute(p, ec);
  return ec ? p : a.lexically_normal().string();
}

// An oscillating segment (docs/config.md, "motion"): a vibrating sieve or shaker.
MotionSegment read_oscillation(const ConfigNode& s) {
  for (const char* k : {"velocity", "angular_velocity", "distance"})
    if (s.has(k))
      s.at(k).fail("an oscillation (frequency or period) has no constant velocity or distance: give that motion in a "
                   "segment of its own, before or after it in time");
  s.check_keys({"start", "end", "frequency", "period", "amplitude", "phase_deg", "angular_amplitude_deg", "axis",
                "angular_phase_deg", "pivot"});
  MotionSegment m;
  m.start = s.number("start", 0.0);
  m.end = s.number("end", 1e300);
  if (!(m.end > m.start)) s.fail("a motion segment needs end > start");
  if (s.has("frequency") && s.has("period")) s.fail("give the oscillation's frequency or its period, not both");
  m.frequency = s.has("frequency") ? s.positive("frequency") : 1.0 / s.positive("period");
  if (!std::isfinite(m.frequency)) s.at("period").fail("the period is too short");
  auto degrees = [](const ConfigNode& a) { return a.as_angle_deg() * kPi / 180; };
  if (s.has("amplitude")) m.amplitude = s.length_vec3("amplitude");
  if (s.has("phase_deg")) {
    const ConfigNode ph = s.at("phase_deg");
    if (ph.is_scalar()) m.phase = Vec3::Constant(degrees(ph));
    else if (ph.is_sequence() && ph.items().size() == 3)
      for (int i = 0; i < 3; ++i) m.phase[i] = degrees(ph.items()[static_cast<std::size_t>(i)]);
    else ph.fail("expected one phase for the three axes, or a list of three [x, y, z] (degrees)");
  }
  if (s.has("angular_amplitude_deg")) {
    m.angular_amplitude = degrees(s.at("angular_amplitude_deg"));
    const Vec3 axis = s.vec3("axis", Vec3::Zero());
    if (!(axis.norm() > 0) || !axis.allFinite())
      s.at(s.has("axis") ? "axis" : "angular_amplitude_deg")
          .fail("an angular oscillation needs a non-zero 'axis' [x, y, z] (world axes, through the pivot)");
    m.axis = axis.normalized();
  } else if (s.has("axis") || s.has("angular_phase_deg")) {
    s.fail("'axis' and 'angular_phase_deg' belong to an angular oscillation: give 'angular_amplitude_deg' too");
  }
  if (s.has("angular_phase_deg")) m.angular_phase = degrees(s.at("angular_phase_deg"));
  m.pivot_local = s.vec3("pivot", Vec3::Zero());
  if (m.amplitude == Vec3::Zero() && m.angular_amplitude == 0)
    s.fail("an oscillation needs an 'amplitude' [x, y, z] (m) or an 'angular_amplitude_deg' that is not zero");
  return m;
}

Motion read_motion(const ConfigNode& n) {
  auto segment = [](const ConfigNode& s) {
    if (s.has("distance")) {
      s.check_keys({"start", "velocity", "distance"});
      const Vec3 v = s.vec3("velocity");
      if (!(v.norm() > 0)) s.at("velocity").fail("a move by a distance needs a non-zero velocity");
      const double start = s.number("start", 0.0), distance = s.length("distance");
      if (!(distance >= 0)) s.at("distance").fail(fmt::format("the distance must not be negative, got {} m (the "
                                                             "velocity gives the direction)", distance));
      try {
        return Motion::translate_by(start, v, distance).segments();
      } catch (const Error& e) {
        s.fail(e.what());
      }
    }
    if (s.has("frequency") || s.has("period")) return std::vector<MotionSegment>{read_oscillation(s)};
    s.check_keys({"start", "end", "velocity", "angular_velocity", "pivot"});
    MotionSegment m;
    m.start = s.number("start", 0.0);
    m.end = s.number("end", 1e300);
    if (!(m.end > m.start)) s.fail("a motion segment needs end > start");
    m.velocity = s.vec3("velocity", Vec3::Zero());
    m.angular_velocity = s.vec3("angular_velocity", Vec3::Zero());
    m.pivot_local = s.vec3("pivot", Vec3::Zero());
    return std::vector<MotionSegment>{m};
  };
  std::vector<MotionSegment> all;
  if (n.is_scalar()) {
    if (n.as_string() != "stationary") n.fail("expected 'stationary', a segment map or a list of segments");
    return Motion{};
  }
  if (n.is_sequence()) {
    for (const auto& s : n.items())
      for (const auto& m : segment(s)) all.push_back(m);
  } else {
    all = segment(n);
  }
  try {
    return Motion(all);
  } catch (const Error& e) {
    n.fail(e.what());  // e.g. overlapping segments: "motion segment 2: ..."
  }
}

unsigned read_box_faces(const ConfigNode& n) {
  unsigned faces = 0;
  for (const auto& f : n.items()) {
    const std::string s = f.as_string();
    if (s == "x-") faces |= BoxShape::XMin;
    else if (s == "x+") faces |= BoxShape::XMax;
    else if (s == "y-") faces |= BoxShape::YMin;
    else if (s == "y+") faces |= BoxShape::YMax;
    else if (s == "z-") faces |= BoxShape::ZMin;
    else if (s == "z+") faces |= BoxShape::ZMax;
    else f.fail(fmt::format("unknown box face '{}' (use x-, x+, y-, y+, z-, z+)", s));
  }
  if (faces == 0) n.fail("a box needs at least one face");
  return faces;
}

std::string resolve_path(const ConfigNode& n, const std::string& p) {
  namespace fs = std::filesystem;
  if (fs::path(p).is_absolute()) return p;
  return (fs::path(n.file()).parent_path() / p).string();
}

// An STL wall without a unit, larger than this across [m], was most likely exported in millimetres.
constexpr double kStlSpanHintingMillimetres = 20.0;

// "FILE:LINE: 'dotted.key'" of `key` in `n` (its own line, or its --set), for messages made by
// readers that take a `where` text; the map's own place when the key is absent.
std::string key_where(const ConfigNode& n, const std::string& key) {
  return fmt::format("{}: '{}'", n.has(key) ? n.at(key).where() : n.where(),
                     n.path().empty() ? key : n.path() + "." + key);
}

// Reads the path at `key` relative to the config file and records it as an absolute path.
std::string read_path(const ConfigNode& n, const std::string& key) {
  const std::string p = resolve_path(n, n.string(key));
  n.record(key, absolute_path(p));
  return p;
}

// Reads a file the scenario is built from (`path`, given at `key`) with `read`, a failure
// being an error at the key, and notes it with the hash of its bytes (Scenario::input_files):
// the bytes the caller parses are the ones hashed, read once (a pipe can be read only once).
std::string read_input_file(const ConfigNode& key, const std::string& path, Scenario& sc,
                            const std::function<std::string(const std::string&)>& read) {
  std::string bytes;
  try {
    bytes = read(path);
  } catch (const Error& e) {
    key.fail(e.what());
  }
  sc.input_files.push_back({key.path(), absolute_path(path), content_hash(bytes)});
  return bytes;
}

// A flat wall's belt speed must lie in its surface: a part along the normal would do nothing
// (only the tangential part acts), so it is a mistake in the input (a belt on the floor given
// [0, 0, 1]).
void check_belt_in_plane(const ConfigNode& w, const Vec3& belt, const Vec3& normal) {
  const double along = belt.dot(normal.normalized());
  if (std::abs(along) > 1e-9 * belt.norm())
    w.at("surface_velocity")
        .fail(fmt::format("a belt's surface moves in the wall's surface, but {:.6g} m/s of this one is along the "
                          "wall's normal: give only the part along the surface",
                          along));
}

void build_wall_shapes(const ConfigNode& w, WallGroup& g, Scenario& sc) {
  const std::string type = w.string("type");
  const std::set<std::string> common{"name", "type", "material", "pose", "motion", "surface_velocity"};
  auto keys = [&](std::initializer_list<const char*> extra) {
    std::set<std::string> k = common;
    for (const char* e : extra) k.insert(e);
    w.check_keys(k);
  };
  if (type == "plane") {
    keys({"point", "normal"});
    const Vec3 n = w.vec3("normal");
    if (!(n.norm() > 0)) w.at("normal").fail("the normal must not be zero");
    check_belt_in_plane(w, g.surface_velocity, n);
    g.shapes.push_back(std::make_shared<PlaneShape>(w.vec3("point", Vec3::Zero()), n));
  } else if (type == "box") {
    keys({"lo", "hi", "faces"});
    const Vec3 lo = w.length_vec3("lo"), hi = w.length_vec3("hi");
    if (!((hi - lo).array() > 0).all()) w.fail("a box needs hi > lo in x, y and z");
    unsigned faces = BoxShape::All;
    if (w.has("faces")) faces = read_box_faces(w.at("faces"));
    else w.record("faces", {"x-", "x+", "y-", "y+", "z-", "z+"});
    g.shapes.push_back(std::make_shared<BoxShape>(lo, hi, faces));
  } else if (type == "cylinder") {
    keys({"radius", "z0", "z1", "bottom", "top"});
    const double z0 = w.length("z0"), z1 = w.length("z1");
    if (!(z1 > z0)) w.fail("a cylinder needs z1 > z0");
    g.shapes.push_back(std::make_shared<CylinderShape>(w.at("radius").as_length(), z0, z1, w.boolean("bottom", true),
                                                       w.boolean("top", false)));
    if (!(w.at("radius").as_length() > 0)) w.at("radius").fail("must be greater than zero");
  } else if (type == "rectangle") {
    keys({"center", "u", "v", "half_u", "half_v", "two_sided"});
    const double hu = w.length("half_u"), hv = w.length("half_v");
    if (!(hu > 0 && hv > 0)) w.fail("half_u and half_v must be greater than zero");
    g.shapes.push_back(std::make_shared<RectangleShape>(w.vec3("center"), w.vec3("u"), w.vec3("v"), hu, hv,
                                                        w.boolean("two_sided", true)));
    check_belt_in_plane(w, g.surface_velocity, w.vec3("u").cross(w.vec3("v")));
  } else if (type == "stl") {
    keys({"file", "unit", "scale", "rotate_axis", "rotate_deg", "euler_deg", "translate"});
    StlReadOptions o;
    o.unit = length_unit_factor(w.string("unit", "m"), key_where(w, "unit"));
    o.transform.scale = w.positive("scale", 1.0);
    if (w.has("rotate_axis") || w.has("rotate_deg"))
      o.transform.rotation = MeshTransform::rotation_axis_angle_deg(w.vec3("rotate_axis"), w.number("rotate_deg"));
    else
      o.transform.rotation = MeshTransform::rotation_euler_xyz_deg(w.vec3("euler_deg", Vec3::Zero()));
    o.transform.translation = w.vec3("translate", Vec3::Zero());
    const std::string file = read_path(w, "file");
    const std::string bytes = read_input_file(w.at("file"), file, sc, read_stl_bytes);
    try {
      const StlMesh stl = parse_stl(bytes, file, o);
      g.shapes.push_back(std::make_shared<MeshShape>(stl.mesh, file));
      // A CAD export with slivers is still a usable wall, but a hole in it lets seeds through.
      if (stl.skipped_degenerate > 0)
        sc.warnings.push_back(fmt::format(
            "{}: '{}.file': the mesh '{}': {} of its {} triangles were dropped (zero area, or collapsed when "
            "vertices closer than the weld tolerance were merged); the wall is made of the other {}",
            w.at("file").where(), w.path(), file, stl.skipped_degenerate, stl.triangles_in_file,
            stl.mesh.triangles.size()));
    } catch (const Error& e) {
      w.at("file").fail(e.what());  // the STL's own problem, at the key that names it
    }
    // An STL has no unit of its own and the default is metres (as LIGGGHTS' scale 1): a CAD
    // export in millimetres then makes a 200 mm hopper 200 m wide, and the seeds fall past it
    // or the bed is one speck inside it. Said, not refused: a large machine is a valid mesh.
    if (!w.has("unit")) {
      const Aabb b = g.shapes.back()->bounds();
      const double span = (b.hi - b.lo).maxCoeff();
      if (span > kStlSpanHintingMillimetres)
        sc.warnings.push_back(fmt::format(
            "{}: '{}.file': the mesh '{}' is {:.4g} m across, read in metres (the default): if the file is in "
            "millimetres add 'unit: mm' to the wall (or 'unit: m' to silence this)",
            w.at("file").where(), w.path(), file, span));
    }
  } else if (type == "perforated_plate") {
    keys({"length", "width", "thickness", "hole_diameter", "pitch", "lattice", "perforated_x0", "perforated_x1",
          "edge_clearance"});
    PerforatedPlateParams p;
    p.length = w.length("length");
    p.width = w.length("width");
    p.thickness = w.length("thickness", p.thickness);
    p.hole_diameter = w.length("hole_diameter");
    p.pitch = w.length("pitch", 1.4 * p.hole_diameter);
    const std::string lat = w.string("lattice", "staggered");
    if (lat == "staggered") p.lattice = HoleLattice::Staggered;
    else if (lat == "square") p.lattice = HoleLattice::Square;
    else w.at("lattice").fail(fmt::format("unknown lattice '{}' (use staggered or square)", shown(lat)));
    p.perforated_x0 = w.length("perforated_x0", 0.0);
    p.perforated_x1 = w.length("perforated_x1", p.length);
    p.edge_clearance = w.length("edge_clearance", 0.0);
    for (double v : {p.length, p.width, p.thickness, p.hole_diameter, p.pitch})
      if (!(v > 0)) w.fail("plate sizes, hole diameter and pitch must be greater than zero");
    if (p.pitch <= p.hole_diameter) w.at("pitch").fail("the pitch must be larger than the hole diameter");
    g.shapes.push_back(std::make_shared<PerforatedPlateShape>(p));
  } else {
    auto it = wall_types().find(type);
    if (it == wall_types().end())
      w.at("type").fail(fmt::format(
          "unknown wall type '{}' (use plane, box, cylinder, rectangle, stl or perforated_plate)", type));
    it->second(w, g, sc);
  }
}

struct TemplateInfo {
  int index;
  Vec3 com_in_shape;
  Quat shape_to_principal;
};

BodyTemplate read_template(const std::string& name, const ConfigNode& t, Scenario& sc, bool& found) {
  MaterialTable& mats = sc.sim->materials();
  const int material = mats.require(t.string("material"), key_where(t, "material"));
  const double density = mats[material].density;
  // Only clump and model templates have a mass convention (read there, so that the resolved
  // config of a sphere template does not get the key).
  auto mass_convention = [&]() {
    return parse_mass_convention(t.string("mass_convention", "union"),
                                 key_where(t, "mass_convention"));
  };
  found = true;
  if (t.has("sphere")) {
    t.check_keys({"material", "sphere"});
    const ConfigNode s = t.at("sphere");
    s.check_keys({"radius"});
    const double r = s.length("radius");
    if (!(r > 0)) s.at("radius").fail("must be greater than zero");
    // "mass must be > 0 (got inf)" named the template, not the radius that made it so.
    const double mass = density * 4.0 / 3.0 * kPi * r * r * r;
    if (!std::isfinite(mass) || !std::isfinite(0.4 * mass * r * r))
      s.at("radius").fail(fmt::format("the radius {} m is too large: the sphere's mass ({} kg/m^3 x its volume) or "
                                      "moment of inertia is beyond the largest floating-point number",
                                      r, density));
    return make_sphere_template(name, r, density, material);
  }
  if (t.has("model")) {
    t.check_keys({"material", "model", "variety", "size", "mass_convention"});
    SeedSize size;
    std::string variety;
    if (t.has("size")) {
      const ConfigNode s = t.at("size");
      s.check_keys({"L", "W", "T"});
      size = {s.length("L"), s.length("W"), s.length("T")};
    } else if (t.has("variety")) {
      variety = find_variety(t.string("variety")).name;
      size = find_variety(variety).size;
    } else {
      t.fail("a model template needs 'variety' (for its size) or 'size: {L, W, T}'");
    }
    check_seed_size(size, key_where(t, "size"));
    const ParticleModel m = build_model(t.string("model"), size, variety);
    BodyTemplate bt = make_body_template(m, density, material, mass_convention());
    bt.name = name;
    return bt;
  }
  if (t.has("spheres") || t.has("spheres_csv")) {
    t.check_keys({"material", "spheres", "spheres_csv", "unit", "mass_convention"});
    // A table's numbers carry no unit, and `soydem model --spheres-csv` demands --unit for the
    // same table: so does the config (a default of metres read a table in mm as 1000x too big).
    if (t.has("spheres_csv") && !t.has("unit"))
      t.at("spheres_csv").fail("a sphere table needs its unit: add 'unit: mm' (or m, cm) to the template");
    const double unit = length_unit_factor(t.string("unit", "m"), key_where(t, "unit"));
    std::vector<SubSphere> spheres;
    std::string source = t.where();
    if (t.has("spheres_csv")) {
      source = read_path(t, "spheres_csv");
      std::istringstream table(read_input_file(t.at("spheres_csv"), source, sc, [](const std::string& p) {
        return io::read_whole_file(p, "sphere table");
      }));
      spheres = parse_sphere_table(table, source, unit);
    } else {
      for (const auto& row : t.at("spheres").items()) {
        if (!row.is_sequence() || row.items().size() != 4) row.fail("each sphere is [x, y, z, r]");
        const auto v = row.items();
        SubSphere s{Vec3(v[0].as_number(), v[1].as_number(), v[2].as_number()) * unit, v[3].as_number() * unit};
        if (!(s.radius > 0)) v[3].fail("a sphere radius must be greater than zero");
        spheres.push_back(s);
      }
      if (spheres.empty()) t.at("spheres").fail("the list of spheres is empty");
      const int bad = first_disconnected_sphere(spheres);
      if (bad >= 0) t.at("spheres").fail(fmt::format("sphere {} does not overlap the others: the body would fall apart", bad));
    }
    const ParticleModel m = model_from_sphere_table(spheres, source);
    const MassConvention convention = mass_convention();
    BodyTemplate bt;
    try {
      bt = make_body_template(m, density, material, convention);
    } catch (const Error& e) {
      // Named at the table (it named the template only, and not the file the spheres came from).
      if (t.has("spheres_csv")) t.at("spheres_csv").fail(fmt::format("sphere table '{}': {}", source, e.what()));
      t.at("spheres").fail(e.what());
    }
    bt.name = name;
    return bt;
  }
  for (auto& [key, parser] : template_sources())
    if (t.has(key)) return parser(t, sc);
  found = false;
  return {};
}

// An output interval in seconds: > 0, or 0 (the default) for none.
double interval(const ConfigNode& o, const char* key) {
  const double v = o.number(key, 0.0);
  if (v < 0) o.at(key).fail(fmt::format("must not be negative (0 means none), got {}", v));
  return v;
}

// A list of times in [0, duration], sorted (default: none).
std::vector<double> times(const ConfigNode& o, const char* key, double duration) {
  std::vector<double> out;
  if (!o.has(key)) {
    o.record(key, nlohmann::ordered_json::array());
    return out;
  }
  for (const auto& t : o.at(key).items()) {
    const double v = t.as_number();
    if (v < 0 || v > duration) t.fail(fmt::format("a time must lie in [0, {}] s (the duration), got {}", duration, v));
    out.push_back(v);
  }
  std::sort(out.begin(), out.end());
  return out;
}

Aabb read_lo_hi(const ConfigNode& n) {
  Aabb b;
  b.lo = n.length_vec3("lo");
  b.hi = n.length_vec3("hi");
  if (!((b.hi - b.lo).array() > 0).all()) n.fail("the box needs hi > lo in x, y and z");
  return b;
}

// Names of regions and sinks are columns of regions.csv: unique, and not a fixed column.
void check_count_name(const ConfigNode& n, const std::string& name, const Scenario& sc) {
  if (name.empty()) n.at("name").fail("the name is empty");
  if (name.find_first_of(",\"\r\n") != std::string::npos)
    n.at("name").fail(fmt::format("'{}': a name must not hold commas, quotes or line breaks (it is a CSV column)", name));
  if (name == "time" || name == "particles") n.at("name").fail(fmt::format("'{}' is reserved (a column of regions.csv)", name));
  for (const auto& s : sc.sinks)
    if (s.name == name) (n.has("name") ? n.at("name") : n).fail(fmt::format("the name '{}' is used twice", name));
  for (const auto& r : sc.regions)
    if (r.name == name) (n.has("name") ? n.at("name") : n).fail(fmt::format("the name '{}' is used twice", name));
}

void read_sinks(const ConfigNode& list, Scenario& sc) {
  int i = 0;
  for (const auto& n : list.items()) {
    n.check_keys({"name", "plane", "box", "pose"});
    Sink s;
    s.name = n.string("name", fmt::format("sink{}", i++));
    check_count_name(n, s.name, sc);
    const bool plane = n.has("plane"), box = n.has("box");
    if (plane == box)
      n.fail(plane ? "a sink is either a plane or a box, not both"
                   : "a sink needs 'plane: {point, normal}' (particles behind it are removed) or 'box: {lo, hi}' "
                     "(particles inside are removed)");
    if (plane) {
      if (n.has("pose")) n.at("pose").fail("a plane sink has no pose: give its point and normal in world coordinates");
      const ConfigNode p = n.at("plane");
      p.check_keys({"point", "normal"});
      s.kind = Sink::Kind::Plane;
      s.point = p.vec3("point");
      const Vec3 normal = p.vec3("normal");
      if (!(normal.norm() > 0)) p.at("normal").fail("the normal must not be zero");
      s.normal = normal.normalized();
    } else {
      const ConfigNode b = n.at("box");
      b.check_keys({"lo", "hi"});
      s.kind = Sink::Kind::Box;
      s.box.name = s.name;
      s.box.box = read_lo_hi(b);
      s.box.frame = read_optional_pose(n);
    }
    sc.sinks.push_back(s);
  }
}

void read_regions(const ConfigNode& list, Scenario& sc) {
  int i = 0;
  for (const auto& n : list.items()) {
    n.check_keys({"name", "lo", "hi", "pose"});
    NamedBox r;
    r.name = n.string("name", fmt::format("region{}", i++));
    check_count_name(n, r.name, sc);
    r.box = read_lo_hi(n);
    r.frame = read_optional_pose(n);
    sc.regions.push_back(r);
  }
}

void emit_yaml(YAML::Emitter& e, const nlohmann::ordered_json& j) {
  switch (j.type()) {
    case nlohmann::ordered_json::value_t::object:
      e << YAML::BeginMap;
      for (const auto& [k, v] : j.items()) {
        e << YAML::Key << YAML::DoubleQuoted << k << YAML::Value;
        emit_yaml(e, v);
      }
      e << YAML::EndMap;
      break;
    case nlohmann::ordered_json::value_t::array: {
      bool flat = true;
      for (const auto& v : j) flat = flat && !v.is_structured();
      if (flat) e << YAML::Flow;
      e << YAML::BeginSeq;
      for (const auto& v : j) emit_yaml(e, v);
      e << YAML::EndSeq;
      break;
    }
    case nlohmann::ordered_json::value_t::string:
      e << YAML::DoubleQuoted << j.get<std::string>();
      break;
    case nlohmann::ordered_json::value_t::boolean:
      e << (j.get<bool>() ? "true" : "false");
      break;
    case nlohmann::ordered_json::value_t::number_integer:
      e << fmt::format("{}", j.get<long long>());
      break;
    case nlohmann::ordered_json::value_t::number_unsigned:
      e << fmt::format("{}", j.get<unsigned long long>());
      break;
    case nlohmann::ordered_json::value_t::number_float:
      e << fmt::format("{}", j.get<double>());  // shortest text that reads back exactly
      break;
    default:
      e << YAML::Null;
  }
}

}  // namespace

std::string resolved_yaml(const nlohmann::ordered_json& resolved) {
  YAML::Emitter e;
  emit_yaml(e, resolved);
  return std::string(e.c_str()) + "\n";
}

void register_wall_type(const std::string& type, WallTypeParser parser) { wall_types()[type] = std::move(parser); }
void register_template_source(const std::string& key, TemplateParser parser) {
  template_sources()[key] = std::move(parser);
}

namespace {

Scenario load_scenario(const std::string& text, const std::string& name,
                       const std::vector<std::pair<std::string, std::string>>& overrides) {
  auto file = std::make_shared<const std::string>(name);
  YAML::Node root;
  try {
    root = YAML::Load(text);
#ifdef SOYDEM_YAML_DEPTH_GUARD
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own message for it is "bad file".
    throw Error(fmt::format("{}:{}: YAML nested too deeply: lists and maps inside one another reach the parser's "
                            "limit here ({} levels of recursion); a scenario needs only a few levels (an unclosed "
                            "'[' or '{{' repeated, or a generated file gone wrong?)",
                            name, e.mark.line + 1, e.depth()));
#endif
  } catch (const YAML::ParserException& e) {
    throw Error(fmt::format("{}:{}: YAML syntax error: {}", name, e.mark.line + 1, e.msg));
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}: cannot read YAML: {}", name, e.msg));
  }
  if (!root.IsMap()) throw Error(fmt::format("{}: a scenario must be a YAML map of sections", name));
  {
    std::set<std::pair<int, int>> seen_maps;
    check_duplicate_keys(root, "", name, seen_maps);
  }
  for (const auto& [k, v] : overrides) apply_override(root, k, v, name);

  auto resolved = std::make_shared<nlohmann::ordered_json>();  // filled as the sections are read
  ConfigNode top(root, "", file, resolved);
  top.set_overrides(std::make_shared<const std::vector<std::pair<std::string, std::string>>>(overrides));
  top.check_keys({"simulation", "contact", "materials", "presets", "interactions", "templates", "particles",
                  "walls", "outputs", "factories", "sinks", "regions"});
  Scenario sc;
  sc.source = name;

  // --- simulation and contact model ---
  SimulationSettings settings;
  const ConfigNode simn = top.at("simulation");
  simn.check_keys({"duration", "time_step", "time_step_safety", "gravity", "skin", "threads", "seed",
                   "sort_interval", "linear_steps_per_contact", "allow_initial_overlap"});
  sc.duration = simn.positive("duration");
  if (sc.duration > 1e6) simn.at("duration").fail("more than a million seconds of simulated time is not a DEM run");
  // time_step: a number, or "auto" (the default) for the automatic choice.
  if (simn.has("time_step") && simn.at("time_step").is_scalar() && simn.yaml()["time_step"].Scalar() == "auto")
    simn.record("time_step", "auto");
  else if (simn.has("time_step"))
    settings.time_step = simn.positive("time_step");
  else
    simn.record("time_step", "auto");
  settings.time_step_safety = simn.positive("time_step_safety", settings.time_step_safety);
  if (settings.time_step_safety > 0.4)
    simn.at("time_step_safety").fail("must be at most 0.4 (of the Rayleigh time)");
  settings.linear_steps_per_contact = simn.positive("linear_steps_per_contact", settings.linear_steps_per_contact);
  if (settings.linear_steps_per_contact < 10)
    simn.at("linear_steps_per_contact").fail("must be at least 10 steps per contact");
  settings.gravity = simn.vec3("gravity", settings.gravity);
  settings.skin = simn.has("skin") ? simn.length("skin") : 0.0;
  if (settings.skin < 0) simn.at("skin").fail("must not be negative");
  settings.threads = static_cast<int>(simn.integer("threads", 0, 0, 1024));
  settings.sort_interval = static_cast<int>(simn.integer("sort_interval", settings.sort_interval, 0, 1000000));
  sc.seed = static_cast<std::uint64_t>(simn.integer("seed", 1, 0, (1ll << 62)));
  sc.allow_initial_overlap = simn.boolean("allow_initial_overlap", false);
  {
    const ConfigNode c = top.section("contact");
    c.check_keys({"law", "rolling", "multi_contact", "attractive_normal_force"});
    auto where = [&](const char* key) {
      return (c.has(key) ? c.at(key).where() : c.where()) + ": 'contact." + key + "'";
    };
    ContactModelChoice& m = settings.contact;
    m.normal = parse_normal_law(c.string("law", to_string(m.normal)), where("law"));
    m.rolling = parse_rolling_law(c.string("rolling", to_string(m.rolling)), where("rolling"));
    m.multi_contact = parse_multi_contact(c.string("multi_contact", to_string(m.multi_contact)), where("multi_contact"));
    m.attractive_normal_force = c.boolean("attractive_normal_force", m.attractive_normal_force);
    // Canonical names, whatever alias was written.
    c.record("law", to_string(m.normal));
    c.record("rolling", to_string(m.rolling));
    c.record("multi_contact", to_string(m.multi_contact));
  }
  sc.sim = std::make_unique<Simulation>(settings);
  Simulation& sim = *sc.sim;
  const bool linear = settings.contact.normal == NormalLaw::Linear;

  // --- materials: presets first, then explicit ones ---
  if (auto p = top.find("presets")) {
    for (const auto& item : p->items()) {
      const VarietyPreset* found = nullptr;
      try {
        found = &find_variety(item.as_string());
      } catch (const Error& e) {
        item.fail(e.what());
      }
      const VarietyPreset& v = *found;
      if (sim.materials().find(kSoybeanMaterial)) item.fail("only one variety preset can be loaded per scenario");
      add_preset_materials(sim.materials(), v);
    }
  }
  if (auto m = top.find("materials")) {
    for (const auto& [name, node] : m->entries()) {
      Material mat;
      mat.name = name;
      check_material(node, mat, sc.warnings);
      if (sim.materials().find(name)) node.fail(fmt::format("material '{}' is defined twice", name));
      sim.materials().add(mat);
    }
  }
  if (sim.materials().size() == 0) top.fail("no materials: add a 'materials' section or 'presets: [J-17]'");
  if (auto in = top.find("interactions")) {
    for (const auto& item : in->items()) {
      item.check_keys({"materials", "restitution", "friction", "rolling_friction", "normal_stiffness",
                       "tangential_stiffness", "normal_damping", "tangential_damping", "rolling_damping"});
      const ConfigNode pair = item.at("materials");
      const auto names = pair.items();
      if (names.size() != 2) pair.fail("expected two material names [a, b]");
      const int a = sim.materials().require(names[0].as_string(), names[0].where() + ": '" + names[0].path() + "'");
      const int b = sim.materials().require(names[1].as_string(), names[1].where() + ": '" + names[1].path() + "'");
      const PairCoefficients base = sim.materials().has_pair(a, b) ? sim.materials().pair(a, b) : PairCoefficients{};
      sim.materials().set_pair(a, b, read_pair(item, base, linear, sc.warnings));
    }
  }

  // --- templates ---
  std::map<std::string, int> template_index;
  if (auto t = top.find("templates")) {
    for (const auto& [name, node] : t->entries()) {
      bool found = false;
      BodyTemplate bt;
      try {
        bt = read_template(name, node, sc, found);
      } catch (const Error& e) {
        // Errors from the model/CSV readers name their own source; add where in the config.
        const std::string msg = e.what();
        if (msg.find(node.file()) != std::string::npos) throw;
        node.fail(msg);
      }
      if (!found) node.fail("a template needs one of: sphere, model, spheres, spheres_csv");
      bt.name = name;
      template_index[name] = sim.add_template(std::move(bt));
    }
  }

  // --- walls ---
  if (auto w = top.find("walls")) {
    int i = 0;
    for (const auto& node : w->items()) {
      WallGroup g;
      g.name = node.string("name", fmt::format("wall{}", i++));
      g.material = sim.materials().require(node.string("material"), key_where(node, "material"));
      g.initial_pose = read_optional_pose(node);
      if (node.has("motion")) g.motion = read_motion(node.at("motion"));
      else node.record("motion", "stationary");
      g.surface_velocity = node.vec3("surface_velocity", Vec3::Zero());
      try {
        build_wall_shapes(node, g, sc);
      } catch (const Error& e) {
        const std::string msg = e.what();
        if (msg.find(node.file()) != std::string::npos) throw;
        node.fail(msg);
      }
      sim.add_wall_group(std::move(g));
    }
  }

  // --- the number of bodies, before any is made: listed particles and every factory's count
  // (a rate factory's too) against the engine's limit. Seven factories of 2 million died of
  // std::bad_alloc, twenty reached add_body's limit after 4 GB and 13 s, naming no key. ---
  {
    std::uint64_t total = 0;
    const YAML::Node plist = root["particles"];
    if (plist.IsSequence()) total = plist.size();
    if (total > engine::kMaxBodies)
      top.at("particles").fail(fmt::format("{} particles, more than the {} bodies the engine can hold", total,
                                           engine::kMaxBodies));
    const YAML::Node flist = root["factories"];
    // Factory i's count as far as it reads as a positive number (0 otherwise: the factory reader
    // reports what is wrong with it), capped where no machine could hold the bodies anyway.
    auto factory_count = [&](std::size_t i) -> std::uint64_t {
      const YAML::Node c = flist[i].IsMap() ? flist[i]["count"] : YAML::Node();
      if (!c.IsDefined() || !c.IsScalar()) return 0;
      char* end = nullptr;
      const double v = std::strtod(c.Scalar().c_str(), &end);
      if (end == c.Scalar().c_str() || !(v > 0) || !std::isfinite(v)) return 0;
      return static_cast<std::uint64_t>(std::min(v, 1e12));
    };
    if (flist.IsSequence())
      for (std::size_t i = 0; i < flist.size(); ++i) {
        total += factory_count(i);
        if (total > engine::kMaxBodies)
          top.at("factories").items()[i].at("count").fail(fmt::format(
              "with this factory the scenario has {} bodies (listed particles and factory counts so far), more "
              "than the {} the engine can hold",
              total, engine::kMaxBodies));
      }
    // The memory the run will need against what the machine (or the process's limits) has: 14
    // million single spheres need about 26 GB and died of std::bad_alloc part-way through the
    // placement. Counted from the templates each listed particle and factory names.
    const std::uint64_t available = memory_available();
    if (available > 0) {
      auto spheres_of = [&](const YAML::Node& tn) -> std::uint64_t {
        if (!tn.IsDefined() || !tn.IsScalar()) return 1;
        const auto it = template_index.find(tn.Scalar());
        return it == template_index.end() ? 1 : std::max<std::size_t>(1, sim.templates()[it->second].spheres.size());
      };
      std::uint64_t bodies = 0, spheres = 0;
      auto check = [&](const ConfigNode& at) {
        const double need = estimated_memory(bodies, spheres);
        if (!(need > static_cast<double>(available))) return;
        at.fail(fmt::format(
            "{} bodies of {} spheres in all{} need about {:.1f} GB of memory (about {:.2f} KB a body and {:.2f} KB a "
            "sphere, docs/running.md), more than the {:.1f} GB {}: the run would die of lack of memory. Use fewer "
            "particles",
            bodies, spheres, at.path() == "particles" ? "" : " (listed particles and factory counts so far)",
            need / 1e9, kBytesPerBody / 1024, kBytesPerSphere / 1024, static_cast<double>(available) / 1e9,
            memory_limit_source()));
      };
      if (plist.IsSequence()) {
        for (const auto& p : plist) {
          ++bodies;
          spheres += p.IsMap() ? spheres_of(p["template"]) : 1;
        }
        check(top.at("particles"));
      }
      if (flist.IsSequence())
        for (std::size_t i = 0; i < flist.size(); ++i) {
          const std::uint64_t n = factory_count(i);
          if (n == 0) continue;
          bodies += n;
          spheres += n * spheres_of(flist[i]["template"]);
          if (estimated_memory(bodies, spheres) > static_cast<double>(available))
            check(top.at("factories").items()[i].at("count"));
        }
    }
  }

  // The fastest start relative to the particle's size: (|v| + |w| r_bound) / r_min [1/s], and the
  // key that gives it, checked against the time step once it is known (below).
  double fastest_rate = 0;
  std::optional<ConfigNode> fastest_at;
  auto note_start_speed = [&](const ConfigNode& n, const BodyTemplate& bt) {
    const Vec3 v = n.has("velocity") ? n.vec3("velocity") : Vec3::Zero();
    const Vec3 w = n.has("angular_velocity") ? n.vec3("angular_velocity") : Vec3::Zero();
    const double r_min = bt.min_radius();
    const double lin = v.norm() / r_min, ang = w.norm() * bt.bounding_radius / r_min;
    if (!(lin + ang > fastest_rate)) return;
    fastest_rate = lin + ang;
    fastest_at = n.at(lin >= ang ? "velocity" : "angular_velocity");
  };

  // --- explicitly listed particles ---
  if (auto p = top.find("particles")) {
    for (const auto& node : p->items()) {
      node.check_keys({"template", "position", "orientation", "velocity", "angular_velocity"});
      const std::string tn = node.string("template");
      auto it = template_index.find(tn);
      if (it == template_index.end()) node.at("template").fail(fmt::format("no template named '{}'", tn));
      const BodyTemplate& bt = sim.templates()[it->second];
      Quat q_seed = Quat::Identity();
      if (node.has("orientation")) q_seed = read_orientation(node.at("orientation"));
      else node.record("orientation", quat_json(q_seed));
      const Quat q = q_seed * bt.shape_to_principal.conjugate();
      const Vec3 pos = node.vec3("position") + q_seed * bt.com_in_shape_frame;
      sim.add_body(it->second, pos, q, node.vec3("velocity", Vec3::Zero()), node.vec3("angular_velocity", Vec3::Zero()));
      note_start_speed(node, bt);
    }
  }

  // --- factories (particles in a region; src/rigs/config_factories.cpp) ---
  if (auto f = top.find("factories")) {
    rigs_internal::build_factories(*f, top.find("templates"), sc, template_index);
    for (const auto& node : f->items()) note_start_speed(node, sim.templates()[template_index.at(node.string("template"))]);
  }

  // --- sinks and counting regions ---
  if (auto s = top.find("sinks")) read_sinks(*s, sc);
  if (auto r = top.find("regions")) read_regions(*r, sc);

  // --- outputs ---
  {
    const ConfigNode o = top.section("outputs");
    o.check_keys({"directory", "trajectories", "contacts", "walls", "vtk", "snapshots", "checkpoint",
                  "snapshot_view", "snapshot_frame", "color_by", "regions", "vtk_contacts"});
    OutputSpec& out = sc.outputs;
    out.directory = o.string("directory", out.directory);
    if (out.directory.empty()) o.at("directory").fail("the output folder name is empty");
    out.trajectory_interval = interval(o, "trajectories");
    out.contact_interval = interval(o, "contacts");
    out.walls_interval = interval(o, "walls");
    if (out.walls_interval > 0 && sim.wall_groups().empty())
      o.at("walls").fail("there are no walls to report (add a 'walls:' section)");
    out.vtk_interval = interval(o, "vtk");
    out.vtk_contacts = o.boolean("vtk_contacts", false);
    if (out.vtk_contacts && out.vtk_interval == 0)
      o.at("vtk_contacts").fail("the contact network is written with each VTK frame: give outputs.vtk an interval too");
    out.checkpoint_interval = interval(o, "checkpoint");
    out.snapshot_times = times(o, "snapshots", sc.duration);
    out.snapshot_view = o.string("snapshot_view", out.snapshot_view);
    if (out.snapshot_view != "front" && out.snapshot_view != "side" && out.snapshot_view != "top")
      o.at("snapshot_view").fail(fmt::format("unknown view '{}' (use front, side or top)", shown(out.snapshot_view)));
    out.snapshot_frame = o.string("snapshot_frame", out.snapshot_frame);
    if (out.snapshot_frame != "particles" && out.snapshot_frame != "walls" && out.snapshot_frame != "both")
      o.at("snapshot_frame").fail(
          fmt::format("unknown framing '{}' (use particles, walls or both)", shown(out.snapshot_frame)));
    out.color_by = o.string("color_by", out.color_by);
    if (out.color_by != "velocity" && out.color_by != "body" && out.color_by != "material")
      o.at("color_by").fail(fmt::format("unknown colouring '{}' (use velocity, body or material)", shown(out.color_by)));
    if (o.has("regions") && o.at("regions").is_sequence()) out.region_times = times(o, "regions", sc.duration);
    else out.region_interval = interval(o, "regions");
    if ((out.region_interval > 0 || !out.region_times.empty()) && sc.regions.empty() && sc.sinks.empty())
      o.at("regions").fail("there are no regions or sinks to count (add a 'regions:' or 'sinks:' section)");
  }
  // Every pair of materials that can meet needs coefficients (as prepare() demands): named at
  // the template's material key, with the template or wall it meets (prepare() named neither).
  {
    auto material_node = [&](const ConfigNode& n) { return n.has("material") ? n.at("material") : n; };
    const MaterialTable& mats = sim.materials();
    auto missing = [&](const ConfigNode& at, int a, int b, const std::string& what) {
      at.fail(fmt::format("no interaction coefficients for the material pair {} - {} ({}): add "
                          "'- {{materials: [{}, {}], restitution: ..., friction: ...}}' to interactions",
                          mats[a].name, mats[b].name, what, mats[a].name, mats[b].name));
    };
    std::vector<std::pair<std::string, int>> tmpl(template_index.begin(), template_index.end());
    std::sort(tmpl.begin(), tmpl.end(), [](const auto& x, const auto& y) { return x.second < y.second; });
    for (std::size_t i = 0; i < tmpl.size(); ++i) {
      const int ma = sim.templates()[tmpl[i].second].material;
      const ConfigNode tn = material_node(top.at("templates").at(tmpl[i].first));
      for (std::size_t j = i; j < tmpl.size(); ++j) {
        const int mb = sim.templates()[tmpl[j].second].material;
        if (!mats.has_pair(ma, mb))
          missing(tn, ma, mb,
                  i == j ? fmt::format("template '{}' meets itself", tmpl[i].first)
                         : fmt::format("templates '{}' and '{}' meet", tmpl[i].first, tmpl[j].first));
      }
      const auto& groups = sim.wall_groups();
      for (std::size_t g = 0; g < groups.size(); ++g)
        if (!mats.has_pair(ma, groups[g].material))
          missing(tn, ma, groups[g].material,
                  fmt::format("template '{}' meets wall '{}'", tmpl[i].first, groups[g].name));
    }
  }
  // Check now that every pair has coefficients and the time step is acceptable, so the
  // error names the config instead of surfacing mid-run.
  try {
    sim.prepare();
  } catch (const Error& e) {
    // A user step above the stable limit is the time_step's error (it named the file only).
    const std::string msg = e.what();
    if (settings.time_step > 0 && msg.rfind("time step ", 0) == 0) simn.at("time_step").fail(msg);
    throw Error(fmt::format("{}: {}", name, msg));
  }
  // The number of steps, now that the time step is known: a duration shorter than one step did
  // nothing and exited 0; a step so small that the run cannot end in any wall time (1e-300 s,
  // an automatic step from a density of 1e-300 or a stiffness of 1e300) ran for ever.
  {
    const double dt = sim.dt();
    const TimeStepInfo& info = sim.time_step_info();
    const bool user_step = settings.time_step > 0;  // a number was given (0: automatic)
    const std::string how =
        user_step ? "simulation.time_step" : fmt::format("chosen automatically: {}", info.method);
    const ConfigNode dur = simn.at("duration");
    if (sc.duration < dt)
      dur.fail(fmt::format("the duration {:g} s is shorter than one time step ({:g} s, {}): the run would do nothing",
                           sc.duration, dt, how));
    const double steps = sc.duration / dt;
    if (!(steps <= kMaxRunSteps))
      (user_step ? simn.at("time_step") : dur)
          .fail(fmt::format("{:.3g} s at a time step of {:.3g} s ({}) is {:.3g} steps, more than the {:.0e} a run may "
                            "take (simulation.duration / simulation.time_step; docs/config.md)",
                            sc.duration, dt, how, steps, kMaxRunSteps));
  }
  // A particle given a speed at which it moves more than a quarter of its smallest radius (sub-sphere,
  // or an ellipsoid's smallest semi-axis) in one step: no step can resolve its collisions (a contact
  // is found deep at once), and the run would blow up with the time step named as the cause (a
  // velocity in mm/s written as m/s, a typo). Refused at its key.
  if (fastest_at && fastest_rate * sim.dt() > kMaxStartTravelPerStep) {
    const double dt = sim.dt();
    const bool user_step = settings.time_step > 0;
    fastest_at->fail(fmt::format(
        "at this speed the particle moves {:.3g} % of its smallest radius in one time step ({:.3g} s, {}); at most "
        "{:.0f} % is allowed, beyond which no step resolves a collision (a contact is found deep at once) and the run "
        "would blow up. Velocities are in m/s (angular velocities in rad/s): give a smaller one, or a smaller "
        "simulation.time_step",
        100 * fastest_rate * dt, dt, user_step ? "simulation.time_step" : "chosen automatically",
        100 * kMaxStartTravelPerStep));
  }
  // The skin the engine uses (prepare() applies its rule for skin 0).
  simn.record("skin", sim.skin());
  // Sections that were absent, as empty ones.
  nlohmann::ordered_json& res = *resolved;
  drop_unread_keys(res);
  for (const char* list : {"presets", "interactions", "walls", "particles", "factories", "sinks", "regions"})
    if (!res.contains(list)) res[list] = nlohmann::ordered_json::array();
  for (const char* map : {"materials", "templates"})
    if (!res.contains(map)) res[map] = nlohmann::ordered_json::object();
  sc.resolved = std::move(res);
  return sc;
}

}  // namespace

Scenario load_scenario_text(const std::string& text, const std::string& name,
                            const std::vector<std::pair<std::string, std::string>>& overrides) {
  try {
    return load_scenario(text, name, overrides);
  } catch (const std::bad_alloc&) {
    // What the estimate before the bodies did not foresee (a huge YAML file, sampled templates).
    const std::uint64_t available = memory_available();
    throw OutOfMemoryError(fmt::format(
        "{}: out of memory while loading the scenario (reading it and building its templates, walls and particles){}",
        name,
        available > 0 ? fmt::format("; {:.1f} GB {}", static_cast<double>(available) / 1e9, memory_limit_source())
                      : std::string()));
  }
}

Scenario load_scenario_file(const std::string& path, const std::vector<std::pair<std::string, std::string>>& overrides) {
  return load_scenario_text(io::read_whole_file(path, "scenario file"), path, overrides);
}

}  // namespace soydem
