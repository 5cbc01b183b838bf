// The two lab tests at full scale (the rigs' defaults: J-17, Yan-13B, Hertz-Mindlin + CDT,
// 4000 seeds in the piling box, 1000 on the screening deck), against the full-scale runs
// recorded in docs/rig-piling.md and docs/rig-screening.md. A run is chaotic: an engine change
// that only reorders round-off moves its results within the spread of a run, which at full
// scale has not been measured. The recorded runs of one set-up differ by 0.1-0.5 deg of mean
// angle (piling: an engine two weeks older, the linear law) and 0.3 points of passing
// (screening, the two laws); single quick-scale runs spread more (slopes' difference: sd 5.3 deg;
// the large-aperture screening 86.7-96.7 % over four seeds), so the bands are wider than the
// recorded differences: 3 deg of mean angle, 10 points of passing. What they catch: a change of
// the physics (friction, rolling friction, damping, the walls, the deck's holes, the removal of
// drained seeds), not a change of a degree.
//
// Long: 8 min (piling) and 5 min (screening) on two threads here; `ctest -L long`.
#include "soydem/rigs.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>

using namespace soydem;
using namespace soydem::rigs;

namespace {

RigCommon full_scale() {
  RigCommon c;  // the defaults: J-17, yan-13, hertz, cdt, seed 1, full scale, all cores
  c.vtk = false;
  c.pictures = false;
  return c;
}

}  // namespace

TEST(FullScale, PilingGivesTheRecordedSlopes) {
  const RigCommon c = full_scale();
  const RigParams p = piling_params(c.variety, false);
  const PilingResult r = run_piling(c, p);
  std::printf("%s\n", r.to_json(c).dump(2).c_str());  // the run's figures, for the record
  EXPECT_EQ(r.particles, 4000u);
  EXPECT_EQ(r.settle_ended_by, "at rest");
  EXPECT_EQ(r.ended_by, "at rest");
  // Recorded: 1044 seeds left in the box, slopes 29.3 and 28.1 deg, mean 28.7 (0f8b880); 1011,
  // 29.9, 27.3, 28.6 (cd7c15e); linear spring 29.3, 27.1, mean 28.2 (ee485d1).
  EXPECT_GT(r.particles_left, 810u);
  EXPECT_LT(r.particles_left, 1210u);
  EXPECT_NEAR(r.angle_mean_deg, 28.6, 3.0);
  EXPECT_NEAR(r.angle_left_deg, 28.6, 5.0);
  EXPECT_NEAR(r.angle_right_deg, 28.6, 5.0);
  EXPECT_LT(std::abs(r.angle_left_deg - r.angle_right_deg), 6.0);
  EXPECT_GE(r.fit.left.points, 100);
  EXPECT_GE(r.fit.right.points, 100);
}

TEST(FullScale, ScreeningPassesTheRecordedShare) {
  const RigCommon c = full_scale();
  const RigParams p = screening_params(c.variety, false);
  const ScreeningResult r = run_screening(c, p);
  std::printf("%s\n", r.to_json(c).dump(2).c_str());  // the run's figures, for the record
  ASSERT_EQ(r.zones_count.size(), 5u);
  EXPECT_EQ(r.particles, 1000u);
  EXPECT_EQ(std::accumulate(r.zones_count.begin(), r.zones_count.end(), std::size_t{0}), r.particles);
  EXPECT_EQ(r.settle_ended_by, "at rest");
  // Recorded: zones 1-5 577 / 26 / 18 / 14 / 365 seeds, 63.5 % passing (0f8b880); linear
  // spring 599 / 27 / 9 / 3 / 362, 63.8 % (cd7c15e). (An earlier engine and rig set-up,
  // 59ad9e6, gave 51.0 %: docs/rig-screening.md.)
  EXPECT_NEAR(r.passing_percent, 63.5, 10.0);
  const std::size_t passed = r.zones_count[0] + r.zones_count[1] + r.zones_count[2] + r.zones_count[3];
  EXPECT_GT(r.zones_count[0], 8 * passed / 10);  // most seeds pass near the charging box
  EXPECT_EQ(r.passed.size(), passed);
}
