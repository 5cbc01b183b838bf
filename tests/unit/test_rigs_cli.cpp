// The rig commands end to end on tiny runs: a screening sweep, the linear contact law in
// both rigs, and `soydem run` on an exported rig config.
#include "soydem/rigs.hpp"
#include "soydem/shapes.hpp"
#include "unit/run_test_support.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <numeric>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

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

// Starts soydem with `args` (no shell between, so a signal reaches soydem itself), standard
// output and error to `log`; its pid.
pid_t start_soydem(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<char*> argv{const_cast<char*>(SOYDEM_BINARY)};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execv(SOYDEM_BINARY, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits for `path` to exist while `pid` runs; false after `seconds` or when it ended first.
bool wait_for_path(const fs::path& path, pid_t pid, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    if (fs::exists(path)) return true;
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The exit status of `pid` (1000 + signal when a signal killed it); -1 and killed when it has not
// ended after `seconds`.
int wait_for_exit(pid_t pid, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  int st = 0;
  while (::waitpid(pid, &st, WNOHANG) != pid) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1000 + WTERMSIG(st);
}

// A few seeds, short phases: the set-up and the counting, not the physics.
const std::string kTinyScreening =
    "--quick --particles 4 --settle-time 0.04 --run-time 0.04 --no-vtk --no-pictures --json";

}  // namespace

// Every rig command's --help lists every particle model, the true ellipsoid included (it listed
// "lv-*, xu-*" and no ellipsoid, which docs/rig-piling.md runs with --model ellipsoid).
TEST_F(RigsCli, HelpListsEveryParticleModel) {
  for (const char* command : {"piling", "screening", "sweep", "contacts-on-deck"}) {
    const auto r = soydem(std::string(command) + " --help");
    EXPECT_EQ(r.status, 0) << command << ": " << r.output;
    for (const auto& name : soydem::model_names())
      EXPECT_NE(r.output.find(name + (name == "ellipsoid" ? "" : ",")), std::string::npos) << command << ": " << name;
  }
}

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

// One seed leaves no slope: that point of a piling sweep fails ("no piling angle"). It ended
// the sweep, and the CSV, plot and JSON were never written. Now the other points run, the files
// are written with the failed point marked, and the sweep exits with status 2 naming it.
TEST_F(RigsCli, PilingSweepGoesOnAfterAPointWithoutAnAngle) {
  const auto r = soydem("sweep piling --param particles --values 1,5 --quick --threads 1 --settle-time 0.05 "
                        "--run-time 0.1 --out '" + dir_.string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  // The failed point said once, short, when it fails; the table with the point; one error
  // naming the value. The long reason (the outline's columns ...) is only in the CSV and JSON:
  // it was printed in full there and in the final error.
  EXPECT_NE(r.output.find("sweep particles = 1: failed (piling rig: no piling angle, 1 of 1 seed left in the box); "
                          "going on with the next value\n"),
            std::string::npos)
      << r.output;
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto at = r.output.find(what); at != std::string::npos; at = r.output.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("no piling angle"), 1u) << r.output;
  EXPECT_EQ(count("outline point"), 0u) << r.output;
  EXPECT_NE(r.output.find("             1          failed\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wrote " + (dir_ / "sweep_piling_particles").string() + ".csv"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("error: sweep piling over particles: 1 of 2 points failed (particles = 1); the others' "
                          "results, and each failed point's error in full (the `error` field), are in"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  const nlohmann::json j = nlohmann::json::parse(runtest::read_text(dir_ / "sweep_piling_particles.json"));
  ASSERT_EQ(j["points"].size(), 2u);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_TRUE(j["points"][0]["result"].is_null());
  EXPECT_NE(j["points"][0]["error"].get<std::string>().find("no piling angle"), std::string::npos);
  EXPECT_NE(j["points"][0]["error"].get<std::string>().find("outline point"), std::string::npos);  // in full
  EXPECT_TRUE(j["points"][1]["error"].is_null());
  EXPECT_TRUE(j["points"][1]["result"].is_number());
  EXPECT_EQ(j["points"][1]["details"]["particles"], 5);
  // Five seeds give no straight slopes: the point is kept, marked, and not counted as stable.
  EXPECT_EQ(j["points"][1]["reliable"], false);
  EXPECT_EQ(j["unreliable"], 1);
  EXPECT_NE(r.output.find("  unreliable\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 unreliable point (the rig's warnings above) left out of 'stable from'"),
            std::string::npos)
      << r.output;
  // The failed point's own run is kept (its summary.json, as a single piling run keeps it).
  EXPECT_TRUE(fs::exists(dir_ / "particles_00" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir_ / "particles_01" / "summary.json"));
  const std::string csv = runtest::read_text(dir_ / "sweep_piling_particles.csv");
  EXPECT_EQ(csv.rfind("particles,angle_mean_deg,error,reliable\n1,,\"piling rig: no piling angle", 0), 0u) << csv;
  EXPECT_TRUE(fs::exists(dir_ / "sweep_piling_particles.png"));
  // With --json: the short line on standard error, the full error only in the JSON printed (it
  // was in the line, the JSON and the final error: three times).
  const auto js = soydem("sweep piling --param particles --values 1 --quick --threads 1 --settle-time 0.05 "
                         "--run-time 0.1 --json --out '" + (dir_ / "json").string() + "'");
  EXPECT_EQ(js.status, 2) << js.output;
  std::size_t n = 0;
  for (auto at = js.output.find("no piling angle"); at != std::string::npos; at = js.output.find("no piling angle", at + 1))
    ++n;
  EXPECT_EQ(n, 2u) << js.output;
  EXPECT_EQ(js.output.find("outline point"), js.output.rfind("outline point")) << js.output;
  EXPECT_NE(js.output.find("\"error\": \"piling rig: no piling angle: "), std::string::npos) << js.output;
}

// Ctrl-C during a sweep killed it: the points that had finished (minutes to hours each) were in
// no CSV, JSON or plot. Now the sweep stops at the end of a step of the running point, writes
// the finished points, records the running one as interrupted and exits with 128 + SIGINT.
// The signal is sent as the second point's run begins (its folder exists); that run, 2000
// seeds (in a box tall enough for their bed), would take minutes.
TEST_F(RigsCli, SigintStopsASweepAndWritesTheFinishedPoints) {
  const pid_t pid = start_soydem({"sweep", "piling", "--param", "particles", "--values", "5,2000,3000", "--quick",
                                  "--threads", "1", "--settle-time", "0.05", "--run-time", "0.1", "--box-height", "800mm",
                                  "--no-vtk", "--out", dir_.string()},
                                 dir_ / "log.txt");
  ASSERT_GT(pid, 0);
  const bool started = wait_for_path(dir_ / "particles_01", pid, 60);
  if (started) ::kill(pid, SIGINT);
  const int status = wait_for_exit(pid, 60);
  const std::string out = runtest::read_text(dir_ / "log.txt");
  ASSERT_TRUE(started) << out;
  EXPECT_EQ(status, 128 + SIGINT) << out;
  EXPECT_NE(out.find("sweep particles = 2000: interrupted by SIGINT (Ctrl-C), no result; the sweep stops"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("soydem sweep: stopped by SIGINT (Ctrl-C) during particles = 2000 (kept as interrupted, no "
                     "result); 1 finished point (0 failed) in"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("; not run: particles = 3000\n"), std::string::npos) << out;
  EXPECT_NE(out.find("         2000     interrupted\n"), std::string::npos) << out;
  // The files, as at the end of a sweep: the finished point with its result, the interrupted
  // one marked (no result), the value not run only in the JSON.
  const std::string csv = runtest::read_text(dir_ / "sweep_piling_particles.csv");
  EXPECT_NE(csv.find("\n5,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2000,,\"interrupted: piling rig stopped by SIGINT (Ctrl-C) at t = "), std::string::npos) << csv;
  EXPECT_EQ(csv.find("\n3000,"), std::string::npos) << csv;
  EXPECT_TRUE(fs::exists(dir_ / "sweep_piling_particles.png"));
  const nlohmann::json j = nlohmann::json::parse(runtest::read_text(dir_ / "sweep_piling_particles.json"));
  ASSERT_EQ(j["points"].size(), 2u) << j.dump(2);
  EXPECT_TRUE(j["points"][0]["result"].is_number());
  EXPECT_EQ(j["points"][1]["interrupted"], true);
  EXPECT_TRUE(j["points"][1]["result"].is_null());
  EXPECT_EQ(j["failed"], 0);
  EXPECT_EQ(j["interrupted"]["signal"], "SIGINT (Ctrl-C)");
  EXPECT_EQ(j["interrupted"]["during"], 2000);
  EXPECT_EQ(j["interrupted"]["not_run"], nlohmann::json::array({3000}));
  // The interrupted run's summary says where it stopped.
  const nlohmann::json s = nlohmann::json::parse(runtest::read_text(dir_ / "particles_01" / "summary.json"));
  EXPECT_NE(s["ended_by"].get<std::string>().find("signal SIGINT"), std::string::npos) << s["ended_by"];
  EXPECT_EQ(s["results"]["interrupted"], true);
}

// The single-rig commands had the same problem (killed, no summary.json): SIGTERM stops the run
// at the end of a step, summary.json is written, exit status 128 + SIGTERM.
TEST_F(RigsCli, SigtermStopsAPilingRunWithItsSummary) {
  const fs::path out_dir = dir_ / "pile";
  const pid_t pid = start_soydem({"piling", "--quick", "--particles", "2000", "--threads", "1", "--no-vtk", "--out",
                                  out_dir.string()},
                                 dir_ / "log.txt");
  ASSERT_GT(pid, 0);
  const bool started = wait_for_path(out_dir, pid, 60);
  if (started) ::kill(pid, SIGTERM);
  const int status = wait_for_exit(pid, 60);
  const std::string out = runtest::read_text(dir_ / "log.txt");
  ASSERT_TRUE(started) << out;
  EXPECT_EQ(status, 128 + SIGTERM) << out;
  EXPECT_NE(out.find("soydem: piling rig stopped by SIGTERM at t = "), std::string::npos) << out;
  EXPECT_NE(out.find("before its result; the run's summary.json is in '" + out_dir.string() + "'"),
            std::string::npos)
      << out;
  const nlohmann::json s = nlohmann::json::parse(runtest::read_text(out_dir / "summary.json"));
  EXPECT_NE(s["ended_by"].get<std::string>().find("signal SIGTERM"), std::string::npos) << s["ended_by"];
}

// contacts-on-deck ended at once on Ctrl-C, with nothing printed or written. Now the seed then
// running is dropped, the finished seeds' histogram is printed (here --json) and written, with
// "interrupted", and the program exits with 128 + SIGINT. How many seeds finish before the
// signal depends on the machine; the counts must agree whatever it is.
TEST_F(RigsCli, SigintStopsContactsOnDeckWithTheFinishedSeeds) {
  const fs::path out_dir = dir_ / "deck";
  const pid_t pid = start_soydem({"contacts-on-deck", "--quick", "--particles", "10000", "--run-time", "0.02",
                                  "--threads", "1", "--json", "--out", out_dir.string()},
                                 dir_ / "log.txt");
  ASSERT_GT(pid, 0);
  const bool started = wait_for_path(out_dir, pid, 60);
  if (started) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    ::kill(pid, SIGINT);
  }
  const int status = wait_for_exit(pid, 60);
  const std::string out = runtest::read_text(dir_ / "log.txt");
  ASSERT_TRUE(started) << out;
  EXPECT_EQ(status, 128 + SIGINT) << out;
  const nlohmann::json j = last_json(out.substr(0, out.rfind("\n}\n") + 3));  // the message after it
  ASSERT_TRUE(j.is_object()) << out;
  EXPECT_EQ(j["interrupted"]["signal"], "SIGINT (Ctrl-C)");
  EXPECT_EQ(j["interrupted"]["seeds_requested"], 10000);
  const std::size_t finished = j["interrupted"]["seeds_finished"].get<std::size_t>();
  EXPECT_LT(finished, 10000u);
  EXPECT_EQ(j["particles"], finished);
  EXPECT_EQ(j["collisions_per_particle"].size(), finished);
  EXPECT_NE(out.find(fmt::format("soydem contacts-on-deck: stopped by SIGINT (Ctrl-C) at seed {} of 10000; the "
                                 "results above are over the {} seed(s) that had finished",
                                 finished + 1, finished)),
            std::string::npos)
      << out;
  EXPECT_EQ(nlohmann::json::parse(runtest::read_text(out_dir / "summary.json")), j);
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

// The screening table says where its files are: a first-time user was not told that the
// pictures and the ParaView series went to out-screening/ (the piling table named its images).
// Its "passing" row lines up with the zone rows.
TEST_F(RigsCli, ScreeningTableNamesTheOutputFolder) {
  const std::string tiny = "screening --quick --particles 4 --settle-time 0.04 --run-time 0.04 --threads 1 ";
  auto r = soydem(tiny + "--out '" + (dir_ / "a").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  // snapshot_mid.png (0.3 s after the opening) is not named: this run ended 0.04 s after it.
  EXPECT_NE(r.output.find("  output: " + (dir_ / "a").string() +
                          "/ (summary.json, snapshot_settled.png, snapshot_end.png, series.pvd (ParaView))\n"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "a" / "series.pvd"));
  EXPECT_TRUE(fs::exists(dir_ / "a" / "snapshot_end.png"));
  EXPECT_FALSE(fs::exists(dir_ / "a" / "snapshot_mid.png"));
  const auto zone = r.output.find("  5 (on deck)"), passing = r.output.find("  passing");
  ASSERT_NE(zone, std::string::npos) << r.output;
  ASSERT_NE(passing, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('%', zone) - zone, r.output.find('%', passing) - passing) << r.output;
  r = soydem(tiny + "--no-vtk --no-pictures --out '" + (dir_ / "b").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("  output: " + (dir_ / "b").string() + "/ (summary.json)\n"), std::string::npos) << r.output;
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
  // The table ends with where the files are (pictures, no series with --no-vtk).
  const std::string line = r.output.substr(r.output.find("  output: "));
  EXPECT_EQ(line.rfind("  output: " + (dir_ / "five").string() + "/ (summary.json, front_view.png, ", 0), 0u)
      << r.output;
  EXPECT_NE(line.find("snapshot_end.png)\n"), std::string::npos) << r.output;  // no series.pvd with --no-vtk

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

// --size-sd outside the loader's range is refused naming the option (a negative value used to be
// exported silently without the size distribution, and run to a misleading fill error), and the
// exported config, loaded back, gives the rig's own seeds with the sizes spread by --size-sd.
TEST_F(RigsCli, SizeSdIsCheckedAndExportedConfigsKeepTheSizeDistribution) {
  for (const std::string rig : {"screening", "piling"}) {
    for (const char* bad : {"-0.1", "0.5"}) {
      const auto r = soydem(rig + " --quick --size-sd " + bad + " --export-config '" + (dir_ / "bad.yaml").string() + "'");
      EXPECT_EQ(r.status, 2) << rig << " " << bad << ": " << r.output;
      EXPECT_NE(r.output.find("--size-sd"), std::string::npos) << r.output;
      EXPECT_NE(r.output.find("[0, 0.2]"), std::string::npos) << r.output;
    }
    const fs::path cfg = dir_ / (rig + ".yaml");
    const auto r = soydem(rig + " --quick --size-sd 0.1 --export-config '" + cfg.string() + "'");
    ASSERT_EQ(r.status, 0) << r.output;
    soydem::rigs::RigCommon c;
    c.quick = true;
    soydem::rigs::RigParams p = rig == "screening" ? soydem::rigs::screening_params(c.variety, true)
                                                   : soydem::rigs::piling_params(c.variety, true);
    p.set("size-sd", "0.1");
    const soydem::Scenario exported = soydem::load_scenario_file(cfg.string());
    const soydem::Scenario own = soydem::load_scenario_text(
        rig == "screening" ? soydem::rigs::screening_config(c, p) : soydem::rigs::piling_config(c, p), rig);
    const auto& eb = exported.sim->bodies();
    const auto& ob = own.sim->bodies();
    ASSERT_EQ(eb.size(), ob.size()) << rig;
    std::vector<double> radii;
    for (std::size_t i = 0; i < eb.size(); ++i) {
      const double re = exported.sim->templates()[eb.template_index[i]].bounding_radius;
      EXPECT_EQ(re, own.sim->templates()[ob.template_index[i]].bounding_radius) << rig << " body " << i;
      EXPECT_EQ(eb.position[i], ob.position[i]) << rig << " body " << i;
      radii.push_back(re);
    }
    // Bounding radii about half the sampled length: spread by about size-sd (0.1) of the mean.
    const double mean = std::accumulate(radii.begin(), radii.end(), 0.0) / radii.size();
    double var = 0;
    for (double x : radii) var += (x - mean) * (x - mean);
    const double rel_sd = std::sqrt(var / (radii.size() - 1)) / mean;
    EXPECT_GT(rel_sd, 0.06) << rig;
    EXPECT_LT(rel_sd, 0.14) << rig;
  }
}
