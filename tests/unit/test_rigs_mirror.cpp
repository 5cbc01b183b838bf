// The piling rig is mirror-symmetric in x (box, floor, slot, plugboard pulled along +y), and
// so must be its simulation: a start mirrored about the box centre gives the mirrored motion.
// This pins the cause of the left/right slope differences of single runs on the initial
// packing (docs/rig-piling.md), not on the engine or the rig.
#include "soydem/config.hpp"
#include "soydem/rigs.hpp"

#include <gtest/gtest.h>

#include <cmath>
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

}  // namespace

TEST(RigsMirror, MirroredPilingStartGivesTheMirroredMotion) {
  RigCommon c;
  c.quick = true;
  c.threads = 1;
  RigParams p = piling_params("J-17", true);
  p.set_value("particles", 20);  // one loose layer: seeds touch the floor, the walls and each other
  const std::string text = piling_config(c, p);
  Scenario a = load_scenario_text(text, "piling"), b = load_scenario_text(text, "piling mirrored");
  const double L = p.get("box-length");
  const Mat3 M = Vec3(-1, 1, 1).asDiagonal();
  BodyArrays& mb = b.sim->bodies_mutable();
  for (std::size_t i = 0; i < mb.size(); ++i) {
    const Mat3 S = body_mirror(b.sim->templates()[mb.template_index[i]]);
    ASSERT_FALSE(S.isZero()) << "the seed model has no mirror plane";
    mb.position[i].x() = L - mb.position[i].x();
    mb.orientation[i] = Quat(Mat3(M * mb.orientation[i].toRotationMatrix() * S));
  }
  // Past the opening of the plugboard (settle-time 0.3 s, 0.05 s travel) and the fall of
  // the seeds that stood on it.
  const double t_end = p.get("settle-time") + 0.1;
  double max_gap = 0, max_speed = 0, max_dv = 0;
  for (double t = 0.05; t < t_end + 1e-9; t += 0.05) {
    a.sim->run_until(t);
    b.sim->run_until(t);
    std::unordered_map<std::int64_t, std::size_t> slot;
    for (std::size_t i = 0; i < b.sim->bodies().size(); ++i) slot[b.sim->bodies().id[i]] = i;
    ASSERT_EQ(a.sim->bodies().size(), b.sim->bodies().size());
    for (std::size_t i = 0; i < a.sim->bodies().size(); ++i) {
      const std::size_t j = slot.at(a.sim->bodies().id[i]);
      const Vec3 xb = M * b.sim->bodies().position[j] + Vec3(L, 0, 0);
      max_gap = std::max(max_gap, (a.sim->bodies().position[i] - xb).norm());
      max_speed = std::max(max_speed, a.sim->bodies().velocity[i].norm());
      // Velocities at the seed's surface (about 5 mm from its centre) agree to 0.1 mm/s;
      // angular velocity is a pseudovector: its mirror image is -M w.
      const Vec3 vb = M * b.sim->bodies().velocity[j];
      const Vec3 wb = -(M * b.sim->angular_velocity(j));
      max_dv = std::max(max_dv, (a.sim->bodies().velocity[i] - vb).norm());
      max_dv = std::max(max_dv, 5e-3 * (a.sim->angular_velocity(i) - wb).norm());
    }
  }
  EXPECT_GT(max_speed, 0.2);  // seeds did fall through the opened slot
  // Round-off grows (the motion is chaotic) but stays far below a seed size (~7 mm); a rule
  // that treats -x and +x differently (walls, edges, contact order) gives 1e-4 m and more.
  EXPECT_LT(max_gap, 2e-6);
  EXPECT_LT(max_dv, 1e-4);
}
