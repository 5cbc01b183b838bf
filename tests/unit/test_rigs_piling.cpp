// A quick-scale piling run leaves two slopes of similar angle, in the range of real seeds,
// and writes the front view, the fit picture and the VTK series.
#include "soydem/rigs.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

using namespace soydem;
using namespace soydem::rigs;

TEST(RigsPiling, QuickRunGivesTwoSimilarAngles) {
  RigCommon c;
  c.quick = true;
  // One thread: under ctest -j on two busy cores, OpenMP's waiting threads cost more than
  // they give (a 2-thread run used 3x the CPU of a 1-thread one here); results do not
  // depend on the thread count.
  c.threads = 1;
  const auto dir = std::filesystem::temp_directory_path() / ("soydem_piling_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  c.out_dir = dir.string();
  const RigParams p = piling_params(c.variety, true);
  const PilingResult r = run_piling(c, p);
  EXPECT_EQ(r.particles, static_cast<std::size_t>(p.get("particles")));
  EXPECT_LT(r.particles_left, r.particles);  // the slot drained some
  EXPECT_GT(r.particles_left, r.particles / 4);
  EXPECT_GT(r.angle_left_deg, 10.0);
  EXPECT_LT(r.angle_left_deg, 50.0);
  EXPECT_GT(r.angle_right_deg, 10.0);
  EXPECT_LT(r.angle_right_deg, 50.0);
  // The quick box's slopes are only about six seed lengths long: over 17 quick runs (nine
  // seeds, eight of them also with the start mirrored in x) left minus right had mean +1.1 deg
  // and standard deviation 5.3 deg (docs/rig-piling.md), so a single run is allowed 12 deg
  // (2.3 sd); a real asymmetry of the rig is tested by RigsMirror, not here.
  EXPECT_LT(std::abs(r.angle_left_deg - r.angle_right_deg), 12.0);
  EXPECT_NEAR(r.angle_mean_deg, 0.5 * (r.angle_left_deg + r.angle_right_deg), 1e-9);
  // Each slope is a real line of many outline points, not a few seeds.
  EXPECT_GE(r.fit.left.points, 60);
  EXPECT_GE(r.fit.right.points, 60);
  EXPECT_TRUE(std::filesystem::exists(r.front_view_png));
  EXPECT_TRUE(std::filesystem::exists(r.fit_png));
  EXPECT_TRUE(std::filesystem::exists(dir / "series.pvd"));
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  std::filesystem::remove_all(dir);
}
