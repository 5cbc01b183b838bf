// Simulation state to bytes and back, for checkpoints (docs/running.md). Every member that
// the next step reads is stored as it is, in its current order (contacts, neighbour lists,
// reference positions, counters), rather than rebuilt: rebuilding would reorder sums or
// shift the next neighbour rebuild / spatial sort, and the run would no longer be bit-exact.
// Fields are written one by one (no struct padding), little-endian as on the machine.
#include "soydem/simulation.hpp"

#include <fmt/core.h>

#include <cstring>
#include <type_traits>

namespace soydem {

namespace {

constexpr char kStateMagic[8] = {'S', 'D', 'M', 'S', 'T', 'A', 'T', 'E'};
constexpr std::uint32_t kStateVersion = 2;

// Appends to a caller's buffer, so that a buffer kept between calls keeps its capacity.
class Out {
 public:
  explicit Out(std::string& buf) : buf_(buf) { buf_.clear(); }
  template <class T>
    requires std::is_arithmetic_v<T>
  void put(T v) {
    buf_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put(const Vec3& v) {
    put(v.x());
    put(v.y());
    put(v.z());
  }
  void put(const Quat& q) {
    put(q.w());
    put(q.x());
    put(q.y());
    put(q.z());
  }
  void put(const Pose& p) {
    put(p.rotation);
    put(p.translation);
  }
  void put(const std::array<int, 3>& a) {
    for (int v : a) put(v);
  }
  void put(const ContactHistory& h) {
    put(h.tangential);
    put(h.rolling);
  }
  void put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    buf_.append(s);
  }
  template <class T>
  void put(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, Vec3>) {
      // Same bytes as element by element (a Vec3 is x, y, z without padding), in one append.
      static_assert(sizeof(Vec3) == 3 * sizeof(double));
      buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    } else {
      for (const T& x : v) put(x);
    }
  }

 private:
  std::string& buf_;
};

class In {
 public:
  explicit In(std::string_view b) : b_(b) {}
  template <class T>
    requires std::is_arithmetic_v<T>
  void get(T& v) {
    need(sizeof v);
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
  }
  void get(Vec3& v) {
    get(v.x());
    get(v.y());
    get(v.z());
  }
  void get(Quat& q) {
    get(q.w());
    get(q.x());
    get(q.y());
    get(q.z());
  }
  void get(Pose& p) {
    get(p.rotation);
    get(p.translation);
  }
  void get(std::array<int, 3>& a) {
    for (int& v : a) get(v);
  }
  void get(ContactHistory& h) {
    get(h.tangential);
    get(h.rolling);
  }
  void get(std::string& s) {
    const std::uint64_t n = count(1);
    s.assign(b_.data() + pos_, n);
    pos_ += n;
  }
  template <class T>
  void get(std::vector<T>& v) {
    const std::uint64_t n = count(1);
    v.resize(n);
    for (T& x : v) get(x);
  }
  bool get_bool() {
    std::uint8_t b = 0;
    get(b);
    return b != 0;
  }
  bool at_end() const { return pos_ == b_.size(); }

 private:
  // A count read from the data, checked against what is left (corrupt counts must not
  // allocate gigabytes).
  std::uint64_t count(std::size_t min_bytes_each) {
    std::uint64_t n = 0;
    get(n);
    if (n > (b_.size() - pos_) / min_bytes_each) throw Error("simulation state: a list is longer than the data");
    return n;
  }
  void need(std::size_t n) const {
    if (b_.size() - pos_ < n) throw Error("simulation state: the data ends too early");
  }
  std::string_view b_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string Simulation::save_state() const {
  std::string bytes;
  save_state(bytes);
  return bytes;
}

void Simulation::save_state(std::string& bytes) const {
  Out o(bytes);
  for (char c : kStateMagic) o.put(c);
  o.put(kStateVersion);
  // Set-up fingerprint, checked on restore.
  o.put(static_cast<std::uint64_t>(templates_.size()));
  for (const auto& t : templates_) {
    o.put(static_cast<std::uint64_t>(t.spheres.size()));
    o.put(t.mass);
  }
  o.put(static_cast<std::uint64_t>(walls_.size()));
  o.put(static_cast<std::uint64_t>(materials_.size()));
  o.put(dt_info_.dt);
  o.put(dt_info_.limit);
  o.put(dt_info_.fraction);
  o.put(dt_info_.method);
  o.put(skin_);
  o.put(time_);
  o.put(step_);
  o.put(rebuilds_);
  o.put(next_id_);
  o.put(static_cast<std::uint8_t>(prepared_));
  o.put(static_cast<std::uint8_t>(need_rebuild_));

  o.put(bodies_.id);
  o.put(bodies_.template_index);
  o.put(bodies_.position);
  o.put(bodies_.velocity);
  o.put(bodies_.orientation);
  o.put(bodies_.angular_momentum_body);
  o.put(bodies_.force);
  o.put(bodies_.torque);
  o.put(bodies_.mass);
  o.put(bodies_.inv_inertia);
  o.put(bodies_.first_sphere);

  o.put(spheres_.body);
  o.put(spheres_.offset);
  o.put(spheres_.radius);
  o.put(spheres_.position);

  o.put(static_cast<std::uint64_t>(pcontacts_.size()));
  for (const auto& c : pcontacts_) {
    o.put(c.key);
    o.put(c.sphere_a);
    o.put(c.sphere_b);
    o.put(c.body_a);
    o.put(c.body_b);
    o.put(c.history);
    o.put(static_cast<std::uint8_t>(c.touching));
    o.put(c.force);
    o.put(c.point);
    o.put(c.overlap);
  }

  o.put(cand_key_);
  o.put(cand_sphere_a_);
  o.put(cand_sphere_b_);
  o.put(cand_warm_);
  o.put(cand_gap_);

  o.put(static_cast<std::uint64_t>(wcontacts_.size()));
  for (const auto& c : wcontacts_) {
    o.put(c.body);
    o.put(c.sphere);
    o.put(c.group);
    o.put(c.shape);
    o.put(c.feature);
    o.put(c.history);
    o.put(c.force);
    o.put(c.torque);
    o.put(c.point);
    o.put(c.overlap);
  }
  o.put(wall_group_start_);
  o.put(wall_candidates_);
  o.put(wall_cand_gap_);
  o.put(ref_sphere_pos_);
  o.put(ref_body_pos_);
  o.put(ref_wall_pose_);
  for (const auto& w : walls_) {
    o.put(w.pose);
    o.put(w.force);
    o.put(w.torque);
  }
}

void Simulation::restore_state(std::string_view bytes) {
  // Pair parameters and the skin come from the set-up; the rest is overwritten below.
  if (!prepared_) prepare();
  In in(bytes);
  char magic[8];
  for (char& c : magic) in.get(c);
  if (std::memcmp(magic, kStateMagic, 8) != 0) throw Error("simulation state: not a soydem simulation state");
  std::uint32_t version = 0;
  in.get(version);
  if (version != kStateVersion)
    throw Error(fmt::format("simulation state: format version {}, this soydem reads version {}", version, kStateVersion));
  auto mismatch = [](const std::string& what) {
    throw Error(fmt::format("simulation state: {} differ from this simulation's set-up (was it saved from another config?)", what));
  };
  std::uint64_t n = 0;
  in.get(n);
  if (n != templates_.size()) mismatch("the particle templates");
  for (const auto& t : templates_) {
    std::uint64_t ns = 0;
    double mass = 0;
    in.get(ns);
    in.get(mass);
    if (ns != t.spheres.size() || mass != t.mass) mismatch(fmt::format("template '{}'", t.name));
  }
  in.get(n);
  if (n != walls_.size()) mismatch("the wall groups");
  in.get(n);
  if (n != static_cast<std::uint64_t>(materials_.size())) mismatch("the materials");
  TimeStepInfo dt;
  in.get(dt.dt);
  in.get(dt.limit);
  in.get(dt.fraction);
  in.get(dt.method);
  if (dt.dt != dt_info_.dt) mismatch(fmt::format("the time step ({:.17g} s saved, {:.17g} s now)", dt.dt, dt_info_.dt));

  Simulation& s = *this;
  double skin = 0, time = 0;
  std::int64_t step = 0, rebuilds = 0, next_id = 0;
  in.get(skin);
  in.get(time);
  in.get(step);
  in.get(rebuilds);
  in.get(next_id);
  const bool prepared = in.get_bool();
  const bool need_rebuild = in.get_bool();

  BodyArrays b;
  in.get(b.id);
  in.get(b.template_index);
  in.get(b.position);
  in.get(b.velocity);
  in.get(b.orientation);
  in.get(b.angular_momentum_body);
  in.get(b.force);
  in.get(b.torque);
  in.get(b.mass);
  in.get(b.inv_inertia);
  in.get(b.first_sphere);
  SphereArrays sp;
  in.get(sp.body);
  in.get(sp.offset);
  in.get(sp.radius);
  in.get(sp.position);
  const std::size_t nb = b.id.size(), ns = sp.body.size();
  auto bad = [](const char* what) { throw Error(fmt::format("simulation state: inconsistent {}", what)); };
  if (b.template_index.size() != nb || b.position.size() != nb || b.velocity.size() != nb ||
      b.orientation.size() != nb || b.angular_momentum_body.size() != nb || b.force.size() != nb ||
      b.torque.size() != nb || b.mass.size() != nb || b.inv_inertia.size() != nb ||
      b.first_sphere.size() != (nb == 0 ? b.first_sphere.size() : nb + 1))
    bad("body arrays");
  for (int t : b.template_index)
    if (t < 0 || t >= static_cast<int>(templates_.size())) bad("template index");
  if (sp.offset.size() != ns || sp.radius.size() != ns || sp.position.size() != ns) bad("sphere arrays");
  if (nb > 0 && (b.first_sphere.front() != 0 || b.first_sphere.back() != static_cast<int>(ns))) bad("sphere ranges");
  for (int i : sp.body)
    if (i < 0 || i >= static_cast<int>(nb)) bad("sphere owners");
  auto check_sphere = [&](int k) {
    if (k < 0 || k >= static_cast<int>(ns)) bad("contact sphere index");
  };
  auto check_body = [&](int i) {
    if (i < 0 || i >= static_cast<int>(nb)) bad("contact body index");
  };

  std::vector<ParticleContact> pc;
  in.get(n);
  if (n > bytes.size()) bad("particle contact count");
  pc.resize(n);
  for (auto& c : pc) {
    in.get(c.key);
    in.get(c.sphere_a);
    in.get(c.sphere_b);
    in.get(c.body_a);
    in.get(c.body_b);
    in.get(c.history);
    c.touching = in.get_bool();
    in.get(c.force);
    in.get(c.point);
    in.get(c.overlap);
    check_sphere(c.sphere_a);
    check_sphere(c.sphere_b);
    check_body(c.body_a);
    check_body(c.body_b);
  }
  // Contacts must come as the neighbour build leaves them: sorted by key, keys matching bodies.
  for (std::size_t c = 0; c < pc.size(); ++c) {
    if (pc[c].body_a >= pc[c].body_b) bad("contact body order");
    if (c > 0 && !(pc[c - 1].key < pc[c].key)) bad("contact order");
  }

  std::vector<std::uint64_t> cand_key;
  std::vector<int> cand_a, cand_b;
  std::vector<double> cand_warm;
  in.get(cand_key);
  in.get(cand_a);
  in.get(cand_b);
  in.get(cand_warm);
  std::vector<double> cand_gap;
  in.get(cand_gap);
  if (cand_a.size() != cand_key.size() || cand_b.size() != cand_key.size() || cand_warm.size() != cand_key.size() ||
      cand_gap.size() != cand_key.size())
    bad("candidate arrays");
  for (std::size_t c = 0; c < cand_key.size(); ++c) {
    check_sphere(cand_a[c]);
    check_sphere(cand_b[c]);
    if ((c > 0 && !(cand_key[c - 1] < cand_key[c])) || (cand_key[c] >> 40) >= nb ||
        ((cand_key[c] >> 16) & 0xffffff) >= nb || sp.body[cand_a[c]] != static_cast<int>(cand_key[c] >> 40) ||
        sp.body[cand_b[c]] != static_cast<int>((cand_key[c] >> 16) & 0xffffff))
      bad("candidate list");
  }

  std::vector<WallContactState> wc;
  in.get(n);
  if (n > bytes.size()) bad("wall contact count");
  wc.resize(n);
  for (auto& c : wc) {
    in.get(c.body);
    in.get(c.sphere);
    in.get(c.group);
    in.get(c.shape);
    in.get(c.feature);
    in.get(c.history);
    in.get(c.force);
    in.get(c.torque);
    in.get(c.point);
    in.get(c.overlap);
    check_body(c.body);
    check_sphere(c.sphere);
    if (c.group < 0 || c.group >= static_cast<int>(walls_.size()) || c.shape < 0 ||
        c.shape >= static_cast<int>(walls_[c.group].shapes.size()))
      bad("wall contact");
  }
  std::vector<int> wall_group_start;
  std::vector<std::array<int, 3>> wall_candidates;
  std::vector<Vec3> ref_sphere, ref_body;
  std::vector<Pose> ref_wall;
  in.get(wall_group_start);
  in.get(wall_candidates);
  std::vector<double> wall_cand_gap;
  in.get(wall_cand_gap);
  if (wall_cand_gap.size() != wall_candidates.size()) bad("wall candidate gaps");
  in.get(ref_sphere);
  in.get(ref_body);
  in.get(ref_wall);
  for (int v : wall_group_start)
    if (v < 0 || v > static_cast<int>(wc.size())) bad("wall contact groups");
  for (const auto& c : wall_candidates) {
    check_sphere(c[0]);
    if (c[1] < 0 || c[1] >= static_cast<int>(walls_.size()) || c[2] < 0 ||
        c[2] >= static_cast<int>(walls_[c[1]].shapes.size()))
      bad("wall candidates");
  }
  if (!ref_wall.empty() && ref_wall.size() != walls_.size()) bad("wall reference poses");
  std::vector<Pose> pose(walls_.size());
  std::vector<Vec3> wforce(walls_.size()), wtorque(walls_.size());
  for (std::size_t g = 0; g < walls_.size(); ++g) {
    in.get(pose[g]);
    in.get(wforce[g]);
    in.get(wtorque[g]);
  }
  if (!in.at_end()) throw Error("simulation state: extra bytes at the end");

  // Everything read and checked: commit.
  s.dt_info_ = dt;
  s.skin_ = skin;
  s.time_ = time;
  s.step_ = step;
  s.rebuilds_ = rebuilds;
  s.next_id_ = next_id;
  s.prepared_ = prepared;
  s.need_rebuild_ = need_rebuild;
  s.bodies_ = std::move(b);
  s.spheres_ = std::move(sp);
  s.pcontacts_ = std::move(pc);
  s.cand_key_ = std::move(cand_key);
  s.cand_sphere_a_ = std::move(cand_a);
  s.cand_sphere_b_ = std::move(cand_b);
  s.cand_warm_ = std::move(cand_warm);
  s.cand_gap_ = std::move(cand_gap);
  s.wcontacts_ = std::move(wc);
  s.wall_group_start_ = std::move(wall_group_start);
  s.wall_candidates_ = std::move(wall_candidates);
  s.wall_cand_gap_ = std::move(wall_cand_gap);
  s.ref_sphere_pos_ = std::move(ref_sphere);
  s.ref_body_pos_ = std::move(ref_body);
  s.ref_wall_pose_ = std::move(ref_wall);
  for (std::size_t g = 0; g < walls_.size(); ++g) {
    walls_[g].pose = pose[g];
    walls_[g].force = wforce[g];
    walls_[g].torque = wtorque[g];
  }
  s.index_contacts();
}

}  // namespace soydem
