// The piling drain ends when the seeds left in the box are at rest: seeds falling from the
// slot towards the sink are no part of the pile and must not keep the run going.
#include "soydem/rigs.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;
using namespace soydem::rigs;

namespace {

// Quick scale, one thread, no files: these tests only look at how the run ends.
RigCommon quiet_quick() {
  RigCommon c;
  c.quick = true;
  c.threads = 1;
  c.vtk = false;
  c.pictures = false;
  return c;
}

}  // namespace

TEST(RigsDrain, SeedsFallingToTheSinkDoNotKeepTheDrainGoing) {
  const RigCommon c = quiet_quick();
  RigParams p = piling_params(c.variety, true);
  p.set_value("particles", 12);     // one layer on the floor
  p.set_value("slot-length", 0.06);  // about half of them stand on the plugboard
  p.set_value("sink-depth", 1.0);    // the sink 1 m down: a free fall of 0.45 s
  p.set_value("run-time", 1.0);
  const PilingResult r = run_piling(c, p);
  ASSERT_LT(r.particles_left, r.particles) << "no seed fell through the slot";
  ASSERT_GT(r.particles_left, 0u);
  EXPECT_EQ(r.ended_by, "at rest");
  // Ended before the first falling seed could reach the sink (0.05 s plugboard travel +
  // sqrt(2 * 1 m / g) = 0.45 s): the falling seeds were still moving when the box was at rest.
  const double fall = std::sqrt(2 * 1.0 / 9.81);
  EXPECT_LT(r.simulated_time_s - r.settle_time_s, fall);
}

TEST(RigsDrain, BedAboveTheBoxHeightIsAnErrorAtTheOpening) {
  const RigCommon c = quiet_quick();
  RigParams p = piling_params(c.variety, true);
  p.set_value("particles", 40);     // a bed one to two seeds deep (about 10 mm)
  p.set_value("box-height", 0.006);  // lower than one seed lying flat: the walls are extended for the fill
  p.set_value("settle-time", 0.15);
  try {
    (void)run_piling(c, p);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--box-height"), std::string::npos) << e.what();
  }
}
