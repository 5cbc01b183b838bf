// ConfigNode: typed reading of YAML with errors that say file:line, the dotted key and
// the problem.
#include "soydem/config.hpp"
#include "soydem/io/text.hpp"

#include <fmt/core.h>

#include <cctype>
#include <cmath>

namespace soydem {

std::string shown(const std::string& s) {
  constexpr std::size_t kMost = 80, kKept = 60;
  if (s.size() <= kMost) return s;
  std::size_t cut = kKept;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // not inside a UTF-8 character
  return fmt::format("{}... ({} characters)", s.substr(0, cut), s.size());
}

ConfigNode::ConfigNode(YAML::Node node, std::string path, std::shared_ptr<const std::string> file,
                       std::shared_ptr<nlohmann::ordered_json> resolved, nlohmann::ordered_json::json_pointer resolved_at)
    : node_(std::move(node)),
      path_(std::move(path)),
      file_(std::move(file)),
      out_(std::move(resolved)),
      out_at_(std::move(resolved_at)) {}

nlohmann::ordered_json* ConfigNode::resolved_slot() const {
  if (!out_) return nullptr;
  return &(*out_)[out_at_];
}

void ConfigNode::record(const nlohmann::ordered_json& value) const {
  if (auto* slot = resolved_slot()) *slot = value;
}

namespace {
// Makes `slot` an object whose first keys are those of the YAML map `node`, in file order
// (placeholders until read). Keys a default adds come after them, so loading the resolved
// config again keeps the order and gives the same text.
void ensure_object(nlohmann::ordered_json& slot, const YAML::Node& node) {
  if (slot.is_object()) return;
  slot = nlohmann::ordered_json::object();
  if (node.IsMap())
    for (auto it = node.begin(); it != node.end(); ++it) slot[it->first.as<std::string>()] = nullptr;
}
}  // namespace

void ConfigNode::record(const std::string& key, const nlohmann::ordered_json& value) const {
  if (auto* slot = resolved_slot()) {
    ensure_object(*slot, node_);
    (*slot)[key] = value;
  }
}

ConfigNode ConfigNode::child(YAML::Node node, const std::string& key) const {
  const std::string p = path_.empty() ? key : path_ + "." + key;
  if (!out_) {
    ConfigNode c(std::move(node), p, file_);
    c.overrides_ = overrides_;
    return c;
  }
  // The parent must exist as an object first, so a key that looks like a number is a key.
  nlohmann::ordered_json* slot = resolved_slot();
  ensure_object(*slot, node_);
  if (!slot->contains(key)) (*slot)[key] = nullptr;
  ConfigNode c(std::move(node), p, file_, out_, out_at_ / key);
  c.overrides_ = overrides_;
  return c;
}

void drop_unread_keys(nlohmann::ordered_json& j) {
  if (j.is_array()) {
    for (auto& v : j) drop_unread_keys(v);
    return;
  }
  if (!j.is_object()) return;
  for (auto it = j.begin(); it != j.end();) {
    if (it->is_null()) {
      it = j.erase(it);
    } else {
      drop_unread_keys(*it);
      ++it;
    }
  }
}

std::string ConfigNode::where() const {
  // The last override that set this node or a node above it (later ones replace earlier ones).
  if (overrides_)
    for (auto it = overrides_->rbegin(); it != overrides_->rend(); ++it) {
      const std::string& key = it->first;
      if (path_ == key || (path_.size() > key.size() && path_.compare(0, key.size(), key) == 0 && path_[key.size()] == '.'))
        return fmt::format("{}, --set {}={}", *file_, key, it->second);
    }
  const YAML::Mark m = node_.Mark();
  if (m.line >= 0) return fmt::format("{}:{}", *file_, m.line + 1);
  return *file_;
}

void ConfigNode::fail(const std::string& message) const {
  throw Error(fmt::format("{}: '{}': {}", where(), path_.empty() ? "(top level)" : path_, message));
}

// An entry written with nothing after its colon (`ball:`) is a null, not an empty map.
std::string ConfigNode::blank_note() const { return node_.IsNull() ? "no value given: " : ""; }

bool ConfigNode::is_blank(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && node_[key].IsNull();
}

// A key written with no value (`friction:` or `friction: ~`) is a mistake, not a request for
// the default: taking the default silently would hide it.
bool ConfigNode::has(const std::string& key) const {
  if (is_blank(key)) fail_blank(key, "no value given: write one, or delete the key to take its default");
  return node_.IsMap() && node_[key].IsDefined();
}

void ConfigNode::fail_blank(const std::string& key, const std::string& message) const {
  // Named at the key's line: a blank value's own mark is the next token's, often a line below.
  for (auto it = node_.begin(); it != node_.end(); ++it)
    if (it->first.IsScalar() && it->first.Scalar() == key) child(it->first, key).fail(message);
  child(node_[key], key).fail(message);
}

ConfigNode ConfigNode::at(const std::string& key) const {
  if (!node_.IsMap()) fail(fmt::format("{}expected a map with the key '{}'", blank_note(), key));
  YAML::Node c = node_[key];
  if (!c.IsDefined()) fail(fmt::format("missing required key '{}'", key));
  if (c.IsNull()) fail_blank(key, "no value given for this required key");
  return child(c, key);
}

// A section or list header whose entries are all commented out reads as empty.
ConfigNode ConfigNode::section(const std::string& key) const {
  if (!is_blank(key) && has(key)) return at(key);
  if (!node_.IsMap()) fail(fmt::format("{}expected a map with the key '{}'", blank_note(), key));
  ConfigNode c = child(YAML::Node(YAML::NodeType::Map), key);
  c.record(nlohmann::ordered_json::object());
  return c;
}

std::optional<ConfigNode> ConfigNode::find(const std::string& key) const {
  if (is_blank(key) || !has(key)) return std::nullopt;
  return at(key);
}

std::vector<ConfigNode> ConfigNode::items() const {
  if (!node_.IsSequence()) fail("expected a list");
  if (auto* slot = resolved_slot(); slot && !(slot->is_array() && slot->size() == node_.size()))
    *slot = nlohmann::ordered_json::array();
  std::vector<ConfigNode> out;
  for (std::size_t i = 0; i < node_.size(); ++i) {
    if (auto* slot = resolved_slot(); slot && slot->size() <= i) slot->push_back(nullptr);
    out.emplace_back(node_[i], fmt::format("{}.{}", path_, i), file_, out_, out_at_ / i);
    out.back().overrides_ = overrides_;
  }
  return out;
}

std::vector<std::pair<std::string, ConfigNode>> ConfigNode::entries() const {
  if (!node_.IsMap()) fail(blank_note() + "expected a map");
  if (auto* slot = resolved_slot()) ensure_object(*slot, node_);
  std::vector<std::pair<std::string, ConfigNode>> out;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    out.emplace_back(key, child(it->second, key));
  }
  return out;
}

double ConfigNode::as_number() const {
  if (!node_.IsScalar()) fail("expected a number");
  const std::string s = node_.Scalar();
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  // Nothing parsed is no number, whatever follows: a text of blanks ('  ') was skipped to its end
  // and read as 0.
  const bool parsed = used > 0;
  while (used < s.size() && std::isspace(static_cast<unsigned char>(s[used]))) ++used;
  if (!parsed || used != s.size()) fail(fmt::format("expected a number, got '{}'", shown(s)));
  if (!std::isfinite(v)) fail(fmt::format("expected a finite number, got '{}'", shown(s)));
  record(v);
  return v;
}

std::string ConfigNode::as_string() const {
  if (!node_.IsScalar()) fail("expected a text value");
  record(node_.Scalar());
  return node_.Scalar();
}

bool ConfigNode::as_bool() const {
  if (!node_.IsScalar()) fail("expected true or false");
  const std::string s = node_.Scalar();
  if (s == "true" || s == "yes" || s == "on") {
    record(true);
    return true;
  }
  if (s == "false" || s == "no" || s == "off") {
    record(false);
    return false;
  }
  fail(fmt::format("expected true or false, got '{}'", shown(s)));
}

Vec3 ConfigNode::as_vec3() const {
  if (!node_.IsSequence() || node_.size() != 3) fail("expected a list of three numbers [x, y, z]");
  const auto it = items();
  return {it[0].as_number(), it[1].as_number(), it[2].as_number()};
}

namespace {
nlohmann::ordered_json vec_json(const Vec3& v) { return nlohmann::ordered_json::array({v.x(), v.y(), v.z()}); }
}  // namespace

namespace {
// Splits "7.6 mm" into 7.6 and "mm"; false if the number part is not a number.
bool split_unit(const std::string& s, double& value, std::string& unit) {
  std::size_t used = 0;
  try {
    value = std::stod(s, &used);
  } catch (...) {
    return false;
  }
  unit = s.substr(used);
  unit.erase(0, unit.find_first_not_of(' '));
  unit.erase(unit.find_last_not_of(' ') + 1);
  return std::isfinite(value);
}
}  // namespace

Vec3 ConfigNode::as_length_vec3() const {
  if (!node_.IsSequence() || node_.size() != 3)
    fail("expected a list of three lengths [x, y, z] (numbers in m, or with a unit, e.g. ['-50 mm', 0, '2 cm'])");
  const auto it = items();
  return {it[0].as_length(), it[1].as_length(), it[2].as_length()};
}

double ConfigNode::as_length() const {
  if (!node_.IsScalar()) fail("expected a length (a number in m, or e.g. '7.6 mm')");
  double v;
  std::string unit;
  if (!split_unit(node_.Scalar(), v, unit)) fail(fmt::format("expected a length, got '{}'", shown(node_.Scalar())));
  const auto factor = unit.empty() ? std::optional<double>(1.0) : metres_per_length_unit(unit);
  if (!factor) fail(fmt::format("unknown length unit '{}' (use m, cm or mm)", shown(unit)));
  const double metres = v * *factor;
  record(metres);
  return metres;
}

double ConfigNode::as_angle_deg() const {
  if (!node_.IsScalar()) fail("expected an angle (degrees, or e.g. '11 deg', '0.2 rad')");
  double v;
  std::string unit;
  if (!split_unit(node_.Scalar(), v, unit)) fail(fmt::format("expected an angle, got '{}'", shown(node_.Scalar())));
  double deg = 0;
  if (unit.empty() || unit == "deg" || unit == "°") deg = v;
  else if (unit == "rad") deg = v * 180.0 / kPi;
  else fail(fmt::format("unknown angle unit '{}' (use deg or rad)", shown(unit)));
  record(deg);
  return deg;
}

double ConfigNode::number(const std::string& key, double fallback) const {
  if (has(key)) return at(key).as_number();
  record(key, fallback);
  return fallback;
}

double ConfigNode::positive(const std::string& key) const {
  const double v = number(key);
  if (!(v > 0)) at(key).fail(fmt::format("must be greater than zero, got {}", v));
  return v;
}

double ConfigNode::positive(const std::string& key, double fallback) const {
  if (has(key)) return positive(key);
  record(key, fallback);
  return fallback;
}

double ConfigNode::length(const std::string& key, double fallback) const {
  if (has(key)) return at(key).as_length();
  record(key, fallback);
  return fallback;
}

std::string ConfigNode::string(const std::string& key, const std::string& fallback) const {
  if (has(key)) return at(key).as_string();
  record(key, fallback);
  return fallback;
}

bool ConfigNode::boolean(const std::string& key, bool fallback) const {
  if (has(key)) return at(key).as_bool();
  record(key, fallback);
  return fallback;
}

Vec3 ConfigNode::vec3(const std::string& key, const Vec3& fallback) const {
  if (has(key)) return at(key).as_vec3();
  record(key, vec_json(fallback));
  return fallback;
}

long long ConfigNode::integer(const std::string& key, long long fallback, long long lo, long long hi) const {
  if (!has(key)) {
    record(key, fallback);
    return fallback;
  }
  const ConfigNode n = at(key);
  const double v = n.as_number();
  if (v != std::floor(v)) n.fail(fmt::format("expected a whole number, got {}", shown(node_[key].Scalar())));
  if (v < static_cast<double>(lo) || v > static_cast<double>(hi))
    n.fail(fmt::format("must be between {} and {}, got {}", lo, hi, shown(node_[key].Scalar())));
  n.record(static_cast<long long>(v));
  return static_cast<long long>(v);
}

void ConfigNode::check_keys(std::initializer_list<const char*> allowed) const {
  std::set<std::string> s;
  for (const char* a : allowed) s.insert(a);
  check_keys(s);
}

void ConfigNode::check_keys(const std::set<std::string>& allowed) const {
  if (!node_.IsMap()) fail(blank_note() + "expected a map of keys");
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    ConfigNode unknown(it->first, path_.empty() ? shown(key) : path_ + "." + shown(key), file_);
    unknown.overrides_ = overrides_;
    unknown.fail(fmt::format("unknown key '{}' (allowed here: {})", shown(key), list));
  }
}

}  // namespace soydem
