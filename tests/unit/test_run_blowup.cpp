// Blow-ups stop the run with a message naming the body, its position, the step and the
// probable cause; the last good state is kept (checkpoint + VTU) and no NaN reaches an
// output. Particles overlapping at the start are refused unless allowed.
#include "run_test_support.hpp"
#include "soydem/runner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

std::string two_balls(double distance, double youngs_modulus) {
  return fmt::format(R"(simulation:
  duration: 0.01
  gravity: [0, 0, 0]
materials:
  hard: {{density: 1000, youngs_modulus: {}, poisson_ratio: 0.3}}
interactions:
  - {{materials: [hard, hard], restitution: 0.9, friction: 0.3}}
templates:
  ball: {{material: hard, sphere: {{radius: 0.005}}}}
outputs:
  trajectories: 0.0001
particles:
  - {{template: ball, position: [0, 0, 0]}}
  - {{template: ball, position: [{}, 0, 0]}}
)",
                     youngs_modulus, distance);
}

// The message of the Error the start check gives ("" when the run starts), failing on a blow-up.
std::string start_error(Scenario& sc, const fs::path& dir, bool allow = false, RunReport* report = nullptr) {
  RunOptions o{dir.string(), true};
  if (allow) o.allow_initial_overlap = true;
  Runner r(sc, o);
  try {
    const RunReport rep = r.run();
    if (report) *report = rep;
  } catch (const BlowUpError& e) {
    ADD_FAILURE() << "must be refused before running, not blow up: " << e.what();
  } catch (const Error& e) {
    EXPECT_EQ(sc.sim->step_count(), 0);
    return e.what();
  }
  return "";
}

std::string start_error(const std::string& yaml, const fs::path& dir, bool allow = false,
                        RunReport* report = nullptr) {
  Scenario sc = load_scenario_text(yaml, "start.yaml");
  return start_error(sc, dir, allow, report);
}

// A state that goes non-finite within a step is found by the engine itself, at the neighbour
// build that follows (an absurd gravity, a force that overflows). That was a plain error (exit
// status 2, no last good state, no config file named); it is a blow-up, reported as the
// runner's own checks report one. The runner's checks are far apart here, so the engine's is first.
TEST(RunBlowUp, AStateThatGoesNonFiniteWithinAStepIsABlowUp) {
  const fs::path dir = runtest::temp_dir("blowup_within_a_step");
  Scenario sc = load_scenario_text(runtest::pile_scenario(0.05), "pile.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  o.blowup_check_every = 200;
  Runner r(sc, o);
  Simulation* sim = sc.sim.get();
  const std::int64_t poisoned_id = sim->bodies().id[3];
  std::string message;
  std::int64_t stopped_at = -1;
  try {
    r.run({}, [&](const Simulation& s) {
      if (s.step_count() == 230)
        sim->bodies_mutable().position[sim->slot_of(poisoned_id)].x() = std::numeric_limits<double>::infinity();
      stopped_at = s.step_count();
    });
    FAIL() << "the run did not stop";
  } catch (const BlowUpError& e) {
    message = e.what();
  } catch (const Error& e) {
    FAIL() << "not a blow-up: " << e.what();
  }
  EXPECT_LT(stopped_at, 400) << "found by the runner's own check, not within the step";
  EXPECT_NE(message.find("blew up"), std::string::npos) << message;
  EXPECT_NE(message.find(fmt::format("body {} at (", poisoned_id)), std::string::npos) << message;
  EXPECT_NE(message.find("step 200"), std::string::npos) << message;  // the last good state
  EXPECT_TRUE(fs::exists(dir / "last_good_state.ckpt"));
  const nlohmann::json j = nlohmann::json::parse(runtest::read_text(dir / "summary.json"));
  EXPECT_EQ(j.at("ended_by").get<std::string>().rfind("blow-up: ", 0), 0u) << j.at("ended_by");
  EXPECT_EQ(message.find("simulation.gravity"), std::string::npos) << message;  // Earth's: not named
}

// An absurd gravity (a slip of units or exponent) blows any run up: the message names it first.
TEST(RunBlowUp, AnAbsurdGravityIsNamedAsTheProbableCause) {
  const fs::path dir = runtest::temp_dir("blowup_gravity");
  std::string yaml = runtest::pile_scenario(0.01);
  const std::string earth = "gravity: [0, 0, -9.81]";
  ASSERT_NE(yaml.find(earth), std::string::npos);
  yaml.replace(yaml.find(earth), earth.size(), "gravity: [0, 0, -9.81e12]");
  Scenario sc = load_scenario_text(yaml, "pile.yaml");
  Runner r(sc, RunOptions{dir.string(), true});
  try {
    r.run();
    FAIL() << "the run did not stop";
  } catch (const BlowUpError& e) {
    EXPECT_NE(std::string(e.what()).find("Probable cause: simulation.gravity (9.81e+12 m/s^2, 1e+12 times Earth's) is "
                                         "probably a slip: check it."),
              std::string::npos)
        << e.what();
  }
}

TEST(RunBlowUp, NaNStopsTheRunAndKeepsTheLastGoodState) {
  const fs::path dir = runtest::temp_dir("blowup_nan");
  Scenario sc = load_scenario_text(runtest::pile_scenario(0.05, "  trajectories: 0.001\n"), "pile.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  o.blowup_check_every = 50;
  Runner r(sc, o);
  Simulation* sim = sc.sim.get();
  const std::int64_t poisoned_id = sim->bodies().id[5];
  std::string message;
  try {
    // Poison one body's velocity at step 230 (as a force NaN would): the next check (an
    // output or step 250) must catch it; the last good state is that of step 200.
    r.run({}, [&](const Simulation& s) {
      if (s.step_count() == 230) sim->bodies_mutable().velocity[sim->slot_of(poisoned_id)].x() = std::nan("");
    });
    FAIL() << "the run did not stop";
  } catch (const BlowUpError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("blew up"), std::string::npos) << message;
  EXPECT_NE(message.find(fmt::format("body {} at (", poisoned_id)), std::string::npos) << message;
  EXPECT_NE(message.find("NaN"), std::string::npos) << message;
  EXPECT_NE(message.find("Probable cause"), std::string::npos) << message;
  EXPECT_NE(message.find("time step"), std::string::npos) << message;
  EXPECT_NE(message.find("step 200"), std::string::npos) << message;  // the last good state
  EXPECT_NE(message.find("last_good_state.vtu"), std::string::npos) << message;
  ASSERT_TRUE(fs::exists(dir / "last_good_state.vtu"));
  ASSERT_TRUE(fs::exists(dir / "last_good_state.ckpt"));

  // The kept state is the finite state of step 200, and resumable.
  const CheckpointFile f = read_checkpoint((dir / "last_good_state.ckpt").string());
  Scenario again = load_scenario_text(f.config_text, "pile.yaml");
  again.sim->restore_state(f.sim_state);
  EXPECT_EQ(again.sim->step_count(), 200);
  for (std::size_t i = 0; i < again.sim->bodies().size(); ++i) {
    EXPECT_TRUE(again.sim->bodies().position[i].allFinite());
    EXPECT_TRUE(again.sim->bodies().velocity[i].allFinite());
  }
  // The outputs hold rows up to the blow-up, none of them NaN.
  const std::string csv = runtest::read_text(dir / "trajectories.csv");
  EXPECT_GT(csv.size(), 1000u);
  EXPECT_EQ(csv.find("nan"), std::string::npos);
  EXPECT_EQ(csv.find("inf"), std::string::npos);
  EXPECT_EQ(runtest::read_text(dir / "last_good_state.vtu").find("nan"), std::string::npos);
}

TEST(RunBlowUp, OverlappingStartIsRefusedWithAClearMessage) {
  const fs::path dir = runtest::temp_dir("blowup_overlap");
  // 0.008 apart with r = 0.005: overlap 2 mm = 40 % of the radius.
  Scenario sc = load_scenario_text(two_balls(0.008, 2e10), "balls.yaml");
  const std::string m = start_error(sc, dir);
  ASSERT_FALSE(m.empty()) << "no error";
  EXPECT_NE(m.find("balls.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("overlap at the start"), std::string::npos) << m;
  EXPECT_NE(m.find("the worst: 'particles.0' (body 0) at (0, 0, 0) m and 'particles.1' (body 1) at (0.008, 0, 0) m "
                   "overlap by 40 %"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("allow_initial_overlap"), std::string::npos) << m;
}

// The overlapping pair was named "bodies 1 and 2" (engine ids), while the wall check names the
// config's keys ('particles.1'); both now name the particles as the config lists them.
TEST(RunBlowUp, OverlappingParticlesAreNamedByTheirConfigKeys) {
  const fs::path dir = runtest::temp_dir("blowup_overlap_keys");
  // particles.0 apart; particles.1 and particles.2 7 mm apart with r = 5 mm: 3 mm = 60 %.
  Scenario sc = load_scenario_text(
      two_balls(0.02, 2e10) + "  - {template: ball, position: [0.027, 0, 0]}\n", "balls.yaml");
  const std::string m = start_error(sc, dir);
  ASSERT_FALSE(m.empty()) << "no error";
  EXPECT_NE(m.find("balls.yaml: 1 pair(s) of particles overlap at the start"), std::string::npos) << m;
  EXPECT_NE(m.find("the worst: 'particles.1' (body 1) at (0.02, 0, 0) m and 'particles.2' (body 2) at (0.027, 0, 0) "
                   "m overlap by 60 %"),
            std::string::npos)
      << m;
}

// Two clumps that overlap with several of their sub-spheres are one pair of particles: the count
// was of sub-sphere pairs ("4 pair(s) of particles" for these two).
TEST(RunBlowUp, OverlappingClumpsAreCountedAsOnePair) {
  const fs::path dir = runtest::temp_dir("blowup_overlap_clumps");
  // Two beans (spheres of 4 and 3.5 mm at x = -2 and +2 mm) 5 mm apart in y: all four
  // sub-sphere pairs overlap (3, 2 and twice 1.1 mm).
  Scenario sc = load_scenario_text(R"(simulation: {duration: 0.01, gravity: [0, 0, 0]}
materials:
  hard: {density: 1000, youngs_modulus: 2.0e10, poisson_ratio: 0.3}
interactions:
  - {materials: [hard, hard], restitution: 0.9, friction: 0.3}
templates:
  bean: {material: hard, spheres: [[-0.002, 0, 0, 0.004], [0.002, 0, 0, 0.0035]]}
particles:
  - {template: bean, position: [0, 0, 0]}
  - {template: bean, position: [0, 0.005, 0]}
)",
                                   "beans.yaml");
  const std::string m = start_error(sc, dir);
  ASSERT_FALSE(m.empty()) << "no error";
  EXPECT_NE(m.find("beans.yaml: 1 pair(s) of particles overlap at the start"), std::string::npos) << m;
  EXPECT_GE(sc.sim->particle_contacts().size(), 4u);
}

// Two (or three) spheres at the same point: the contact code skips a pair at distance 0, so they
// passed the start check and fell through each other (exit 0). Refused, naming the particles,
// even when overlaps are allowed.
TEST(RunBlowUp, CoincidentStartIsRefusedEvenWhenOverlapsAreAllowed) {
  const fs::path dir = runtest::temp_dir("blowup_coincident");
  for (bool allow : {false, true}) {
    Scenario sc = load_scenario_text(two_balls(0.0, 2e10) + "  - {template: ball, position: [0, 0, 0]}\n", "balls.yaml");
    RunOptions o{dir.string(), true};
    if (allow) o.allow_initial_overlap = true;
    Runner r(sc, o);
    try {
      r.run();
      FAIL() << "no error (allow " << allow << ")";
    } catch (const BlowUpError&) {
      FAIL() << "must be refused before running, not blow up";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("balls.yaml: 'particles.0' (body 0) and 'particles.1' (body 1) start with their centres"),
                std::string::npos)
          << m;
      EXPECT_NE(m.find("at the same point (0, 0, 0) m (2 particles in all start where another one is)"), std::string::npos) << m;
    }
    EXPECT_EQ(sc.sim->step_count(), 0);
  }
}

TEST(RunBlowUp, SmallInitialOverlapIsAccepted) {
  const fs::path dir = runtest::temp_dir("blowup_small");
  // 0.15 mm = 3 % of the radius: below the 5 % limit.
  Scenario sc = load_scenario_text(two_balls(0.00985, 1e8), "balls.yaml");
  Runner r(sc, RunOptions{dir.string(), true});
  EXPECT_NO_THROW(r.run());
}

// Runs a config with the start check off until it blows up: the message ("" and a failure
// when it does not). check_every 0 keeps the default.
std::string blow_up_of(const std::string& yaml, const fs::path& dir, int check_every = 0) {
  Scenario sc = load_scenario_text(yaml, "case.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  o.allow_initial_overlap = true;
  if (check_every > 0) o.blowup_check_every = check_every;
  Runner r(sc, o);
  try {
    r.run();
  } catch (const BlowUpError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no blow-up";
  return "";
}

// Two balls `distance` apart (overlapping).
std::string blow_up_of_two_balls(const fs::path& dir, double distance, double youngs_modulus, int check_every = 0) {
  return blow_up_of(two_balls(distance, youngs_modulus), dir, check_every);
}

TEST(RunBlowUp, AllowedOverlapWithHugeStiffnessBlowsUpAndNamesTheCause) {
  const fs::path dir = runtest::temp_dir("blowup_stiff");
  const std::string m = blow_up_of_two_balls(dir, 0.008, 2e10);
  EXPECT_NE(m.find("blew up at step"), std::string::npos) << m;
  EXPECT_NE(m.find("m/s (limit 100 m/s)"), std::string::npos) << m;
  EXPECT_NE(m.find("Probable cause"), std::string::npos) << m;
  EXPECT_NE(m.find("stiffness"), std::string::npos) << m;
  EXPECT_TRUE(fs::exists(dir / "last_good_state.vtu"));
  EXPECT_TRUE(fs::exists(dir / "last_good_state.ckpt"));
  // Every trajectory row written is finite.
  const std::string csv = runtest::read_text(dir / "trajectories.csv");
  EXPECT_EQ(csv.find("nan"), std::string::npos);
  EXPECT_EQ(csv.find("inf"), std::string::npos);
  // summary.json is written as for any other ending (it was missing after a blow-up), with the
  // message as the ending reason and the time and step of the blow-up in results.blowup.
  ASSERT_TRUE(fs::exists(dir / "summary.json"));
  const auto j = nlohmann::json::parse(runtest::read_text(dir / "summary.json"));
  const std::string ended = j.at("ended_by").get<std::string>();
  EXPECT_EQ(ended.rfind("blow-up: the simulation blew up at step", 0), 0u) << ended;
  EXPECT_NE(ended.find("last_good_state.ckpt"), std::string::npos) << ended;
  const auto& b = j.at("results").at("blowup");
  EXPECT_GT(b.at("step").get<std::int64_t>(), 0);
  EXPECT_GT(b.at("time_s").get<double>(), 0.0);
  // The engine is back at the last good state: that is where summary.json says it is.
  EXPECT_LT(j.at("simulated_time_s").get<double>(), b.at("time_s").get<double>());
  EXPECT_LT(j.at("total_steps").get<std::int64_t>(), b.at("step").get<std::int64_t>());
  EXPECT_NE(b.at("last_good_state").get<std::string>().find("last_good_state.ckpt"), std::string::npos);
  EXPECT_TRUE(j.at("config").is_object());
}

// Two seed-sized ellipsoids (semi-axes 4, 3.4, 2.8 mm), one above the other with their short
// c axes on the line of centres, overlapping by `overlap` (the penetration depth 2c - d of
// this aligned pair); a soft contact and a small time step keep them overlapping for a while.
std::string two_eggs(double overlap, const std::string& extra_simulation = "") {
  return fmt::format(R"(simulation:
  duration: 0.0002
  time_step: 1.0e-6
  gravity: [0, 0, 0]{}
materials:
  soft: {{density: 1200, youngs_modulus: 1.0e5, poisson_ratio: 0.3}}
interactions:
  - {{materials: [soft, soft], restitution: 0.9, friction: 0.3}}
templates:
  egg: {{model: ellipsoid, size: {{L: 8 mm, W: 6.8 mm, T: 5.6 mm}}, material: soft}}
particles:
  - {{template: egg, position: [0, 0, 0]}}
  - {{template: egg, position: [0, 0, {}]}}
)",
                     extra_simulation, 2 * 0.0028 - overlap);
}

TEST(RunBlowUp, EllipsoidOverlapIsMeasuredAgainstTheSmallestSemiAxis) {
  // 1.7 mm: 61 % of the 2.8 mm semi-axis (caught), 43 % of the 4 mm bounding radius (which
  // the check used to measure against, and would have let pass).
  const std::string m = blow_up_of(two_eggs(0.0017), runtest::temp_dir("blowup_eggs"), 1);
  EXPECT_NE(m.find("bodies 0 at"), std::string::npos) << m;
  EXPECT_NE(m.find("overlap by 1.7 mm, 61 % of the smaller radius"), std::string::npos) << m;
  EXPECT_NE(m.find("smallest semi-axis; limit 50 %"), std::string::npos) << m;
}

TEST(RunBlowUp, EllipsoidOverlapBelowHalfTheSmallestSemiAxisRuns) {
  // 1.2 mm = 43 % of the smallest semi-axis: no blow-up. The start check measures against
  // the same semi-axis (1.2 / 2.8 = 43 %, not 1.2 / 4 = 30 %).
  const fs::path dir = runtest::temp_dir("blowup_eggs_ok");
  Scenario sc = load_scenario_text(two_eggs(0.0012, "\n  allow_initial_overlap: true"), "eggs.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  o.blowup_check_every = 1;
  Runner r(sc, o);
  EXPECT_NO_THROW(r.run());
  EXPECT_GT(sc.sim->step_count(), 1);

  Scenario refused = load_scenario_text(two_eggs(0.0012), "eggs.yaml");
  Runner r2(refused, RunOptions{dir.string(), true});
  try {
    r2.run();
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("overlap by 43 %"), std::string::npos) << msg;
  }
}

TEST(RunBlowUp, EllipsoidSunkIntoAWallIsMeasuredAgainstTheSmallestSemiAxis) {
  // The same egg lying flat, its centre 1.1 mm above a floor: 1.7 mm deep in the floor.
  const std::string m = blow_up_of(R"(simulation: {duration: 0.0002, time_step: 1.0e-6, gravity: [0, 0, 0]}
materials:
  soft: {density: 1200, youngs_modulus: 1.0e5, poisson_ratio: 0.3}
interactions:
  - {materials: [soft, soft], restitution: 0.9, friction: 0.3}
templates:
  egg: {model: ellipsoid, size: {L: 8 mm, W: 6.8 mm, T: 5.6 mm}, material: soft}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: soft}
particles:
  - {template: egg, position: [0, 0, 0.0011]}
)",
                                  runtest::temp_dir("blowup_egg_wall"), 1);
  EXPECT_NE(m.find("overlaps wall group 'floor' by 1.7 mm, 61 % of its radius"), std::string::npos) << m;
}

TEST(RunBlowUp, RunawayOverlapIsCaught) {
  // A deep overlap with a soft contact: the spheres stay interpenetrated beyond half a
  // radius, which no contact law is meant for.
  const fs::path dir = runtest::temp_dir("blowup_deep");
  const std::string m = blow_up_of_two_balls(dir, 0.0045, 1e5, 1);
  EXPECT_NE(m.find("bodies 0 at"), std::string::npos) << m;
  EXPECT_NE(m.find("far beyond the contact law's range"), std::string::npos) << m;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Particles placed inside a wall, or given an absurd speed, at the start: a config error
// naming the particle and the wall (they were reported later as a blow-up blaming the time
// step). A seed resting on a wall is not refused.

namespace {

// A ball of radius 5 mm at height z over a floor plane, inside a box (walls.1).
std::string ball_over_floor(double z, const std::string& velocity = "[0, 0, 0]", const std::string& extra = "") {
  return fmt::format(R"(simulation:
  duration: 0.002
  gravity: [0, 0, -9.81]
{}materials:
  soft: {{density: 1000, youngs_modulus: 1.0e6, poisson_ratio: 0.3}}
interactions:
  - {{materials: [soft, soft], restitution: 0.5, friction: 0.3}}
templates:
  ball: {{material: soft, sphere: {{radius: 0.005}}}}
walls:
  - {{name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: soft}}
  - {{name: bin, type: box, lo: [-0.05, -0.05, -0.1], hi: [0.05, 0.05, 0.1], faces: [x-, x+], material: soft}}
particles:
  - {{template: ball, position: [0.02, 0, 0.03]}}
  - {{template: ball, position: [0, 0, {}], velocity: {}}}
)",
                     extra, z, velocity);
}

}  // namespace

TEST(RunStart, ParticleSunkIntoAPlaneIsRefusedNamingItAndTheWall) {
  const fs::path dir = runtest::temp_dir("start_in_plane");
  // Centre 2 mm above the floor: 3 mm (60 %) inside it.
  const std::string m = start_error(ball_over_floor(0.002), dir);
  EXPECT_NE(m.find("start.yaml: 1 particle(s) start inside a wall"), std::string::npos) << m;
  EXPECT_NE(m.find("'particles.1' (body 1) at (0, 0, 0.002) m is 3 mm (60 %) inside wall 'floor' ('walls.0')"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("allow_initial_overlap"), std::string::npos) << m;
}

TEST(RunStart, ParticleSunkIntoABoxFaceIsRefusedNamingItAndTheWall) {
  const fs::path dir = runtest::temp_dir("start_in_box");
  std::string yaml = ball_over_floor(0.03);
  yaml.replace(yaml.find("position: [0, 0, 0.03]"), 22, "position: [0.047, 0, 0.03]");
  const std::string m = start_error(yaml, dir);
  EXPECT_NE(m.find("'particles.1' (body 1) at (0.047, 0, 0.03) m is 2 mm (40 %) inside wall 'bin' ('walls.1')"),
            std::string::npos)
      << m;
}

TEST(RunStart, ParticleBehindAFloorPlaneIsRefused) {
  const fs::path dir = runtest::temp_dir("start_behind_plane");
  const std::string m = start_error(ball_over_floor(-0.02), dir);
  EXPECT_NE(m.find("start.yaml: 1 particle(s) start wholly behind a plane wall"), std::string::npos) << m;
  EXPECT_NE(m.find("'particles.1' (body 1) at (0, 0, -0.02) m, its centre 20 mm behind wall 'floor' ('walls.0')"),
            std::string::npos)
      << m;
}

TEST(RunStart, AllowedWallOverlapIsAWarningInTheSummary) {
  const fs::path dir = runtest::temp_dir("start_in_plane_allowed");
  RunReport rep;
  EXPECT_EQ(start_error(ball_over_floor(0.0045), dir, true, &rep), "");
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_NE(rep.warnings[0].find("inside wall 'floor' ('walls.0')"), std::string::npos) << rep.warnings[0];
  EXPECT_NE(rep.warnings[0].find("(allowed by allow_initial_overlap)"), std::string::npos) << rep.warnings[0];
}

TEST(RunStart, ParticleRestingOnTheFloorIsAccepted) {
  const fs::path dir = runtest::temp_dir("start_on_plane");
  RunReport rep;
  // 0.1 mm = 2 % of the radius into the floor (a seed settled on a deck), and exactly touching.
  EXPECT_EQ(start_error(ball_over_floor(0.0049), dir, false, &rep), "");
  EXPECT_TRUE(rep.warnings.empty());
  EXPECT_EQ(start_error(ball_over_floor(0.005), dir), "");
}

TEST(RunStart, SpeedAboveTheRunawayLimitIsAConfigErrorNotABlowUp) {
  const fs::path dir = runtest::temp_dir("start_fast");
  // 150 m/s with a step small enough for the loader's per-step check (0.15 mm of 5 mm a step).
  const std::string m =
      start_error(ball_over_floor(0.03, "[150, 0, 0]", "  time_step: 1.0e-6\n"), dir);
  EXPECT_NE(m.find("start.yaml: 'particles.1' (body 1) starts with a speed of 150 m/s, more than the 100 m/s"),
            std::string::npos)
      << m;
  EXPECT_EQ(m.find("time step"), std::string::npos) << m;
}

// A factory's particle is named by its factory, as a listed one by its key (it was "body 4").
TEST(RunStart, AFactorysParticleIsNamedByItsFactory) {
  const fs::path dir = runtest::temp_dir("start_fast_factory");
  std::string yaml = ball_over_floor(0.03, "[0, 0, 0]", "  time_step: 1.0e-6\n");
  yaml += "factories:\n"
          "  - {name: later, template: ball, count: 2, rate: 100, region: {lo: [-0.04, -0.04, 0.05], hi: [0.04, 0.04, 0.09]}}\n"
          "  - {name: calm, template: ball, count: 2, region: {lo: [-0.04, -0.04, 0.05], hi: [0.04, 0.04, 0.09]}}\n"
          "  - {name: hasty, template: ball, count: 3, velocity: [0, 0, -150], region: {lo: [-0.04, -0.04, 0.05], hi: [0.04, 0.04, 0.09]}}\n";
  const std::string m = start_error(yaml, dir);
  EXPECT_NE(m.find("start.yaml: particle 0 of factory 'hasty' ('factories.2') (body 4) starts with a speed of 150 m/s"),
            std::string::npos)
      << m;
}

// Memory that runs out during a run (the contact lists of a compressed bed) ended the program
// with std::bad_alloc ("internal error", or a crash): an Error saying what was being done, and
// summary.json with it as ended_by. Its own type (OutOfMemoryError), so that a sweep stops at
// it rather than going on to a point that would run out too.
TEST(RunStart, OutOfMemoryDuringTheRunIsAClearError) {
  const fs::path dir = runtest::temp_dir("run_out_of_memory");
  Scenario sc = load_scenario_text(runtest::pile_scenario(0.01, "  trajectories: 0.001\n"), "pile.yaml");
  Runner r(sc, RunOptions{dir.string(), true});
  try {
    r.run({}, [](const Simulation& s) {
      if (s.step_count() == 120) throw std::bad_alloc();
    });
    FAIL() << "no error";
  } catch (const OutOfMemoryError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("pile.yaml: out of memory while running, at step 120 (t = "), std::string::npos) << m;
    EXPECT_NE(m.find("with 27 particles"), std::string::npos) << m;
  } catch (const Error& e) {
    FAIL() << "not an OutOfMemoryError: " << e.what();
  }
  // The rows written before are kept, in the finished file, and summary.json says how it ended.
  EXPECT_GT(runtest::read_text(dir / "trajectories.csv").size(), 100u);
  ASSERT_TRUE(fs::exists(dir / "summary.json"));
  const auto j = nlohmann::json::parse(runtest::read_text(dir / "summary.json"));
  EXPECT_EQ(j["ended_by"].get<std::string>().rfind("error: pile.yaml: out of memory while running, at step 120", 0), 0u)
      << j.dump(2);
}

// The same for memory that runs out while the scenario is built.
TEST(RunStart, OutOfMemoryWhileLoadingIsAnOutOfMemoryError) {
  register_wall_type("soydem_test_greedy", [](const ConfigNode&, WallGroup&, Scenario&) { throw std::bad_alloc(); });
  std::string text = runtest::pile_scenario(0.01);
  const std::size_t at = text.find("walls:\n");
  ASSERT_NE(at, std::string::npos) << text;
  text.insert(at + 7, "  - {name: greedy, type: soydem_test_greedy, material: grain}\n");
  try {
    load_scenario_text(text, "greedy.yaml");
    FAIL() << "no error";
  } catch (const OutOfMemoryError& e) {
    EXPECT_NE(std::string(e.what()).find("greedy.yaml: out of memory while loading the scenario"), std::string::npos)
        << e.what();
  } catch (const Error& e) {
    FAIL() << "not an OutOfMemoryError: " << e.what();
  }
}
