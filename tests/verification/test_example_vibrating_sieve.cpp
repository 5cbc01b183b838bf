// The vibrating-sieve example (examples/vibrating_sieve/vibrating_sieve.yaml) run as a user runs
// it, through the Runner, shortened (40 seeds, vibrating from 0.25 s, 0.45 s in all):
//  - the sieve and its frame move as the closed form of their oscillation at every step;
//  - every seed that goes through the sieve does so through a hole: where its centre crosses the
//    sieve's plane, it lies inside a hole's disc (a seed through a ligament or the sieve's edge
//    would not);
//  - the regions' counts add up to all seeds, nothing is NaN, and seeds pass.
#include "soydem/config.hpp"
#include "support/example_run.hpp"
#include "support/scene.hpp"
#include "soydem/runner.hpp"
#include "soydem/shapes_wall.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <unistd.h>

using namespace soydem;
using soydem::testing::group_index;
namespace fs = std::filesystem;

namespace {
const std::string kExample = std::string(SOYDEM_SOURCE_DIR) + "/examples/vibrating_sieve/vibrating_sieve.yaml";
constexpr double kStart = 0.25, kDuration = 0.45, kFrequency = 12, kAmplitude = 2e-3;
constexpr int kSeeds = 40;

}  // namespace

TEST(ExampleVibratingSieve, SeedsPassOnlyThroughTheHolesOfTheVibratingSieve) {
  Scenario sc = load_scenario_file(kExample, {{"simulation.duration", fmt::format("{}", kDuration)},
                                              {"simulation.threads", "1"},
                                              {"factories.0.count", fmt::format("{}", kSeeds)},
                                              {"walls.0.motion.start", fmt::format("{}", kStart)},
                                              {"walls.1.motion.start", fmt::format("{}", kStart)},
                                              {"outputs.snapshots", "[]"},
                                              {"outputs.vtk", "0"}});
  Simulation& sim = *sc.sim;
  const int sieve = group_index(sim, "sieve"), frame = group_index(sim, "frame");
  ASSERT_GE(sieve, 0);
  ASSERT_GE(frame, 0);
  const auto* plate = dynamic_cast<const PerforatedPlateShape*>(sim.wall_groups()[sieve].shapes.at(0).get());
  ASSERT_NE(plate, nullptr);
  const Vec3 sieve0 = sim.wall_groups()[sieve].initial_pose.translation;
  const Vec3 frame0 = sim.wall_groups()[frame].initial_pose.translation;
  const double w = 2 * kPi * kFrequency;
  const BodyArrays& b = sim.bodies();
  ASSERT_EQ(b.size(), static_cast<std::size_t>(kSeeds));
  std::vector<double> last_z(b.size() + 64, 1e9);  // by body id: the centre's height over the sieve
  double worst_pose = 0;
  int crossings = 0, outside_a_hole = 0, not_finite = 0;
  auto observe = [&](const Simulation& s) {
    const double tau = std::max(0.0, s.time() - kStart);
    const Vec3 moved = kAmplitude * std::sin(w * tau) * Vec3(1, 0, 1);
    const Pose& now = s.wall_groups()[sieve].pose;
    worst_pose = std::max({worst_pose, (now.translation - sieve0 - moved).norm(),
                           (s.wall_groups()[frame].pose.translation - frame0 - moved).norm()});
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (!b.position[i].allFinite()) {
        ++not_finite;
        continue;
      }
      const Vec3 local = now.to_local(b.position[i]);
      double& prev = last_z.at(static_cast<std::size_t>(b.id[i]));
      if (prev >= 0 && local.z() < 0) {
        ++crossings;
        if (plate->hole_at(local.x(), local.y()) < 0) ++outside_a_hole;
      }
      prev = local.z();
    }
  };
  const fs::path dir = soydem::testing::fresh_example_dir("sieve");
  const RunReport rep = soydem::testing::run_quietly(sc, dir, observe);
  const int passed = rep.results["regions"]["passed"].get<int>();
  const int on_sieve = rep.results["regions"]["on_sieve"].get<int>();
  std::printf("t = %.3f s, %lld steps; %d crossings of the sieve's plane, %d outside a hole; regions: on the sieve %d, "
              "passed %d; worst pose error %.2e m\n",
              sim.time(), static_cast<long long>(rep.steps), crossings, outside_a_hole, on_sieve, passed, worst_pose);
  EXPECT_NEAR(sim.time(), kDuration, 1e-5);
  EXPECT_EQ(not_finite, 0);
  EXPECT_LT(worst_pose, 1e-12);
  EXPECT_EQ(outside_a_hole, 0);
  EXPECT_EQ(passed + on_sieve, kSeeds);
  EXPECT_GT(passed, 0);
  EXPECT_GE(crossings, passed);  // more when a seed is still in a hole (its centre below the top face), or came back up
  fs::remove_all(dir);
}
