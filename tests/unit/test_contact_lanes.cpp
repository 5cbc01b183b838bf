// The contact laws on a block of lanes (contact/contact_lanes.hpp). The laws compute every case
// and select one without branching, so each case is checked here against its closed form, in
// lanes whose neighbours are in the other cases: at rest (Hertz's force), sticking (a fresh
// spring), sliding (Coulomb's limit, the spring set to carry it), and the rolling laws' limits.
#include "contact/contact_lanes.hpp"
#include "contact/hertz_mindlin.hpp"
#include "contact/linear_spring.hpp"
#include "contact/rolling_cdt.hpp"
#include "contact/rolling_epsd.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;
using contact::ContactLanes;

namespace {

PairParameters soybean_like() {
  PairParameters p;
  p.e_star = 1.3e7;
  p.g_star = 5.0e6;
  p.tangential_damping_ratio = std::sqrt(4.0 * p.g_star / p.e_star);
  const double ln_e = std::log(0.6);
  p.beta = ln_e / std::sqrt(ln_e * ln_e + M_PI * M_PI);
  p.friction = 0.4;
  p.rolling_friction = 0.05;
  p.rolling_damping = 0.3;
  p.kn = 2e4;
  p.kt = 1e4;
  return p;
}

constexpr double kDt = 2e-6;

// Lane l: a contact of overlap d along +z, radius 3 mm, mass 0.2 g; a slip velocity vx along x.
void set_lane(ContactLanes& c, int l, double d, double vx) {
  c.overlap[l] = d;
  c.r_eff[l] = 1.65e-3;
  c.m_eff[l] = 1e-4;
  c.scale_n[l] = 1;
  c.scale_t[l] = 1;
  ContactLanes::put(c.normal, l, Vec3::UnitZ());
  c.sphere_pair[l] = 0;
  ContactLanes::put(c.dv, l, Vec3(vx, 0, 0));
  ContactLanes::put(c.arm_a, l, Vec3(0, 0, -3e-3));
  ContactLanes::put(c.arm_b, l, Vec3(0, 0, 3e-3));
  ContactLanes::put(c.spin_axis_a, l, Vec3::UnitY());
  ContactLanes::put(c.spin_axis_b, l, -Vec3::UnitY());
  ContactLanes::put(c.omega_a, l, Vec3::Zero());
  ContactLanes::put(c.omega_b, l, Vec3::Zero());
  c.rolling_inertia[l] = 1e-9;
  ContactLanes::put(c.tangential, l, Vec3::Zero());
  ContactLanes::put(c.rolling, l, Vec3::Zero());
}

template <class Law>
contact::LaneForce evaluate(const PairParameters& p, ContactLanes& c, int l) {
  return Law::evaluate(p, contact::contact_geometry(c, l), c, l, true, kDt);
}

}  // namespace

TEST(ContactLanes, ASpherePairLaneGetsTheClosedFormAndTheVelocityOfTheContactPoint) {
  ContactLanes c{};
  const Vec3 xa(0.01, 0.02, 0.03), xb(0.012, 0.0215, 0.0318);        // the bodies' centres
  const Vec3 pa(0.0105, 0.0203, 0.0302), pb(0.0116, 0.0212, 0.0312);  // their spheres' centres
  const double ra = 1.2e-3, rb = 0.9e-3;
  const Vec3 va(0.1, -0.2, 0.05), vb(-0.03, 0.01, 0.2), wa(3, -1, 2), wb(-4, 0.5, 1);
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    set_lane(c, l, 1e-5, 0.3);  // a finished contact in the other lanes
    if (l % 3 != 1) continue;
    c.sphere_pair[l] = 1;
    ContactLanes::put(c.normal, l, Vec3(pa - pb));
    c.overlap[l] = ra;
    c.r_eff[l] = rb;
    ContactLanes::put(c.arm_a, l, Vec3(pb - xa));
    ContactLanes::put(c.arm_b, l, Vec3(pb - xb));
    ContactLanes::put(c.dv, l, Vec3(va - vb));
    ContactLanes::put(c.omega_a, l, wa);
    ContactLanes::put(c.omega_b, l, wb);
  }
  const double dist = (pa - pb).norm();
  const Vec3 n = (pa - pb) / dist;
  const double overlap = ra + rb - dist;
  const Vec3 point = pb + (rb - 0.5 * overlap) * n;  // midway through the overlap
  const Vec3 v_rel = (va + wa.cross(point - xa)) - (vb + wb.cross(point - xb));
  ASSERT_GT(overlap, 0.0);
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    const contact::LaneContact k = contact::contact_geometry(c, l);
    if (l % 3 != 1) {  // left as it was
      EXPECT_EQ(k.overlap, 1e-5);
      EXPECT_EQ(k.r_eff, 1.65e-3);
      EXPECT_EQ(k.normal.z, 1.0);
      EXPECT_EQ(k.v_rel.x, 0.3);
      continue;
    }
    EXPECT_NEAR(k.overlap, overlap, 1e-15) << "lane " << l;
    EXPECT_NEAR(k.r_eff, ra * rb / (ra + rb), 1e-18);
    const Vec3 got_n(k.normal.x, k.normal.y, k.normal.z), arm_a(k.arm_a.x, k.arm_a.y, k.arm_a.z),
        arm_b(k.arm_b.x, k.arm_b.y, k.arm_b.z), got_v(k.v_rel.x, k.v_rel.y, k.v_rel.z);
    EXPECT_NEAR((got_n - n).norm(), 0.0, 1e-15);
    EXPECT_NEAR((arm_a - (point - xa)).norm(), 0.0, 1e-17);
    EXPECT_NEAR((arm_b - (point - xb)).norm(), 0.0, 1e-17);
    EXPECT_NEAR((got_v - v_rel).norm(), 0.0, 1e-15);
  }
}

TEST(ContactLanes, HertzAtRestIsTheHertzForceWhateverTheNeighbouringLanesHold) {
  const PairParameters p = soybean_like();
  ContactLanes c{};
  for (int l = 0; l < ContactLanes::kLanes; ++l) set_lane(c, l, 1e-5 * (1 + l), l % 2 ? 0.5 : 0.0);
  for (int l = 0; l < ContactLanes::kLanes; l += 2) {
    const double d = 1e-5 * (1 + l);
    const contact::LaneForce f = evaluate<contact::HertzMindlin>(p, c, l);
    const double hertz = 4.0 / 3.0 * p.e_star * std::sqrt(1.65e-3) * std::pow(d, 1.5);
    EXPECT_NEAR(f.fn, hertz, 1e-12 * hertz) << "lane " << l;
    EXPECT_NEAR(f.force.z, hertz, 1e-12 * hertz);
    EXPECT_EQ(f.force.x, 0.0);
    EXPECT_NEAR(f.normal_stiffness, 2.0 * p.e_star * std::sqrt(1.65e-3 * d), 1e-12 * f.normal_stiffness);
  }
}

TEST(ContactLanes, AStickingSpringGrowsBySlipTimesDtAndASlidingOneCarriesTheCoulombLimit) {
  const PairParameters p = soybean_like();
  ContactLanes c{};
  // Even lanes stick (slow slip, deep overlap), odd ones slide (fast slip, shallow overlap).
  for (int l = 0; l < ContactLanes::kLanes; ++l) set_lane(c, l, l % 2 ? 1e-6 : 1e-4, l % 2 ? 2.0 : 1e-4);
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    const double d = c.overlap[l], v = c.dv[0][l];
    const contact::LaneForce f = evaluate<contact::HertzMindlin>(p, c, l);
    const contact::Stiffness s = contact::HertzMindlin::stiffness(p, c.r_eff[l], d);
    const double c_base = -contact::HertzMindlin::kDampingFactor * p.beta * std::sqrt(s.normal * c.m_eff[l]);
    const double fn = (2.0 / 3.0) * s.normal * d;  // no normal velocity
    ASSERT_NEAR(f.fn, fn, 1e-12 * fn);
    const double ft_stick = -s.tangential * v * kDt - c_base * p.tangential_damping_ratio * v;
    if (l % 2 == 0) {
      ASSERT_LT(std::abs(ft_stick), p.friction * fn) << "lane " << l << " was meant to stick";
      EXPECT_NEAR(f.force.x, ft_stick, 1e-12 * std::abs(ft_stick)) << "lane " << l;
      EXPECT_NEAR(c.tangential[0][l], v * kDt, 1e-15 * v * kDt);
    } else {
      ASSERT_GT(std::abs(ft_stick), p.friction * fn) << "lane " << l << " was meant to slide";
      EXPECT_NEAR(f.force.x, -p.friction * fn, 1e-12 * p.friction * fn) << "lane " << l;
      EXPECT_NEAR(c.tangential[0][l], p.friction * fn / s.tangential, 1e-12 * p.friction * fn / s.tangential);
    }
    EXPECT_EQ(f.force.y, 0.0);
    EXPECT_EQ(c.tangential[2][l], 0.0);
  }
}

TEST(ContactLanes, LinearSpringIsKnTimesOverlapAndCarriesTheSameCoulombLimit) {
  const PairParameters p = soybean_like();
  ContactLanes c{};
  for (int l = 0; l < ContactLanes::kLanes; ++l) set_lane(c, l, 1e-4, l % 2 ? 50.0 : 0.0);
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    const contact::LaneForce f = evaluate<contact::LinearSpring>(p, c, l);
    EXPECT_DOUBLE_EQ(f.fn, p.kn * 1e-4);
    EXPECT_DOUBLE_EQ(f.normal_stiffness, p.kn);
    if (l % 2) EXPECT_NEAR(f.force.x, -p.friction * f.fn, 1e-12 * f.fn) << "lane " << l;
    else EXPECT_EQ(f.force.x, 0.0) << "lane " << l;
  }
}

TEST(ContactLanes, ConstantTorqueOpposesEachBodysSpinWithMuRTimesFnTimesItsLever) {
  const PairParameters p = soybean_like();
  ContactLanes c{};
  for (int l = 0; l < ContactLanes::kLanes; ++l) set_lane(c, l, 1e-5, 0.0);
  ContactLanes::put(c.arm_b, 3, Vec3(0, 0, 0));  // a wall: no lever
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    const double fn = 2.0;
    const contact::LaneTorques t = contact::RollingConstantTorque::evaluate(p, contact::contact_geometry(c, l), c, l, fn, 0.0, kDt);
    EXPECT_NEAR(t.on_a.y, -p.rolling_friction * fn * 3e-3, 1e-15);
    EXPECT_NEAR(t.on_b.y, l == 3 ? 0.0 : p.rolling_friction * fn * 3e-3, 1e-15) << "lane " << l;
    EXPECT_EQ(t.on_a.x, 0.0);
    // No rolling resistance once the contact pulls (fn < 0).
    const contact::LaneTorques none = contact::RollingConstantTorque::evaluate(p, contact::contact_geometry(c, l), c, l, -1.0, 0.0, kDt);
    EXPECT_EQ(none.on_a.y, 0.0);
  }
}

TEST(ContactLanes, EpsdSpringIsCappedAtMuRTimesREffTimesFnAndDampedBelowIt) {
  const PairParameters p = soybean_like();
  ContactLanes c{};
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    set_lane(c, l, 1e-5, 0.0);
    ContactLanes::put(c.omega_a, l, Vec3(0, 5.0, 0));
  }
  const double kn = 1e5, r = 1.65e-3, w = 5.0;
  const double k_r = 2.25 * kn * p.rolling_friction * p.rolling_friction * r * r;
  for (int l = 0; l < ContactLanes::kLanes; ++l) {
    // Even lanes: a large normal force, the spring below its cap; odd: a tiny one, capped.
    const double fn = l % 2 ? 1e-9 : 10.0;
    const contact::LaneTorques t = contact::RollingEpsd::evaluate(p, contact::contact_geometry(c, l), c, l, fn, kn, kDt);
    const double spring = -k_r * w * kDt, cap = p.rolling_friction * r * fn;
    if (l % 2 == 0) {
      const double c_r = p.rolling_damping * 2.0 * std::sqrt(1e-9 * k_r);
      EXPECT_NEAR(c.rolling[1][l], spring, 1e-12 * std::abs(spring)) << "lane " << l;
      EXPECT_NEAR(t.on_a.y, spring - c_r * w, 1e-12 * std::abs(spring - c_r * w));
    } else {
      EXPECT_NEAR(c.rolling[1][l], -cap, 1e-12 * cap) << "lane " << l;
      EXPECT_NEAR(t.on_a.y, -cap, 1e-12 * cap);
    }
    EXPECT_EQ(t.on_b.y, -t.on_a.y);
  }
}
