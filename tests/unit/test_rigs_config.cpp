// Rig scenarios as configs: the exported text loads with the ordinary loader, parameters
// parse with units, the fill region is inside the tilted box, sweeps find "stable from".
#include "soydem/config.hpp"
#include "soydem/rigs.hpp"
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;
using namespace soydem::rigs;

TEST(RigsConfig, ScreeningExportLoadsWithTheLoader) {
  RigCommon c;
  c.quick = true;
  RigParams p = screening_params("J-17", true);
  const std::string text = screening_config(c, p);
  Scenario sc = load_scenario_text(text, "exported screening");
  EXPECT_EQ(sc.sim->bodies().size(), static_cast<std::size_t>(p.get("particles")));
  ASSERT_EQ(sc.sim->wall_groups().size(), 3u);
  EXPECT_EQ(sc.sim->wall_groups()[0].name, "deck");
  const auto* plate = dynamic_cast<const PerforatedPlateShape*>(sc.sim->wall_groups()[0].shapes[0].get());
  ASSERT_NE(plate, nullptr);
  EXPECT_DOUBLE_EQ(plate->params().hole_diameter, 7.8e-3);
  EXPECT_GT(plate->hole_count(), 10u);
  // The plugboard moves perpendicular to the deck: along the rotated z axis.
  const auto& segs = sc.sim->wall_groups()[2].motion.segments();
  ASSERT_EQ(segs.size(), 1u);
  const double th = 11.0 * kPi / 180;
  EXPECT_NEAR(segs[0].velocity.x(), 0.3 * std::sin(th), 1e-12);
  EXPECT_NEAR(segs[0].velocity.z(), 0.3 * std::cos(th), 1e-12);
  // Every seed starts inside the charging box (deck frame), above the deck.
  const Quat q(Eigen::AngleAxisd(th, Vec3::UnitY()));
  for (const Vec3& x : sc.sim->bodies().position) {
    const Vec3 l = q.conjugate() * x;
    EXPECT_GT(l.x(), 0);
    EXPECT_LT(l.x(), p.get("box-length"));
    EXPECT_GT(l.z(), 0);
    EXPECT_LT(std::abs(l.y()), p.get("box-width") / 2);
  }
}

TEST(RigsConfig, PilingAndDeckExportsLoad) {
  RigCommon c;
  c.quick = true;
  c.variety = "Z-39";
  c.model = "yan-9";
  const RigParams pp = piling_params("Z-39", true);
  Scenario pile = load_scenario_text(piling_config(c, pp), "exported piling");
  EXPECT_EQ(pile.sim->bodies().size(), static_cast<std::size_t>(pp.get("particles")));
  EXPECT_EQ(pile.sim->wall_groups().size(), 4u);
  EXPECT_DOUBLE_EQ(pile.sim->settings().time_step_safety, pp.get("time-step-safety"));
  for (const Vec3& x : pile.sim->bodies().position) {
    EXPECT_GT(x.z(), 0);
    EXPECT_LT(x.z(), pp.get("box-height"));
    EXPECT_GT(x.x(), 0);
    EXPECT_LT(x.x(), pp.get("box-length"));
  }
  Scenario deck = load_scenario_text(deck_contact_config(c, deck_contact_params("Z-39", true), 0), "deck");
  EXPECT_EQ(deck.sim->bodies().size(), 1u);
  // The header comment gives the sizes as a user writes them ("aperture 8.200000000000001 mm").
  const std::string screen = screening_config(c, screening_params("Z-39", true));
  EXPECT_NE(screen.find("# variety Z-39, model Yan-9B, incline 15 deg, aperture 8.2 mm\n"), std::string::npos)
      << screen.substr(0, 300);
}

TEST(RigsConfig, VarietyDefaultsAndUnits) {
  EXPECT_DOUBLE_EQ(screening_params("Z-39", false).get("incline"), 15.0);
  EXPECT_DOUBLE_EQ(screening_params("Z-39", false).get("aperture"), 8.2e-3);
  EXPECT_DOUBLE_EQ(screening_params("J-17", false).get("incline"), 11.0);
  EXPECT_DOUBLE_EQ(screening_params("J-17", false).get("particles"), 1000.0);
  EXPECT_DOUBLE_EQ(piling_params("J-17", false).get("particles"), 4000.0);
  RigParams p = screening_params("J-17", false);
  p.set("aperture", "7.6mm");
  EXPECT_DOUBLE_EQ(p.get("aperture"), 7.6e-3);
  p.set("incline", "0.2rad");
  EXPECT_NEAR(p.get("incline"), 0.2 * 180 / kPi, 1e-12);
  p.set("plug-speed", "50mm/s");
  EXPECT_DOUBLE_EQ(p.get("plug-speed"), 0.05);
  EXPECT_THROW(p.set("aperture", "7.6 furlongs"), Error);
  EXPECT_THROW(p.set("aperture", "wide"), Error);
  EXPECT_THROW(p.set("no-such-thing", "1"), Error);
  RigCommon c;
  c.model = "no-such-model";
  EXPECT_THROW(screening_config(c, p), Error);
  c.model = "yan-13";
  p.set("particles", "100000");
  EXPECT_THROW(screening_config(c, p), Error);  // the charging box cannot hold them
}

TEST(RigsConfig, StableFromAndCollisionCounter) {
  EXPECT_EQ(stable_from_index({10, 20, 28, 29.5, 30}, 2.0), 2u);
  EXPECT_EQ(stable_from_index({30, 10, 29.5, 30}, 1.0), 2u);
  EXPECT_EQ(stable_from_index({1, 2, 3}, 0.5), 2u);
  CollisionCounter cc;
  for (int k : {0, 1, 1, 2, 1, 0, 0, 1, 0, 3, 3}) cc.observe(k);
  cc.finish();
  ASSERT_EQ(cc.collisions().size(), 3u);
  EXPECT_EQ(cc.collisions()[0], 2);
  EXPECT_EQ(cc.collisions()[1], 1);
  EXPECT_EQ(cc.collisions()[2], 3);
}
