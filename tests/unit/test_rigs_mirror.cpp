// The piling rig is mirror-symmetric in x (box, floor, slot, plugboard pulled along +y), and
// so must be its simulation: a start mirrored about the box centre gives the mirrored motion.
// This pins the cause of the left/right slope differences of single runs on the initial
// packing (docs/rig-piling.md), not on the engine or the rig.
#include "soydem/config.hpp"
#include "soydem/rigs.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <unordered_map>

using namespace soydem;
using namespace soydem::rigs;

namespace {

// The reflection of the body frame that maps a template's sub-spheres onto themselves.
Mat3 body_mirror(const BodyTemplate& t) {
  for (const Vec3 d : {Vec3(-1, 1, 1), Vec3(1, -1, 1), Vec3(1, 1, -1)}) {
    bool all = true;
    for (const auto& s : t.spheres) {
      bool found = false;
      for (const auto& s2 : t.spheres)
        found = found || ((s2.center - d.asDiagonal() * s.center).norm() < 1e-12 && s2.radius == s.radius);
      all = all && found;
    }
    if (all) return d.asDiagonal();
  }
  return Mat3::Zero();
}

struct MirrorDifference {
  double max_gap = 0;    // largest distance between a seed and its mirror image's image [m]
  double max_dv = 0;     // largest velocity difference, surface speed of the spin included [m/s]
  double max_speed = 0;  // fastest seed of the first run [m/s]
};

// Runs the quick piling rig with 20 seeds and the same start mirrored about the box centre;
// `twist` [rad] turns every mirrored seed about z before the start, to show what a start that
// is not quite the mirror image gives.
MirrorDifference run_mirrored(double twist) {
  RigCommon c;
  c.quick = true;
  c.threads = 1;
  RigParams p = piling_params("J-17", true);
  p.set_value("particles", 20);  // one loose layer: seeds touch the floor, the walls and each other
  const std::string text = piling_config(c, p);
  Scenario a = load_scenario_text(text, "piling"), b = load_scenario_text(text, "piling mirrored");
  const double L = p.get("box-length");
  const Mat3 M = Vec3(-1, 1, 1).asDiagonal();
  const Mat3 turn = Eigen::AngleAxisd(twist, Vec3::UnitZ()).toRotationMatrix();
  BodyArrays& mb = b.sim->bodies_mutable();
  MirrorDifference d;
  for (std::size_t i = 0; i < mb.size(); ++i) {
    const Mat3 S = body_mirror(b.sim->templates()[mb.template_index[i]]);
    if (S.isZero()) throw Error("the seed model has no mirror plane");
    mb.position[i].x() = L - mb.position[i].x();
    mb.orientation[i] = Quat(Mat3(turn * M * mb.orientation[i].toRotationMatrix() * S));
  }
  // Past the opening of the plugboard (settle-time 0.3 s, 0.05 s travel) and the fall of
  // the seeds that stood on it.
  const double t_end = p.get("settle-time") + 0.1;
  for (double t = 0.05; t < t_end + 1e-9; t += 0.05) {
    a.sim->run_until(t);
    b.sim->run_until(t);
    std::unordered_map<std::int64_t, std::size_t> slot;
    for (std::size_t i = 0; i < b.sim->bodies().size(); ++i) slot[b.sim->bodies().id[i]] = i;
    if (a.sim->bodies().size() != b.sim->bodies().size()) throw Error("the two runs lost different seeds");
    for (std::size_t i = 0; i < a.sim->bodies().size(); ++i) {
      const std::size_t j = slot.at(a.sim->bodies().id[i]);
      const Vec3 xb = M * b.sim->bodies().position[j] + Vec3(L, 0, 0);
      d.max_gap = std::max(d.max_gap, (a.sim->bodies().position[i] - xb).norm());
      d.max_speed = std::max(d.max_speed, a.sim->bodies().velocity[i].norm());
      // Velocities at the seed's surface (about 5 mm from its centre); angular velocity is a
      // pseudovector: its mirror image is -M w.
      const Vec3 vb = M * b.sim->bodies().velocity[j];
      const Vec3 wb = -(M * b.sim->angular_velocity(j));
      d.max_dv = std::max(d.max_dv, (a.sim->bodies().velocity[i] - vb).norm());
      d.max_dv = std::max(d.max_dv, 5e-3 * (a.sim->angular_velocity(i) - wb).norm());
    }
  }
  return d;
}

// Bounds for "the same motion, mirrored". Round-off grows (the motion is chaotic): engine
// versions that only reorder arithmetic gave gaps of 1e-7 m and less and velocity differences
// of 1.6e-5 to 1.1e-4 m/s. A start whose mirrored seeds are turned by 1e-6 rad gave a gap of
// 2.0e-6 m and 6.7e-4 m/s; by 1e-5 rad, the test below.
constexpr double kMirrorGap = 1e-6;  // m
constexpr double kMirrorDv = 3e-4;   // m/s

}  // namespace

TEST(RigsMirror, MirroredPilingStartGivesTheMirroredMotion) {
  const MirrorDifference d = run_mirrored(0.0);
  std::printf("mirrored start: max gap %.3g m, max velocity difference %.3g m/s\n", d.max_gap, d.max_dv);
  EXPECT_GT(d.max_speed, 0.2);  // seeds did fall through the opened slot
  EXPECT_LT(d.max_gap, kMirrorGap);
  EXPECT_LT(d.max_dv, kMirrorDv);
}

// The bounds above can fail: a start that differs from the mirror image by a 1e-5 rad turn of
// every mirrored seed (a rule treating -x and +x differently would amount to that or more)
// exceeds both.
TEST(RigsMirror, AStartTurnedByTenMicroradiansIsCaughtByTheBounds) {
  const MirrorDifference d = run_mirrored(1e-5);
  std::printf("start turned by 1e-5 rad: max gap %.3g m, max velocity difference %.3g m/s\n", d.max_gap, d.max_dv);
  EXPECT_GT(d.max_gap, 5 * kMirrorGap);
  EXPECT_GT(d.max_dv, 5 * kMirrorDv);
}
