// End-to-end outputs a user looks at: `soydem model --vtk`, and `soydem run` writing the VTK
// series, CSV and summary.json; files are read back with the independent Python reader.
#include "support/scene.hpp"
#include "support/shell.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace {

using soydem::testing::fresh_dir;
using soydem::testing::read_vtk;
using soydem::testing::shell_output;

std::vector<double> values_of(const nlohmann::json& a) { return a["values"].get<std::vector<double>>(); }

// Writes `text` as DIR/NAME.yaml and runs it (`soydem run --quiet --out DIR/NAME`).
void run_scenario(const fs::path& d, const std::string& name, const std::string& text) {
  const fs::path cfg = d / (name + ".yaml");
  std::ofstream(cfg) << text;
  int status = 0;
  const std::string log =
      shell_output(std::string(SOYDEM_BINARY) + " run " + cfg.string() + " --quiet --out " + (d / name).string(), &status);
  EXPECT_EQ(status, 0) << log;
}

}  // namespace

TEST(ModelVtk, SpheresOfYan13ReadBackWithTheirRadii) {
  const fs::path d = fresh_dir("soydem_model_vtk");
  const fs::path f = d / "yan13.vtu";
  int status = 0;
  const std::string out =
      shell_output(std::string(SOYDEM_BINARY) + " model --variety J-17 --model yan-13 --vtk " + f.string(), &status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json j = read_vtk(f);
  ASSERT_TRUE(j.contains("points")) << j.dump();
  EXPECT_EQ(j["number_of_points"], 13);
  EXPECT_EQ(j["points"].size(), 3u * 13u);
  // Ball 1 is at the origin with radius c = T/2 (J-17: T = 5.57 mm).
  const auto& r = j["point_data"]["radius"]["values"];
  ASSERT_EQ(r.size(), 13u);
  EXPECT_NEAR(r[0].get<double>(), 5.57e-3 / 2, 1e-12);
}

TEST(RunOutputs, SeriesCsvAndSummary) {
  const fs::path d = fresh_dir("soydem_run_outputs");
  const fs::path cfg = d / "drop.yaml";
  std::ofstream(cfg) << R"(simulation: {duration: 0.02, gravity: [0, 0, -9.81]}
presets: [J-17]
templates:
  seed: {model: yan-5, variety: J-17, material: soybean}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: galvanized-steel}
particles:
  - {template: seed, position: [0, 0, 0.004]}
  - {template: seed, position: [0.01, 0, 0.004], orientation: {axis: [1, 0, 0], angle_deg: 90}}
outputs: {vtk: 0.01, trajectories: 0.005, contacts: 0.005}
)";
  int status = 0;
  const std::string out =
      shell_output(std::string(SOYDEM_BINARY) + " run " + cfg.string() + " --quiet --out " + (d / "out").string(), &status);
  ASSERT_EQ(status, 0) << out;
  // The series: three frames (t = 0, 0.01, 0.02; the last is the final state), particles and
  // walls each.
  const nlohmann::json pvd = read_vtk(d / "out" / "series.pvd");
  ASSERT_TRUE(pvd.contains("datasets")) << pvd.dump();
  EXPECT_GE(pvd["datasets"].size(), 6u);
  const nlohmann::json p0 = read_vtk(d / "out" / "particles_00000.vtu");
  EXPECT_EQ(p0["number_of_points"], 10);  // 2 bodies x 5 spheres
  EXPECT_TRUE(p0["point_data"].contains("body_id"));
  EXPECT_TRUE(p0["point_data"].contains("velocity"));
  // Trajectories: header + 2 bodies x 5 times.
  std::ifstream traj(d / "out" / "trajectories.csv");
  std::string line;
  int rows = 0;
  while (std::getline(traj, line)) ++rows;
  EXPECT_EQ(rows, 1 + 2 * 5);
  std::ifstream sj(d / "out" / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(sj);
  EXPECT_EQ(s["particles"], 2);
  EXPECT_EQ(s["ended_by"], "duration");
  EXPECT_NEAR(s["simulated_time_s"].get<double>(), 0.02, 1e-5);
  EXPECT_GT(s["time_step"]["dt_s"].get<double>(), 0);
  EXPECT_EQ(s["config"]["presets"][0], "J-17");
  // The seeds have fallen onto the floor: both touch it at the end.
  EXPECT_TRUE(fs::exists(d / "out" / "contacts.csv"));
}

// summary.json and the run's table count the neighbour list rebuilds, as LIGGGHTS' "Neighbor list
// builds": a sphere gliding at 1 m/s for 0.01 s with a 1 mm skin uses up half the skin every
// 0.5 mm (and a step more), so the lists are rebuilt 19 times in the 9.9986 mm of the 2823 steps
// of 3.54 µs (the loader's first build is not the run's).
TEST(RunOutputs, TheSummaryCountsTheNeighbourListBuilds) {
  const fs::path d = fresh_dir("soydem_run_builds");
  const fs::path cfg = d / "glide.yaml";
  std::ofstream(cfg) << R"(simulation: {duration: 0.01, gravity: [0, 0, 0], skin: 1 mm}
presets: [J-17]
templates:
  ball: {material: soybean, sphere: {radius: 3 mm}}
particles:
  - {template: ball, position: [0, 0, 0], velocity: [1, 0, 0]}
)";
  int status = 0;
  const std::string out =
      shell_output(std::string(SOYDEM_BINARY) + " run " + cfg.string() + " --out " + (d / "out").string(), &status);
  ASSERT_EQ(status, 0) << out;
  std::ifstream sj(d / "out" / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(sj);
  ASSERT_TRUE(s.contains("neighbour_lists")) << s.dump();
  EXPECT_DOUBLE_EQ(s["neighbour_lists"]["skin_m"].get<double>(), 1e-3);
  EXPECT_EQ(s["neighbour_lists"]["rebuilds"], 19);
  EXPECT_EQ(s["total_steps"], 2823);
  EXPECT_NE(out.find("neighbour lists    19 rebuilds, skin 1 mm (one every 149 steps)"), std::string::npos) << out;
}

// The series ends on the final state once. A duration that is a multiple of outputs.vtk (the
// hopper example's 0.6 s at 0.01 s) gave two frames of the last step (particles_00060.vtu and
// particles_00061.vtu, both at t = 0.600001 s), two datasets of one part at one time in the .pvd.
TEST(RunOutputs, TheSeriesEndsOnTheFinalStateOnce) {
  const fs::path d = fresh_dir("soydem_run_final_frame");
  auto frames = [&](const std::string& duration, const std::string& out) {
    run_scenario(d, out, "simulation: {duration: " + duration + R"(, gravity: [0, 0, -9.81]}
presets: [J-17]
templates:
  ball: {material: soybean, sphere: {radius: 3 mm}}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: galvanized-steel}
particles:
  - {template: ball, position: [0, 0, 0.01]}
outputs: {vtk: 0.01}
)");
    std::ifstream sj(d / out / "summary.json");
    const double end = nlohmann::json::parse(sj)["simulated_time_s"].get<double>();
    const nlohmann::json pvd = read_vtk(d / out / "series.pvd");
    std::vector<double> times;
    std::set<std::pair<double, int>> seen;
    for (const auto& ds : pvd["datasets"]) {
      EXPECT_TRUE(seen.insert({ds["timestep"].get<double>(), ds["part"].get<int>()}).second)
          << out << ": two datasets of part " << ds["part"] << " at t = " << ds["timestep"];
      if (ds["part"].get<int>() == 0) times.push_back(ds["timestep"].get<double>());
    }
    EXPECT_FALSE(times.empty());
    if (!times.empty()) EXPECT_NEAR(times.back(), end, 1e-12) << out << ": the series does not end on the final state";
    return times.size();
  };
  EXPECT_EQ(frames("0.02", "multiple"), 3u);      // t = 0, 0.01, 0.02 (the final state)
  EXPECT_EQ(frames("0.025", "not_multiple"), 4u);  // t = 0, 0.01, 0.02 and the final 0.025
  EXPECT_FALSE(fs::exists(d / "multiple" / "particles_00003.vtu"));
}

// Walls that have not moved since the last walls file are not written again: the series lists
// that file at each later time (a perforated deck was 3.3 MB a frame, 530 MB for the
// vibrating-sieve example). A moving wall is written at every frame, and a wall that starts
// moving during the run is written from then on.
TEST(RunOutputs, WallsAreWrittenOnlyWhenTheyHaveMoved) {
  const fs::path d = fresh_dir("soydem_run_wall_frames");
  auto walls_files = [&](const std::string& motion, const std::string& out) {
    run_scenario(d, out, R"(simulation: {duration: 0.05, gravity: [0, 0, -9.81]}
presets: [J-17]
templates:
  ball: {material: soybean, sphere: {radius: 3 mm}}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: galvanized-steel}
  - {name: lid, type: box, lo: [-0.02, -0.02, 0.03], hi: [0.02, 0.02, 0.04], material: galvanized-steel)" +
                             motion + R"(}
particles:
  - {template: ball, position: [0, 0, 0.01]}
outputs: {vtk: 0.01}
)");
    const nlohmann::json pvd = read_vtk(d / out / "series.pvd");
    std::vector<std::string> listed;  // the walls file of each frame, in time order
    for (const auto& ds : pvd["datasets"])
      if (ds["part"].get<int>() == 1) {
        listed.push_back(ds["file"].get<std::string>());
        EXPECT_TRUE(fs::exists(d / out / listed.back())) << listed.back();
      }
    EXPECT_EQ(listed.size(), 6u) << out;  // t = 0, 0.01, ..., 0.05
    return listed;
  };
  const auto still = walls_files("", "still");
  for (const auto& f : still) EXPECT_EQ(f, "walls_00000.vtu");
  EXPECT_FALSE(fs::exists(d / "still" / "walls_00001.vtu"));
  const auto moving = walls_files(", motion: {velocity: [0, 0, 0.1]}", "moving");
  EXPECT_EQ(std::set<std::string>(moving.begin(), moving.end()).size(), 6u);
  // Still until t = 0.025 s: the frames at 0, 0.01 and 0.02 share the first file.
  const auto later = walls_files(", motion: {start: 0.025, velocity: [0, 0, 0.1]}", "later");
  EXPECT_EQ(later[1], later[0]);
  EXPECT_EQ(later[2], later[0]);
  EXPECT_EQ(std::set<std::string>(later.begin(), later.end()).size(), 4u);
}

// walls.csv: one row per wall group at each output time, in the groups' order, with the force the
// particles exert on it (about its own origin for the torque) and where its origin is. A sphere
// rests on a plate that lifts at 0.05 m/s from 0.02 s; once the sphere rides along, the plate
// carries its weight (fz = -m g, nothing sideways) and its origin follows the motion's closed
// form; a wall the sphere never touches has no force.
TEST(RunOutputs, WallsCsvHasEachGroupsForceAndPosition) {
  const fs::path d = fresh_dir("soydem_run_walls_csv");
  run_scenario(d, "lift", std::string(soydem::testing::kGrainAndSteelHead) + R"(templates:
  ball: {material: grain, sphere: {radius: 5 mm}}
walls:
  - {name: lift, type: rectangle, center: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], half_u: 20 mm, half_v: 20 mm,
     material: steel, motion: {start: 0.02, velocity: [0, 0, 0.05], distance: 20 mm}}
  - {name: side, type: plane, point: [0.1, 0, 0], normal: [-1, 0, 0], material: steel}
particles:
  - {template: ball, position: [0, 0, 0.005]}
outputs: {walls: 0.01}
)");
  std::ifstream in(d / "lift" / "walls.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "time,wall,fx,fy,fz,tx,ty,tz,x,y,z");
  const double m = 1000 * 4.0 / 3.0 * 3.141592653589793 * 1.25e-7, g = 9.81;
  int rows = 0, checked = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    ASSERT_EQ(c.size(), 11u) << line;
    EXPECT_EQ(c[1], rows % 2 == 0 ? "lift" : "side") << line;
    const double t = std::stod(c[0]);
    EXPECT_NEAR(t, 0.01 * (rows / 2), 1e-5) << line;
    if (c[1] == "side")
      for (int k = 2; k < 8; ++k) EXPECT_EQ(std::stod(c[k]), 0.0) << line;
    if (c[1] == "lift") {
      EXPECT_NEAR(std::stod(c[10]), 0.05 * std::clamp(t - 0.02, 0.0, 0.4), 1e-12) << line;  // stops after 20 mm
      if (t > 0.05 && t < 0.4) {  // riding at constant speed (the plate stops at 0.42 s and the ball hops)
        EXPECT_NEAR(std::stod(c[4]) / (-m * g), 1.0, 1e-3) << line;
        EXPECT_LT(std::abs(std::stod(c[2])) + std::abs(std::stod(c[3])), 1e-9) << line;
        ++checked;
      }
    }
    ++rows;
  }
  EXPECT_EQ(rows, 2 * 101);  // t = 0, 0.01, ..., 1 s
  EXPECT_GT(checked, 10);
}

// outputs.vtk_contacts: each VTK frame has contacts_NNNNN.vtu, every touching contact a line
// (VTK_LINE) between the sub-spheres' centres or from the sub-sphere's centre to the wall
// contact point, with the force on the first body, its normal part and the overlap. Two balls
// stacked on a floor, at rest: the ball-ball line is vertical and presses with the top ball's
// weight, the floor line with both weights; listed in the series as part 3, "contacts".
TEST(RunOutputs, TheContactNetworkIsWrittenWithEachFrame) {
  const fs::path d = fresh_dir("soydem_run_vtk_contacts");
  run_scenario(d, "stack", R"(simulation: {duration: 0.3, gravity: [0, 0, -9.81]}
contact: {law: hertz, rolling: none}
materials:
  grain: {density: 1000, youngs_modulus: 1.0e8, poisson_ratio: 0.3}
interactions:
  - {materials: [grain, grain], restitution: 0.3, friction: 0.3}
templates:
  ball: {material: grain, sphere: {radius: 5 mm}}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: grain}
particles:
  - {template: ball, position: [0, 0, 0.005]}
  - {template: ball, position: [0, 0, 0.015]}
outputs: {vtk: 0.1, vtk_contacts: true}
)");
  const nlohmann::json pvd = read_vtk(d / "stack" / "series.pvd");
  int listed = 0;
  for (const auto& e : pvd["datasets"])
    if (e["name"] == "contacts") {
      EXPECT_EQ(e["part"], 3);
      ++listed;
    }
  EXPECT_EQ(listed, 4);  // t = 0, 0.1, 0.2, 0.3
  const nlohmann::json j = read_vtk(d / "stack" / "contacts_00003.vtu");
  ASSERT_EQ(j["number_of_cells"], 2) << j.dump();
  EXPECT_EQ(j["cells"]["types"].get<std::vector<int>>(), (std::vector<int>{3, 3}));
  EXPECT_EQ(j["cells"]["connectivity"].get<std::vector<int>>(), (std::vector<int>{0, 1, 2, 3}));
  const auto kind = j["cell_data"]["kind"]["values"].get<std::vector<int>>();
  const auto normal = values_of(j["cell_data"]["normal_force"]);
  const auto force = values_of(j["cell_data"]["force"]);
  const auto& p = j["points"];
  const double w = 1000 * 4.0 / 3.0 * 3.141592653589793 * 1.25e-7 * 9.81;  // one ball's weight
  ASSERT_EQ(kind, (std::vector<int>{0, 1}));
  EXPECT_NEAR(normal[0] / w, 1.0, 1e-3);
  EXPECT_NEAR(normal[1] / (2 * w), 1.0, 1e-3);
  // The ball-ball line from the lower ball's centre up to the upper one's; the force on the
  // lower ball points down, the floor's on the lower ball up.
  EXPECT_NEAR(p[2].get<double>(), 0.005, 1e-5);
  EXPECT_NEAR(p[5].get<double>(), 0.015, 1e-5);
  EXPECT_NEAR(force[2] / -w, 1.0, 1e-3);
  EXPECT_NEAR(force[5] / (2 * w), 1.0, 1e-3);
  EXPECT_NEAR(p[11].get<double>(), 0.0, 1e-5);  // the floor line ends on the floor
}
