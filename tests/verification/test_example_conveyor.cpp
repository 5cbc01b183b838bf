// The conveyor example (examples/conveyor/conveyor.yaml) run as a user runs it, through the
// Runner, shortened (20 seeds fed in 0.2 s, 1.8 s in all, as the example):
//  - the belt's geometry stays where it is (only its surface moves);
//  - the seeds lying on the belt's middle stretch move at the belt's speed: their median speed
//    along it is U (a seed that rolls lags, none is faster than the belt by more than a bounce);
//  - no seed reaches the bin sooner than the belt could carry it from the feed region's far
//    edge (195 mm at U), and every seed is delivered: the bin's count is all of them, nothing
//    is NaN.
#include "soydem/config.hpp"
#include "soydem/runner.hpp"
#include "support/example_run.hpp"
#include "support/scene.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <unistd.h>

using namespace soydem;
using soydem::testing::group_index;
namespace fs = std::filesystem;

namespace {
const std::string kExample = std::string(SOYDEM_SOURCE_DIR) + "/examples/conveyor/conveyor.yaml";
constexpr double kBeltSpeed = 0.25, kDuration = 1.8;
constexpr int kSeeds = 20;
}  // namespace

TEST(ExampleConveyor, TheBeltCarriesEverySeedToTheBinAtItsSpeed) {
  Scenario sc = load_scenario_file(kExample, {{"simulation.duration", fmt::format("{}", kDuration)},
                                              {"simulation.threads", "1"},
                                              {"factories.0.count", fmt::format("{}", kSeeds)},
                                              {"outputs.snapshots", "[]"},
                                              {"outputs.vtk", "0"}});
  Simulation& sim = *sc.sim;
  const int belt = group_index(sim, "belt");
  ASSERT_GE(belt, 0);
  EXPECT_EQ(sim.wall_groups()[belt].surface_velocity, Vec3(kBeltSpeed, 0, 0));
  std::vector<double> riding;  // speed along the belt of seeds lying on its middle stretch
  double first_delivery = 1e9, worst_pose = 0;
  int not_finite = 0;
  long long steps = 0;
  std::size_t present = 0;
  auto observe = [&](const Simulation& s) {
    const BodyArrays& b = s.bodies();
    worst_pose = std::max(worst_pose, s.wall_groups()[belt].pose.translation.norm());
    if (b.size() < present && first_delivery > 1e8) first_delivery = s.time();
    present = b.size();
    if (++steps % 2000) return;
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (!b.position[i].allFinite() || !b.velocity[i].allFinite()) ++not_finite;
      const Vec3& x = b.position[i];
      if (x.x() > 0.06 && x.x() < 0.2 && x.z() < 6e-3 && std::abs(b.velocity[i].z()) < 0.01)
        riding.push_back(b.velocity[i].x());
    }
  };
  const fs::path dir = soydem::testing::fresh_example_dir("conveyor");
  const RunReport rep = soydem::testing::run_quietly(sc, dir, observe);
  const int delivered = rep.results["sinks"]["bin"].get<int>();
  ASSERT_GT(riding.size(), 50u);
  std::sort(riding.begin(), riding.end());
  const double median = riding[riding.size() / 2];
  std::printf("t = %.3f s: %d of %d seeds in the bin, the first at %.3f s; %zu samples of seeds on the belt, speed "
              "median %.5f m/s (belt %.2f), range [%.4f, %.4f]\n",
              sim.time(), delivered, kSeeds, first_delivery, riding.size(), median, kBeltSpeed, riding.front(),
              riding.back());
  EXPECT_EQ(not_finite, 0);
  EXPECT_EQ(worst_pose, 0.0);
  EXPECT_NEAR(median / kBeltSpeed, 1.0, 1e-2);
  EXPECT_LT(riding.back(), 1.5 * kBeltSpeed);
  EXPECT_GT(first_delivery, 0.195 / kBeltSpeed);
  EXPECT_EQ(delivered, kSeeds);
  EXPECT_EQ(sim.bodies().size(), 0u);
  fs::remove_all(dir);
}
