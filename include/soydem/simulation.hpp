// The DEM engine: rigid bodies made of spheres (or ellipsoids), walls, contacts, time step.
// Data-oriented: bodies and spheres live in arrays (structure of arrays); contacts are
// kept sorted by key so their history survives neighbour rebuilds without hash maps.
// See ARCHITECTURE.md for the data flow of one step.
#pragma once

#include "soydem/body_template.hpp"
#include "soydem/contact_model.hpp"
#include "soydem/ellipsoid.hpp"
#include "soydem/geometry.hpp"
#include "soydem/material.hpp"
#include "soydem/thread_split.hpp"
#include "soydem/types.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace soydem {

// The state became non-finite during a step (a NaN or infinite position found at a neighbour
// build, which cannot go on with it): the Runner turns it into its blow-up report (last good
// state kept, exit status 4), as for what its own checks find between steps.
struct NonFiniteStateError : Error {
  using Error::Error;
};

namespace detail {
// A sphere pair found by the neighbour search, before it becomes a candidate of the arrays.
struct FoundCandidate {
  std::uint64_t key;
  int sphere_a, sphere_b;
  double gap;  // centre distance minus the radii
};
// What an ellipsoid pair's contact query carries from one step to the next.
struct EllipsoidWarmStart {
  double lambda = -1.0;       // Perram-Wertheim's (kEllipsoidColdStart: none)
  Vec3 normal{Vec3::Zero()};  // the common normal of the last step it was solved (zero: none)
};
}  // namespace detail

struct SimulationSettings {
  Vec3 gravity{0, 0, -9.81};
  ContactModelChoice contact;          // normal/tangential law, rolling law, multi-contact
  double time_step = 0;                // 0: automatic (see TimeStepInfo)
  double time_step_safety = 0.15;      // automatic step = safety * T_Rayleigh (Hertz)
  double linear_steps_per_contact = 50;// automatic step = t_contact / this (linear)
  double skin = 0;                     // neighbour skin [m]; 0: 0.25 * smallest sub-sphere radius
  int threads = 0;                     // 0: OpenMP default
  int sort_interval = 50;              // spatially sort bodies every N neighbour rebuilds
};

// How the time step was chosen; reported in summaries.
struct TimeStepInfo {
  double dt = 0;
  double limit = 0;          // the critical time (Rayleigh time or linear contact duration)
  double fraction = 0;       // dt / limit
  std::string method;        // "auto: 0.15 T_Rayleigh" / "user" ...
};

// Structure of arrays of the bodies. Index i is the current slot; `id` is the persistent
// id a user sees (bodies are reordered by the spatial sort).
struct BodyArrays {
  std::vector<std::int64_t> id;
  std::vector<int> template_index;
  std::vector<Vec3> position;          // centre of mass, world
  std::vector<Vec3> velocity;
  std::vector<Quat> orientation;       // principal frame -> world
  std::vector<Vec3> angular_momentum_body;  // principal frame
  std::vector<Vec3> force, torque;     // world, accumulated this step
  std::vector<double> mass;
  std::vector<Vec3> inv_inertia;       // principal
  std::vector<int> first_sphere;       // spheres of body i: [first_sphere[i], first_sphere[i+1])
  std::size_t size() const { return id.size(); }
};

struct SphereArrays {
  std::vector<int> body;               // owning body slot
  std::vector<Vec3> offset;            // principal frame, from the body's centre of mass
  std::vector<double> radius;
  std::vector<Vec3> position;          // world, updated every step
  std::size_t size() const { return body.size(); }
};

// One touching particle-particle contact (two sub-spheres of two bodies, or two ellipsoids).
// particle_contacts() lists exactly the touching ones, sorted by key; a contact that stops
// touching leaves the list and its history with it. The engine keeps only the key, history and
// force of each (what a step needs); the rest is derived from them and the sphere positions of
// the last force evaluation when the list is asked for.
struct ParticleContact {
  std::uint64_t key = 0;   // (body_a, body_b, local sphere a, local sphere b), a < b
  int sphere_a = 0, sphere_b = 0;
  int body_a = 0, body_b = 0;
  ContactHistory history;
  // Force on a at the last evaluation (b gets the opposite), contact point and overlap.
  Vec3 force{Vec3::Zero()};
  Vec3 point{Vec3::Zero()};
  double overlap = 0;
};

// One particle-wall contact (a sub-sphere or ellipsoid against one feature of a shape).
struct WallContactState {
  int body = 0, sphere = 0, group = 0, shape = 0;
  std::uint32_t feature = 0;
  ContactHistory history;
  Vec3 force{Vec3::Zero()};  // on the body, world
  Vec3 torque{Vec3::Zero()}; // on the body about its centre of mass
  Vec3 point{Vec3::Zero()};
  double overlap = 0;
};

class Simulation {
 public:
  explicit Simulation(SimulationSettings settings = {});

  MaterialTable& materials() { return materials_; }
  const MaterialTable& materials() const { return materials_; }
  const SimulationSettings& settings() const { return settings_; }

  int add_template(BodyTemplate t);
  const std::vector<BodyTemplate>& templates() const { return templates_; }
  // Adds a body; orientation is principal frame -> world. Returns its persistent id.
  std::int64_t add_body(int template_index, const Vec3& position, const Quat& orientation,
                        const Vec3& velocity = Vec3::Zero(),
                        const Vec3& angular_velocity = Vec3::Zero());
  // Removes all bodies for which pred(slot) is true; returns how many.
  std::size_t remove_bodies(const std::function<bool(std::size_t slot)>& pred);

  int add_wall_group(WallGroup g);
  std::vector<WallGroup>& wall_groups() { return walls_; }
  const std::vector<WallGroup>& wall_groups() const { return walls_; }

  // Chooses the time step and checks the set-up; called by step() when needed.
  void prepare();
  void step();
  void run_until(double t_end);

  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  double dt() const { return dt_info_.dt; }
  const TimeStepInfo& time_step_info() const { return dt_info_; }
  double skin() const { return skin_; }  // the neighbour skin in use (set by prepare())

  const BodyArrays& bodies() const { return bodies_; }
  BodyArrays& bodies_mutable() { return bodies_; }
  const SphereArrays& spheres() const { return spheres_; }
  // Built on the first call after a step (or a restore, sort or removal) and kept until the
  // next: not to be called from two threads at once.
  const std::vector<ParticleContact>& particle_contacts() const;
  std::size_t particle_contact_count() const { return pcontacts_.size(); }  // without building the list
  const std::vector<WallContactState>& wall_contacts() const { return wcontacts_; }
  std::size_t touching_contact_count() const;
  // Sub-sphere pairs within reach (radii + skin) found by the last neighbour build.
  std::size_t candidate_pair_count() const { return cand_key_.size(); }
  // Whether the bed is large enough for a step to be shared between threads (when more than one
  // may run); below that the engine runs it on one, which is faster there (bench/RESULTS.md).
  bool shares_steps_between_threads() const { return forces_in_parallel(true); }

  // Slot of the body with persistent id `id` (bodies move between slots when sorted);
  // throws Error when no such body exists (removed, or never added).
  std::size_t slot_of(std::int64_t id) const;

  Vec3 angular_velocity(std::size_t slot) const;   // world
  Vec3 angular_momentum(std::size_t slot) const;   // world
  double kinetic_energy() const;                    // of all bodies: the sum of the next in slot order
  double kinetic_energy(std::size_t slot) const;    // translation + rotation of one body
  std::int64_t neighbour_rebuilds() const { return rebuilds_; }

  // Velocity of a world point rigidly attached to body `slot`.
  Vec3 point_velocity(std::size_t slot, const Vec3& p) const;
  // Sets the angular velocity (world) of a body, e.g. for initial conditions.
  void set_angular_velocity(std::size_t slot, const Vec3& omega);

  // Checkpoints (src/engine/checkpoint.cpp): the complete dynamic state as bytes (bodies,
  // spheres, contacts in list order with history, wall poses and forces, neighbour-list
  // reference positions, counters, time step), so a Simulation built from the same config
  // and restored continues bit for bit as the original would have.
  std::string save_state() const;
  void save_state(std::string& bytes) const;  // the same bytes into `bytes` (its capacity reused)
  // Throws Error when the bytes are malformed or do not fit this set-up (templates, walls,
  // materials, time step).
  void restore_state(std::string_view bytes);

 private:
  SimulationSettings settings_;
  MaterialTable materials_;
  std::vector<BodyTemplate> templates_;
  bool any_ellipsoid_template_ = false;  // has_ellipsoids()
  std::vector<WallGroup> walls_;
  BodyArrays bodies_;
  SphereArrays spheres_;
  // Touching particle contacts, sorted by key (the active list; rebuilt every step in order):
  // what the step needs of each, 80 bytes where a whole ParticleContact is 128. The law pass
  // reads the last step's list and writes the next at every step, and those two streams were
  // most of its memory traffic.
  struct ContactState {
    std::uint64_t key = 0;  // as ParticleContact::key
    ContactHistory history;
    Vec3 force{Vec3::Zero()};  // on body a at the last evaluation
  };
  std::vector<ContactState> pcontacts_, pcontacts_next_;
  mutable std::vector<ParticleContact> contact_report_;  // particle_contacts(), derived from pcontacts_
  mutable bool contact_report_current_ = false;
  // Candidates from the neighbour build: compact arrays, grouped by body pair (pairs in key
  // order), in gap order inside a group. Group g (one body
  // pair) owns candidates [pair_group_start_[g], pair_group_start_[g+1]) and active contacts
  // [group_active_start_[g], group_active_start_[g+1]). index_contacts() derives the groups and
  // the per-body group lists (CSR, fixed order, so the gather sums in the same order whatever
  // the thread count).
  std::vector<std::uint64_t> cand_key_;
  // What the force pass reads of a candidate, in one 16-byte record: one cache line holds a
  // group's nearest candidates (separate arrays cost three misses per touching group).
  struct CandidatePair {
    int sphere_a, sphere_b;
    double gap;  // see cand gaps below
  };
  std::vector<CandidatePair> cand_;
  std::vector<detail::EllipsoidWarmStart> cand_warm_;  // ellipsoid pairs: what their query keeps (empty without ellipsoids)
  // Gaps at the last neighbour build (bounding spheres for ellipsoids). Two spheres close a gap
  // by at most the sum of their displacements since then, so a candidate (or a whole group, by
  // its smallest gap) farther apart than its bodies have moved cannot touch and is not looked at.
  std::vector<double> wall_cand_gap_;
  // What the force pass's geometry loop reads of a group (one body pair), in one dense record
  // read in order: its bodies, its two nearest candidates (sub-sphere indices within the bodies)
  // and the gaps of the first three, the bounding spheres' reach. Most groups need nothing more,
  // and the scattered cache lines of their candidates in cand_ are not touched. The gaps are
  // floats rounded down and the reach rounded up (32 bytes a group; a bed of single spheres has
  // 3.3 groups a sphere): a bound taken looser only lets a few more candidates be looked at,
  // and whether one touches is decided from the positions alone.
  struct PairGroup {
    int body_a, body_b;
    float gap;        // the nearest candidate's (the group's smallest)
    float next_gap;   // the second's (infinite when there is none)
    float next_gap2;  // the third's (likewise)
    float reach2;     // (bounding radius a + b)^2: farther apart, nothing touches
    std::uint32_t first_candidate : 31;  // = pair_group_start_[g]
    std::uint32_t spheres : 1;           // both bodies are sphere clumps (closed-form contacts)
    // The nearest and the second nearest candidate's sub-spheres (a template has at most 255);
    // the second is the nearest again when there is none.
    std::uint8_t local_a, local_b, local_a2, local_b2;
  };
  std::vector<PairGroup> groups_;  // in key order, as the candidates
  std::vector<int> group_pair_params_;    // each group's material pair, its index in pair_params_
  std::vector<double> body_moved_;          // bound on the largest displacement of a body's spheres since the build
  double max_body_moved_ = 0;               // the largest of them
  int steps_since_exact_moved_ = 0;         // steps whose body_moved_ grew by a bound (0: exact this step)
  std::vector<double> team_max_moved_;      // each thread's share's largest (advance_bodies)
  std::vector<double> wall_moved_;          // largest displacement of a wall group's points since the build
  std::vector<int> pair_group_start_;
  std::vector<int> group_active_start_;
  std::vector<int> group_start_next_;  // compute_forces' new group starts (swapped with the above)
  // A touching group's totals on a (b gets -force), at the index of its first active contact,
  // kept only for the groups of bodies whose groups lie on two threads' ranges (summed after the
  // force pass's barrier); the others are summed in the law pass and need none.
  struct GroupTotals {
    Vec3 force{Vec3::Zero()}, torque_a{Vec3::Zero()}, torque_b{Vec3::Zero()};
  };
  std::vector<GroupTotals> group_totals_;
  std::vector<int> body_group_start_, body_group_list_;  // CSR: groups of each body (2g: as a, 2g+1: as b)
  struct GroupSpan {
    int first = -1, last = -1;  // a body's first and last group (-1: none)
  };
  std::vector<GroupSpan> body_group_span_;
  // The largest body b of groups 0..g: the bodies whose groups can lie on both sides of a range
  // boundary B are from group B's body a to this figure at B - 1 (bodies are a < b).
  std::vector<int> group_reach_b_;
  ThreadSplit group_split_;                 // the force pass's ranges of groups
  ThreadSplit body_split_;                  // advance_bodies' ranges of bodies (in batches of eight)
  std::vector<Vec3> omega_;                 // world angular velocity of each body, this step
  std::vector<Vec3> spin_axis_;             // omega_ / |omega_| (zero when not rotating)
  std::vector<Mat3> body_rotation_;         // orientation matrices, from advance_bodies
  // Each ellipsoid body as it is this step, with its covariance and shape matrix, from
  // advance_bodies with its rotation (every pair query took them anew for both of its bodies: 6 %
  // of a settled ellipsoid bed). Current in compute_forces only, which always comes right after
  // advance_bodies.
  struct EllipsoidMatrices {
    Mat3 covariance, shape;
    Ellipsoid world;
  };
  std::vector<EllipsoidMatrices> ellipsoid_matrices_;
  std::vector<WallContactState> wcontacts_, wcontacts_next_;
  std::vector<std::vector<WallContactState>> wall_chunks_;  // per-thread wall queries, in candidate order
  ThreadSplit wall_split_;                  // the wall pass's runs of candidates (see wall_body_begin)
  static constexpr int kWallBodyBlock = 64;  // the wall pass's runs and reaction sums are whole blocks of bodies
  struct WallReaction {
    Vec3 force{Vec3::Zero()}, torque{Vec3::Zero()};
  };
  std::vector<WallReaction> wall_reaction_parts_;  // per block of bodies and wall group
  std::vector<std::array<int, 3>> wall_candidates_;  // (sphere, group, shape) near each other
  std::vector<Vec3> ref_sphere_pos_;        // sphere positions at the last rebuild
  // The neighbour build's found pairs, each thread's own list (each body's run in it sorted),
  // kept from build to build: a list per body, made and freed at each build, was a few thousand
  // allocations a build (bench/RESULTS.md: a bed rebuilding every ~40 steps ran 4.5 % faster).
  std::vector<std::vector<detail::FoundCandidate>> build_lists_;
  std::vector<Pose> ref_wall_pose_;
  std::vector<PairParameters> pair_params_;  // per material pair, derived once
  TimeStepInfo dt_info_;
  double skin_ = 0;
  double time_ = 0;
  std::int64_t step_ = 0, rebuilds_ = 0, next_id_ = 0;
  bool prepared_ = false, need_rebuild_ = true;

  bool has_ellipsoids() const;  // any template is an ellipsoid
  bool is_ellipsoid(std::size_t slot) const;
  Ellipsoid world_ellipsoid(std::size_t slot) const;
  Ellipsoid world_ellipsoid(std::size_t slot, const Mat3& rotation) const;  // rotation: the body's, known
  void query_wall(std::size_t body, int sphere, const WallGroup& w, const WallShape& shape, double margin,
                  std::vector<WallContact>& out) const;
  // in_force_pass: the bodies' matrices of this step's advance_bodies (ellipsoid_matrices_,
  // body_rotation_); otherwise computed from the orientations.
  bool ellipsoid_contact_geometry(int body_a, int body_b, int sphere_a, int sphere_b, bool touched_last_step,
                                  bool in_force_pass, detail::EllipsoidWarmStart& warm, double& overlap, Vec3& normal,
                                  Vec3& point, double& r_eff) const;
  void advance_bodies(double dt);  // half kick, drift and sphere positions (dt = 0: only the last)
  bool update_motion_bounds();  // fills body_moved_/wall_moved_; true when the skin is used up
  void rebuild_neighbours();
  void index_contacts();
  void put_restored_lists_in_order();
  void spatial_sort();
  // The bodies old_slots[0], old_slots[1], ... (with their spheres) become slots 0, 1, ...; the
  // others go. new_sphere[k] is old sphere k's new index (untouched for a body that goes).
  void gather_bodies(const std::vector<int>& old_slots, std::vector<int>& new_sphere);
  void update_walls();
  void compute_forces(bool then_kick);  // then_kick: the step's second half kick too
  bool forces_in_parallel(bool then_kick) const;  // compute_forces shares its work between threads
  int wall_body_begin(int t, int team) const;  // thread t's first body in the wall pass (t = team: all)
  std::size_t wall_candidate_begin(int body) const;  // the first wall candidate of this body or a later one
  void kick_body(std::size_t i, double half_dt, bool rotation_current);  // rotation_current: body_rotation_ is this step's
  void drift_batch(std::size_t batch, double dt);  // bodies [4 batch, 4 batch + 4)
  void choose_time_step();
};

}  // namespace soydem
