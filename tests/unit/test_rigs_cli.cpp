// The rig commands end to end on tiny runs: a screening sweep, the linear contact law in
// both rigs, and `soydem run` on an exported rig config.
#include "unit/run_test_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <numeric>

namespace fs = std::filesystem;

namespace {

class RigsCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = runtest::temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name()); }
  void TearDown() override { fs::remove_all(dir_); }
  runtest::CommandResult soydem(const std::string& args) {
    return runtest::run_command(std::string("'") + SOYDEM_BINARY + "' " + args, dir_ / "log.txt");
  }
  // The JSON object that a command printed last on its standard output.
  static nlohmann::json last_json(const std::string& out) {
    const auto at = out.find("{\n");
    if (at == std::string::npos) return nlohmann::json();
    return nlohmann::json::parse(out.substr(at), nullptr, false);
  }
  fs::path dir_;
};

// A few seeds, short phases: the set-up and the counting, not the physics.
const std::string kTinyScreening =
    "--quick --particles 4 --settle-time 0.04 --run-time 0.04 --no-vtk --no-pictures --json";

}  // namespace

TEST_F(RigsCli, ScreeningSweepOverIncline) {
  const auto r = soydem("sweep screening --param incline --values 9,13deg " + kTinyScreening + " --out '" +
                        dir_.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = last_json(r.output);
  ASSERT_TRUE(j.is_object()) << r.output;
  ASSERT_EQ(j["points"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["points"][0]["value"].get<double>(), 9.0);
  EXPECT_DOUBLE_EQ(j["points"][1]["value"].get<double>(), 13.0);
  for (const auto& pt : j["points"]) {
    const auto zones = pt["details"]["zones_count"].get<std::vector<int>>();
    EXPECT_EQ(std::accumulate(zones.begin(), zones.end(), 0), 4);
    EXPECT_DOUBLE_EQ(pt["result"].get<double>(), pt["details"]["passing_percent"].get<double>());
  }
  EXPECT_TRUE(j.contains("stable_from"));
  EXPECT_TRUE(fs::exists(dir_ / "sweep_screening_incline.csv"));
  EXPECT_TRUE(fs::exists(dir_ / "sweep_screening_incline.png"));
  EXPECT_TRUE(fs::exists(dir_ / "sweep_screening_incline.json"));
}

TEST_F(RigsCli, ScreeningWithTheLinearLaw) {
  const auto r = soydem("screening --contact linear " + kTinyScreening + " --out '" + dir_.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = last_json(r.output);
  ASSERT_TRUE(j.is_object()) << r.output;
  EXPECT_EQ(j["contact"], "linear");
  const auto zones = j["zones_count"].get<std::vector<int>>();
  EXPECT_EQ(std::accumulate(zones.begin(), zones.end(), 0), 4);
  // The summary records the law the engine used and its time step.
  const nlohmann::json s = nlohmann::json::parse(runtest::read_text(dir_ / "summary.json"));
  EXPECT_EQ(s["results"]["contact"], "linear");
}

TEST_F(RigsCli, ExportedConfigsRunWithSoydemRun) {
  for (const std::string rig : {"screening", "piling"}) {
    const fs::path cfg = dir_ / (rig + ".yaml");
    const std::string extra = rig == "screening" ? "--particles 4" : "--particles 6";
    auto r = soydem(rig + " --quick --contact linear " + extra + " --export-config '" + cfg.string() + "'");
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string text = runtest::read_text(cfg);
    EXPECT_NE(text.find("law: linear"), std::string::npos);
    r = soydem("run '" + cfg.string() + "' --quiet --set simulation.duration=0.01 --out '" + (dir_ / rig).string() +
               "'");
    ASSERT_EQ(r.status, 0) << rig << ": " << r.output;
    EXPECT_TRUE(fs::exists(dir_ / rig / "summary.json")) << rig;
  }
}

// A pile of a few seeds has no straight slopes: the rig keeps the run's results but flags the
// angle with the rule of `soydem angle --min-r2` (it used to print R^2 < 0 as a valid angle),
// and a pile too small to measure at all still leaves summary.json (it used to be lost).
TEST_F(RigsCli, PilingFlagsAnAngleOfAFewSeedsAsUnreliable) {
  const std::string tiny = "piling --quick --threads 1 --no-vtk --settle-time 0.05 --run-time 0.1 ";
  auto r = soydem(tiny + "--particles 5 --out '" + (dir_ / "five").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("UNRELIABLE"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: the"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--min-r2"), std::string::npos) << r.output;
  const nlohmann::json s = nlohmann::json::parse(runtest::read_text(dir_ / "five" / "summary.json"));
  const nlohmann::json& res = s["results"];
  EXPECT_EQ(res["reliable"], false) << res.dump(2);
  EXPECT_DOUBLE_EQ(res["min_r2"].get<double>(), 0.5);
  ASSERT_FALSE(res["warnings"].empty());
  EXPECT_NE(res["warnings"][0].get<std::string>().find("R^2"), std::string::npos);
  // The flag is the R^2 rule, side by side.
  const double r2l = res["fit"]["fit"]["left"]["r_squared"], r2r = res["fit"]["fit"]["right"]["r_squared"];
  EXPECT_LT(std::min(r2l, r2r), 0.5);
  EXPECT_EQ(res["warnings"].size(), static_cast<std::size_t>((r2l < 0.5) + (r2r < 0.5)));
  EXPECT_DOUBLE_EQ(res["params"]["min-r2"]["value"].get<double>(), 0.5);

  // One seed: no slope to fit at all. An error naming what to change, and the results kept.
  r = soydem(tiny + "--particles 1 --out '" + (dir_ / "one").string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("no piling angle"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--particles"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("--crop"), std::string::npos) << r.output;  // not an option of this rig
  const nlohmann::json one = nlohmann::json::parse(runtest::read_text(dir_ / "one" / "summary.json"));
  EXPECT_EQ(one["results"]["reliable"], false);
  EXPECT_TRUE(one["results"]["angle_mean_deg"].is_null());
  EXPECT_TRUE(fs::exists(dir_ / "one" / "front_view.png"));

  r = soydem(tiny + "--particles 5 --min-r2 1.5 --export-config '" + (dir_ / "x.yaml").string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--min-r2"), std::string::npos) << r.output;
}

