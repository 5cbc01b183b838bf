// Quick-scale self-flow screening with apertures much larger than the seed.
#include "support/screening_setup.hpp"

#include <gtest/gtest.h>

using namespace soydem;
using namespace soydem::rigs;
using namespace soydem::testing;

// Every seed passes and lands: the run ends because the deck is empty (about 1 s simulated,
// 10-15 CPU-seconds).
TEST(RigsScreening, AperturesMuchLargerThanTheLengthPassNearlyAll) {
  const RigCommon c = quick_common();
  RigParams p = test_params(c);
  const double L = find_variety(c.variety).size.L;
  p.set_value("aperture", 2.5 * L);
  // Three rows of these holes reaching to within 0.5 mm of the side walls: with a wider
  // deck a seed can roll down the unperforated strip along a wall.
  p.set_value("box-width", 0.066);
  // At 11 deg part of the charge stays at rest in the charging box (steeper than its
  // angle of repose is needed to empty it); the test is about the holes, so tilt more.
  p.set_value("incline", 20.0);
  p.set_value("run-time", 1.0);
  const ScreeningResult r = run_screening(c, p);
  EXPECT_EQ(total(r), r.particles);
  // A few seeds slide over the rims between the holes and off the deck's end. Which ones is
  // chaotic: seeds 1-4, before and after a change that only reordered round-off, gave
  // 86.7-96.7 % (26-29 of 30), so "nearly all" is taken as at least 80 %; broken holes give 0 %.
  EXPECT_GE(r.passing_percent, 80.0);
  EXPECT_EQ(r.ended_by, "all seeds left the deck");
}
