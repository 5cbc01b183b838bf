// Simulation state to bytes and back, for checkpoints (docs/running.md). Every member that
// the next step reads is stored as it is, in its current order (contacts, neighbour lists,
// reference positions, counters), rather than rebuilt: rebuilding would reorder sums or
// shift the next neighbour rebuild / spatial sort, and the run would no longer be bit-exact.
// Fields are written one by one (no struct padding), little-endian as on the machine; an
// array of numbers or Vec3 in one piece, which gives the same bytes.
#include "soydem/simulation.hpp"

#include "engine/contact_key.hpp"

#include <fmt/core.h>

#include <cmath>
#include <concepts>
#include <cstring>
#include <type_traits>

namespace soydem {

namespace {

constexpr char kStateMagic[8] = {'S', 'D', 'M', 'S', 'T', 'A', 'T', 'E'};
// 3: each ellipsoid pair's last common normal after the candidate arrays. Version 2 (the cached
// settled beds of bench/) is still read: its pairs start from Perram-Wertheim again.
constexpr std::uint32_t kStateVersion = 3;
constexpr std::uint32_t kOldestStateVersion = 2;

// The fields of each record in file order. One list serves writing (Out, const records) and
// reading (In), so the two directions cannot drift apart.
template <class T, class R>
concept RecordOf = std::same_as<std::remove_const_t<T>, R>;

void fields(auto& ar, RecordOf<Vec3> auto& v) { ar(v.x(), v.y(), v.z()); }
void fields(auto& ar, RecordOf<Quat> auto& q) { ar(q.w(), q.x(), q.y(), q.z()); }
void fields(auto& ar, RecordOf<Pose> auto& p) { ar(p.rotation, p.translation); }
void fields(auto& ar, RecordOf<std::array<int, 3>> auto& a) { ar(a[0], a[1], a[2]); }
void fields(auto& ar, RecordOf<ContactHistory> auto& h) { ar(h.tangential, h.rolling); }
void fields(auto& ar, RecordOf<TimeStepInfo> auto& t) { ar(t.dt, t.limit, t.fraction, t.method); }
void fields(auto& ar, RecordOf<BodyArrays> auto& b) {
  ar(b.id, b.template_index, b.position, b.velocity, b.orientation, b.angular_momentum_body, b.force, b.torque,
     b.mass, b.inv_inertia, b.first_sphere);
}
void fields(auto& ar, RecordOf<SphereArrays> auto& s) { ar(s.body, s.offset, s.radius, s.position); }
void fields(auto& ar, RecordOf<ParticleContact> auto& c) {
  bool touching = true;  // a flag of format 2, always true (every listed contact touches); read and dropped
  ar(c.key, c.sphere_a, c.sphere_b, c.body_a, c.body_b, c.history, touching, c.force, c.point, c.overlap);
}
void fields(auto& ar, RecordOf<WallContactState> auto& c) {
  ar(c.body, c.sphere, c.group, c.shape, c.feature, c.history, c.force, c.torque, c.point, c.overlap);
}

// Arrays whose elements are stored exactly as they lie in memory (a Vec3 is x, y, z).
template <class T>
constexpr bool kFlat = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;
template <>
constexpr bool kFlat<Vec3> = true;
static_assert(sizeof(Vec3) == 3 * sizeof(double));

// Appends to a caller's buffer, so that a buffer kept between calls keeps its capacity.
class Out {
 public:
  explicit Out(std::string& buf) : buf_(buf) { buf_.clear(); }
  template <class... T>
  void operator()(const T&... v) {
    (put(v), ...);
  }
  template <class T>
    requires std::is_arithmetic_v<T>
  void put(T v) {
    buf_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put(bool v) { put(static_cast<std::uint8_t>(v)); }
  void put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    buf_.append(s);
  }
  template <class R>
    requires requires(Out& o, const R& r) { fields(o, r); }
  void put(const R& r) {
    fields(*this, r);
  }
  template <class T>
  void put(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    if constexpr (kFlat<T>) {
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
  template <class... T>
  void operator()(T&... v) {
    (get(v), ...);
  }
  template <class T>
    requires std::is_arithmetic_v<T>
  void get(T& v) {
    need(sizeof v);
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
  }
  void get(bool& v) {
    std::uint8_t b = 0;
    get(b);
    v = b != 0;
  }
  void get(std::string& s) {
    const std::uint64_t n = count(1);
    s.assign(b_.data() + pos_, n);
    pos_ += n;
  }
  template <class R>
    requires requires(In& in, R& r) { fields(in, r); }
  void get(R& r) {
    fields(*this, r);
  }
  template <class T>
  void get(std::vector<T>& v) {
    if constexpr (kFlat<T>) {
      const std::uint64_t n = count(sizeof(T));
      v.resize(n);
      // As void*: a Vec3 has no trivial copy assignment in Eigen's terms, but it is three
      // doubles (static_assert above), written the same way by Out::put.
      // Not for an empty list: its data() may be null, which memcpy must not get even for 0 bytes.
      if (n > 0) std::memcpy(static_cast<void*>(v.data()), b_.data() + pos_, n * sizeof(T));
      pos_ += n * sizeof(T);
    } else {
      const std::uint64_t n = count(1);
      v.resize(n);
      for (T& x : v) get(x);
    }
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
  for (const auto& t : templates_) o(static_cast<std::uint64_t>(t.spheres.size()), t.mass);
  o(static_cast<std::uint64_t>(walls_.size()), static_cast<std::uint64_t>(materials_.size()));
  o(dt_info_, skin_, time_, step_, rebuilds_, next_id_, prepared_, need_rebuild_);
  // The contacts as format 2 keeps them, whole records (their point and overlap are derived,
  // and not read back).
  o(bodies_, spheres_, particle_contacts());
  {
    // The file keeps one array per field (format 3 added the normals after the gaps).
    std::vector<int> cand_a, cand_b;
    std::vector<double> cand_gap, cand_lambda;
    std::vector<Vec3> cand_normal;
    for (const auto& c : cand_) {
      cand_a.push_back(c.sphere_a);
      cand_b.push_back(c.sphere_b);
      cand_gap.push_back(c.gap);
    }
    for (const auto& w : cand_warm_) {
      cand_lambda.push_back(w.lambda);
      cand_normal.push_back(w.normal);
    }
    o(cand_key_, cand_a, cand_b, cand_lambda, cand_gap, cand_normal);
  }
  // The format keeps the starts of the wall contacts' (body, wall group) runs; the force pass
  // finds them itself now, so they are derived here and only checked on restore.
  std::vector<int> wall_runs;
  for (std::size_t c = 0; c < wcontacts_.size(); ++c)
    if (c == 0 || wcontacts_[c].body != wcontacts_[c - 1].body || wcontacts_[c].group != wcontacts_[c - 1].group)
      wall_runs.push_back(static_cast<int>(c));
  wall_runs.push_back(static_cast<int>(wcontacts_.size()));
  o(wcontacts_, wall_runs, wall_candidates_, wall_cand_gap_);
  const std::vector<Vec3> unused_ref_body;  // format 2 kept an (always empty) array here
  o(ref_sphere_pos_, unused_ref_body, ref_wall_pose_);
  for (const auto& w : walls_) o(w.pose, w.force, w.torque);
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
  if (version < kOldestStateVersion || version > kStateVersion)
    throw Error(fmt::format("simulation state: format version {}, this soydem reads versions {} to {}", version,
                            kOldestStateVersion, kStateVersion));
  auto mismatch = [](const std::string& what) {
    throw Error(fmt::format("simulation state: {} differ from this simulation's set-up (was it saved from another config?)", what));
  };
  std::uint64_t n = 0;
  in.get(n);
  if (n != templates_.size()) mismatch("the particle templates");
  for (const auto& t : templates_) {
    std::uint64_t ns = 0;
    double mass = 0;
    in(ns, mass);
    if (ns != t.spheres.size() || mass != t.mass) mismatch(fmt::format("template '{}'", t.name));
  }
  in.get(n);
  if (n != walls_.size()) mismatch("the wall groups");
  in.get(n);
  if (n != static_cast<std::uint64_t>(materials_.size())) mismatch("the materials");
  TimeStepInfo dt;
  in(dt);
  if (dt.dt != dt_info_.dt) mismatch(fmt::format("the time step ({:.17g} s saved, {:.17g} s now)", dt.dt, dt_info_.dt));

  Simulation& s = *this;
  double skin = 0, time = 0;
  std::int64_t step = 0, rebuilds = 0, next_id = 0;
  bool prepared = false, need_rebuild = false;
  in(skin, time, step, rebuilds, next_id, prepared, need_rebuild);

  BodyArrays b;
  SphereArrays sp;
  in(b, sp);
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
  in(pc);
  for (const auto& c : pc) {
    check_sphere(c.sphere_a);
    check_sphere(c.sphere_b);
    check_body(c.body_a);
    check_body(c.body_b);
    // The engine keeps the key alone (and derives the rest from it): it must name these spheres.
    if (sp.body[c.sphere_a] != c.body_a || sp.body[c.sphere_b] != c.body_b ||
        engine::body_a_of(c.key) != c.body_a || engine::body_b_of(c.key) != c.body_b ||
        engine::local_a_of(c.key) != c.sphere_a - b.first_sphere[c.body_a] ||
        engine::local_b_of(c.key) != c.sphere_b - b.first_sphere[c.body_b])
      bad("contact key");
  }
  // Contacts must come as the neighbour build leaves them: sorted by key, keys matching bodies.
  for (std::size_t c = 0; c < pc.size(); ++c) {
    if (pc[c].body_a >= pc[c].body_b) bad("contact body order");
    if (c > 0 && !(pc[c - 1].key < pc[c].key)) bad("contact order");
  }

  std::vector<std::uint64_t> cand_key;
  std::vector<int> cand_a, cand_b;
  std::vector<double> cand_lambda, cand_gap;
  std::vector<Vec3> cand_normal;
  in(cand_key, cand_a, cand_b, cand_lambda, cand_gap);
  if (version >= 3)
    in(cand_normal);
  else
    cand_normal.assign(cand_lambda.size(), Vec3::Zero());  // format 2: no normals kept
  if (cand_a.size() != cand_key.size() || cand_b.size() != cand_key.size() ||
      (cand_lambda.size() != cand_key.size() && !cand_lambda.empty()) || cand_gap.size() != cand_key.size() ||
      cand_normal.size() != cand_lambda.size())
    bad("candidate arrays");
  for (const Vec3& n : cand_normal)
    if (!n.allFinite() || (n != Vec3::Zero() && std::abs(n.squaredNorm() - 1.0) > 1e-9)) bad("ellipsoid pair normals");
  // Body pairs in key order, each pair's candidates distinct (in gap order, which
  // put_restored_lists_in_order() restores if a state of an older version was in key order).
  std::size_t pair_start = 0;
  for (std::size_t c = 0; c < cand_key.size(); ++c) {
    check_sphere(cand_a[c]);
    check_sphere(cand_b[c]);
    if (c > 0 && (cand_key[c - 1] >> 16) != (cand_key[c] >> 16)) pair_start = c;
    for (std::size_t q = pair_start; q < c; ++q)
      if (cand_key[q] == cand_key[c]) bad("candidate list");
    const int key_a = engine::body_a_of(cand_key[c]), key_b = engine::body_b_of(cand_key[c]);
    if ((c > 0 && (cand_key[c - 1] >> 16) > (cand_key[c] >> 16)) || key_a >= static_cast<int>(nb) ||
        key_b >= static_cast<int>(nb) || sp.body[cand_a[c]] != key_a || sp.body[cand_b[c]] != key_b)
      bad("candidate list");
  }

  std::vector<WallContactState> wc;
  std::vector<int> wall_group_start;
  std::vector<std::array<int, 3>> wall_candidates;
  std::vector<double> wall_cand_gap;
  std::vector<Vec3> ref_sphere, ref_body;  // ref_body: always empty, dropped
  std::vector<Pose> ref_wall;
  in(wc, wall_group_start, wall_candidates, wall_cand_gap);
  in(ref_sphere, ref_body, ref_wall);
  for (const auto& c : wc) {
    check_body(c.body);
    check_sphere(c.sphere);
    if (c.group < 0 || c.group >= static_cast<int>(walls_.size()) || c.shape < 0 ||
        c.shape >= static_cast<int>(walls_[c.group].shapes.size()))
      bad("wall contact");
  }
  if (wall_cand_gap.size() != wall_candidates.size()) bad("wall candidate gaps");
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
  for (std::size_t g = 0; g < walls_.size(); ++g) in(pose[g], wforce[g], wtorque[g]);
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
  s.body_rotation_.clear();  // the matrices are the old run's: the next step computes its displacements exactly
  s.bodies_ = std::move(b);
  s.spheres_ = std::move(sp);
  s.pcontacts_.resize(pc.size());
  for (std::size_t c = 0; c < pc.size(); ++c) s.pcontacts_[c] = {pc[c].key, pc[c].history, pc[c].force};
  s.contact_report_current_ = false;
  s.cand_key_ = std::move(cand_key);
  s.cand_.resize(cand_a.size());
  for (std::size_t c = 0; c < cand_a.size(); ++c) s.cand_[c] = {cand_a[c], cand_b[c], cand_gap[c]};
  s.cand_warm_.resize(cand_lambda.size());
  for (std::size_t c = 0; c < cand_lambda.size(); ++c) s.cand_warm_[c] = {cand_lambda[c], cand_normal[c]};
  s.wcontacts_ = std::move(wc);
  s.wall_candidates_ = std::move(wall_candidates);
  s.wall_cand_gap_ = std::move(wall_cand_gap);
  s.ref_sphere_pos_ = std::move(ref_sphere);
  s.ref_wall_pose_ = std::move(ref_wall);
  for (std::size_t g = 0; g < walls_.size(); ++g) {
    walls_[g].pose = pose[g];
    walls_[g].force = wforce[g];
    walls_[g].torque = wtorque[g];
  }
  s.put_restored_lists_in_order();
  s.index_contacts();
}

}  // namespace soydem
