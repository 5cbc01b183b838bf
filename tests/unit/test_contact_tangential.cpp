// The tangential spring's carry-over into the turned tangent plane (contact/kinematics.hpp):
// projected onto the new plane and brought back to its old length. For the small turns of one
// step the length factor comes from a short series, for large ones from a root; both must give
// the exact rescaled projection to round-off (computed here in long double).
#include "contact/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;

namespace {

// The spring xi carried into the plane of normal n, with no slip and no force limit (lane 5
// of a block, the others left as they are).
Vec3 carried(const Vec3& xi, const Vec3& n) {
  contact::ContactLanes c{};
  contact::ContactLanes::put(c.tangential, 5, xi);
  contact::tangential_force_with_history(c, 5, {n.x(), n.y(), n.z()}, {0, 0, 0}, 1e-6, 1.0, 0.0, 1e300, 1.0);
  return contact::ContactLanes::vec(c.tangential, 5);
}

}  // namespace

TEST(TangentialSpring, CarriedIntoATurnedPlaneKeepsItsLengthToRoundOff) {
  const Vec3 xi0(3e-5, -1e-5, 0.0);  // in the plane of z
  const Vec3 turn_axis = Vec3(0.3, 0.9, 0.1).normalized();
  // The series serves below e = 1e-6 (a turn of ~1e-3 rad with xi across the axis), the root above.
  for (double angle : {1e-9, 1e-7, 1e-5, 3e-4, 9.9e-4, 1.01e-3, 3e-3, 1e-2, 0.1, 0.5}) {
    const Vec3 n = Eigen::AngleAxisd(angle, turn_axis) * Vec3::UnitZ();
    const Vec3 got = carried(xi0, n);
    // Reference: project in long double and rescale to the old length.
    long double x[3], nn[3], along = 0, len2 = 0, len2_after = 0;
    for (int c = 0; c < 3; ++c) {
      x[c] = xi0[c];
      nn[c] = n[c];
      along += x[c] * nn[c];
      len2 += x[c] * x[c];
    }
    for (int c = 0; c < 3; ++c) {
      x[c] -= along * nn[c];
      len2_after += x[c] * x[c];
    }
    const long double scale = std::sqrt(len2 / len2_after);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(got[c], static_cast<double>(x[c] * scale), 4e-16 * xi0.norm()) << "turn " << angle << " rad, component " << c;
    EXPECT_NEAR(got.norm(), xi0.norm(), 3e-16 * xi0.norm()) << "turn " << angle << " rad";
    EXPECT_NEAR(got.dot(n), 0.0, 3e-16 * xi0.norm()) << "turn " << angle << " rad";
  }
}

TEST(TangentialSpring, ASpringAlongTheNewNormalIsDroppedAndAFreshOneIsUntouched) {
  // Turned by 90 degrees onto the spring's own direction: nothing is left in the plane.
  EXPECT_EQ(carried(Vec3(2e-5, 0, 0), Vec3::UnitX()), Vec3::Zero());
  // No spring yet: only this step's slip (none here).
  EXPECT_EQ(carried(Vec3::Zero(), Vec3::UnitZ()), Vec3::Zero());
}
