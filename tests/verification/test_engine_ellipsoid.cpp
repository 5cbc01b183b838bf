// True ellipsoid particles in the engine: a = b = c reproduces spheres, normal impacts keep
// the input restitution in several orientations, a tilted ellipsoid settles on its flattest side,
// a spinning seed's contact with another seed or a sphere follows its rotation.
#include "soydem/ellipsoid.hpp"
#include "soydem/shapes.hpp"
#include "soydem/shapes_wall.hpp"
#include "support/scene.hpp"

#include <gtest/gtest.h>

using namespace soydem;
using namespace soydem::testing;

namespace {

struct Rig {
  std::unique_ptr<Simulation> sim;
  int mat = 0, wall = 0;
};

Rig make(double restitution, double friction, double dt, const Vec3& gravity, RollingLaw rolling = RollingLaw::None) {
  SimulationSettings s;
  s.gravity = gravity;
  s.time_step = dt;
  s.contact.rolling = rolling;
  Rig st;
  st.sim = std::make_unique<Simulation>(s);
  st.mat = add_material(*st.sim, "bean", 1213, 6.1e8, 0.4);
  st.wall = add_material(*st.sim, "steel", 7850, 2.0e11, 0.3);
  PairCoefficients c = coefficients(restitution, friction, 0.03);
  st.sim->materials().set_pair(st.mat, st.mat, c);
  st.sim->materials().set_pair(st.mat, st.wall, c);
  return st;
}

int ellipsoid_template(Simulation& sim, int mat, double L, double W, double T) {
  const ParticleModel m = build_model("ellipsoid", SeedSize{L, W, T});
  return sim.add_template(make_body_template(m, 1213, mat));
}

}  // namespace

TEST(EngineEllipsoid, EqualAxesReproduceTheSphereImpact) {
  // The same head-on impact with two spheres and with two "ellipsoids" a = b = c.
  const double r = 3e-3, v = 0.5;
  double fmax[2] = {0, 0}, dmax[2] = {0, 0}, vout[2] = {0, 0};
  for (int kind = 0; kind < 2; ++kind) {
    Rig st = make(0.6, 0.2, 2e-8, Vec3::Zero());
    const int t = kind == 0 ? st.sim->add_template(make_sphere_template("s", r, 1213, st.mat))
                            : ellipsoid_template(*st.sim, st.mat, 2 * r, 2 * r, 2 * r);
    st.sim->add_body(t, Vec3(-r - 1e-7, 0, 0), Quat::Identity(), Vec3(v, 0, 0));
    st.sim->add_body(t, Vec3(r + 1e-7, 0, 0), Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())),
                     Vec3(-v, 0, 0));
    const ImpactRecord rec = record_impact(*st.sim, 1e-3);
    ASSERT_TRUE(rec.ended);
    fmax[kind] = rec.max_force;
    dmax[kind] = rec.max_overlap;
    vout[kind] = st.sim->bodies().velocity[st.sim->slot_of(0)].x();
  }
  EXPECT_NEAR(fmax[1] / fmax[0], 1.0, 1e-6);
  EXPECT_NEAR(dmax[1] / dmax[0], 1.0, 1e-6);
  EXPECT_NEAR(vout[1] / vout[0], 1.0, 1e-6);
  EXPECT_NEAR(vout[0], -0.6 * v, 0.01 * 0.6 * v);
}

TEST(EngineEllipsoid, NormalImpactKeepsRestitutionInSeveralOrientations) {
  // J-17-like ellipsoid falling on a plane with one principal axis along the normal: no
  // rotation is induced and the rebound/impact speed ratio must equal e.
  const double e = 0.562, v = 1.0;
  const std::vector<Quat> orientations = {Quat::Identity(),                                   // c axis vertical
                                          Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitX())),   // b vertical
                                          Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()))};  // a vertical
  const Vec3 semi(3.8e-3, 3.4e-3, 2.785e-3);
  for (std::size_t k = 0; k < orientations.size(); ++k) {
    Rig st = make(e, 0.2, 1e-8, Vec3::Zero());
    const int t = ellipsoid_template(*st.sim, st.mat, 2 * semi.x(), 2 * semi.y(), 2 * semi.z());
    add_plane(*st.sim, st.wall, Vec3::Zero(), Vec3::UnitZ());
    const Vec3 vertical_extent = (orientations[k].toRotationMatrix() * semi.asDiagonal()).rowwise().norm();
    st.sim->add_body(t, Vec3(0, 0, vertical_extent.z() + 1e-7), orientations[k], Vec3(0, 0, -v));
    const ImpactRecord rec = record_impact(*st.sim, 1e-3);
    ASSERT_TRUE(rec.ended) << k;
    const std::size_t s = st.sim->slot_of(0);
    EXPECT_NEAR(st.sim->bodies().velocity[s].z() / v, e, 0.01 * e) << "orientation " << k;
    EXPECT_LT(st.sim->angular_velocity(s).norm(), 1e-6) << "orientation " << k;
  }
}

TEST(EngineEllipsoid, SettlesOnItsFlattestSide) {
  const Vec3 semi(3.8e-3, 3.4e-3, 2.785e-3);
  Rig st = make(0.3, 0.5, 0, Vec3(0, 0, -9.81), RollingLaw::Epsd);
  const int t = ellipsoid_template(*st.sim, st.mat, 2 * semi.x(), 2 * semi.y(), 2 * semi.z());
  add_plane(*st.sim, st.wall, Vec3::Zero(), Vec3::UnitZ());
  // Tilted 40 degrees about an oblique axis, just above the floor.
  const Quat q(Eigen::AngleAxisd(40 * kPi / 180, Vec3(1, 1, 0).normalized()));
  const Vec3 ext = (q.toRotationMatrix() * semi.asDiagonal()).rowwise().norm();
  st.sim->add_body(t, Vec3(0, 0, ext.z() + 1e-4), q);
  st.sim->run_until(0.5);
  const std::size_t s = st.sim->slot_of(0);
  EXPECT_NEAR(st.sim->bodies().position[s].z(), semi.z(), 0.01 * semi.z());
  // Its thickness axis (principal axis of the smallest semi-axis) is vertical.
  const Mat3 r = st.sim->bodies().orientation[s].toRotationMatrix();
  EXPECT_GT(std::abs(r.col(2).z()), 0.99);  // within 8 deg: rolling resistance holds small tilts
  EXPECT_LT(st.sim->bodies().velocity[s].norm(), 1e-3);
}

// An ellipsoid standing end-first over a circular aperture of the perforated deck falls
// through when its cross-section (2b x 2c) fits the hole and stays on the rim when it does not.
TEST(EngineEllipsoid, DropsThroughAnApertureOnlyIfItsCrossSectionFits) {
  const Vec3 semi(3.8e-3, 3.4e-3, 2.785e-3);
  for (double hole : {7.2e-3, 6.0e-3}) {  // 2b = 6.8 mm fits the first only
    Rig st = make(0.5, 0.3, 0, Vec3(0, 0, -9.81));
    const int t = ellipsoid_template(*st.sim, st.mat, 2 * semi.x(), 2 * semi.y(), 2 * semi.z());
    PerforatedPlateParams p;
    p.length = 0.05;
    p.width = 0.05;
    p.thickness = 1e-3;
    p.hole_diameter = hole;
    p.pitch = 2.0 * hole;
    p.lattice = HoleLattice::Square;
    p.perforated_x0 = 0;
    p.perforated_x1 = 0.05;
    auto plate = std::make_shared<PerforatedPlateShape>(p);
    // Centre the deck so that one hole is at the origin.
    const std::vector<Vec3> holes = plate->hole_centers();
    ASSERT_FALSE(holes.empty());
    Vec3 nearest = holes.front();
    for (const Vec3& h : holes)
      if (std::hypot(h.x() - 0.025, h.y()) < std::hypot(nearest.x() - 0.025, nearest.y())) nearest = h;
    WallGroup g;
    g.name = "deck";
    g.material = st.wall;
    g.shapes.push_back(plate);
    g.initial_pose.translation = -Vec3(nearest.x(), nearest.y(), 0);
    st.sim->add_wall_group(std::move(g));
    // Length axis vertical, tip 0.5 mm above the deck.
    const Quat q(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()));
    st.sim->add_body(t, Vec3(0, 0, semi.x() + 5e-4), q);
    st.sim->run_until(0.15);
    const double z = st.sim->bodies().position[st.sim->slot_of(0)].z();
    if (hole > 2 * semi.y())
      EXPECT_LT(z, -semi.x()) << "should have fallen through a " << hole * 1e3 << " mm hole";
    else
      EXPECT_GT(z, 0.0) << "should rest on a " << hole * 1e3 << " mm hole";
  }
}

// A simulation of spheres keeps no Perram-Wertheim warm starts; ellipsoids added to it later
// (template and bodies, after neighbour builds without any) must collide exactly as in a
// simulation that had them from the start. Two J-17 ellipsoids meet head on, one of them tilted.
TEST(EngineEllipsoid, EllipsoidsAddedToARunningSphereSimulationCollideAsInAFreshOne) {
  const double v = 0.5;
  const Vec3 semi(3.8e-3, 3.4e-3, 2.785e-3);
  const Quat tilt(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  struct Outcome {
    double max_force = 0;
    Vec3 v_out{Vec3::Zero()}, w_out{Vec3::Zero()};
  };
  auto collide = [&](bool spheres_first) {
    Rig st = make(0.6, 0.3, 2e-8, Vec3::Zero());
    if (spheres_first) {
      // Two spheres far from the pair, resting side by side (candidates, no warm starts), stepped.
      const int s = st.sim->add_template(make_sphere_template("s", 3e-3, 1213, st.mat));
      st.sim->add_body(s, Vec3(0, 0, 0.05), Quat::Identity());
      st.sim->add_body(s, Vec3(6.1e-3, 0, 0.05), Quat::Identity());
      for (int i = 0; i < 20; ++i) st.sim->step();
    }
    const int t = ellipsoid_template(*st.sim, st.mat, 2 * semi.x(), 2 * semi.y(), 2 * semi.z());
    const std::int64_t a = st.sim->add_body(t, Vec3(-semi.x() - 5e-6, 0, 0), Quat::Identity(), Vec3(v, 0, 0));
    st.sim->add_body(t, Vec3(semi.x() + 5e-6, 0, 0), tilt, Vec3(-v, 0, 0));
    Outcome out;
    bool touched = false;
    for (int i = 0; i < 200000; ++i) {
      st.sim->step();
      const int sa = static_cast<int>(st.sim->slot_of(a));
      Vec3 f = Vec3::Zero();
      int n = 0;
      for (const auto& c : st.sim->particle_contacts())
        if (c.body_a == sa || c.body_b == sa) {
          f += c.body_a == sa ? c.force : Vec3(-c.force);
          ++n;
        }
      if (n > 0) touched = true;
      out.max_force = std::max(out.max_force, f.norm());
      if (touched && n == 0) break;
    }
    EXPECT_TRUE(touched);
    const std::size_t sa = st.sim->slot_of(a);
    out.v_out = st.sim->bodies().velocity[sa];
    out.w_out = st.sim->angular_velocity(sa);
    return out;
  };
  const Outcome fresh = collide(false), late = collide(true);
  ASSERT_GT(fresh.max_force, 1.0);  // the pair did collide, hard enough for the law to matter
  EXPECT_NEAR(late.max_force / fresh.max_force, 1.0, 1e-9);
  EXPECT_LT((late.v_out - fresh.v_out).norm(), 1e-9 * v);
  EXPECT_LT((late.w_out - fresh.w_out).norm(), 1e-6 * (1.0 + fresh.w_out.norm()));
  EXPECT_LT(fresh.v_out.x(), 0.0);  // a rebound
}

namespace {

// The force pass takes each ellipsoid's covariance and shape matrix from its step's body pass.
// Without damping and friction the normal force is K sqrt(R) overlap^1.5 with one constant K;
// so with R and the overlap from an independent query of the bodies' poses after each step, the
// ratio stays constant while a seed spins against another body (its extent along the line of
// centres changes by about half the overlap during the contact). The seed (semi-axes `semi`,
// yawed 0.5 rad, 600 rad/s about z) is pressed 20 um into a body of template `other` whose
// extent along x is `other_reach`; `query(seed, slot of the other)` is the independent query.
template <class OtherTemplate, class Query>
void expect_constant_hertz_ratio_while_spinning(const Vec3& semi, double other_reach, OtherTemplate other,
                                                 Query query) {
  Rig st = make(1.0, 0.0, 1e-8, Vec3::Zero());
  const int t = ellipsoid_template(*st.sim, st.mat, 2 * semi.x(), 2 * semi.y(), 2 * semi.z());
  const int t_other = other(st, t);
  const Quat yaw(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  const Vec3 extent = (yaw.toRotationMatrix() * semi.asDiagonal()).rowwise().norm();
  const std::int64_t a = st.sim->add_body(t, Vec3::Zero(), yaw, Vec3::Zero(), Vec3(0, 0, 600));
  const std::int64_t b = st.sim->add_body(t_other, Vec3(extent.x() + other_reach - 2e-5, 0, 0), Quat::Identity());
  double lo = 1e300, hi = 0, turned = 0;
  int steps_in_contact = 0;
  for (int i = 0; i < 20000; ++i) {
    st.sim->step();
    const auto& contacts = st.sim->particle_contacts();
    if (contacts.empty()) {
      if (steps_in_contact > 0) break;
      continue;
    }
    ASSERT_EQ(contacts.size(), 1u);
    const std::size_t sa = st.sim->slot_of(a), sb = st.sim->slot_of(b);
    const Ellipsoid seed{st.sim->bodies().position[sa], st.sim->bodies().orientation[sa].toRotationMatrix(), semi};
    const EllipsoidContact k = query(*st.sim, seed, sb);
    if (!(k.overlap > 1e-7)) continue;  // the last steps: a ratio of two vanishing numbers
    const double ratio = std::abs(contacts[0].force.dot(k.normal)) / (std::sqrt(k.radius) * std::pow(k.overlap, 1.5));
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
    ++steps_in_contact;
    turned = st.sim->angular_velocity(sa).norm() * 1e-8 * steps_in_contact;
  }
  ASSERT_GT(steps_in_contact, 500);
  EXPECT_GT(lo, 0);
  EXPECT_GT(turned, 0.01);  // rad: the seed turned while pressed
  EXPECT_LT(hi / lo - 1, 1e-6) << lo << " .. " << hi;
}

const Vec3 kSpinningSeed(3.8e-3, 3.4e-3, 2.785e-3);

}  // namespace

TEST(EngineEllipsoid, ContactOfASpinningSeedFollowsItsRotation) {
  const Vec3 semi = kSpinningSeed;
  expect_constant_hertz_ratio_while_spinning(
      semi, semi.x(), [](Rig&, int seed_template) { return seed_template; },
      [&](const Simulation& sim, const Ellipsoid& seed, std::size_t other) {
        const Ellipsoid e{sim.bodies().position[other], sim.bodies().orientation[other].toRotationMatrix(), semi};
        return ellipsoid_ellipsoid_contact(seed, e);
      });
}

// The same with a single sphere against the spinning seed: the force pass's ellipsoid-sphere
// contact takes the seed's pose of this step too.
TEST(EngineEllipsoid, ContactOfASpinningSeedWithASphereFollowsItsRotation) {
  const double r = 3.3e-3;
  expect_constant_hertz_ratio_while_spinning(
      kSpinningSeed, r,
      [r](Rig& st, int) { return st.sim->add_template(make_sphere_template("s", r, 1213, st.mat)); },
      [r](const Simulation& sim, const Ellipsoid& seed, std::size_t other) {
        return ellipsoid_sphere_contact(seed, sim.bodies().position[other], r);
      });
}
