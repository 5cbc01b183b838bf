// The engine's time step. Data flow of one step (ARCHITECTURE.md):
//   half kick -> drift (translation + free rotation) -> wall poses -> sphere positions
//   -> neighbour rebuild if a skin is used up -> contact forces (per contact, parallel)
//   -> gather per body in a fixed order -> half kick.
#include "soydem/simulation.hpp"

#include "contact/contact_lanes.hpp"
#include "contact/hertz_mindlin.hpp"
#include "contact/linear_spring.hpp"
#include "contact/rolling_cdt.hpp"
#include "contact/rolling_epsd.hpp"
#include "engine/contact_key.hpp"
#include "engine/rigid_body.hpp"
#include "geometry/ellipsoid_internal.hpp"
#include "soydem/ellipsoid.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/core.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

namespace soydem {

namespace {

// The smallest effective mass a normal contact on the body can see: along the normal n at the
// contact point r (from the centre of mass), 1/m_eff = 1/m + (r x n)^T I^-1 (r x n). On a
// sub-sphere of centre c, r x n = c x n, so the worst normal gives the largest eigenvalue of
// [c]x^T I^-1 [c]x. On an ellipsoid r x n is sampled over the surface. A single sphere gives m.
double min_contact_mass(const BodyTemplate& t) {
  const Vec3 inv_i = t.principal_inertia.cwiseInverse();
  double worst = 0;  // max of (r x n)^T I^-1 (r x n)
  if (t.kind == ShapeKind::Ellipsoid) {
    const Vec3& ax = t.semi_axes;
    const int n_theta = 64, n_phi = 128;
    for (int i = 0; i <= n_theta; ++i) {
      const double th = kPi * i / n_theta;
      for (int j = 0; j < n_phi; ++j) {
        const double ph = 2 * kPi * j / n_phi;
        const Vec3 u(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        const Vec3 r = ax.cwiseProduct(u);
        const Vec3 n = u.cwiseQuotient(ax).normalized();
        const Vec3 rn = r.cross(n);
        worst = std::max(worst, rn.dot(inv_i.cwiseProduct(rn)));
      }
    }
    worst *= 1.05;  // margin for the sampling
  } else {
    for (const SubSphere& s : t.spheres) {
      Mat3 cx;
      cx << 0, -s.center.z(), s.center.y(), s.center.z(), 0, -s.center.x(), -s.center.y(), s.center.x(), 0;
      const Mat3 m = cx.transpose() * inv_i.asDiagonal() * cx;
      worst = std::max(worst, Eigen::SelfAdjointEigenSolver<Mat3>(m, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff());
    }
  }
  return 1.0 / (1.0 / t.mass + worst);
}

// Below this many items a loop runs serially: an OpenMP region costs microseconds, more than
// a small loop (and far more when the cores are shared).
constexpr std::size_t kParallelMin = 2048;

// Runs `body` in an OpenMP parallel region when that is worth it and more than one thread may
// run, otherwise outside any region. Even a region of one thread (`if` false, or one thread
// set) ends in a libgomp barrier whose wake-up is a futex system call: about ten per step,
// 10 % of a small rig run on this kind of virtual machine. Worksharing constructs (`omp for`,
// `omp single`) inside `body` bind to no team then and run the whole range at no cost.
//
// Both ways call the one compiled copy of `body` (run_body is never inlined): two inlined copies
// may be optimised differently (other FMA contractions, other vectorisation), and results would
// then depend on the thread count by round-off (Determinism.* caught this once).
template <class Body>
[[gnu::noinline]] void run_body(Body& body) {
  body();
}

template <class Body>
void maybe_parallel(bool worth_it, Body&& body) {
  if (worth_it && omp_get_max_threads() > 1) {
#pragma omp parallel
    run_body(body);
  } else {
    run_body(body);
  }
}

// for i in [0, n): f(i), split statically over the threads (the partition of
// `omp parallel for schedule(static)`), serially below `min_items` or with one thread.
template <class F>
void parallel_for(std::size_t n, std::size_t min_items, F&& f) {
  maybe_parallel(n >= min_items, [&] {
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) f(i);
  });
}

// f(i0, i1, me, team) on each thread with its range [i0, i1) of n items from `split` (see
// ThreadSplit), serially below `min_items` or with one thread.
template <class F>
void split_ranges(const ThreadSplit& split, std::size_t n, std::size_t min_items, F&& f) {
  maybe_parallel(n >= min_items, [&] {
    const int team = omp_get_num_threads(), me = omp_get_thread_num();
    const int nn = static_cast<int>(n);
    f(static_cast<std::size_t>(split.begin(nn, me, team)), static_cast<std::size_t>(split.begin(nn, me + 1, team)), me,
      team);
  });
}

using engine::body_a_of;
using engine::body_b_of;
using engine::kMaxBodies;
using engine::local_a_of;
using engine::local_b_of;
using engine::pair_key;

using Candidate = detail::FoundCandidate;

// Room for n elements, with a quarter more when an array that had some grows: made at the count
// alone, arrays sized by the contacts or candidates were made anew (zeroed, faulted in) at every
// step or build of a bed that gains them (one settling or piling up). Callers that do not need
// the old elements clear first, so that nothing is copied.
template <class V>
void reserve_with_room(V& v, std::size_t n) {
  if (v.capacity() < n) v.reserve(v.capacity() == 0 ? n : n + n / 4);
}

// Candidates are grouped by body pair (pairs in key order) and ordered by gap inside a group,
// ties by key: the force pass then stops at a group's first candidate whose gap is wider than
// the bodies have moved, without reading the far ones (most of a group, in a settled bed).
bool candidate_order(const Candidate& x, const Candidate& y) {
  if ((x.key >> 16) != (y.key >> 16)) return x.key < y.key;
  if (x.gap != y.gap) return x.gap < y.gap;
  return x.key < y.key;
}

// Round-off allowance when a gap is compared with displacements [m] (positions are ~1e-1 m).
constexpr double kGapRoundOff = 1e-12;
// A step's share of the displacement bounds' round-off [m] (far above the ~1e-17 m of a position's).
constexpr double kMovedRoundOff = 1e-15;
// Steps from one exact computation of the bodies' displacements to the next (advance_bodies).
constexpr int kExactMovedEvery = 16;

// The nearest float not above x (float(x) rounds to nearest).
float float_at_most(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}

// The nearest float not below x.
float float_at_least(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

// Wall-contact order: the order in which the wall candidates are built and queried (body, wall
// group, shape, sphere; then the shape's feature), so each step's list comes out sorted and the
// history is found by walking the previous list forward, not by a search per contact.
bool wall_less(const WallContactState& x, const WallContactState& y) {
  if (x.body != y.body) return x.body < y.body;
  if (x.group != y.group) return x.group < y.group;
  if (x.shape != y.shape) return x.shape < y.shape;
  if (x.sphere != y.sphere) return x.sphere < y.sphere;
  return x.feature < y.feature;
}

double mean_inertia(const Vec3& inv_inertia) {
  return (1.0 / inv_inertia.x() + 1.0 / inv_inertia.y() + 1.0 / inv_inertia.z()) / 3.0;
}

}  // namespace

Simulation::Simulation(SimulationSettings settings) : settings_(std::move(settings)) {
  if (settings_.threads > 0) omp_set_num_threads(settings_.threads);
}

int Simulation::add_template(BodyTemplate t) {
  t.finalize();
  if (t.kind == ShapeKind::Ellipsoid && !((t.semi_axes.array() > 0).all() && t.semi_axes.allFinite()))
    throw Error(fmt::format("template '{}': an ellipsoid needs three positive semi-axes", t.name));
  if (t.material < 0 || t.material >= materials_.size())
    throw Error(fmt::format("template '{}': material index {} is not defined", t.name, t.material));
  any_ellipsoid_template_ = any_ellipsoid_template_ || t.kind == ShapeKind::Ellipsoid;
  templates_.push_back(std::move(t));
  prepared_ = false;
  return static_cast<int>(templates_.size()) - 1;
}

std::int64_t Simulation::add_body(int template_index, const Vec3& position, const Quat& orientation,
                                  const Vec3& velocity, const Vec3& angular_velocity) {
  if (template_index < 0 || template_index >= static_cast<int>(templates_.size()))
    throw Error(fmt::format("add_body: template index {} is not defined", template_index));
  if (!position.allFinite() || !velocity.allFinite() || !angular_velocity.allFinite() ||
      !orientation.coeffs().allFinite())
    throw Error("add_body: position, orientation and velocities must be finite numbers");
  if (bodies_.size() >= kMaxBodies) throw Error("add_body: too many bodies (at most 16 million)");
  const BodyTemplate& t = templates_[template_index];
  const Quat q = orientation.normalized();
  bodies_.id.push_back(next_id_);
  bodies_.template_index.push_back(template_index);
  bodies_.position.push_back(position);
  bodies_.velocity.push_back(velocity);
  bodies_.orientation.push_back(q);
  const Vec3 omega_body = q.conjugate() * angular_velocity;
  bodies_.angular_momentum_body.push_back(t.principal_inertia.cwiseProduct(omega_body));
  bodies_.force.push_back(Vec3::Zero());
  bodies_.torque.push_back(Vec3::Zero());
  bodies_.mass.push_back(t.mass);
  bodies_.inv_inertia.push_back(t.principal_inertia.cwiseInverse());
  if (bodies_.first_sphere.empty()) bodies_.first_sphere.push_back(0);
  const int slot = static_cast<int>(bodies_.size()) - 1;
  if (t.kind == ShapeKind::Ellipsoid) {
    // One bounding sphere stands for the ellipsoid in the neighbour search.
    spheres_.body.push_back(slot);
    spheres_.offset.push_back(Vec3::Zero());
    spheres_.radius.push_back(t.semi_axes.maxCoeff());
    spheres_.position.push_back(position);
  }
  for (const SubSphere& s : t.spheres) {
    spheres_.body.push_back(slot);
    spheres_.offset.push_back(s.center);
    spheres_.radius.push_back(s.radius);
    spheres_.position.push_back(position + q * s.center);
  }
  bodies_.first_sphere.push_back(static_cast<int>(spheres_.size()));
  need_rebuild_ = true;
  return next_id_++;
}

void Simulation::gather_bodies(const std::vector<int>& old_slots, std::vector<int>& new_sphere) {
  BodyArrays b;
  SphereArrays s;
  b.first_sphere.push_back(0);
  for (std::size_t i = 0; i < old_slots.size(); ++i) {
    const int o = old_slots[i];
    b.id.push_back(bodies_.id[o]);
    b.template_index.push_back(bodies_.template_index[o]);
    b.position.push_back(bodies_.position[o]);
    b.velocity.push_back(bodies_.velocity[o]);
    b.orientation.push_back(bodies_.orientation[o]);
    b.angular_momentum_body.push_back(bodies_.angular_momentum_body[o]);
    b.force.push_back(bodies_.force[o]);
    b.torque.push_back(bodies_.torque[o]);
    b.mass.push_back(bodies_.mass[o]);
    b.inv_inertia.push_back(bodies_.inv_inertia[o]);
    for (int k = bodies_.first_sphere[o]; k < bodies_.first_sphere[o + 1]; ++k) {
      new_sphere[k] = static_cast<int>(s.body.size());
      s.body.push_back(static_cast<int>(i));
      s.offset.push_back(spheres_.offset[k]);
      s.radius.push_back(spheres_.radius[k]);
      s.position.push_back(spheres_.position[k]);
    }
    b.first_sphere.push_back(static_cast<int>(s.body.size()));
  }
  bodies_ = std::move(b);
  spheres_ = std::move(s);
}

std::size_t Simulation::remove_bodies(const std::function<bool(std::size_t)>& pred) {
  const std::size_t n = bodies_.size();
  std::vector<int> new_slot(n, -1);
  int kept = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!pred(i)) new_slot[i] = kept++;
  const std::size_t removed = n - static_cast<std::size_t>(kept);
  if (removed == 0) return 0;
  std::vector<int> kept_slots;
  kept_slots.reserve(static_cast<std::size_t>(kept));
  for (std::size_t i = 0; i < n; ++i)
    if (new_slot[i] >= 0) kept_slots.push_back(static_cast<int>(i));
  std::vector<int> new_sphere(spheres_.size(), -1);
  gather_bodies(kept_slots, new_sphere);
  // Contacts of removed bodies go; the others keep their history. Slots keep their order,
  // so the re-keyed lists stay sorted.
  std::vector<ContactState> kept_p;
  for (auto c : pcontacts_) {
    const int a = new_slot[body_a_of(c.key)], bb = new_slot[body_b_of(c.key)];
    if (a < 0 || bb < 0) continue;
    c.key = pair_key(a, bb, local_a_of(c.key), local_b_of(c.key));
    kept_p.push_back(c);
  }
  pcontacts_ = std::move(kept_p);
  contact_report_current_ = false;
  std::vector<WallContactState> kept_w;
  for (auto c : wcontacts_) {
    if (new_slot[c.body] < 0) continue;
    c.body = new_slot[c.body];
    c.sphere = new_sphere[c.sphere];
    kept_w.push_back(c);
  }
  wcontacts_ = std::move(kept_w);
  wall_candidates_.clear();
  wall_cand_gap_.clear();
  cand_key_.clear();  // slots changed: the next step rebuilds the candidates
  cand_.clear();
  need_rebuild_ = true;
  return removed;
}

int Simulation::add_wall_group(WallGroup g) {
  if (g.material < 0 || g.material >= materials_.size())
    throw Error(fmt::format("wall group '{}': material index {} is not defined", g.name, g.material));
  g.pose = g.initial_pose;
  walls_.push_back(std::move(g));
  prepared_ = false;
  need_rebuild_ = true;
  return static_cast<int>(walls_.size()) - 1;
}

// ---------------------------------------------------------------------------------------
// Set-up: pair parameters and time step.

void Simulation::choose_time_step() {
  const int nm = materials_.size();
  // Materials that particles use, and materials that walls use.
  std::vector<char> particle_mat(nm, 0), wall_mat(nm, 0);
  for (const auto& t : templates_) particle_mat[t.material] = 1;
  for (const auto& w : walls_) wall_mat[w.material] = 1;

  double limit = std::numeric_limits<double>::infinity();
  std::string what;
  if (settings_.contact.normal == NormalLaw::HertzMindlin) {
    // Rayleigh time of the smallest sub-sphere of each particle material.
    for (const auto& t : templates_) {
      const Material& m = materials_[t.material];
      const double g = m.youngs_modulus / (2 * (1 + m.poisson_ratio));
      const double tr = kPi * t.min_radius() * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
      if (tr < limit) {
        limit = tr;
        what = fmt::format("Rayleigh time of the smallest sub-sphere (r = {:.4g} m, template '{}')",
                           t.min_radius(), t.name);
      }
    }
  } else {
    // Undamped half-period of the stiffest pair, t_c = pi sqrt(m*/k_n), with m* the smallest
    // effective mass a contact on the particle can see (rotation included, see
    // min_contact_mass); m* is halved between two particles of the template.
    for (const auto& t : templates_) {
      const Material& m = materials_[t.material];
      const double m_contact = min_contact_mass(t);
      for (int other = 0; other < nm; ++other) {
        if (!particle_mat[other] && !wall_mat[other]) continue;
        if (!materials_.has_pair(t.material, other)) continue;
        const PairCoefficients& c = materials_.pair(t.material, other);
        if (!(c.normal_stiffness > 0)) continue;
        const double m_eff = wall_mat[other] && !particle_mat[other] ? m_contact : 0.5 * m_contact;
        const double tc = kPi * std::sqrt(m_eff / c.normal_stiffness);
        if (tc < limit) {
          limit = tc;
          what = fmt::format("linear contact duration of {}-{} (template '{}', contact mass {:.4g} kg)",
                             m.name, materials_[other].name, t.name, m_contact);
        }
      }
    }
  }
  if (!std::isfinite(limit)) limit = 1e-3;  // no particles yet: nothing constrains the step
  dt_info_.limit = limit;
  const bool hertz = settings_.contact.normal == NormalLaw::HertzMindlin;
  const double auto_fraction = hertz ? settings_.time_step_safety : 1.0 / settings_.linear_steps_per_contact;
  const double max_fraction = hertz ? 0.4 : 0.1;
  if (settings_.time_step > 0) {
    dt_info_.dt = settings_.time_step;
    dt_info_.fraction = settings_.time_step / limit;
    dt_info_.method = fmt::format("user ({:.3g} of the {})", dt_info_.fraction, what);
    if (dt_info_.fraction > max_fraction)
      throw Error(fmt::format(
          "time step {:.4g} s is too large: it is {:.3g} times the {} ({:.4g} s); the stable limit "
          "used here is {} of it, i.e. at most {:.4g} s. Use a smaller time_step or leave it out "
          "for the automatic step ({:.4g} s)",
          settings_.time_step, dt_info_.fraction, what, limit, max_fraction, max_fraction * limit,
          auto_fraction * limit));
  } else {
    dt_info_.dt = auto_fraction * limit;
    dt_info_.fraction = auto_fraction;
    dt_info_.method = fmt::format("auto: {:.3g} x {} ({:.4g} s)", auto_fraction, what, limit);
  }
}

void Simulation::prepare() {
  const int nm = materials_.size();
  pair_params_.assign(static_cast<std::size_t>(nm) * nm, PairParameters{});
  for (int a = 0; a < nm; ++a)
    for (int b = 0; b < nm; ++b)
      if (materials_.has_pair(a, b))
        pair_params_[a * nm + b] = derive_pair_parameters(materials_[a], materials_[b], materials_.pair(a, b));
  // Every pair that can meet must have coefficients.
  for (std::size_t i = 0; i < templates_.size(); ++i) {
    for (std::size_t j = i; j < templates_.size(); ++j) materials_.pair(templates_[i].material, templates_[j].material);
    for (const auto& w : walls_) materials_.pair(templates_[i].material, w.material);
  }
  choose_time_step();
  double rmin = std::numeric_limits<double>::infinity();
  for (const auto& t : templates_) rmin = std::min(rmin, t.min_radius());
  skin_ = settings_.skin > 0 ? settings_.skin : (std::isfinite(rmin) ? 0.25 * rmin : 1e-3);
  prepared_ = true;
  need_rebuild_ = true;
  update_walls();
  advance_bodies(0);  // the sphere positions
  rebuild_neighbours();
  compute_forces(false);  // each body's force and torque: gravity, its particle and wall contacts
}

// ---------------------------------------------------------------------------------------
// Integration.

void Simulation::kick_body(std::size_t i, double h, bool rotation_current) {
  bodies_.velocity[i] += (h / bodies_.mass[i]) * bodies_.force[i];
  if (rotation_current)
    bodies_.angular_momentum_body[i] += h * (body_rotation_[i].transpose() * bodies_.torque[i]);
  else
    bodies_.angular_momentum_body[i] += h * (bodies_.orientation[i].conjugate() * bodies_.torque[i]);
}

void Simulation::drift_batch(std::size_t batch, double dt) {
  const std::size_t n = bodies_.size();
  auto isotropic = [&](std::size_t i) {
    const Vec3& inv_i = bodies_.inv_inertia[i];
    return inv_i.x() == inv_i.y() && inv_i.y() == inv_i.z();
  };
  auto one_body = [&](std::size_t i) {
    if (isotropic(i))
      engine::free_rotation_isotropic(dt, bodies_.inv_inertia[i].x(), bodies_.angular_momentum_body[i],
                                      bodies_.orientation[i]);
    else
      engine::free_rotation(dt, bodies_.inv_inertia[i], bodies_.angular_momentum_body[i], bodies_.orientation[i]);
  };
  // Rotations eight bodies at a time (SIMD over the bodies; the same bits as one at a time).
  // Batches start at fixed indices, whatever the thread count.
  constexpr std::size_t kLanes = engine::kRotorLanes;
  const std::size_t i0 = batch * kLanes, i1 = std::min(n, i0 + kLanes);
  for (std::size_t i = i0; i < i1; ++i) bodies_.position[i] += dt * bodies_.velocity[i];
  // A batch of one kind (all spheres, or none); a mixed or short batch goes one at a time.
  std::size_t n_isotropic = 0;
  for (std::size_t i = i0; i < i1; ++i) n_isotropic += isotropic(i);
  if (i1 - i0 != kLanes || (n_isotropic != 0 && n_isotropic != kLanes)) {
    for (std::size_t i = i0; i < i1; ++i) one_body(i);
    return;
  }
  engine::RotorBatch<kLanes> rotors;
  for (std::size_t l = 0; l < kLanes; ++l)
    engine::load_rotor(rotors, static_cast<int>(l), bodies_.inv_inertia[i0 + l], bodies_.angular_momentum_body[i0 + l],
                       bodies_.orientation[i0 + l]);
  if (n_isotropic == kLanes)
    engine::free_rotation_isotropic(dt, rotors);
  else
    engine::free_rotation(dt, rotors);
  for (std::size_t l = 0; l < kLanes; ++l)
    engine::store_rotor(rotors, static_cast<int>(l), bodies_.angular_momentum_body[i0 + l], bodies_.orientation[i0 + l]);
}

void Simulation::advance_bodies(double dt) {
  const std::size_t n = bodies_.size();
  const bool move = dt > 0;
  // Each body's largest sphere displacement since the neighbour build comes with the new
  // positions, while they are in registers (update_motion_bounds uses it; a rebuild resets it).
  const bool track = ref_sphere_pos_.size() == spheres_.size();
  // Each sphere's exact displacement since the build takes the sphere positions of the build,
  // 24 bytes a sphere (2 % of a dense step, 4 % at 16 000 clumps), so it is computed every
  // kExactMovedEvery steps (and after a rebuild or a restore). In between, a body's bound grows
  // by how far its spheres can have gone this step, |v| dt + |R - R_old| r (from the body alone).
  // A looser bound only sends more pairs to the exact test, and the rebuild's test asks for the
  // exact figures when the bound says rebuild (update_motion_bounds): the same contacts and the
  // same rebuilds, so the same bits.
  const bool exact = !move || !track || need_rebuild_ || body_moved_.size() != n || body_rotation_.size() != n ||
                     steps_since_exact_moved_ + 1 >= kExactMovedEvery;
  steps_since_exact_moved_ = exact ? 0 : steps_since_exact_moved_ + 1;
  body_moved_.resize(n);
  body_rotation_.resize(n);
  // The angular velocities for the force passes too, while the rotation is in registers
  // (a pass of its own re-read the matrices and momenta of every body).
  omega_.resize(n);
  spin_axis_.resize(n);
  const bool with_ellipsoids = has_ellipsoids();
  ellipsoid_matrices_.resize(with_ellipsoids ? n : 0);
  auto place_spheres = [&](std::size_t i) {
    // The arrays in locals: Eigen's stores may alias anything, so members would be re-read
    // from the object after every store (three loads a sphere; the step ran 6 % slower).
    const Vec3* offset = spheres_.offset.data();
    Vec3* position = spheres_.position.data();
    const Vec3* ref = track ? ref_sphere_pos_.data() : nullptr;
    const Mat3 r = bodies_.orientation[i].toRotationMatrix();
    if (!exact) {
      // The Frobenius norm of R - R_old bounds its spectral norm (how far it moves a unit
      // offset); the reach bounds every sphere's offset. Close to the exact figure for a body
      // moving straight (a falling one), so the exact one is seldom asked for early.
      const double turn = (r - body_rotation_[i]).norm();
      const double reach = templates_[bodies_.template_index[i]].bounding_radius;
      body_moved_[i] += dt * bodies_.velocity[i].norm() * (1 + 1e-12) + turn * reach + kMovedRoundOff;
    }
    body_rotation_[i] = r;
    if (with_ellipsoids && is_ellipsoid(i)) {
      // Through Ellipsoid's own functions: the same bits as the queries' own.
      const Ellipsoid e = world_ellipsoid(i, r);
      ellipsoid_matrices_[i] = {e.covariance(), e.shape_matrix(), e};
    }
    const Vec3 omega = r * bodies_.inv_inertia[i].cwiseProduct(bodies_.angular_momentum_body[i]);
    omega_[i] = omega;
    const Vec3 x = bodies_.position[i];
    double d2 = 0;
    const int k0 = bodies_.first_sphere[i], k1 = bodies_.first_sphere[i + 1];
    if (!exact) {
      for (int k = k0; k < k1; ++k) position[k] = x + r * offset[k];
      return;
    }
    for (int k = k0; k < k1; ++k) {
      const Vec3 p = x + r * offset[k];
      position[k] = p;
      if (ref) d2 = std::max(d2, (p - ref[k]).squaredNorm());
    }
    body_moved_[i] = d2;  // the root below
  };
  // The three steps of a body one after the other, a batch of the drift's eight bodies at a time,
  // in one region: each body's data is read once, and a step has two forks and joins fewer.
  // The roots in a loop of their own: in the one above each body's waited for its chain (rotation,
  // angular velocity, root, division) with the next body's spheres still to come. Both loops in
  // one region and the same ranges, so a thread takes the roots of its own bodies and needs
  // no barrier between them.
  // The largest displacement too (update_motion_bounds' test), each thread over its own bodies:
  // a serial pass over the array after the region was ~2 % of a two-thread step (the master
  // read the other thread's half).
  constexpr std::size_t kLanes = engine::kRotorLanes;
  const std::size_t n_batches = (n + kLanes - 1) / kLanes;
  team_max_moved_.assign(static_cast<std::size_t>(std::max(1, omp_get_max_threads())), 0.0);
  // The ranges of batches (this pass's and, in bodies, the second half kick's) follow the
  // threads' speeds in this pass.
  body_split_.prepare(omp_get_max_threads());
  // Shared whenever the force pass is: each thread then reads in that pass the sphere positions it
  // wrote here, in its own core's cache (written by the master alone, 1000 clumps ran no faster on
  // two threads than on one, the second thread's groups each waiting for lines from the other core).
  const std::size_t min_batches = forces_in_parallel(true) ? 2 : kParallelMin / kLanes;
  split_ranges(body_split_, n_batches, min_batches, [&](std::size_t b0, std::size_t b1, int me, int team) {
    const double clock = omp_get_wtime();
    const std::size_t i0 = b0 * kLanes, i1 = std::min(n, b1 * kLanes);
    // A few batches at a time: a step that reads what the one before has just stored (the
    // momenta, the orientations) waits for those stores when it comes right after them.
    constexpr std::size_t kChunk = 8;
    for (std::size_t c0 = b0; c0 < b1; c0 += kChunk) {
      const std::size_t c1 = std::min(b1, c0 + kChunk);
      const std::size_t j0 = c0 * kLanes, j1 = std::min(n, c1 * kLanes);
      if (move) {
        for (std::size_t i = j0; i < j1; ++i) kick_body(i, 0.5 * dt, false);  // the bodies may have been changed
        for (std::size_t batch = c0; batch < c1; ++batch) drift_batch(batch, dt);
      }
      for (std::size_t i = j0; i < j1; ++i) place_spheres(i);
    }
    double max_moved = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      spin_axis_[i] = contact::spin_axis(omega_[i]);
      if (exact) body_moved_[i] = std::sqrt(body_moved_[i]);
      max_moved = std::max(max_moved, body_moved_[i]);
    }
    body_split_.record(me, team, omp_get_wtime() - clock, static_cast<int>(b1 - b0));
    team_max_moved_[static_cast<std::size_t>(me)] = max_moved;
  });
  body_split_.rebalance();
  max_body_moved_ = *std::max_element(team_max_moved_.begin(), team_max_moved_.end());
}

void Simulation::update_walls() {
  for (auto& w : walls_) w.pose = w.pose_at(time_);
}

void Simulation::step() {
  if (!prepared_) prepare();
  const double dt = dt_info_.dt;
  time_ += dt;
  ++step_;
  update_walls();
  advance_bodies(dt);  // half kick, drift, sphere positions
  if (need_rebuild_ || update_motion_bounds()) rebuild_neighbours();
  compute_forces(true);  // each body's force and torque, then the second half kick
}

void Simulation::run_until(double t_end) {
  if (!prepared_) prepare();
  // Stop at the step nearest to t_end (never one step beyond because of round-off).
  while (time_ + 0.5 * dt_info_.dt < t_end) step();
}

// ---------------------------------------------------------------------------------------
// Neighbour search: cell list over spheres with a Verlet skin.

bool Simulation::update_motion_bounds() {
  const std::size_t ns = spheres_.size(), nb = bodies_.size();
  if (ref_sphere_pos_.size() != ns || body_moved_.size() != nb) return true;
  double max_sphere = max_body_moved_;  // this step's, from advance_bodies
  // Walls: how far any point of a moving group may have travelled since the rebuild.
  double max_wall = 0;
  wall_moved_.assign(walls_.size(), 0.0);
  for (std::size_t g = 0; g < walls_.size(); ++g) {
    const auto& w = walls_[g];
    if (w.motion.stationary()) continue;
    const Pose& p0 = ref_wall_pose_[g];
    double reach = 0;
    for (const auto& s : w.shapes) {
      const Aabb b = s->bounds();
      reach = std::max(reach, std::max(b.lo.cwiseAbs().maxCoeff(), b.hi.cwiseAbs().maxCoeff()) * std::sqrt(3.0));
    }
    const double angle = w.pose.rotation.angularDistance(p0.rotation);
    wall_moved_[g] = (w.pose.translation - p0.translation).norm() + angle * std::min(reach, 1e6);
    max_wall = std::max(max_wall, wall_moved_[g]);
  }
  // True when spheres that have moved m use the skin up (monotone in m, also in round-off).
  auto used_up = [&](double m) { return m > 0.5 * skin_ || m + max_wall > skin_; };
  const bool exact_this_step = steps_since_exact_moved_ == 0;  // advance_bodies' figures are exact
  if (!used_up(max_sphere) || exact_this_step) return used_up(max_sphere);
  // The bounds say rebuild: the exact displacements decide, as every step did before the bounds.
  // Only the bodies whose bound uses the skin up need theirs: the others' exact figures do not.
  max_sphere = 0;
  for (std::size_t i = 0; i < nb; ++i) {
    if (used_up(body_moved_[i])) {
      double d2 = 0;
      for (int k = bodies_.first_sphere[i]; k < bodies_.first_sphere[i + 1]; ++k)
        d2 = std::max(d2, (spheres_.position[k] - ref_sphere_pos_[k]).squaredNorm());
      body_moved_[i] = std::sqrt(d2);
    }
    max_sphere = std::max(max_sphere, body_moved_[i]);
  }
  max_body_moved_ = max_sphere;
  return used_up(max_sphere);
}

void Simulation::spatial_sort() {
  const std::size_t n = bodies_.size();
  if (n < 2) return;
  Aabb box;
  for (const auto& x : bodies_.position) box.extend(x);
  double rmax = 0;
  for (const auto& t : templates_) rmax = std::max(rmax, t.bounding_radius);
  const double h = 2 * rmax + skin_;
  // The longest side of the bodies' box varies slowest, the shortest fastest: a body's
  // neighbours then lie within (cells across the two shorter sides) slots of it, the smallest
  // window of the three orders, and so does the boundary between two threads' ranges (the
  // bodies whose groups straddle it are summed from the other thread's records).
  std::array<int, 3> axis{0, 1, 2};  // slowest first
  const Vec3 extent = box.hi - box.lo;
  std::stable_sort(axis.begin(), axis.end(), [&](int p, int q) { return extent[p] > extent[q]; });
  auto cell_of = [&](const Vec3& x) {
    const Vec3 c = ((x - box.lo) / h).array().floor();
    return (static_cast<std::uint64_t>(c[axis[0]]) << 42) | (static_cast<std::uint64_t>(c[axis[1]]) << 21) |
           static_cast<std::uint64_t>(c[axis[2]]);
  };
  std::vector<std::uint64_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) cell[i] = cell_of(bodies_.position[i]);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cell[a] < cell[b]; });
  bool identity = true;
  for (std::size_t i = 0; i < n && identity; ++i) identity = order[i] == static_cast<int>(i);
  if (identity) return;
  std::vector<int> new_slot(n);
  for (std::size_t i = 0; i < n; ++i) new_slot[order[i]] = static_cast<int>(i);

  std::vector<int> new_sphere(spheres_.size());
  gather_bodies(order, new_sphere);
  // Re-key the contacts to the new slots so their history carries over (a body's local sphere
  // indices stay).
  for (auto& c : pcontacts_) {
    int a = new_slot[body_a_of(c.key)], bb = new_slot[body_b_of(c.key)];
    int la = local_a_of(c.key), lb = local_b_of(c.key);
    if (a > bb) {
      std::swap(a, bb);
      std::swap(la, lb);
      c.history.tangential = -c.history.tangential;  // the normal flips with the order
      c.history.rolling = -c.history.rolling;
      c.force = -c.force;
    }
    c.key = pair_key(a, bb, la, lb);
  }
  std::sort(pcontacts_.begin(), pcontacts_.end(), [](const auto& x, const auto& y) { return x.key < y.key; });
  contact_report_current_ = false;
  cand_key_.clear();  // rebuilt right after the sort (ellipsoid warm starts restart cold)
  cand_.clear();
  for (auto& c : wcontacts_) {
    c.body = new_slot[c.body];
    c.sphere = new_sphere[c.sphere];
  }
  std::sort(wcontacts_.begin(), wcontacts_.end(), wall_less);
}

void Simulation::rebuild_neighbours() {
  if (settings_.sort_interval > 0 && rebuilds_ % settings_.sort_interval == 0) {
    spatial_sort();
    advance_bodies(0);  // the sphere positions in the new order
  }
  ++rebuilds_;
  need_rebuild_ = false;
  const std::size_t ns = spheres_.size();
  const std::size_t nb = bodies_.size();

  // --- particle-particle candidates: spheres within r_a + r_b + skin -----------------
  std::vector<std::uint64_t> new_key;
  std::vector<CandidatePair> new_cand;
  if (ns > 0) {
    for (std::size_t k = 0; k < ns; ++k)
      if (!spheres_.position[k].allFinite())
        throw NonFiniteStateError(fmt::format("the simulation blew up at step {} (t = {:.6g} s): body {} has a non-finite "
                                "position; the time step ({:.3g} s) is probably too large for the stiffest contact",
                                step_, time_, bodies_.id[spheres_.body[k]], dt_info_.dt));
    // Bodies first: a cell list of the bodies' centres, and only the body pairs whose bounding
    // spheres are within reach compare their spheres, all of both bodies' (each body's spheres
    // lie together in the arrays). A cell list of the spheres compared ~50 pairs per candidate
    // found: the neighbour build cost ~80 ms for 52 000 spheres.
    std::vector<double> body_reach(nb);
    double rmax = 0;
    Aabb box;
    for (std::size_t i = 0; i < nb; ++i) {
      body_reach[i] = templates_[bodies_.template_index[i]].bounding_radius;
      rmax = std::max(rmax, body_reach[i]);
      box.extend(bodies_.position[i]);
    }
    double h = 2 * rmax + skin_;
    Vec3 extent = box.hi - box.lo;
    // Keep the grid at most ~2 cells per body (a lone particle far away must not blow it up).
    auto cells_for = [&](double hh) {
      return (std::floor(extent.x() / hh) + 1) * (std::floor(extent.y() / hh) + 1) * (std::floor(extent.z() / hh) + 1);
    };
    while (cells_for(h) > 2.0 * static_cast<double>(nb) + 64) h *= 1.26;
    const int nx = static_cast<int>(extent.x() / h) + 1, ny = static_cast<int>(extent.y() / h) + 1,
              nz = static_cast<int>(extent.z() / h) + 1;
    const std::size_t ncell = static_cast<std::size_t>(nx) * ny * nz;
    std::vector<int> cell_of(nb), cell_start(ncell + 1, 0), cell_items(nb);
    auto index3 = [&](const Vec3& p, int& ix, int& iy, int& iz) {
      ix = std::min(nx - 1, static_cast<int>((p.x() - box.lo.x()) / h));
      iy = std::min(ny - 1, static_cast<int>((p.y() - box.lo.y()) / h));
      iz = std::min(nz - 1, static_cast<int>((p.z() - box.lo.z()) / h));
    };
    for (std::size_t i = 0; i < nb; ++i) {
      int ix, iy, iz;
      index3(bodies_.position[i], ix, iy, iz);
      cell_of[i] = (iz * ny + iy) * nx + ix;
      ++cell_start[cell_of[i] + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
    {
      std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
      for (std::size_t i = 0; i < nb; ++i) cell_items[fill[cell_of[i]]++] = static_cast<int>(i);
    }
    // Per body: the candidate sphere pairs with bodies of higher slot, pairs in key order and
    // each pair's candidates by gap (candidate_order), a run in the list of the thread that
    // searched the body.
    struct Run {
      std::size_t begin = 0, count = 0;
      int thread = 0;
    };
    std::vector<Run> runs(nb);
    const std::size_t n_lists = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
    // One per thread of this build: a list left by a run on more threads is given back.
    build_lists_.resize(n_lists);
    maybe_parallel(nb >= kParallelMin / 8, [&] {
      const int me = omp_get_thread_num();
      std::vector<Candidate>& found = build_lists_[static_cast<std::size_t>(me)];
      found.clear();  // keeps its room
#pragma omp for schedule(dynamic, 32)
      for (std::size_t i = 0; i < nb; ++i) {
        const std::size_t run_begin = found.size();
        const Vec3& xi = bodies_.position[i];
        int ix, iy, iz;
        index3(xi, ix, iy, iz);
        for (int dz = -1; dz <= 1; ++dz) {
          const int cz = iz + dz;
          if (cz < 0 || cz >= nz) continue;
          for (int dy = -1; dy <= 1; ++dy) {
            const int cy = iy + dy;
            if (cy < 0 || cy >= ny) continue;
            for (int dx = -1; dx <= 1; ++dx) {
              const int cx = ix + dx;
              if (cx < 0 || cx >= nx) continue;
              const int c = (cz * ny + cy) * nx + cx;
              for (int q = cell_start[c]; q < cell_start[c + 1]; ++q) {
                const int j = cell_items[q];
                if (j <= static_cast<int>(i)) continue;  // counted from j's side
                const Vec3& xj = bodies_.position[j];
                const double body_reach_ij = body_reach[i] + body_reach[j] + skin_ + kGapRoundOff;
                if ((xj - xi).squaredNorm() >= body_reach_ij * body_reach_ij) continue;
                for (int ka = bodies_.first_sphere[i]; ka < bodies_.first_sphere[i + 1]; ++ka) {
                  const Vec3& pa = spheres_.position[ka];
                  const double ra = spheres_.radius[ka];
                  // A sphere out of reach of body j's bounding sphere is out of reach of all of
                  // j's spheres (most of a clump's, for a neighbour on one side of it).
                  const double sphere_reach = ra + body_reach[j] + skin_ + kGapRoundOff;
                  if ((xj - pa).squaredNorm() >= sphere_reach * sphere_reach) continue;
                  for (int kb = bodies_.first_sphere[j]; kb < bodies_.first_sphere[j + 1]; ++kb) {
                    const double reach = ra + spheres_.radius[kb] + skin_;
                    const double d2 = (spheres_.position[kb] - pa).squaredNorm();
                    if (d2 >= reach * reach) continue;
                    found.push_back({pair_key(static_cast<int>(i), j, ka - bodies_.first_sphere[i],
                                              kb - bodies_.first_sphere[j]),
                                     ka, kb, std::sqrt(d2) - (reach - skin_)});
                  }
                }
              }
            }
          }
        }
        std::sort(found.begin() + static_cast<std::ptrdiff_t>(run_begin), found.end(), candidate_order);
        runs[i] = {run_begin, found.size() - run_begin, me};
      }
    });
    // Joined in body order, each thread copying a range of bodies' runs, into the last build's
    // arrays when nothing needs them (no ellipsoid warm starts to carry over): fresh arrays cost
    // a page fault per 4 KB, and this join took ~20 ms a rebuild (as long as the search on two
    // threads), ~7 ms with both.
    std::vector<std::size_t> body_offset(nb + 1, 0);
    for (std::size_t i = 0; i < nb; ++i) body_offset[i + 1] = body_offset[i] + runs[i].count;
    if (!has_ellipsoids()) {
      new_key.swap(cand_key_);
      new_cand.swap(cand_);
      new_key.clear();  // resized below without copying the old contents
      new_cand.clear();
    }
    const std::size_t n_cand = body_offset[nb];
    reserve_with_room(new_key, n_cand);
    reserve_with_room(new_cand, n_cand);
    new_key.resize(n_cand);
    new_cand.resize(n_cand);
    parallel_for(nb, kParallelMin / 8, [&](std::size_t i) {
      const Candidate* run = build_lists_[static_cast<std::size_t>(runs[i].thread)].data() + runs[i].begin;
      for (std::size_t q = 0, at = body_offset[i]; q < runs[i].count; ++q, ++at) {
        new_key[at] = run[q].key;
        new_cand[at] = {run[q].sphere_a, run[q].sphere_b, run[q].gap};
      }
    });
  }
  // Ellipsoid warm starts carry over by a merge of the two lists' body pairs (both in key
  // order; no hash map), then a look through the old pair's few candidates (in gap order). The
  // history lives in the active list, keyed the same way. Without ellipsoids there are none
  // (index_contacts() below empties the array).
  if (has_ellipsoids()) {
    std::vector<detail::EllipsoidWarmStart> new_warm(new_key.size());
    std::size_t o = 0;
    for (std::size_t c = 0; c < new_key.size(); ++c) {
      const std::uint64_t pair = new_key[c] >> 16;
      while (o < cand_key_.size() && (cand_key_[o] >> 16) < pair) ++o;
      for (std::size_t q = o; q < cand_key_.size() && (cand_key_[q] >> 16) == pair; ++q)
        if (cand_key_[q] == new_key[c]) {
          if (q < cand_warm_.size()) new_warm[c] = cand_warm_[q];  // none kept before the first ellipsoid
          break;
        }
    }
    cand_warm_ = std::move(new_warm);
  }
  cand_key_ = std::move(new_key);
  cand_ = std::move(new_cand);
  index_contacts();

  // --- particle-wall candidates: (sphere, group, shape) within skin -------------------
  // A body whose bounding sphere is outside a shape's inflated bounds cannot reach it; the
  // rest ask the shape. Threads take contiguous runs of bodies, joined in order.
  {
    std::vector<std::vector<Aabb>> bounds(walls_.size());
    for (std::size_t g = 0; g < walls_.size(); ++g)
      for (const auto& shape : walls_[g].shapes) {
        Aabb bx = shape->bounds();
        bx.inflate(skin_);
        bounds[g].push_back(bx);
      }
    const int nthreads = nb >= kParallelMin / 4 ? std::max(1, omp_get_max_threads()) : 1;
    std::vector<std::vector<std::array<int, 3>>> chunks(nthreads);
    std::vector<std::vector<double>> gap_chunks(nthreads);
    int used_chunks = 1;
    maybe_parallel(nthreads > 1, [&] {
      const int t = omp_get_thread_num(), nt = omp_get_num_threads();
      std::vector<WallContact> tmp;
      // Local lists, moved in at the end: the chunks' headers share a cache line (see
      // compute_forces).
      std::vector<std::array<int, 3>> out;
      std::vector<double> out_gap;
      const std::size_t i0 = share_begin(nb, t, nt), i1 = share_begin(nb, t + 1, nt);
      for (std::size_t i = i0; i < i1; ++i) {
        const double r_body = templates_[bodies_.template_index[i]].bounding_radius;
        for (std::size_t g = 0; g < walls_.size(); ++g) {
          const auto& w = walls_[g];
          const Vec3 body_local = w.pose.to_local(bodies_.position[i]);
          for (std::size_t s = 0; s < w.shapes.size(); ++s) {
            Aabb bx = bounds[g][s];
            bx.inflate(r_body);
            if (!(bx.lo.array() <= body_local.array()).all() || !(body_local.array() <= bx.hi.array()).all()) continue;
            for (int k = bodies_.first_sphere[i]; k < bodies_.first_sphere[i + 1]; ++k) {
              tmp.clear();
              query_wall(i, k, w, *w.shapes[s], skin_, tmp);
              if (tmp.empty()) continue;
              out.push_back({k, static_cast<int>(g), static_cast<int>(s)});
              // An ellipsoid turning inside its bounding sphere moves its surface without moving
              // the sphere, so its wall candidates are always looked at.
              double gap = -std::numeric_limits<double>::infinity();
              if (!is_ellipsoid(i)) {
                gap = std::numeric_limits<double>::infinity();
                for (const WallContact& wc : tmp) gap = std::min(gap, -wc.overlap);
              }
              out_gap.push_back(gap);
            }
          }
        }
      }
      chunks[t] = std::move(out);
      gap_chunks[t] = std::move(out_gap);
      if (t == 0) used_chunks = nt;
    });
    wall_candidates_.clear();
    wall_cand_gap_.clear();
    for (int t = 0; t < used_chunks; ++t) {
      wall_candidates_.insert(wall_candidates_.end(), chunks[t].begin(), chunks[t].end());
      wall_cand_gap_.insert(wall_cand_gap_.end(), gap_chunks[t].begin(), gap_chunks[t].end());
    }
  }
  ref_sphere_pos_ = spheres_.position;
  body_moved_.assign(nb, 0.0);
  max_body_moved_ = 0;
  wall_moved_.assign(walls_.size(), 0.0);
  ref_wall_pose_.resize(walls_.size());
  for (std::size_t g = 0; g < walls_.size(); ++g) ref_wall_pose_[g] = walls_[g].pose;
}

// The force pass needs each body pair's candidates in gap order (candidate_order), and the wall
// pass the wall contacts in wall_less order; the neighbour build and the force passes keep both.
// A state restored from a checkpoint of a version that kept other orders is put in them here.
void Simulation::put_restored_lists_in_order() {
  if (!std::is_sorted(wcontacts_.begin(), wcontacts_.end(), wall_less))
    std::sort(wcontacts_.begin(), wcontacts_.end(), wall_less);
  // The wall pass walks its candidates in the order of the contacts they give (wall_less: body,
  // group, shape, sphere), the order they are built in, and splits them between the threads
  // by body (wall_candidate_begin).
  auto wall_candidate_less = [&](std::size_t x, std::size_t y) {
    const auto& cx = wall_candidates_[x];
    const auto& cy = wall_candidates_[y];
    const int bx = spheres_.body[cx[0]], by = spheres_.body[cy[0]];
    return std::tie(bx, cx[1], cx[2], cx[0]) < std::tie(by, cy[1], cy[2], cy[0]);
  };
  bool wall_in_order = true;
  for (std::size_t q = 1; q < wall_candidates_.size() && wall_in_order; ++q)
    wall_in_order = !wall_candidate_less(q, q - 1);
  if (!wall_in_order) {
    std::vector<std::size_t> order(wall_candidates_.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), wall_candidate_less);
    std::vector<std::array<int, 3>> candidates(order.size());
    std::vector<double> gaps(order.size());
    for (std::size_t q = 0; q < order.size(); ++q) {
      candidates[q] = wall_candidates_[order[q]];
      gaps[q] = wall_cand_gap_[order[q]];
    }
    wall_candidates_ = std::move(candidates);
    wall_cand_gap_ = std::move(gaps);
  }
  std::vector<std::pair<Candidate, detail::EllipsoidWarmStart>> pair_cands;  // with the warm start
  for (std::size_t c0 = 0, c1 = 0; c0 < cand_key_.size(); c0 = c1) {
    c1 = c0 + 1;
    while (c1 < cand_key_.size() && (cand_key_[c1] >> 16) == (cand_key_[c0] >> 16)) ++c1;
    pair_cands.clear();
    for (std::size_t c = c0; c < c1; ++c)
      pair_cands.push_back({{cand_key_[c], cand_[c].sphere_a, cand_[c].sphere_b, cand_[c].gap},
                            cand_warm_.empty() ? detail::EllipsoidWarmStart{} : cand_warm_[c]});
    std::sort(pair_cands.begin(), pair_cands.end(),
              [](const auto& x, const auto& y) { return candidate_order(x.first, y.first); });
    for (std::size_t c = c0; c < c1; ++c) {
      const Candidate& cd = pair_cands[c - c0].first;
      cand_key_[c] = cd.key;
      cand_[c] = {cd.sphere_a, cd.sphere_b, cd.gap};
      if (!cand_warm_.empty()) cand_warm_[c] = pair_cands[c - c0].second;
    }
  }
}

void Simulation::index_contacts() {
  const std::size_t nc = cand_key_.size(), nb = bodies_.size();
  // Ellipsoid warm starts only where ellipsoids can meet (32 bytes a candidate otherwise unused).
  if (!has_ellipsoids())
    std::vector<detail::EllipsoidWarmStart>().swap(cand_warm_);
  else if (cand_warm_.size() != nc)
    cand_warm_.assign(nc, detail::EllipsoidWarmStart{});
  // Without known gaps every candidate is looked at.
  if (cand_.size() != nc) throw std::logic_error("candidate arrays out of step");
  if (wall_cand_gap_.size() != wall_candidates_.size())
    wall_cand_gap_.assign(wall_candidates_.size(), -std::numeric_limits<double>::infinity());
  if (nc > (std::size_t{1} << 31) - 1) throw Error("neighbour build: more than 2^31 - 1 candidate pairs");
  pair_group_start_.clear();
  for (std::size_t c = 0; c < nc; ++c)
    if (c == 0 || (cand_key_[c] >> 16) != (cand_key_[c - 1] >> 16)) pair_group_start_.push_back(static_cast<int>(c));
  pair_group_start_.push_back(static_cast<int>(nc));
  const std::size_t ng = pair_group_start_.size() - 1;
  static_assert(sizeof(PairGroup) == 32, "two group records a cache line");
  groups_.resize(ng);
  group_pair_params_.resize(ng);
  const int nm = materials_.size();
  auto assign_with_room = [](auto& v, std::size_t n, const auto& value) {
    v.clear();
    reserve_with_room(v, n);
    v.assign(n, value);
  };
  assign_with_room(group_active_start_, ng + 1, 0);
  body_group_start_.assign(nb + 1, 0);
  // Active contacts belong to the group of their body pair (both lists are sorted by key);
  // an active contact without a candidate cannot happen (touching implies within reach), and
  // would simply end at the next step.
  std::size_t o = 0;
  for (std::size_t g = 0; g < ng; ++g) {
    const std::uint64_t pair = cand_key_[pair_group_start_[g]] >> 16;
    const int a = body_a_of(cand_key_[pair_group_start_[g]]), b = body_b_of(cand_key_[pair_group_start_[g]]);
    const BodyTemplate& ta = templates_[bodies_.template_index[a]];
    const BodyTemplate& tb = templates_[bodies_.template_index[b]];
    const double reach = ta.bounding_radius + tb.bounding_radius;
    const int c0 = pair_group_start_[g];  // the group is in gap order
    PairGroup& pg = groups_[g];
    pg.body_a = a;
    pg.body_b = b;
    const int c_end = pair_group_start_[g + 1];
    const int c_second = c0 + 1 < c_end ? c0 + 1 : c0;
    const int first_a = bodies_.first_sphere[a], first_b = bodies_.first_sphere[b];
    pg.local_a = static_cast<std::uint8_t>(cand_[c0].sphere_a - first_a);
    pg.local_b = static_cast<std::uint8_t>(cand_[c0].sphere_b - first_b);
    pg.local_a2 = static_cast<std::uint8_t>(cand_[c_second].sphere_a - first_a);
    pg.local_b2 = static_cast<std::uint8_t>(cand_[c_second].sphere_b - first_b);
    constexpr float kNone = std::numeric_limits<float>::infinity();
    pg.gap = float_at_most(cand_[c0].gap);
    pg.next_gap = c0 + 1 < c_end ? float_at_most(cand_[c0 + 1].gap) : kNone;
    pg.next_gap2 = c0 + 2 < c_end ? float_at_most(cand_[c0 + 2].gap) : kNone;
    pg.reach2 = float_at_least(reach * reach);
    pg.first_candidate = static_cast<std::uint32_t>(c0);
    pg.spheres = ta.kind != ShapeKind::Ellipsoid && tb.kind != ShapeKind::Ellipsoid;
    // Read in order by the law pass, where the bodies' templates were one more scattered load
    // each (+2.3 % of a one-thread step).
    group_pair_params_[g] = ta.material * nm + tb.material;
    while (o < pcontacts_.size() && (pcontacts_[o].key >> 16) < pair) ++o;
    group_active_start_[g] = static_cast<int>(o);
    while (o < pcontacts_.size() && (pcontacts_[o].key >> 16) == pair) ++o;
    ++body_group_start_[a + 1];
    ++body_group_start_[b + 1];
  }
  group_active_start_[ng] = static_cast<int>(o);
  for (std::size_t i = 0; i < nb; ++i) body_group_start_[i + 1] += body_group_start_[i];
  assign_with_room(body_group_list_, 2 * ng, 0);
  std::vector<int> fill(body_group_start_.begin(), body_group_start_.end() - 1);
  for (std::size_t g = 0; g < ng; ++g) {
    body_group_list_[fill[groups_[g].body_a]++] = static_cast<int>(2 * g);
    body_group_list_[fill[groups_[g].body_b]++] = static_cast<int>(2 * g + 1);
  }
  body_group_span_.resize(nb);
  for (std::size_t i = 0; i < nb; ++i) {
    const int q0 = body_group_start_[i], q1 = body_group_start_[i + 1];
    body_group_span_[i] = q1 > q0 ? GroupSpan{body_group_list_[q0] >> 1, body_group_list_[q1 - 1] >> 1} : GroupSpan{};
  }
  group_reach_b_.resize(ng);
  for (std::size_t g = 0, reach_b = 0; g < ng; ++g)
    group_reach_b_[g] = static_cast<int>(reach_b = std::max<std::size_t>(reach_b, groups_[g].body_b));
}

// ---------------------------------------------------------------------------------------
// Forces.

namespace {

// Damping rescale for simultaneous sub-contacts: sqrt(sum S) / sum sqrt(S), so that the
// group's damping equals that of one contact with the group's total stiffness.
double restitution_scale(double sum_s, double sum_sqrt_s) {
  return sum_sqrt_s > 0 ? std::sqrt(sum_s) / sum_sqrt_s : 1.0;
}

// One wall sub-contact as the wall pass gathers it (the particle pass fills lanes directly).
struct SubContact {
  double overlap, r_eff, m_eff;
  Vec3 normal, dv, point, arm_a;  // dv: the body's velocity minus the wall's at the point
};

template <class LawT, class Rolling>
struct ForceKernel {
  using Law = LawT;
  using Lanes = contact::ContactLanes;
  static constexpr int kLanes = Lanes::kLanes;
  static constexpr bool needs_spin_axes = Rolling::needs_spin_axes;
  static constexpr bool needs_rolling_inertia = Rolling::needs_rolling_inertia;
  static constexpr bool rolling_has_history = Rolling::has_history;

  // Every lane of the block, padding lanes too: then each contact goes through the same vector
  // instructions wherever it sits in a block (no scalar remainder loop, whose round-off could
  // differ), so the result does not depend on how the threads' ranges cut the list.
  // `ivdep`, not `omp simd`: the latter makes each lane's small structs arrays that GCC then
  // does not vectorise.
  // Each lane's material pair from `pairs` (lane.pair): a block mixes pairs freely (a seed touching
  // the steel deck and the glass side walls), read by vector gathers.
  static void evaluate_lanes(const PairParameters* pairs, Lanes& c, bool attractive, double dt) {
#pragma GCC ivdep
    for (int l = 0; l < kLanes; ++l) {
      const PairParameters& pp = pairs[c.pair[l]];
      const contact::LaneContact k = contact::contact_geometry(c, l);
      const contact::LaneForce f = Law::evaluate(pp, k, c, l, attractive, dt);
      const contact::LaneTorques r = Rolling::evaluate(pp, k, c, l, f.fn, f.normal_stiffness, dt);
      Lanes::put(c.force, l, f.force);
      Lanes::put(c.torque_a, l, cross(k.arm_a, f.force) + r.on_a);
      Lanes::put(c.torque_b, l, cross(k.arm_b, -f.force) + r.on_b);
    }
  }

  // The damping rescales of a group of n simultaneous sub-contacts (MultiContact::Restitution;
  // 1 otherwise), from each one's r_eff and overlap.
  template <class Geometry>
  static std::pair<double, double> damping_scales(const PairParameters& pp, const ContactModelChoice& choice,
                                                  std::size_t n, Geometry&& r_eff_overlap) {
    if (choice.multi_contact != MultiContact::Restitution || n < 2) return {1.0, 1.0};
    double sum_n = 0, sum_sqrt_n = 0, sum_t = 0, sum_sqrt_t = 0;
    for (std::size_t q = 0; q < n; ++q) {
      const auto [r_eff, overlap] = r_eff_overlap(q);
      const contact::Stiffness s = Law::stiffness(pp, r_eff, overlap);
      sum_n += s.normal;
      sum_sqrt_n += std::sqrt(s.normal);
      sum_t += s.tangential;
      sum_sqrt_t += std::sqrt(s.tangential);
    }
    return {restitution_scale(sum_n, sum_sqrt_n), restitution_scale(sum_t, sum_sqrt_t)};
  }

  // The per-body inputs of lane l (the spin axes and rolling inertia only for a rolling law that
  // reads them).
  static void put_bodies(Lanes& c, int l, const Vec3& omega_a, const Vec3& omega_b, const Vec3& spin_axis_a,
                         const Vec3& spin_axis_b, double inertia_rolling) {
    if constexpr (needs_spin_axes) {
      Lanes::put(c.spin_axis_a, l, spin_axis_a);
      Lanes::put(c.spin_axis_b, l, spin_axis_b);
    }
    Lanes::put(c.omega_a, l, omega_a);
    Lanes::put(c.omega_b, l, omega_b);
    if constexpr (needs_rolling_inertia) c.rolling_inertia[l] = inertia_rolling;
  }

  // Lane l's contact, as the two passes have it (see ContactLanes for a sphere pair's raw form).
  static void put_contact(Lanes& c, int l, bool sphere_pair, double overlap, double r_eff, double m_eff,
                          double scale_n, double scale_t, const Vec3& normal, const Vec3& arm_a, const Vec3& arm_b,
                          const Vec3& dv) {
    c.sphere_pair[l] = sphere_pair ? 1.0 : 0.0;
    c.overlap[l] = overlap;
    c.r_eff[l] = r_eff;
    c.m_eff[l] = m_eff;
    c.scale_n[l] = scale_n;
    c.scale_t[l] = scale_t;
    Lanes::put(c.normal, l, normal);
    Lanes::put(c.arm_a, l, arm_a);
    Lanes::put(c.arm_b, l, arm_b);
    Lanes::put(c.dv, l, dv);
  }

  static void put_history(Lanes& c, int l, const ContactHistory& h) {
    Lanes::put(c.tangential, l, h.tangential);
    if constexpr (Rolling::has_history) Lanes::put(c.rolling, l, h.rolling);
  }
  static void take_history(const Lanes& c, int l, ContactHistory& h) {
    h.tangential = Lanes::vec(c.tangential, l);
    if constexpr (Rolling::has_history) h.rolling = Lanes::vec(c.rolling, l);
  }

  // A block being filled from a contact list in the list's order, evaluated when full and then
  // emptied by `drain(l, target, tag)` in the same order (the caller's sums keep their order).
  struct Batch {
    Batch(Lanes& lanes, const PairParameters* pair_table, bool attractive_normal_force, double time_step)
        : c(lanes), pairs(pair_table), attractive(attractive_normal_force), dt(time_step) {}
    Lanes& c;
    const PairParameters* pairs;
    bool attractive;
    double dt;
    int n = 0;
    int target[kLanes] = {}, tag[kLanes] = {};

    // Inline: the drain is the caller's inner loop (out of line, a change to the caller's code
    // made the whole particle pass 5 % slower).
    template <class Drain>
    __attribute__((always_inline)) void flush(Drain&& drain) {
      if (n == 0) return;
      // Padding lanes: a pair of this table (one left by another simulation might not be).
      for (int l = n; l < kLanes; ++l) c.pair[l] = c.pair[0];
      evaluate_lanes(pairs, c, attractive, dt);
      for (int l = 0; l < n; ++l) drain(l, target[l], tag[l]);
      n = 0;
    }
    // The lane to fill next, for a contact of material pair `pair` (its index in the table).
    template <class Drain>
    int lane(int pair, int target_of, int tag_of, Drain&& drain) {
      if (n == kLanes) flush(drain);
      c.pair[n] = pair;
      target[n] = target_of;
      tag[n] = tag_of;
      return n++;
    }
  };
};

template <class Fn>
void dispatch_laws(const ContactModelChoice& c, Fn&& fn) {
  auto with_rolling = [&](auto law) {
    using Law = decltype(law);
    switch (c.rolling) {
      case RollingLaw::None: fn(ForceKernel<Law, contact::NoRolling>{}); break;
      case RollingLaw::ConstantTorque: fn(ForceKernel<Law, contact::RollingConstantTorque>{}); break;
      case RollingLaw::Epsd: fn(ForceKernel<Law, contact::RollingEpsd>{}); break;
    }
  };
  if (c.normal == NormalLaw::HertzMindlin)
    with_rolling(contact::HertzMindlin{});
  else
    with_rolling(contact::LinearSpring{});
}

}  // namespace

// A flag kept by add_template: the rigs make a template per seed, and a scan of them at every
// step (the body pass asks) was 0.45 % of a full-scale screening run.
bool Simulation::has_ellipsoids() const { return any_ellipsoid_template_; }

bool Simulation::is_ellipsoid(std::size_t slot) const {
  return templates_[bodies_.template_index[slot]].kind == ShapeKind::Ellipsoid;
}

Ellipsoid Simulation::world_ellipsoid(std::size_t slot) const {
  return world_ellipsoid(slot, bodies_.orientation[slot].toRotationMatrix());
}

Ellipsoid Simulation::world_ellipsoid(std::size_t slot, const Mat3& rotation) const {
  Ellipsoid e;
  e.center = bodies_.position[slot];
  e.rotation = rotation;
  e.semi_axes = templates_[bodies_.template_index[slot]].semi_axes;
  return e;
}

// A wall group in the world frame (a fixed box, floor or mesh as given): its points need no
// transform. Rotating by the identity gives the same numbers, only at ~30 flops a vector, three
// times per wall query.
namespace {
bool is_identity(const Pose& p) {
  const Quat& q = p.rotation;
  return q.w() == 1.0 && q.x() == 0.0 && q.y() == 0.0 && q.z() == 0.0 && p.translation.x() == 0.0 &&
         p.translation.y() == 0.0 && p.translation.z() == 0.0;
}
}  // namespace

void Simulation::query_wall(std::size_t body, int sphere, const WallGroup& w, const WallShape& shape, double margin,
                            std::vector<WallContact>& out) const {
  if (is_ellipsoid(body)) {
    const Vec3 c_local = w.pose.to_local(bodies_.position[body]);
    // A wall group in the world frame takes the body pass's matrix (the same bits: the product
    // with the identity quaternion is exact); the neighbour build and the wall pass both come
    // after that pass.
    const Mat3 r_local = is_identity(w.pose) ? body_rotation_[body]
                                             : (w.pose.rotation.conjugate() * bodies_.orientation[body]).toRotationMatrix();
    shape.ellipsoid_contacts(c_local, r_local, templates_[bodies_.template_index[body]].semi_axes, margin, out);
  } else {
    const Vec3& p = spheres_.position[sphere];
    shape.sphere_contacts(is_identity(w.pose) ? p : w.pose.to_local(p), spheres_.radius[sphere], margin, out);
  }
}

// Overlap, normal (from b to a), contact point and Hertz radius of one candidate pair with an
// ellipsoid (src/geometry/ellipsoid*); false when not touching. `warm` is what the pair's last
// solve left (Perram-Wertheim's lambda, the common normal), updated; its normal is used only when
// the pair `touched_last_step`. Two sphere clumps take the closed form (sphere_pair_geometry; in the force
// pass, contact_geometry on the law's lanes).
bool Simulation::ellipsoid_contact_geometry(int body_a, int body_b, int sphere_a, int sphere_b, bool touched_last_step,
                                            bool in_force_pass, detail::EllipsoidWarmStart& warm, double& overlap,
                                            Vec3& normal, Vec3& point, double& r_eff) const {
  const bool ea = is_ellipsoid(body_a), eb = is_ellipsoid(body_b);
  EllipsoidContact k;
  if (ea && eb) {
    // Two ellipsoids' group has this one candidate, so the group's contact of the last step was
    // this pair's, and the normal kept is that step's.
    const Vec3 last_normal = touched_last_step ? warm.normal : Vec3::Zero();
    if (in_force_pass) {
      const EllipsoidMatrices &qa = ellipsoid_matrices_[body_a], &qb = ellipsoid_matrices_[body_b];
      k = detail::ellipsoid_pair_contact(qa.world, qa.covariance, qa.shape, qb.world, qb.covariance, qb.shape, 0.0,
                                         warm.lambda, last_normal);
    } else {
      k = ellipsoid_ellipsoid_contact(world_ellipsoid(body_a), world_ellipsoid(body_b), 0.0, warm.lambda, last_normal);
    }
    warm.lambda = k.warm_start;
    warm.normal = k.normal;  // zero when the pair was rejected before the common normal
  } else {
    const int body = ea ? body_a : body_b, sphere = ea ? sphere_b : sphere_a;
    k = ellipsoid_sphere_contact(in_force_pass ? ellipsoid_matrices_[body].world : world_ellipsoid(body),
                                 spheres_.position[sphere], spheres_.radius[sphere]);
    if (!ea) k.normal = -k.normal;  // the query's A is our b
  }
  if (!k.touching || !(k.overlap > 0)) return false;
  overlap = k.overlap;
  normal = k.normal;
  point = k.point;
  r_eff = k.radius;
  return true;
}

// How many groups (geometry pass) or contacts (law pass) ahead the force pass asks for the
// scattered records it will need.
constexpr int kPrefetchAhead = 16;

// Asks for every cache line of the records [from, to] (both included).
template <class T>
[[gnu::always_inline]] inline void prefetch_records(const T* from, const T* to) {
  const auto first = reinterpret_cast<std::uintptr_t>(from) & ~std::uintptr_t{63};
  const auto last = reinterpret_cast<std::uintptr_t>(to + 1);
  for (std::uintptr_t p = first; p < last; p += 64) __builtin_prefetch(reinterpret_cast<const void*>(p));
}

// a x b written out: in the large force-pass functions GCC stopped inlining Eigen's cross
// (a call per sub-contact, ~5 % of a dense step).
[[gnu::always_inline]] inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return Vec3(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
}

// Where a touching sub-contact found by the geometry pass belongs, and its two spheres (kept
// here: by the law pass the candidate's record has left the cache). Its geometry is kept in a
// parallel array, as compact as it can be (the buffer runs through all the groups between the
// two passes, so it leaves the cache): the law pass adds the motion from its bodies' records,
// which it reads anyway, into a small per-group buffer.
struct TouchingGeometry {
  Vec3 normal, point;
  double overlap, r_eff;
};
// The geometry pass keeps a sphere pair's as found (ContactLanes' sphere_pair lanes): `normal`
// holds pa - pb, `point` pb, `overlap` and `r_eff` the radii ra and rb. An ellipsoid pair's is
// complete.

// Two spheres' contact (normal from b to a, the point midway through the overlap); false when
// apart or concentric. The force pass's and the contact report's one formula.
[[gnu::always_inline]] inline bool sphere_pair_geometry(const Vec3& pa, const Vec3& pb, double ra, double rb,
                                                        TouchingGeometry& tg) {
  const Vec3 d = pa - pb;
  const double dist2 = d.squaredNorm(), reach = ra + rb;
  if (dist2 >= reach * reach || dist2 == 0.0) return false;
  const double dist = std::sqrt(dist2);
  tg.overlap = reach - dist;
  tg.normal = d / dist;
  tg.point = pb + (rb - 0.5 * tg.overlap) * tg.normal;
  tg.r_eff = ra * rb / reach;
  return true;
}

struct TouchingAt {
  int group, sphere_a, sphere_b;
};

// Below these sizes two threads ran a step slower than one on this kind of machine (bench/RESULTS.md,
// 2026-12-23: 250 clumps 0.83x, 500 clumps 1.13-1.2x, 1000 clumps 1.5x): a region, its barriers and
// the lines that go from one core to the other cost some 40 us a step, whatever the bed.
constexpr std::size_t kParallelGroups = 1536;          // body pairs near each other (~400 clumps)
constexpr std::size_t kParallelWallCandidates = 2048;  // (sphere, wall shape) pairs near each other

bool Simulation::forces_in_parallel(bool then_kick) const {
  return groups_.size() >= kParallelGroups || wall_candidates_.size() >= kParallelWallCandidates ||
         (then_kick && bodies_.size() >= kParallelMin);
}

int Simulation::wall_body_begin(int t, int team) const {
  const int nb = static_cast<int>(bodies_.size());
  if (t <= 0) return 0;
  if (t >= team) return nb;
  const int ncand = static_cast<int>(wall_candidates_.size());
  int body = static_cast<int>(share_begin(static_cast<std::size_t>(nb), t, team));
  if (ncand > 0) {
    const int q = wall_split_.begin(ncand, t, team);
    body = q < ncand ? spheres_.body[wall_candidates_[static_cast<std::size_t>(q)][0]] : nb;
  }
  return std::min(nb, (body + kWallBodyBlock - 1) / kWallBodyBlock * kWallBodyBlock);
}

std::size_t Simulation::wall_candidate_begin(int body) const {
  // The candidates are in body order (rebuild_neighbours, put_restored_lists_in_order).
  return static_cast<std::size_t>(
      std::lower_bound(wall_candidates_.begin(), wall_candidates_.end(), body,
                       [&](const std::array<int, 3>& c, int b) { return spheres_.body[c[0]] < b; }) -
      wall_candidates_.begin());
}

void Simulation::compute_forces(bool then_kick) {
  // omega_ and spin_axis_ are this step's, from advance_bodies.
  // One parallel region: the particle contacts, then the wall contacts, then (then_kick) the
  // second half kick. Separate regions cost a fork and a join each, and each began with the
  // worker a few microseconds behind the master (per-thread timers, bench/RESULTS.md).
  //
  // Particle contacts, two passes. Geometry: every group's candidates, the touching ones
  // kept in the thread's own list. Then the new active list's layout (a prefix sum over the
  // groups' counts), and the law evaluation of each thread's own list, writing each contact to
  // its place with the history found in the previous list and adding the group's totals to its
  // two bodies' force and torque (gravity first). The list and every sum come out the same
  // whatever the thread count.
  const int ngroups = static_cast<int>(groups_.size());
  const std::size_t nb = bodies_.size();
  const Vec3 gravity = settings_.gravity;
  const double dt = dt_info_.dt;
  const Vec3* sphere_pos = spheres_.position.data();
  const double* sphere_rad = spheres_.radius.data();
  // Key order inside a group is (sphere a, sphere b) order.
  auto key_before = [](const TouchingAt& x, const TouchingAt& y) {
    return x.sphere_a != y.sphere_a ? x.sphere_a < y.sphere_a : x.sphere_b < y.sphere_b;
  };
  // The new list's group starts, in the buffer of the list before last (no allocation and no
  // zeroing a step: every group's count is written below, a zero where nothing can touch).
  std::vector<int>& new_start = group_start_next_;
  new_start.resize(static_cast<std::size_t>(ngroups) + 1);
  new_start[0] = 0;
  std::vector<std::size_t> team_found(static_cast<std::size_t>(omp_get_max_threads()), 0);
  ThreadSplit& group_split = group_split_;
  group_split.prepare(omp_get_max_threads());
  // Wall contacts: every candidate is queried and the new list built in key order, carrying
  // history. Threads take contiguous runs of candidates and their lists are joined in thread
  // order (each thread copying its own), so the list is the same whatever the thread count.
  const int nthreads = std::max(1, omp_get_max_threads());
  if (static_cast<int>(wall_chunks_.size()) < nthreads) wall_chunks_.resize(nthreads);
  std::vector<std::size_t> chunk_size(static_cast<std::size_t>(nthreads), 0);
  wall_split_.prepare(nthreads);
  wall_reaction_parts_.assign((nb + kWallBodyBlock - 1) / kWallBodyBlock * walls_.size(), WallReaction{});
  const int nm = materials_.size();
  const bool worth_it = forces_in_parallel(then_kick);
  dispatch_laws(settings_.contact, [&](auto kernel) {
    using Kernel = decltype(kernel);
    maybe_parallel(worth_it, [&] {
      const int team = omp_get_num_threads(), me = omp_get_thread_num();
      // The force pass's ranges of groups (one contiguous range per thread, so that each can lay
      // out its own part of the list); the wall pass uses them for the straddling bodies' sums.
      auto range_begin = [&](int t) { return group_split.begin(ngroups, t, team); };
      // The two passes as functions of their own (as the regions' bodies were before they
      // shared one): inlined into one, the geometry's sphere-pair test went out of line.
      auto particle_pass = [&]() __attribute__((noinline)) {
        static thread_local std::vector<TouchingAt> found_at;
        static thread_local std::vector<TouchingGeometry> found;
        // Filled by index, grown by hand and never shrunk: a push_back per sub-contact was not
        // inlined in this large function (a call each, ~3 % of a dense step). Sized from the last
        // step's contacts and grown by a quarter, not doubled (which had the old and the doubled
        // buffer alive at once: the peak memory of a sphere bed).
        auto ensure_room = [&](std::size_t need) {
          if (found.size() >= need) return;
          found.reserve(need);
          found.resize(need);
          found_at.reserve(need);
          found_at.resize(need);
        };
        // Each thread starts its own range of bodies' sums (the law pass below adds to them only
        // after the barriers of the layout).
        const std::size_t b_begin = share_begin(nb, me, team), b_end = share_begin(nb, me + 1, team);
        for (std::size_t i = b_begin; i < b_end; ++i) {
          bodies_.force[i] = bodies_.mass[i] * gravity;
          bodies_.torque[i] = Vec3::Zero();
        }
        const std::size_t want = pcontacts_.size() / team + pcontacts_.size() / (8 * team) + 64;
        // Nothing in them is needed now: a buffer too small, or more than twice too large (left by
        // a run on fewer threads, or by another Simulation on this thread), is given back first, so
        // that the old and the new one are never held at once.
        // A new one has a quarter more room: sized to the step's figure alone, it was made anew at
        // every step whose bed had a few more contacts than the last (a re-settling bed: a fresh
        // megabyte zeroed and faulted in each step, a third of the step).
        if (found.size() < want || found.size() > 2 * want) {
          std::vector<TouchingGeometry>().swap(found);
          std::vector<TouchingAt>().swap(found_at);
          ensure_room(want + want / 4);
        }
        std::size_t n_found = 0;
        // Static, not dynamic: each thread then takes the same groups (and so mostly the same
        // bodies, which are sorted spatially) at every step, and their data stays in its core's
        // cache. With dynamic chunks half of the group and contact records moved between the cores
        // every step, and two threads ran no faster than one here (bench/RESULTS.md, 2026-12-14).
        const int g_begin = range_begin(me), g_end = range_begin(me + 1);
        const double clock_geometry = omp_get_wtime();
        // The highest body b of the groups up to the prefetch's: the groups come in order of body
        // a, and a body's records are first needed when it appears as a group's b, which it does
        // up to a few hundred bodies ahead of a. Each body's spheres (all of their lines) and
        // records are asked for once, as it first appears.
        int edge = g_begin < g_end ? groups_[g_begin].body_a - 1 : 0;
        const int* first_sphere = bodies_.first_sphere.data();
        for (int g = g_begin; g < g_end; ++g) {
          // The spheres of a group's nearest pair lie anywhere in the sphere array (body b's most
          // of all): ask for them a few groups ahead, from the dense group records (with the law
          // pass's prefetch below: 16 000 clumps +9.5 % while the machine's memory was slow, no
          // change while it was not; 4000 clumps +2-3 %); likewise the new bodies' records as
          // they appear (above; 16 000 clumps +7.6 % with the wall pass's, 4000 unchanged), and
          // a group's third candidate when it will be looked at, the first one not in its record
          // (without it the pass took 1.95 s instead of 1.36 at 16 000 clumps; bench/RESULTS.md).
          if (g + kPrefetchAhead < g_end) {
            const int ahead = g + kPrefetchAhead;
            const PairGroup& front_ahead = groups_[ahead];
            if (const int b = front_ahead.body_b; b > edge) {
              const int k0 = first_sphere[edge + 1], k1 = first_sphere[b + 1] - 1;
              prefetch_records(sphere_pos + k0, sphere_pos + k1);
              prefetch_records(sphere_rad + k0, sphere_rad + k1);
              prefetch_records(&bodies_.position[edge + 1], &bodies_.position[b]);
              prefetch_records(&body_moved_[edge + 1], &body_moved_[b]);
              edge = b;
            }
            __builtin_prefetch(&sphere_pos[first_sphere[front_ahead.body_a] + front_ahead.local_a]);
            __builtin_prefetch(&sphere_pos[first_sphere[front_ahead.body_b] + front_ahead.local_b]);
            const double moved_ahead = body_moved_[front_ahead.body_a] + body_moved_[front_ahead.body_b];
            if (front_ahead.next_gap2 <= moved_ahead + kGapRoundOff) __builtin_prefetch(&cand_[front_ahead.first_candidate + 2]);
          }
          const PairGroup& front = groups_[g];
          const int a = front.body_a, b = front.body_b;
          const Vec3& xa = bodies_.position[a];
          const Vec3& xb = bodies_.position[b];
          const bool was_active = group_active_start_[g + 1] > group_active_start_[g];
          // Nothing touched before and the closest pair's gap is wider than the two bodies have
          // moved, or their bounding spheres are apart: no contact of the pair can touch.
          const double moved = body_moved_[a] + body_moved_[b] + kGapRoundOff;
          if (!was_active && (front.gap > moved || (xa - xb).squaredNorm() >= front.reach2)) {
            new_start[g + 1] = 0;
            continue;
          }
          const int c0 = static_cast<int>(front.first_candidate);
          const std::size_t first_found = n_found;
          auto accept = [&](int ka, int kb, const TouchingGeometry& tg) __attribute__((always_inline)) {
            if (n_found == found.size()) ensure_room(n_found + n_found / 4 + 64);
            found_at[n_found] = {g, ka, kb};
            found[n_found] = tg;
            ++n_found;
          };
          if (front.gap > moved) {
            // No candidate of the group can touch (gap order): an active group ends here.
          } else if (front.spheres) {
            // Only the test here; the closed form (a root and three divisions) is left to the law's
            // lanes, where it takes vector instructions (contact_geometry in contact_lanes.hpp).
            auto sphere_pair = [&](int ka, int kb) __attribute__((always_inline)) {
              const Vec3& pb = sphere_pos[kb];
              const Vec3 d = sphere_pos[ka] - pb;
              const double dist2 = d.squaredNorm(), reach = sphere_rad[ka] + sphere_rad[kb];
              if (dist2 < reach * reach && dist2 != 0.0) accept(ka, kb, {d, pb, sphere_rad[ka], sphere_rad[kb]});
            };
            const int first_a = first_sphere[a], first_b = first_sphere[b];
            sphere_pair(first_a + front.local_a, first_b + front.local_b);
            if (front.next_gap <= moved) sphere_pair(first_a + front.local_a2, first_b + front.local_b2);
            if (front.next_gap2 <= moved)
              for (int c = c0 + 2, c1 = pair_group_start_[g + 1]; c < c1; ++c) {
                if (cand_[c].gap > moved) break;  // and so are the rest (gap order)
                sphere_pair(cand_[c].sphere_a, cand_[c].sphere_b);
              }
          } else {
            for (int c = c0, c1 = pair_group_start_[g + 1]; c < c1; ++c) {
              if (cand_[c].gap > moved) break;
              TouchingGeometry tg;
              if (ellipsoid_contact_geometry(a, b, cand_[c].sphere_a, cand_[c].sphere_b, was_active, true, cand_warm_[c],
                                             tg.overlap, tg.normal, tg.point, tg.r_eff))
                accept(cand_[c].sphere_a, cand_[c].sphere_b, tg);
            }
          }
          // Back to key order (the active list's order, which the history merge below needs);
          // a group rarely has more than a few touching sub-contacts.
          for (std::size_t q = first_found + 1; q < n_found; ++q)
            for (std::size_t r = q; r > first_found && key_before(found_at[r], found_at[r - 1]); --r) {
              std::swap(found_at[r], found_at[r - 1]);
              std::swap(found[r], found[r - 1]);
            }
          new_start[g + 1] = static_cast<int>(n_found - first_found);  // this group's count, summed below
        }
        // The layout: each thread turns its own groups' counts into starts, from the contacts
        // found by the threads before it (a serial sum over all the groups was ~2 % of a
        // two-thread step).
        team_found[me] = n_found;
        double busy = omp_get_wtime() - clock_geometry;
#pragma omp barrier
        int start = 0;
        for (int t = 0; t < me; ++t) start += static_cast<int>(team_found[t]);
        for (int g = g_begin; g < g_end; ++g) new_start[g + 1] = start += new_start[g + 1];
#pragma omp single
        {
          // Grown by an eighth when short, not doubled as resize would (two lists of 128 bytes
          // per contact: a doubling was the peak memory of a bed of single spheres).
          std::size_t n_new = 0;
          for (int t = 0; t < team; ++t) n_new += team_found[t];
          auto resize_growing_by_an_eighth = [n_new](auto& v) {
            if (v.capacity() < n_new) v.reserve(n_new + n_new / 8 + 16);
            v.resize(n_new);
          };
          resize_growing_by_an_eighth(pcontacts_next_);
          resize_growing_by_an_eighth(group_totals_);
        }  // implicit barrier: the layout is known to all
        const double clock_law = omp_get_wtime();
        // The laws a block of contacts at a time (ForceKernel::evaluate_lanes): the block is filled
        // in list order, from one group after another (each lane with its material pair), evaluated
        // when full, then emptied in the same order into the list and the groups' sums, so that
        // every sum is taken in the order it was before.
        using Lanes = contact::ContactLanes;
        static thread_local Lanes lanes{};  // zeroed: a padding lane holds finite numbers
        typename Kernel::Batch batch{lanes, pair_params_.data(), settings_.contact.attractive_normal_force, dt};
        Vec3 f_sum = Vec3::Zero(), ta_sum = Vec3::Zero(), tb_sum = Vec3::Zero();  // of the group being emptied
        auto drain = [&](int l, int slot, int g) {
          ContactState& pc = pcontacts_next_[slot];
          Kernel::take_history(lanes, l, pc.history);
          pc.force = Lanes::vec(lanes.force, l);
          f_sum += pc.force;
          ta_sum += Lanes::vec(lanes.torque_a, l);
          tb_sum += Lanes::vec(lanes.torque_b, l);
          if (slot + 1 < new_start[g + 1]) return;  // the group goes on
          // Straight into the sums of the bodies whose first group is this thread's: they get
          // their groups' totals in group order, the order of a body's group list, so the bits
          // are those of summing that list afterwards, on any thread count. That separate pass
          // cost 8-11 % of a dense step, all in its own loop overhead. A body with groups in a
          // later thread's range too gets those after the barrier below, added on in order.
          const int ga = groups_[g].body_a, gb = groups_[g].body_b;
          // One thread's range holds every group: no span to look up (body b's is a scattered load;
          // +1.2 % on one thread, 2026-12-24).
          const GroupSpan& span_a = body_group_span_[ga];
          const bool a_here = team == 1 || span_a.first >= g_begin;
          if (a_here) {
            bodies_.force[ga] += f_sum;
            bodies_.torque[ga] += ta_sum;
          }
          const GroupSpan& span_b = body_group_span_[gb];
          const bool b_here = team == 1 || span_b.first >= g_begin;
          if (b_here) {
            bodies_.force[gb] -= f_sum;
            bodies_.torque[gb] += tb_sum;
          }
          // The rest (a group in a body's range after its first thread's) are added from the
          // group's totals after the barrier. Stored only for them: on one thread none, and the
          // totals of every touching group were 72 bytes a group written at every step (3 MB at
          // 16 000 clumps) that nothing read.
          if (!a_here || !b_here) group_totals_[new_start[g]] = {f_sum, ta_sum, tb_sum};
          f_sum = ta_sum = tb_sum = Vec3::Zero();
        };
        for (std::size_t q0 = 0; q0 < n_found;) {
          const int g = found_at[q0].group;
          // Likewise the motion of body b of a group a few contacts ahead.
          if (q0 + kPrefetchAhead < n_found) {
            const int b_ahead = groups_[found_at[q0 + kPrefetchAhead].group].body_b;
            __builtin_prefetch(&bodies_.position[b_ahead]);
            __builtin_prefetch(&bodies_.velocity[b_ahead]);
            __builtin_prefetch(&omega_[b_ahead]);
            __builtin_prefetch(&spin_axis_[b_ahead]);
          }
          std::size_t q1 = q0;
          while (q1 < n_found && found_at[q1].group == g) ++q1;
          const int a = groups_[g].body_a, b = groups_[g].body_b;
          const Vec3& xa = bodies_.position[a];
          const Vec3& xb = bodies_.position[b];
          const double ma = bodies_.mass[a], mb = bodies_.mass[b];
          const double m_eff = ma * mb / (ma + mb);
          const Vec3& wa = omega_[a];
          const Vec3& wb = omega_[b];
          const Vec3& va = bodies_.velocity[a];
          const Vec3& vb = bodies_.velocity[b];
          const PairParameters& pp = pair_params_[group_pair_params_[g]];
          const bool spheres = groups_[g].spheres;
          // A sphere pair's complete geometry where the fill needs it (rarely: the damping
          // rescales, the EPSD rolling inertia), from the same formula.
          auto complete = [&](std::size_t q) {
            TouchingGeometry tg = found[q];
            if (spheres) {
              const int ka = found_at[q].sphere_a, kb = found_at[q].sphere_b;
              sphere_pair_geometry(sphere_pos[ka], sphere_pos[kb], sphere_rad[ka], sphere_rad[kb], tg);
            }
            return tg;
          };
          const auto [sn, st] = Kernel::damping_scales(pp, settings_.contact, q1 - q0, [&](std::size_t q) {
            const TouchingGeometry tg = complete(q0 + q);
            return std::pair{tg.r_eff, tg.overlap};
          });
          double i_roll = 0;
          if constexpr (Kernel::needs_rolling_inertia) {
            const Vec3 p0 = complete(q0).point;
            const double ia = mean_inertia(bodies_.inv_inertia[a]) + ma * (p0 - xa).squaredNorm();
            const double ib = mean_inertia(bodies_.inv_inertia[b]) + mb * (p0 - xb).squaredNorm();
            i_roll = ia * ib / (ia + ib);
          }
          const Vec3 dv = va - vb;
          int old = group_active_start_[g];
          const int old_end = group_active_start_[g + 1];
          for (std::size_t q = q0; q < q1; ++q) {
            const int slot = new_start[g] + static_cast<int>(q - q0);
            ContactState& pc = pcontacts_next_[slot];
            // The key from data already in cache, rather than one more scattered load.
            pc.key = pair_key(a, b, found_at[q].sphere_a - bodies_.first_sphere[a],
                              found_at[q].sphere_b - bodies_.first_sphere[b]);
            while (old < old_end && pcontacts_[old].key < pc.key) ++old;
            const int l = batch.lane(group_pair_params_[g], slot, g, drain);
            Kernel::put_history(lanes, l, old < old_end && pcontacts_[old].key == pc.key ? pcontacts_[old].history
                                                                                         : ContactHistory{});
            const TouchingGeometry& tg = found[q];  // a sphere pair's as found (see TouchingGeometry)
            Kernel::put_contact(lanes, l, spheres, tg.overlap, tg.r_eff, m_eff, sn, st, tg.normal, tg.point - xa,
                                tg.point - xb, dv);
            Kernel::put_bodies(lanes, l, wa, wb, spin_axis_[a], spin_axis_[b], i_roll);
          }
          q0 = q1;
        }
        batch.flush(drain);
        busy += omp_get_wtime() - clock_law;
        group_split.record(me, team, busy, g_end - g_begin);
      };
      particle_pass();
      // Wall contacts. Each thread queries its own run of candidates, evaluates their laws on
      // its own list and sums them onto its own bodies: the runs begin at a block of
      // kWallBodyBlock bodies, so that a body's contacts (and a block's, for the reactions) are
      // all one thread's. The queries need only the sphere positions and the walls: no barrier
      // before them (one thread's queries begin while the other's laws go on). The runs follow
      // the threads' speeds in the queries and laws.
      auto wall_pass = [&]() __attribute__((noinline)) {
        const double clock_split = omp_get_wtime();
        const int body_begin = wall_body_begin(me, team), body_end = wall_body_begin(me + 1, team);
        const std::size_t k0 = wall_candidate_begin(body_begin), k1 = wall_candidate_begin(body_end);
        // The threads' list headers sit side by side in wall_chunks_ (one cache line): pushing
        // through them made both cores write that line at every contact, and the queries ran no
        // faster on two threads than on one. Each thread fills its own local list instead.
        std::vector<WallContactState> out;
        out.swap(wall_chunks_[me]);  // keeps the capacity from the last step
        out.clear();
        static thread_local std::vector<WallContact> found;  // kept, as `sub` below
        auto old = wcontacts_.end();
        bool searched = false;
        for (std::size_t q = k0; q < k1; ++q) {
          // The candidates' spheres are every few bodies apart (those near a wall): too far apart
          // for the hardware's stream prefetch, and a large bed's sphere records have left the
          // cache since the particle pass read them.
          if (q + kPrefetchAhead < k1) {
            const int k_ahead = wall_candidates_[q + kPrefetchAhead][0];
            __builtin_prefetch(&spheres_.body[k_ahead]);
            __builtin_prefetch(&spheres_.position[k_ahead]);
            __builtin_prefetch(&spheres_.radius[k_ahead]);
          }
          const auto& cand = wall_candidates_[q];
          const int k = cand[0], g = cand[1], s = cand[2];
          if (wall_cand_gap_[q] > body_moved_[spheres_.body[k]] + wall_moved_[g] + kGapRoundOff) continue;
          const WallGroup& w = walls_[g];
          const bool world_frame = is_identity(w.pose);
          found.clear();
          query_wall(spheres_.body[k], k, w, *w.shapes[s], 0.0, found);
          if (found.size() > 1)
            std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.feature < y.feature; });
          for (const WallContact& wc : found) {
            if (!(wc.overlap > 0)) continue;
            WallContactState st;
            st.body = spheres_.body[k];
            st.sphere = k;
            st.group = g;
            st.shape = s;
            st.feature = wc.feature;
            st.overlap = wc.overlap;
            st.point = world_frame ? wc.point : w.pose.to_world(wc.point);
            // Reuse .force as scratch for the world normal until the force is evaluated.
            st.force = world_frame ? wc.normal : Vec3(w.pose.rotation * wc.normal);
            // This thread's contacts come in wall_less order: the first is searched for, the rest
            // found by walking on from there.
            if (!searched) {
              old = std::lower_bound(wcontacts_.begin(), wcontacts_.end(), st, wall_less);
              searched = true;
            }
            while (old != wcontacts_.end() && wall_less(*old, st)) ++old;
            if (old != wcontacts_.end() && !wall_less(st, *old)) st.history = old->history;
            out.push_back(st);
          }
        }
        // The laws, one (body, wall group) run of the thread's list at a time.
        static thread_local std::vector<SubContact> sub;  // kept: no allocation a step
        using Lanes = contact::ContactLanes;
        static thread_local Lanes lanes{};  // zeroed: a padding lane holds finite numbers
        typename Kernel::Batch batch{lanes, pair_params_.data(), settings_.contact.attractive_normal_force, dt};
        auto drain = [&](int l, int c, int) {
          WallContactState& st = out[static_cast<std::size_t>(c)];
          Kernel::take_history(lanes, l, st.history);
          st.force = Lanes::vec(lanes.force, l);
          st.torque = Lanes::vec(lanes.torque_a, l);
        };
        const int n_out = static_cast<int>(out.size());
        for (int c0 = 0, c1 = 0; c0 < n_out; c0 = c1) {
          const int a = out[c0].body, group = out[c0].group;
          c1 = c0 + 1;
          while (c1 < n_out && out[c1].body == a && out[c1].group == group) ++c1;
          const WallGroup& w = walls_[group];
          const Twist tw = w.motion.stationary() ? Twist{} : w.motion.twist_at(time_, w.pose);
          const bool belt = !w.surface_velocity.isZero(0);
          const Vec3 belt_velocity = belt ? Vec3(w.pose.rotation * w.surface_velocity) : Vec3::Zero();
          const Vec3& xa = bodies_.position[a];
          const Vec3& wa = omega_[a];
          const int pair = templates_[bodies_.template_index[a]].material * nm + w.material;
          const PairParameters& pp = pair_params_[pair];
          const bool ellipsoid = is_ellipsoid(a);
          sub.clear();
          for (int c = c0; c < c1; ++c) {
            WallContactState& st = out[c];
            SubContact sc;
            double r = spheres_.radius[st.sphere];
            sc.overlap = st.overlap;
            sc.normal = st.force;
            if (ellipsoid) {
              // st.point is on the wall surface; the radius is the ellipsoid's Gaussian curvature
              // radius where its outward normal is -n.
              sc.point = st.point + 0.5 * st.overlap * sc.normal;
              // From the covariance of this step (the radius is the same for n and -n).
              const EllipsoidMatrices& q = ellipsoid_matrices_[a];
              r = detail::gaussian_radius(q.world.semi_axes, q.covariance, sc.normal);
            } else {
              sc.point = spheres_.position[st.sphere] - (r - 0.5 * st.overlap) * sc.normal;
            }
            sc.arm_a = sc.point - xa;
            sc.dv = bodies_.velocity[a] - tw.velocity_at(sc.point);
            if (belt) sc.dv -= belt_velocity - belt_velocity.dot(sc.normal) * sc.normal;
            sc.r_eff = r;
            sc.m_eff = bodies_.mass[a];
            st.point = sc.point;
            sub.push_back(sc);
          }
          double i_roll = 0;
          if constexpr (Kernel::needs_rolling_inertia)
            i_roll = mean_inertia(bodies_.inv_inertia[a]) + bodies_.mass[a] * sub[0].arm_a.squaredNorm();
          const auto [sn, st] = Kernel::damping_scales(pp, settings_.contact, sub.size(), [&](std::size_t q) {
            return std::pair{sub[q].r_eff, sub[q].overlap};
          });
          const Vec3 spin_axis_wall = contact::spin_axis(tw.angular);
          for (int c = c0; c < c1; ++c) {
            const SubContact& sc = sub[static_cast<std::size_t>(c - c0)];
            const int l = batch.lane(pair, c, 0, drain);
            Kernel::put_contact(lanes, l, false, sc.overlap, sc.r_eff, sc.m_eff, sn, st, sc.normal, sc.arm_a,
                                Vec3::Zero(), sc.dv);
            Kernel::put_bodies(lanes, l, wa, tw.angular, spin_axis_[a], spin_axis_wall, i_roll);
            Kernel::put_history(lanes, l, out[c].history);
          }
        }
        batch.flush(drain);
        // The reactions on the wall groups: partial sums per block of bodies in contact order; the
        // blocks are fixed, so the totals (after the region) are the same on any thread count.
        for (const WallContactState& st : out) {
          WallReaction& r = wall_reaction_parts_[static_cast<std::size_t>(st.body / kWallBodyBlock) * walls_.size() +
                                                 static_cast<std::size_t>(st.group)];
          r.force -= st.force;
          r.torque += (st.point - walls_[st.group].pose.translation).cross(-st.force);
        }
        wall_split_.record(me, team, omp_get_wtime() - clock_split, static_cast<int>(k1 - k0));
        chunk_size[me] = out.size();
#pragma omp barrier
#pragma omp single
        {
          std::size_t total = 0;
          for (int u = 0; u < team; ++u) total += chunk_size[u];
          if (team > 1) wcontacts_next_.resize(total);  // the elements are overwritten below, not cleared first
        }  // implicit barrier: the particle pass's group totals are all written too
        // Bodies with groups on two threads' ranges (near a boundary) get the rest of their sums
        // here, before their wall contacts: the groups after their first thread's range, added on
        // in group order to what that thread's law pass added (gravity and its groups; so the
        // order of the sum is that of one thread). The particle pass needs no barrier after its
        // laws, and the wall queries begin while the other thread's laws go on. (Summed here from
        // all of a body's groups' totals, most of them written by the other core, after a scan of
        // all of the thread's bodies, this took 6-10 us of a 510 us two-thread step; now 3-5.)
        if (team > 1) {
          // The ranges' bounds once: a division per body and bound (share_begin) made this loop the
          // second thread's longest wait at the step's end. Kept per thread (no allocation a step).
          static thread_local std::vector<int> range_at;
          range_at.resize(static_cast<std::size_t>(team) + 1);
          for (int t = 0; t <= team; ++t) range_at[static_cast<std::size_t>(t)] = range_begin(t);
          // Only the bodies in the window of each range boundary can straddle it (group_reach_b_),
          // not all of the thread's ~2000.
          int scanned_to = body_begin;
          for (int t = 1; t < team; ++t) {
            const int bound = range_at[static_cast<std::size_t>(t)];
            if (bound <= 0 || bound >= ngroups) continue;
            const int window_end = std::min(body_end, group_reach_b_[bound - 1] + 1);
            for (int i = std::max(scanned_to, groups_[bound].body_a); i < window_end; ++i) {
              const GroupSpan& span = body_group_span_[i];
              if (span.first < 0) continue;
              std::size_t first_thread = 0;
              while (range_at[first_thread + 1] <= span.first) ++first_thread;
              const int first_thread_end = range_at[first_thread + 1];
              if (span.last < first_thread_end) continue;  // summed in the law pass
              Vec3 f = bodies_.force[i], torque = bodies_.torque[i];
              int q = body_group_start_[i];
              while ((body_group_list_[q] >> 1) < first_thread_end) ++q;  // the list is in group order
              for (; q < body_group_start_[i + 1]; ++q) {
                const int e = body_group_list_[q];
                const int grp = e >> 1;
                const int slot = new_start[grp];
                if (new_start[grp + 1] == slot) continue;  // nothing touches
                const GroupTotals& tot = group_totals_[slot];
                if ((e & 1) == 0) {
                  f += tot.force;
                  torque += tot.torque_a;
                } else {
                  f -= tot.force;
                  torque += tot.torque_b;
                }
              }
              bodies_.force[i] = f;
              bodies_.torque[i] = torque;
            }
            scanned_to = std::max(scanned_to, window_end);
          }
        }
        // Each thread copies its own contacts into the joined list, in thread order: when the
        // master joined them, the other thread's next pushes into its list (lines the master had
        // read) each waited for the line to come back, and its queries took three times as long
        // as on a warm list (timed twice in a row).
        // One thread's list is the joined list: swapped in, not copied (~150 bytes a contact).
        if (team == 1) {
          wcontacts_next_.swap(out);
        } else {
          std::size_t offset = 0;
          for (int u = 0; u < me; ++u) offset += chunk_size[u];
          std::copy(out.begin(), out.end(), wcontacts_next_.begin() + static_cast<std::ptrdiff_t>(offset));
        }
        const std::vector<WallContactState>& mine = team == 1 ? wcontacts_next_ : out;
        // Onto the bodies' sums, after their particle contacts, in contact order (the order of the
        // sums is fixed); then, their forces whole, the second half kick while they are in this
        // core's cache (a region of its own cost a fork and a join a step and a second read of
        // the bodies).
        for (const WallContactState& st : mine) {
          bodies_.force[st.body] += st.force;
          bodies_.torque[st.body] += st.torque;
        }
        if (then_kick)
          for (int i = body_begin; i < body_end; ++i) kick_body(static_cast<std::size_t>(i), 0.5 * dt, true);
        wall_chunks_[me].swap(out);
      };
      wall_pass();
    });
  });
  std::swap(pcontacts_, pcontacts_next_);
  contact_report_current_ = false;
  std::swap(group_active_start_, group_start_next_);
  group_split.rebalance();
  std::swap(wcontacts_, wcontacts_next_);
  wall_split_.rebalance();
  const std::size_t n_blocks = wall_reaction_parts_.size() / std::max<std::size_t>(1, walls_.size());
  for (std::size_t g = 0; g < walls_.size(); ++g) {
    WallGroup& w = walls_[g];
    w.force.setZero();
    w.torque.setZero();
    for (std::size_t blk = 0; blk < n_blocks; ++blk) {
      const WallReaction& r = wall_reaction_parts_[blk * walls_.size() + g];
      w.force += r.force;
      w.torque += r.torque;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Queries.

Vec3 Simulation::angular_velocity(std::size_t i) const {
  return bodies_.orientation[i] * bodies_.inv_inertia[i].cwiseProduct(bodies_.angular_momentum_body[i]);
}

std::size_t Simulation::slot_of(std::int64_t id) const {
  // Ids are handed out in increasing order and the sort keeps no order, so search.
  for (std::size_t i = 0; i < bodies_.size(); ++i)
    if (bodies_.id[i] == id) return i;
  throw Error(fmt::format("no body with id {}", id));
}

Vec3 Simulation::angular_momentum(std::size_t i) const {
  return bodies_.orientation[i] * bodies_.angular_momentum_body[i];
}

void Simulation::set_angular_velocity(std::size_t i, const Vec3& omega) {
  const Vec3 omega_body = bodies_.orientation[i].conjugate() * omega;
  bodies_.angular_momentum_body[i] = bodies_.inv_inertia[i].cwiseInverse().cwiseProduct(omega_body);
}

Vec3 Simulation::point_velocity(std::size_t i, const Vec3& p) const {
  return bodies_.velocity[i] + angular_velocity(i).cross(p - bodies_.position[i]);
}

double Simulation::kinetic_energy(std::size_t i) const {
  const Vec3& pi = bodies_.angular_momentum_body[i];
  return 0.5 * bodies_.mass[i] * bodies_.velocity[i].squaredNorm() + 0.5 * pi.dot(bodies_.inv_inertia[i].cwiseProduct(pi));
}

double Simulation::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < bodies_.size(); ++i) e += kinetic_energy(i);
  return e;
}

const std::vector<ParticleContact>& Simulation::particle_contacts() const {
  if (contact_report_current_ && contact_report_.size() == pcontacts_.size()) return contact_report_;
  contact_report_.resize(pcontacts_.size());
  bool rolling_has_history = false;
  dispatch_laws(settings_.contact, [&](auto kernel) { rolling_has_history = decltype(kernel)::rolling_has_history; });
  for (std::size_t i = 0; i < pcontacts_.size(); ++i) {
    const ContactState& cs = pcontacts_[i];
    ParticleContact& pc = contact_report_[i];
    pc.key = cs.key;
    pc.body_a = body_a_of(cs.key);
    pc.body_b = body_b_of(cs.key);
    pc.sphere_a = bodies_.first_sphere[pc.body_a] + local_a_of(cs.key);
    pc.sphere_b = bodies_.first_sphere[pc.body_b] + local_b_of(cs.key);
    pc.history = cs.history;
    // Only a rolling law with a spring keeps one; the engine's records (reused from two steps
    // before) are otherwise left as they were.
    if (!rolling_has_history) pc.history.rolling = Vec3::Zero();
    pc.force = cs.force;
    // The geometry again from the positions of the evaluation (they change only at the next
    // step's); an ellipsoid pair's from a cold start of the same solver (its tolerance apart).
    TouchingGeometry tg{Vec3::Zero(), Vec3::Zero(), 0.0, 0.0};
    if (!is_ellipsoid(pc.body_a) && !is_ellipsoid(pc.body_b)) {
      sphere_pair_geometry(spheres_.position[pc.sphere_a], spheres_.position[pc.sphere_b], spheres_.radius[pc.sphere_a],
                           spheres_.radius[pc.sphere_b], tg);
    } else {
      detail::EllipsoidWarmStart cold;
      ellipsoid_contact_geometry(pc.body_a, pc.body_b, pc.sphere_a, pc.sphere_b, false, false, cold, tg.overlap,
                                 tg.normal, tg.point, tg.r_eff);
    }
    pc.overlap = tg.overlap;
    pc.point = tg.point;
  }
  contact_report_current_ = true;
  return contact_report_;
}

std::size_t Simulation::touching_contact_count() const {
  std::size_t n = wcontacts_.size() + pcontacts_.size();
  return n;
}

}  // namespace soydem
