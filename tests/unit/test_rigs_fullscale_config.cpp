// The full-scale defaults of both rigs and the sweep ranges the docs advertise build a
// config whose initial lattice lies inside the (possibly extended) walls. No run.
#include "soydem/config.hpp"
#include "soydem/rigs.hpp"
#include "soydem/runner.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fmt/core.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

using namespace soydem;
using namespace soydem::rigs;

namespace {

Vec3 v3(const YAML::Node& n) { return Vec3(n[0].as<double>(), n[1].as<double>(), n[2].as<double>()); }

YAML::Node wall(const YAML::Node& cfg, const std::string& name) {
  for (const auto& w : cfg["walls"])
    if (w["name"].as<std::string>() == name) return w;
  ADD_FAILURE() << "no wall " << name;
  return YAML::Node();
}

// The piling box's walls hold the fill region; they are the user's box-height unless the
// lattice needs more, and then only just taller than the lattice.
void check_piling(const std::string& text, const RigParams& p, double r, const std::string& what) {
  SCOPED_TRACE(what);
  const YAML::Node cfg = YAML::Load(text);
  const YAML::Node box = wall(cfg, "box");
  const Vec3 lo = v3(box["lo"]), hi = v3(box["hi"]);
  const Vec3 flo = v3(cfg["factories"][0]["region"]["lo"]), fhi = v3(cfg["factories"][0]["region"]["hi"]);
  const double L = p.get("box-length"), W = p.get("box-width"), H = p.get("box-height");
  EXPECT_DOUBLE_EQ(lo.x(), 0);
  EXPECT_DOUBLE_EQ(hi.x(), L);
  EXPECT_DOUBLE_EQ(hi.y() - lo.y(), W);
  EXPECT_GE(hi.z(), H);
  EXPECT_GE(flo.x(), lo.x());
  EXPECT_LE(fhi.x(), hi.x());
  EXPECT_GE(flo.y(), lo.y());
  EXPECT_LE(fhi.y(), hi.y());
  EXPECT_GE(flo.z(), 0);
  EXPECT_LE(fhi.z(), hi.z());
  if (hi.z() > H) EXPECT_LT(hi.z() - fhi.z(), r) << "walls extended more than the lattice needs";
  EXPECT_EQ(cfg["factories"][0]["count"].as<long>(), std::lround(p.get("particles")));
}

}  // namespace

TEST(RigsFullScale, DefaultPilingLoadsWithEverySeedInsideTheWalls) {
  RigCommon c;  // J-17, Yan-13B, full scale
  const RigParams p = piling_params("J-17", false);
  ASSERT_EQ(p.get("particles"), 4000);
  const std::string text = piling_config(c, p);
  check_piling(text, p, 5e-3, "default");
  const YAML::Node box = wall(YAML::Load(text), "box");
  const double top = v3(box["hi"]).z();
  EXPECT_GT(top, p.get("box-height"));  // the 4000-seed lattice is about 300 mm high
  Scenario sc = load_scenario_text(text, "full-scale piling");
  ASSERT_EQ(sc.sim->bodies().size(), 4000u);
  EXPECT_TRUE(sc.warnings.empty()) << sc.warnings.front();  // the fill region cuts no wall
  const double L = p.get("box-length"), W = p.get("box-width");
  for (std::size_t i = 0; i < sc.sim->bodies().size(); ++i) {
    const Vec3& x = sc.sim->bodies().position[i];
    const double r = sc.sim->templates()[sc.sim->bodies().template_index[i]].bounding_radius;
    ASSERT_GT(x.x() - r, 0);
    ASSERT_LT(x.x() + r, L);
    ASSERT_LT(std::abs(x.y()) + r, W / 2);
    ASSERT_GT(x.z() - r, 0);
    ASSERT_LT(x.z() + r, top);
  }
}

TEST(RigsFullScale, PilingSweepRangesBuild) {
  for (const char* v : {"J-17", "Z-39", "S-42"}) {
    RigCommon c;
    c.variety = v;
    for (double L : {0.14, 0.16, 0.18, 0.2, 0.22, 0.24, 0.26}) {
      RigParams p = piling_params(v, false);
      p.set_value("box-length", L);
      check_piling(piling_config(c, p), p, 5e-3, fmt::format("{} box-length {}", v, L));
    }
    for (double W : {0.02, 0.032, 0.048, 0.064, 0.08}) {
      RigParams p = piling_params(v, false);
      p.set_value("box-width", W);
      check_piling(piling_config(c, p), p, 5e-3, fmt::format("{} box-width {}", v, W));
    }
    for (double n : {500.0, 1000.0, 2000.0, 4000.0, 6000.0, 8000.0}) {
      RigParams p = piling_params(v, false);
      p.set_value("particles", n);
      check_piling(piling_config(c, p), p, 5e-3, fmt::format("{} particles {}", v, n));
    }
  }
  // The quick box still fits its walls as they are.
  RigCommon c;
  const RigParams q = piling_params("J-17", true);
  const YAML::Node box = wall(YAML::Load(piling_config(c, q)), "box");
  EXPECT_DOUBLE_EQ(v3(box["hi"]).z(), q.get("box-height"));
}

TEST(RigsFullScale, DefaultScreeningLoadsWithEverySeedInsideTheChargingBox) {
  for (const char* v : {"J-17", "Z-39", "S-42"}) {
    SCOPED_TRACE(v);
    RigCommon c;
    c.variety = v;
    const RigParams p = screening_params(v, false);
    const std::string text = screening_config(c, p);
    const YAML::Node cfg = YAML::Load(text);
    const double Hw = v3(wall(cfg, "side-walls")["hi"]).z();
    EXPECT_GE(Hw, p.get("box-height"));
    // The plugboard (the charging box's downhill wall) is as tall as the side walls.
    EXPECT_DOUBLE_EQ(2 * wall(cfg, "plugboard")["half_v"].as<double>(), Hw);
    Scenario sc = load_scenario_text(text, "full-scale screening");
    ASSERT_EQ(sc.sim->bodies().size(), 1000u);
    EXPECT_TRUE(sc.warnings.empty()) << sc.warnings.front();  // the fill region cuts no wall
    const double th = p.get("incline") * kPi / 180;
    const Quat q(Eigen::AngleAxisd(th, Vec3::UnitY()));
    for (std::size_t i = 0; i < sc.sim->bodies().size(); ++i) {
      const Vec3 l = q.conjugate() * sc.sim->bodies().position[i];
      const double r = sc.sim->templates()[sc.sim->bodies().template_index[i]].bounding_radius;
      ASSERT_GT(l.x() - r, 0);
      ASSERT_LT(l.x() + r, p.get("box-length"));
      ASSERT_LT(std::abs(l.y()) + r, p.get("box-width") / 2);
      ASSERT_GT(l.z() - r, 0);
      ASSERT_LT(l.z() + r, Hw);
    }
  }
}

TEST(RigsFullScale, ScreeningSweepRangesBuild) {
  // Paper Fig. 7: incline 5-11 deg (Z-39 runs at 15), aperture 6.6-8.2 mm; up to the default 1000 seeds
  // (at 15 deg about 1100 is the most the 100 mm charging box holds as a lattice).
  for (const char* v : {"J-17", "Z-39"}) {
    RigCommon c;
    c.variety = v;
    auto check = [&](const RigParams& p, const std::string& what) {
      SCOPED_TRACE(what);
      const YAML::Node cfg = YAML::Load(screening_config(c, p));
      const double Hw = v3(wall(cfg, "side-walls")["hi"]).z();
      EXPECT_GE(Hw, p.get("box-height"));
      // The region's corners, in the deck frame, inside the charging box.
      const Vec3 lo = v3(cfg["factories"][0]["region"]["lo"]), hi = v3(cfg["factories"][0]["region"]["hi"]);
      const Quat q(Eigen::AngleAxisd(p.get("incline") * kPi / 180, Vec3::UnitY()));
      for (int k = 0; k < 8; ++k) {
        const Vec3 w((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
        const Vec3 l = q.conjugate() * w;
        EXPECT_GT(l.x(), 0);
        EXPECT_LT(l.x(), p.get("box-length"));
        EXPECT_GT(l.z(), 0);
        EXPECT_LT(l.z(), Hw);
      }
    };
    for (double inc : {5.0, 7.0, 9.0, 11.0, 15.0}) {
      RigParams p = screening_params(v, false);
      p.set_value("incline", inc);
      check(p, fmt::format("{} incline {}", v, inc));
    }
    for (double n : {250.0, 500.0, 1000.0}) {
      RigParams p = screening_params(v, false);
      p.set_value("particles", n);
      check(p, fmt::format("{} particles {}", v, n));
    }
  }
}

// The runner refuses particles that start inside a wall (or behind a plane) and particles too fast
// for the time step: the full-scale rigs' starts, and the deck-contact seeds released over the
// deck, must pass those checks. A few steps only.
TEST(RigsFullScale, StartsPassTheRunnersStartChecks) {
  auto start = [](const std::string& text, const std::string& what) {
    SCOPED_TRACE(what);
    Scenario sc = load_scenario_text(text, what);
    sc.duration = 3 * sc.sim->dt();
    sc.outputs = OutputSpec{};
    RunOptions o;
    o.out_dir = (std::filesystem::temp_directory_path() / fmt::format("soydem_fullscale_start_{}", ::getpid())).string();
    o.quiet = true;
    Runner r(sc, o);
    RunReport rep;
    EXPECT_NO_THROW(rep = r.run());
    EXPECT_TRUE(rep.warnings.empty()) << rep.warnings.front();
    std::filesystem::remove_all(o.out_dir);
  };
  RigCommon c;
  start(piling_config(c, piling_params("J-17", false)), "full-scale piling");
  for (const char* v : {"J-17", "Z-39", "S-42"}) {
    c.variety = v;
    start(screening_config(c, screening_params(v, false)), fmt::format("full-scale screening {}", v));
  }
  c.variety = "J-17";
  for (int i : {0, 1, 7}) start(deck_contact_config(c, deck_contact_params("J-17", false), i), fmt::format("deck seed {}", i));
}
