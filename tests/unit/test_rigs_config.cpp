// Rig scenarios as configs: the exported text loads with the ordinary loader, parameters
// parse with units, the fill region is inside the tilted box, sweeps find "stable from" and
// go on after a failed point.
#include "soydem/config.hpp"
#include "soydem/rigs.hpp"
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>
#include <fmt/core.h>

#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <new>
#include <tuple>

using namespace soydem;
using namespace soydem::rigs;

namespace {

// The sweep's CSV as written (its lines), with its plot written beside it (checked to exist).
std::vector<std::string> written_sweep_csv(const SweepResult& r, const std::string& tag) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("soydem_sweep_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_sweep_csv(r, (dir / "s.csv").string());
  std::ifstream in(dir / "s.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  write_sweep_plot(r, (dir / "s.png").string());
  EXPECT_TRUE(fs::exists(dir / "s.png")) << tag;
  fs::remove_all(dir);
  return lines;
}

}  // namespace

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

// Messages that said the wrong thing: a number beyond double's range ("1e400", "1e-320") was
// "not a number"; holes too wide for the deck named --aperture alone when --pitch-factor made it.
TEST(RigsConfig, OutOfRangeValuesAndAWideHolePitchAreNamedForWhatTheyAre) {
  RigParams p = screening_params("J-17", true);
  for (const char* v : {"1e400", "1e-320", "-1e400mm"}) {
    try {
      p.set("aperture", v);
      FAIL() << v;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), fmt::format("--aperture: '{}' is beyond the range of a floating-point number", v));
    }
  }
  p.set("pitch-factor", "100");
  RigCommon c;
  try {
    screening_config(c, p);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--aperture, --pitch-factor: the holes do not fit across the deck width"), std::string::npos) << m;
    EXPECT_NE(m.find("(aperture x pitch-factor = 780 mm) is wider than the deck (--box-width 50 mm)"), std::string::npos)
        << m;
  }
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

// A point whose run throws soydem::Error used to end the whole sweep, the later points and the
// CSV and plot lost. It is kept as failed now, and the sweep goes on (the rig's run replaced by
// a stand-in that fails at 7 deg: no simulation).
TEST(RigsConfig, SweepGoesOnAfterAFailedPointAndKeepsItsError) {
  RigCommon c;
  c.quick = true;
  std::vector<double> ran;
  const SweepPointRun fake = [&](const RigCommon&, const RigParams& p) {
    const double incline = p.get("incline");
    ran.push_back(incline);
    if (incline == 7) throw Error("piling rig: no piling angle: the front view holds no pile");
    SweepPoint pt;
    pt.result = incline == 11 ? 29.5 : 40 - incline;  // 35, (33), 31, 29.5
    pt.details = {{"incline", incline}};
    return pt;
  };
  const SweepResult r = run_sweep("screening", c, screening_params("J-17", true), "incline", {5, 7, 9, 11}, 2.0, fake);
  EXPECT_EQ(ran, (std::vector<double>{5, 7, 9, 11}));
  ASSERT_EQ(r.points.size(), 4u);
  EXPECT_EQ(r.failed(), 1u);
  EXPECT_FALSE(r.points[0].failed());
  EXPECT_TRUE(r.points[1].failed());
  EXPECT_DOUBLE_EQ(r.points[1].value, 7.0);
  EXPECT_EQ(r.points[1].error, "piling rig: no piling angle: the front view holds no pile");
  EXPECT_DOUBLE_EQ(r.points[3].result, 29.5);
  // "Stable from" over the points that ran: 35, 31, 29.5 within 2 of 29.5 from 9 deg.
  ASSERT_TRUE(r.stable_from.has_value());
  EXPECT_DOUBLE_EQ(*r.stable_from, 9.0);
  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["failed"], 1);
  EXPECT_TRUE(j["points"][1]["result"].is_null());
  EXPECT_EQ(j["points"][1]["error"], r.points[1].error);
  EXPECT_TRUE(j["points"][0]["error"].is_null());
  EXPECT_DOUBLE_EQ(j["points"][0]["result"].get<double>(), 35.0);

  // The CSV keeps its columns and adds `error`: a failed point's result cell is empty.
  // The plot (written with it): the points that ran, the failed one marked; and a sweep whose
  // every point failed is drawn too (it threw "sweep plot: no points" for an empty sweep).
  const std::vector<std::string> lines = written_sweep_csv(r, "failed");
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "incline [deg],passing_percent,error,reliable");
  EXPECT_EQ(lines[1], "5,35,,true");
  EXPECT_EQ(lines[2], "7,,piling rig: no piling angle: the front view holds no pile,");
  EXPECT_EQ(lines[4], "11,29.5,,true");
  const SweepResult none = run_sweep("screening", c, screening_params("J-17", true), "incline", {5, 7}, 2.0,
                                     [](const RigCommon&, const RigParams&) -> SweepPoint { throw Error("no"); });
  EXPECT_EQ(none.failed(), 2u);
  EXPECT_FALSE(none.stable_from.has_value());
  EXPECT_EQ(written_sweep_csv(none, "none").size(), 3u);
  // A rig error with a brief form (the piling rig's "no piling angle"): the brief one for the
  // sweep's line, the full one kept for the CSV and JSON.
  const SweepResult brief = run_sweep("screening", c, screening_params("J-17", true), "incline", {5}, 2.0,
                                      [](const RigCommon&, const RigParams&) -> SweepPoint {
                                        throw RigRunError("piling rig: no piling angle: a long reason", "no angle");
                                      });
  ASSERT_EQ(brief.points.size(), 1u);
  EXPECT_EQ(brief.points[0].error, "piling rig: no piling angle: a long reason");
  EXPECT_EQ(brief.points[0].error_brief, "no angle");
  EXPECT_EQ(none.points[0].error_brief, "no");
}

// A piling angle flagged unreliable (a slope whose fit has R^2 below --min-r2) is no piling
// angle: it counted in "stable from" and could be named as the value from which the sweep is
// stable, or be the last result the band is drawn around. It is kept and shown, and left out.
TEST(RigsConfig, AnUnreliableAngleIsNoPointOfStableFrom) {
  RigCommon c;
  c.quick = true;
  const RigParams piling = piling_params("J-17", true);
  // particles -> (angle, reliable)
  auto sweep = [&](const std::map<double, std::pair<double, bool>>& angles, const std::vector<double>& values) {
    return run_sweep("piling", c, piling, "particles", values, 1.0, [&](const RigCommon&, const RigParams& p) {
      SweepPoint pt;
      std::tie(pt.result, pt.reliable) = angles.at(p.get("particles"));
      return pt;
    });
  };
  // The first angle within 1 deg of the last is unreliable: stable from the next one (was 200).
  SweepResult r = sweep({{100, {20, true}}, {200, {28.4, false}}, {300, {28, true}}, {400, {28.5, true}}},
                        {100, 200, 300, 400});
  ASSERT_TRUE(r.stable_from.has_value());
  EXPECT_DOUBLE_EQ(*r.stable_from, 300.0);
  EXPECT_EQ(r.unreliable(), 1u);
  EXPECT_EQ(r.failed(), 0u);
  // The last angle is unreliable: the band is around the last reliable one (was: stable from 400
  // alone, around 35).
  r = sweep({{100, {20, true}}, {200, {28, true}}, {300, {28.5, true}}, {400, {35, false}}}, {100, 200, 300, 400});
  ASSERT_TRUE(r.stable_from.has_value());
  EXPECT_DOUBLE_EQ(*r.stable_from, 200.0);
  // The unreliable result is kept and marked: JSON, CSV.
  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["unreliable"], 1);
  EXPECT_EQ(j["points"][3]["reliable"], false);
  EXPECT_DOUBLE_EQ(j["points"][3]["result"].get<double>(), 35.0);
  EXPECT_EQ(j["points"][0]["reliable"], true);
  const std::vector<std::string> lines = written_sweep_csv(r, "unreliable");
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[3], "300,28.5,,true");
  EXPECT_EQ(lines[4], "400,35,,false");
  // Fewer than two reliable results: no "stable from" (two results within 1 deg named 100).
  r = sweep({{100, {28, false}}, {200, {28.2, true}}}, {100, 200});
  EXPECT_FALSE(r.stable_from.has_value());
}

// SIGINT during a sweep killed it, the finished points in no file. With handle_signals the sweep
// holds the stop handler over all its points: the point whose run the signal stops
// (StoppedBySignal, as the rig's run throws it) is kept as interrupted, the later values are not
// run, and the finished points come back as usual; a signal after a point's run (while it is
// measured) keeps that point and stops before the next. The stand-in raises SIGINT itself.
TEST(RigsConfig, SweepStoppedBySignalKeepsTheFinishedPoints) {
  namespace fs = std::filesystem;
  RigCommon c;
  c.quick = true;
  c.handle_signals = true;
  const RigParams piling = piling_params("J-17", true);
  std::vector<double> ran;
  auto sweep = [&](bool during_the_run) {
    ran.clear();
    return run_sweep("piling", c, piling, "particles", {10, 20, 30}, 1.0, [&](const RigCommon&, const RigParams& p) {
      const double n = p.get("particles");
      ran.push_back(n);
      if (n == 20) {
        std::raise(SIGINT);
        if (during_the_run) throw StoppedBySignal("piling rig stopped by SIGINT (Ctrl-C) at t = 0.1 s", SIGINT);
      }
      SweepPoint pt;
      pt.result = 30 + n / 10;
      return pt;
    });
  };
  SweepResult r = sweep(true);
  EXPECT_EQ(ran, (std::vector<double>{10, 20}));
  EXPECT_EQ(r.signal, SIGINT);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_TRUE(r.points[0].has_result());
  EXPECT_TRUE(r.points[1].interrupted);
  EXPECT_FALSE(r.points[1].has_result());
  EXPECT_FALSE(r.points[1].failed());
  EXPECT_EQ(r.failed(), 0u);
  EXPECT_EQ(r.points[1].error, "interrupted: piling rig stopped by SIGINT (Ctrl-C) at t = 0.1 s");
  EXPECT_EQ(r.not_run, (std::vector<double>{30}));
  EXPECT_FALSE(r.stable_from.has_value());  // one result
  nlohmann::json j = r.to_json();
  EXPECT_EQ(j["interrupted"]["signal"], "SIGINT (Ctrl-C)");
  EXPECT_EQ(j["interrupted"]["during"], 20);
  EXPECT_EQ(j["interrupted"]["not_run"], nlohmann::json::array({30}));
  EXPECT_EQ(j["points"][1]["interrupted"], true);
  EXPECT_TRUE(j["points"][1]["result"].is_null());
  EXPECT_EQ(j["points"][0]["interrupted"], false);
  const std::vector<std::string> lines = written_sweep_csv(r, "signal");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1], "10,31,,true");
  EXPECT_EQ(lines[2], "20,,interrupted: piling rig stopped by SIGINT (Ctrl-C) at t = 0.1 s,");
  // The handler is gone with the sweep: SIGINT's default action is back.
  struct sigaction now {};
  sigaction(SIGINT, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_DFL);

  r = sweep(false);
  EXPECT_EQ(ran, (std::vector<double>{10, 20}));
  EXPECT_EQ(r.signal, SIGINT);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_TRUE(r.points[1].has_result());
  EXPECT_DOUBLE_EQ(r.points[1].result, 32.0);
  EXPECT_EQ(r.not_run, (std::vector<double>{30}));
  j = r.to_json();
  EXPECT_TRUE(j["interrupted"]["during"].is_null());
  ASSERT_TRUE(r.stable_from.has_value());
  // Without a signal: "interrupted" is null, every value runs.
  r = run_sweep("piling", c, piling, "particles", {10, 20}, 1.0, [](const RigCommon&, const RigParams&) {
    SweepPoint pt;
    pt.result = 30;
    return pt;
  });
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.points.size(), 2u);
  EXPECT_TRUE(r.to_json()["interrupted"].is_null());
}

// A signal that came between two runs is kept for the next one (a StopSignals inside another
// does nothing): a rig's run started with it pending stops after its first step, writes its
// summary.json and throws StoppedBySignal.
TEST(RigsConfig, APendingStopSignalStopsTheNextRigRun) {
  namespace fs = std::filesystem;
  RigCommon c;
  c.quick = true;
  c.handle_signals = true;
  c.threads = 1;
  c.vtk = false;
  c.pictures = false;
  const fs::path dir = fs::temp_directory_path() / ("soydem_rig_signal_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  c.out_dir = dir.string();
  RigParams p = piling_params("J-17", true);
  p.set_value("particles", 5);
  {
    const StopSignals outer;
    std::raise(SIGTERM);
    EXPECT_EQ(stop_signal(), SIGTERM);
    try {
      run_piling(c, p);
      FAIL() << "no StoppedBySignal";
    } catch (const StoppedBySignal& e) {
      EXPECT_EQ(e.signal(), SIGTERM);
      EXPECT_NE(std::string(e.what()).find("piling rig stopped by SIGTERM at t = "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("(step 1, settling), before its result"), std::string::npos) << e.what();
    }
    EXPECT_EQ(stop_signal(), SIGTERM);  // still there for the caller
  }
  EXPECT_EQ(stop_signal(), 0);
  const std::string summary = [&] {
    std::ifstream in(dir / "summary.json");
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }();
  EXPECT_NE(summary.find("signal SIGTERM"), std::string::npos) << summary;
  fs::remove_all(dir);
}

// What must still end a sweep at once: a value the rig refuses (before any point runs: it
// was found only when its turn came), and memory that runs out (it would again; the points
// so far are kept and written).
TEST(RigsConfig, SweepStopsForARefusedValueAndForOutOfMemory) {
  RigCommon c;
  c.quick = true;
  int runs = 0;
  const SweepPointRun count = [&](const RigCommon&, const RigParams& p) {
    ++runs;
    if (p.get("particles") == 30) throw OutOfMemoryError("pile.yaml: out of memory while running, at step 3");
    if (p.get("particles") == 40) throw std::bad_alloc();
    SweepPoint pt;
    pt.result = 30;
    return pt;
  };
  const RigParams piling = piling_params("J-17", true);
  try {
    run_sweep("piling", c, piling, "particles", {20, 10, 0}, 1.0, count);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sweep piling: particles = 0: --particles: at least one seed"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(runs, 0);
  // Out of memory: the sweep stops there, the finished points and the failed one kept (they were
  // lost: run_sweep threw, and no CSV or JSON was written).
  const SweepResult oom = run_sweep("piling", c, piling, "particles", {20, 30, 50}, 1.0, count);
  EXPECT_EQ(runs, 2);  // 50 was not run
  EXPECT_EQ(oom.out_of_memory, "sweep piling stopped at particles = 30: pile.yaml: out of memory while running, at step 3");
  ASSERT_EQ(oom.points.size(), 2u);
  EXPECT_TRUE(oom.points[0].has_result());
  EXPECT_TRUE(oom.points[1].failed());
  EXPECT_EQ(oom.not_run, std::vector<double>{50});
  const nlohmann::json oj = oom.to_json();
  EXPECT_EQ(oj["out_of_memory"]["error"], oom.out_of_memory);
  EXPECT_EQ(oj["out_of_memory"]["not_run"], nlohmann::json::array({50}));
  EXPECT_TRUE(run_sweep("piling", c, piling, "particles", {20}, 1.0, count).to_json()["out_of_memory"].is_null());
  // A raw std::bad_alloc (from a rig's set-up, outside the runner's steps) stops it the same way
  // (it escaped run_sweep, and no file was written).
  runs = 0;
  const SweepResult raw = run_sweep("piling", c, piling, "particles", {20, 40, 50}, 1.0, count);
  EXPECT_EQ(runs, 2);
  EXPECT_EQ(raw.out_of_memory, "sweep piling stopped at particles = 40: out of memory while setting up the run");
  ASSERT_EQ(raw.points.size(), 2u);
  EXPECT_TRUE(raw.points[0].has_result());
  EXPECT_TRUE(raw.points[1].failed());
  EXPECT_EQ(raw.not_run, std::vector<double>{50});
  // The sweep's own arguments, as before.
  EXPECT_THROW(run_sweep("piling", c, piling, "no-such", {1}, 1.0, count), Error);
  EXPECT_THROW(run_sweep("piling", c, piling, "particles", {}, 1.0, count), Error);
  EXPECT_THROW(run_sweep("piling", c, piling, "particles", {10}, 0.0, count), Error);
  EXPECT_EQ(runs, 2);
}

// The plot's note: "every point failed" only when each one did (it said so for one failed point
// and one interrupted by Ctrl-C); the unreliable and the stop by a signal said after it.
TEST(RigsConfig, SweepPlotNoteCountsFailedInterruptedAndUnreliablePoints) {
  SweepResult r;
  SweepPoint failed;
  failed.error = "no angle";
  SweepPoint interrupted;
  interrupted.interrupted = true;
  interrupted.error = "interrupted: stopped";
  SweepPoint unreliable;
  unreliable.reliable = false;
  r.points = {failed, failed};
  EXPECT_EQ(sweep_plot_note(r), "every point failed (2): no result to plot");
  r.points = {failed, interrupted};
  r.signal = SIGINT;
  EXPECT_EQ(sweep_plot_note(r), "x: 1 of 2 points failed (no result)   stopped by SIGINT (Ctrl-C)");
  r.points = {SweepPoint(), unreliable, failed};
  r.signal = 0;
  EXPECT_EQ(sweep_plot_note(r), "x: 1 of 3 points failed (no result)   o: 1 unreliable (not in 'stable from')");
  r.points = {SweepPoint()};
  EXPECT_EQ(sweep_plot_note(r), "");
}
