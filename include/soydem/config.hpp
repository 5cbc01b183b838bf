// Scenario configs (YAML): reading with errors that name the file, line and key, and
// building a Simulation from them. The schema is documented in docs/config.md.
#pragma once

#include "soydem/factory.hpp"
#include "soydem/simulation.hpp"

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace soydem {

// A YAML node with its dotted path and source file, so every error can say where it is.
// check_keys() reports typos. With a `resolved` tree, every value read is also written there
// at the same place, in SI units, and so is every default a keyed helper falls back to: the
// tree ends up holding every key the loader used with its effective value.
class ConfigNode {
 public:
  ConfigNode(YAML::Node node, std::string path, std::shared_ptr<const std::string> file,
             std::shared_ptr<nlohmann::ordered_json> resolved = nullptr,
             nlohmann::ordered_json::json_pointer resolved_at = nlohmann::ordered_json::json_pointer());

  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }
  const YAML::Node& yaml() const { return node_; }
  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_scalar() const { return node_.IsScalar(); }
  // True when the key is given; a key given without a value is an error (see section/find).
  bool has(const std::string& key) const;

  // Child by key (required) and by index.
  ConfigNode at(const std::string& key) const;
  // A section or list, or nothing when the key is absent or has no entries (`walls:` alone).
  std::optional<ConfigNode> find(const std::string& key) const;
  std::vector<ConfigNode> items() const;                          // sequence elements
  std::vector<std::pair<std::string, ConfigNode>> entries() const;  // map entries, in file order
  // The map at `key`, or an empty map when the key is absent (its defaults are then
  // recorded all the same).
  ConfigNode section(const std::string& key) const;

  // Sets the resolved value of this node, or of its child `key` (no-op without a tree).
  void record(const nlohmann::ordered_json& value) const;
  void record(const std::string& key, const nlohmann::ordered_json& value) const;

  // Scalars of this node.
  double as_number() const;
  std::string as_string() const;
  bool as_bool() const;
  Vec3 as_vec3() const;
  // A length: a number in metres, or a string with a unit: "7.6 mm", "0.2 m", "2cm".
  double as_length() const;
  // A point or corner: three lengths, each a number in metres or with a unit ([0, "-50 mm", 0.1]).
  Vec3 as_length_vec3() const;
  // An angle in degrees: a number, or "11 deg" / "0.2 rad".
  double as_angle_deg() const;

  // Keyed helpers: required, or with a default when absent.
  double number(const std::string& key) const { return at(key).as_number(); }
  double number(const std::string& key, double fallback) const;
  double positive(const std::string& key) const;  // > 0
  double positive(const std::string& key, double fallback) const;
  double length(const std::string& key) const { return at(key).as_length(); }
  double length(const std::string& key, double fallback) const;
  std::string string(const std::string& key) const { return at(key).as_string(); }
  std::string string(const std::string& key, const std::string& fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  Vec3 vec3(const std::string& key) const { return at(key).as_vec3(); }
  Vec3 length_vec3(const std::string& key) const { return at(key).as_length_vec3(); }
  Vec3 vec3(const std::string& key, const Vec3& fallback) const;
  long long integer(const std::string& key, long long fallback, long long lo, long long hi) const;

  // Error unless every key of this map is in `allowed`.
  void check_keys(std::initializer_list<const char*> allowed) const;
  void check_keys(const std::set<std::string>& allowed) const;
  // Throws Error "file:line: key: message".
  [[noreturn]] void fail(const std::string& message) const;
  // "file:line", or for a value given on the command line "file, --set key=value" (a value
  // from an override has no line in the file).
  std::string where() const;
  // The overrides applied to the tree (dotted key, YAML value), for where(); children inherit them.
  void set_overrides(std::shared_ptr<const std::vector<std::pair<std::string, std::string>>> overrides) {
    overrides_ = std::move(overrides);
  }

 private:
  bool is_blank(const std::string& key) const;  // given with no value
  std::string blank_note() const;                // "no value given: " for a null node, else ""
  [[noreturn]] void fail_blank(const std::string& key, const std::string& message) const;
  ConfigNode child(YAML::Node node, const std::string& key) const;
  nlohmann::ordered_json* resolved_slot() const;  // null without a tree
  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  std::shared_ptr<nlohmann::ordered_json> out_;
  nlohmann::ordered_json::json_pointer out_at_;
  std::shared_ptr<const std::vector<std::pair<std::string, std::string>>> overrides_;
};

// Per-body and per-contact CSV outputs (issue: run from a config).
struct OutputSpec {
  std::string directory = "out";
  double trajectory_interval = 0;   // 0: none
  double contact_interval = 0;      // 0: none
  double walls_interval = 0;        // walls.csv (each wall group's force, torque, position); 0: none
  double vtk_interval = 0;          // 0: none
  bool vtk_contacts = false;        // each VTK frame also has contacts_NNNNN.vtu (the force network)
  std::vector<double> snapshot_times;
  double checkpoint_interval = 0;   // 0: none (RunOptions::checkpoint_every overrides)
  std::string snapshot_view = "front";  // front | side | top
  std::string snapshot_frame = "both";  // particles | walls | both: what the snapshots are framed to
  std::string color_by = "velocity";    // velocity | body | material
  // Rows of regions.csv (counts in the regions, particles removed by each sink): every
  // region_interval seconds, or at region_times; always at the start and the end.
  double region_interval = 0;
  std::vector<double> region_times;
};

// A factory that inserts its particles during the run at a rate (the runner does it); the
// templates of all its particles exist from the start.
struct TimedFactory {
  std::string name;
  std::vector<int> templates;  // one per particle, in insertion order
  Aabb region;
  Vec3 velocity{Vec3::Zero()};
  double rate = 0;             // particles per second
  double start = 0;            // s: the first particle at start, then one every 1/rate
  double gap = 0;
  std::uint64_t seed = 1;
};

// A file the scenario was built from besides the config itself (an STL mesh, a sphere table):
// the config key that names it, its path and the hash of the bytes read (content_hash).
// Checkpoints store them, so that a resume notices a file that changed since (docs/running.md).
struct InputFile {
  std::string key;   // "walls.2.file", "templates.bean.spheres_csv"
  std::string path;  // as read (absolute in the resolved config)
  std::uint64_t hash = 0;
};

// FNV-1a, 64 bit, of `bytes`: what checkpoints use for the config and the input files.
std::uint64_t content_hash(std::string_view bytes);

struct Scenario {
  std::string source;                 // file name (or "<text>")
  std::unique_ptr<Simulation> sim;
  double duration = 0;                // simulated time to run [s]
  std::uint64_t seed = 1;
  bool allow_initial_overlap = false; // simulation.allow_initial_overlap
  OutputSpec outputs;
  std::vector<Sink> sinks;            // sinks: particles removed there are counted
  std::vector<NamedBox> regions;      // regions: particles counted there (each box on its own)
  std::vector<TimedFactory> timed_factories;  // factories with a rate
  // Load-time warnings ("file:line: 'factories.0.region': ..."): the config loads, but
  // probably does not do what was meant. soydem run prints them on standard error; the runner
  // puts them in summary.json "warnings".
  std::vector<std::string> warnings;
  std::vector<InputFile> input_files;         // in the order the loader read them
  // The config as the loader understood it: every key it accepts with its effective value
  // (defaults filled in, lengths in metres, paths absolute). Loading resolved_yaml(resolved)
  // gives the same scenario again.
  nlohmann::ordered_json resolved = nlohmann::ordered_json::object();
};

// Removes the members of objects that are still null (keys present in a config but never
// read: they had no effect).
void drop_unread_keys(nlohmann::ordered_json& resolved);

// The resolved config as YAML text (strings quoted, numbers that read back exactly).
std::string resolved_yaml(const nlohmann::ordered_json& resolved);

// Hooks for subsystems that extend the schema without editing config.cpp: a wall type
// (walls[].type) builds shapes into the group; a template source (templates.NAME has
// this key) builds a BodyTemplate.
using WallTypeParser = std::function<void(const ConfigNode& wall, WallGroup& group, Scenario& sc)>;
using TemplateParser = std::function<BodyTemplate(const ConfigNode& tmpl, Scenario& sc)>;
void register_wall_type(const std::string& type, WallTypeParser parser);
void register_template_source(const std::string& key, TemplateParser parser);

// Loads a scenario. `overrides` set values by dotted path before parsing
// ("materials.sphere.density" = "2500", "particles.0.velocity" = "[0, 0, -1]"); values
// are YAML. Every error names the file, the line and the key.
Scenario load_scenario_file(const std::string& path,
                            const std::vector<std::pair<std::string, std::string>>& overrides = {});
Scenario load_scenario_text(const std::string& text, const std::string& name,
                            const std::vector<std::pair<std::string, std::string>>& overrides = {});

}  // namespace soydem
