// soydem run from the command line: plain progress lines when not on a terminal, --quiet,
// --snapshot with views and colourings, Ctrl-C (SIGINT) then --resume giving the same
// result as an uninterrupted run, and the exit statuses of failures.
#include "run_test_support.hpp"
#include "soydem/runner.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <regex>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

const std::string kBin = SOYDEM_BINARY;

TEST(RunCli, PlainProgressLinesWhenNotATerminal) {
  const fs::path dir = runtest::temp_dir("cli_progress");
  runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(0.02));
  const auto r = runtest::run_command(
      fmt::format("'{}' run '{}' --out '{}' --progress-every 0", kBin, (dir / "pile.yaml").string(), (dir / "out").string()),
      dir / "log.txt");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::regex line(
      R"(progress: t = [0-9.e+-]+ / 0\.02 s \([0-9.]+ %\) \| [0-9]+ steps/s \| [0-9.e+]+ particle-steps/s \| ETA [^|]+ \| 27 particles \| [0-9]+ contacts\n)");
  const auto n = std::distance(std::sregex_iterator(r.output.begin(), r.output.end(), line), std::sregex_iterator());
  EXPECT_GT(n, 100) << r.output.substr(0, 2000);
  EXPECT_EQ(r.output.find('\r'), std::string::npos);     // no carriage-return updates in a log
  EXPECT_EQ(r.output.find("\x1b["), std::string::npos);  // no terminal escapes
  EXPECT_NE(r.output.find("summary.json"), std::string::npos);

  const auto q = runtest::run_command(fmt::format("'{}' run '{}' --out '{}' --progress-every 0 --quiet", kBin,
                                                  (dir / "pile.yaml").string(), (dir / "out2").string()),
                                      dir / "log2.txt");
  ASSERT_EQ(q.status, 0) << q.output;
  EXPECT_EQ(q.output.find("progress:"), std::string::npos) << q.output;
}

TEST(RunCli, SnapshotsAtChosenTimesViewsAndColours) {
  const fs::path dir = runtest::temp_dir("cli_snap");
  runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(0.02));
  auto run = [&](const std::string& extra, const std::string& out) {
    return runtest::run_command(fmt::format("'{}' run '{}' --out '{}' --quiet {}", kBin, (dir / "pile.yaml").string(),
                                            (dir / out).string(), extra),
                                dir / "log.txt");
  };
  auto r = run("--snapshot 0.005,0.015", "front");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("--snapshot 0.015 --view top --color-by body", "top");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("--snapshot 0.015 --view top --color-by material", "material");
  ASSERT_EQ(r.status, 0) << r.output;
  const cv::Mat f0 = cv::imread((dir / "front/snapshot_0.0050s.png").string());
  const cv::Mat f1 = cv::imread((dir / "front/snapshot_0.0150s.png").string());
  const cv::Mat top = cv::imread((dir / "top/snapshot_0.0150s.png").string());
  const cv::Mat mat = cv::imread((dir / "material/snapshot_0.0150s.png").string());
  ASSERT_FALSE(f0.empty());
  ASSERT_FALSE(f1.empty());
  ASSERT_FALSE(top.empty());
  ASSERT_FALSE(mat.empty());
  // Different times and views give different pictures; one material gives one colour where
  // colouring by body gives many.
  EXPECT_TRUE(f0.size() != f1.size() || cv::norm(f0, f1, cv::NORM_L1) > 0);
  EXPECT_TRUE(top.size() != f1.size() || cv::norm(top, f1, cv::NORM_L1) > 0);
  auto hues = [](const cv::Mat& img) {
    std::set<int> h;
    for (int y = 0; y < img.rows; y += 2)
      for (int x = 0; x < img.cols; x += 2) {
        const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
        const int mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
        if (mx - mn < 60) continue;  // greys: background, walls, shading
        h.insert((c[0] * 4 / mx) * 100 + (c[1] * 4 / mx) * 10 + (c[2] * 4 / mx));
      }
    return h.size();
  };
  EXPECT_GT(hues(top), hues(mat));

  r = run("--snapshot 0.01 --view diagonal", "bad");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--view"), std::string::npos) << r.output;
  r = run("--snapshot 5", "bad2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--snapshot 5"), std::string::npos) << r.output;
}

// outputs.snapshot_frame: the snapshots show the walls by default (they were framed to the
// particles only, the walls cut off, with no way to change it); an infinite plane (the paddle,
// drawn as a 0.3 m patch) frames nothing.
TEST(RunCli, SnapshotFrameShowsTheWallsByDefault) {
  const fs::path dir = runtest::temp_dir("cli_frame");
  auto rows = [&](const std::string& frame) {
    const std::string key = frame.empty() ? "" : "  snapshot_frame: " + frame + "\n";
    runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(0.002, "  snapshots: [0.001]\n" + key));
    const fs::path out = dir / ("out_" + (frame.empty() ? std::string("default") : frame));
    const auto r = runtest::run_command(
        fmt::format("'{}' run '{}' --out '{}' --quiet", kBin, (dir / "pile.yaml").string(), out.string()),
        dir / "log.txt");
    EXPECT_EQ(r.status, 0) << frame << ": " << r.output;
    const cv::Mat img = cv::imread((out / "snapshot_0.0010s.png").string());
    EXPECT_FALSE(img.empty()) << frame;
    return img.rows;
  };
  // 800 px wide scenes plus the 30 px title: the 60 x 100 mm box (with 5 mm margins) is
  // 800 x 1257 px; the particles, about as high as wide, near 800 x 800 (a frame including the
  // paddle's 0.3 m patch would be 800 x 800 too).
  const int particles = rows("particles"), walls = rows("walls"), both = rows("both"), fallback = rows("");
  EXPECT_LT(particles, 1000);
  EXPECT_NEAR(walls, 30 + 800 * 0.11 / 0.07, 2);
  EXPECT_NEAR(both, 30 + 800 * 0.11 / 0.07, 2);
  EXPECT_EQ(fallback, both);

  runtest::write_text(dir / "bad.yaml", runtest::pile_scenario(0.002, "  snapshot_frame: box\n"));
  const auto r = runtest::run_command(
      fmt::format("'{}' run '{}' --out '{}' --quiet", kBin, (dir / "bad.yaml").string(), (dir / "bad").string()),
      dir / "log.txt");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("outputs.snapshot_frame"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("particles, walls or both"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// A factory region sticking out through a wall is a load-time warning naming the factory's
// key, its name and the wall (its seeds used to be placed outside the container silently).
TEST(RunCli, FactoryRegionThroughAWallIsAWarning) {
  const fs::path dir = runtest::temp_dir("cli_region");
  auto run = [&](const std::string& region) {
    runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(0.0005, "", 2) +
                                               "factories:\n  - {name: fill, template: bean, count: 2, region: " +
                                               region + "}\n");
    return runtest::run_command(fmt::format("'{}' run '{}' --out '{}' --quiet", kBin, (dir / "pile.yaml").string(),
                                            (dir / "out").string()),
                                dir / "log.txt");
  };
  auto r = run("{lo: [0.0, -0.02, 0.06], hi: [0.05, 0.02, 0.09]}");  // the box ends at x = 0.03
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'factories.0.region'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("factory 'fill'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("x+ face of box 'box'"), std::string::npos) << r.output;
  // and in summary.json, with the run's own warnings
  const auto summary = nlohmann::json::parse(runtest::read_text(dir / "out" / "summary.json"));
  ASSERT_EQ(summary["warnings"].size(), 1u) << summary.dump(2);
  EXPECT_NE(summary["warnings"][0].get<std::string>().find("'factories.0.region'"), std::string::npos);
  r = run("{lo: [0.0, -0.02, 0.06], hi: [0.025, 0.02, 0.09]}");  // inside
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(RunCli, InterruptThenResumeGivesTheUninterruptedResult) {
  const fs::path dir = runtest::temp_dir("cli_resume");
  // Long enough in wall time to be interrupted in the middle: the simulated duration doubles
  // until the straight run takes at least 0.8 s on this machine (a fixed duration finished
  // before a fixed delay once the engine got faster, and the test could only skip).
  double duration = 0.4;
  const std::string cfg = (dir / "pile.yaml").string();
  runtest::CommandResult straight;
  double straight_s = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(duration, "  trajectories: 0.02\n  walls: 0.01\n  vtk: 0.1\n  vtk_contacts: true\n"));
    fs::remove_all(dir / "straight");
    const auto t0 = std::chrono::steady_clock::now();
    straight = runtest::run_command(fmt::format("'{}' run '{}' --out '{}' --quiet", kBin, cfg, (dir / "straight").string()),
                                    dir / "log_straight.txt");
    straight_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(straight.status, 0) << straight.output;
    if (straight_s >= 0.8) break;
    duration *= 2;
  }

  // SIGINT half-way through the straight run's time; earlier if the run finished first, later
  // if the signal came before the run loop started.
  runtest::CommandResult stopped;
  bool interrupted = false;
  for (double fraction : {0.5, 0.25, 0.75}) {
    fs::remove_all(dir / "resumed");
    stopped = runtest::run_command(fmt::format("timeout --preserve-status -s INT {:.3f} '{}' run '{}' --out '{}' --progress-every 0.05",
                                               fraction * straight_s, kBin, cfg, (dir / "resumed").string()),
                                   dir / "log_stopped.txt");
    if (stopped.status == 130 && fs::exists(dir / "resumed/checkpoint.bin")) {
      interrupted = true;
      break;
    }
  }
  ASSERT_TRUE(interrupted) << "could not interrupt the run mid-way (straight run " << straight_s << " s, last status "
                           << stopped.status << "): " << stopped.output;
  EXPECT_NE(stopped.output.find("stopped by SIGINT"), std::string::npos) << stopped.output;
  EXPECT_NE(stopped.output.find("soydem run --resume"), std::string::npos) << stopped.output;

  const auto resumed = runtest::run_command(fmt::format("'{}' run --resume '{}' --quiet", kBin, (dir / "resumed").string()),
                                            dir / "log_resumed.txt");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("(resumed)"), std::string::npos) << resumed.output;
  const std::string a = runtest::read_text(dir / "straight/trajectories.csv");
  const std::string b = runtest::read_text(dir / "resumed/trajectories.csv");
  ASSERT_GT(a.size(), 10000u);
  EXPECT_TRUE(a == b) << "trajectories differ: " << a.size() << " vs " << b.size() << " bytes";
  EXPECT_EQ(runtest::read_text(dir / "straight/series.pvd"), runtest::read_text(dir / "resumed/series.pvd"));
  const std::string walls_a = runtest::read_text(dir / "straight/walls.csv");
  EXPECT_GT(walls_a.size(), 1000u);
  EXPECT_TRUE(walls_a == runtest::read_text(dir / "resumed/walls.csv")) << "walls.csv differs";
  // The contact network of the last frame, written after the resume, as the straight run wrote it.
  const std::string pvd = runtest::read_text(dir / "straight/series.pvd");
  const auto last = pvd.rfind("contacts_");
  ASSERT_NE(last, std::string::npos);
  const std::string last_contacts = pvd.substr(last, pvd.find('"', last) - last);
  const std::string contacts_a = runtest::read_text(dir / "straight" / last_contacts);
  EXPECT_GT(contacts_a.size(), 1000u) << last_contacts;
  EXPECT_TRUE(contacts_a == runtest::read_text(dir / "resumed" / last_contacts)) << last_contacts << " differs";

  // A checkpoint for another config is refused, naming the file.
  runtest::write_text(dir / "other.yaml", runtest::pile_scenario(duration / 2));
  const auto other = runtest::run_command(
      fmt::format("'{}' run '{}' --resume '{}' --quiet", kBin, (dir / "other.yaml").string(), (dir / "resumed").string()),
      dir / "log_other.txt");
  EXPECT_EQ(other.status, 2);
  EXPECT_NE(other.output.find("different config"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("checkpoint.bin"), std::string::npos) << other.output;

  // A damaged one too.
  std::string bytes = runtest::read_text(dir / "resumed/checkpoint.bin");
  bytes[bytes.size() / 2] ^= 1;
  runtest::write_text(dir / "resumed/checkpoint.bin", bytes);
  const auto corrupt = runtest::run_command(fmt::format("'{}' run --resume '{}'", kBin, (dir / "resumed").string()),
                                            dir / "log_corrupt.txt");
  EXPECT_EQ(corrupt.status, 2);
  EXPECT_NE(corrupt.output.find("corrupt"), std::string::npos) << corrupt.output;
  EXPECT_NE(corrupt.output.find((dir / "resumed/checkpoint.bin").string()), std::string::npos) << corrupt.output;
}

// --set with --resume: refused as such (it used to be refused as "a different config", telling
// the user who had given --resume alone to resume "with 'soydem run --resume' alone").
TEST(RunCli, SetWithResumeIsRefusedAsSuch) {
  const fs::path dir = runtest::temp_dir("cli_resume_set");
  runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(0.02));
  const auto first = runtest::run_command(fmt::format("'{}' run '{}' --out '{}' --checkpoint-every 0.01 --quiet", kBin,
                                                      (dir / "pile.yaml").string(), (dir / "a").string()),
                                          dir / "log_first.txt");
  ASSERT_EQ(first.status, 0) << first.output;
  ASSERT_TRUE(fs::exists(dir / "a/checkpoint.bin"));
  const auto r = runtest::run_command(
      fmt::format("'{}' run --resume '{}' --set simulation.duration=0.04 --quiet", kBin, (dir / "a").string()),
      dir / "log_set.txt");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("error: --set simulation.duration=0.04: --set cannot be combined with --resume"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("alone"), std::string::npos) << r.output;
  // Without --set the same checkpoint resumes.
  const auto ok = runtest::run_command(fmt::format("'{}' run --resume '{}' --quiet", kBin, (dir / "a").string()),
                                       dir / "log_ok.txt");
  EXPECT_EQ(ok.status, 0) << ok.output;
  fs::remove_all(dir);
}

// --resume DIR --out OTHER continues the run's files in OTHER, so they must be there: refused
// naming the missing frame of the series (it said "'OTHER/series.pvd': data set '...' does not
// exist"); into a copy of the run's folder it resumes.
TEST(RunCli, ResumeIntoAFolderWithoutTheRunsFilesIsExplained) {
  const fs::path dir = runtest::temp_dir("cli_resume_out");
  runtest::write_text(dir / "pile.yaml", runtest::pile_scenario(0.02, "  vtk: 0.01\n"));
  const auto first = runtest::run_command(fmt::format("'{}' run '{}' --out '{}' --checkpoint-every 0.01 --quiet", kBin,
                                                      (dir / "pile.yaml").string(), (dir / "a").string()),
                                          dir / "log_first.txt");
  ASSERT_EQ(first.status, 0) << first.output;
  const auto r = runtest::run_command(
      fmt::format("'{}' run --resume '{}' --out '{}' --quiet", kBin, (dir / "a").string(), (dir / "b").string()),
      dir / "log_b.txt");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("error: cannot resume: the ParaView series of the checkpoint lists 'particles_00000.vtu', "
                          "which is not in '" + (dir / "b").string() + "'"),
            std::string::npos)
      << r.output;
  fs::copy(dir / "a", dir / "c", fs::copy_options::recursive);
  const auto ok = runtest::run_command(
      fmt::format("'{}' run --resume '{}' --out '{}' --quiet", kBin, (dir / "a").string(), (dir / "c").string()),
      dir / "log_c.txt");
  EXPECT_EQ(ok.status, 0) << ok.output;
  fs::remove_all(dir);
}

// --threads says where its default comes from: the config's simulation.threads (docs/running.md).
TEST(RunCli, ThreadsHelpNamesTheConfigDefault) {
  const fs::path dir = runtest::temp_dir("cli_threads_help");
  const auto r = runtest::run_command(fmt::format("'{}' run --help", kBin), dir / "log.txt");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("simulation.threads"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(RunCli, BlowUpExitsWithStatus4AndOverlapWith2) {
  const fs::path dir = runtest::temp_dir("cli_blowup");
  runtest::write_text(dir / "balls.yaml", R"(simulation:
  duration: 0.01
  gravity: [0, 0, 0]
materials:
  hard: {density: 1000, youngs_modulus: 2.0e10, poisson_ratio: 0.3}
interactions:
  - {materials: [hard, hard], restitution: 0.9, friction: 0.3}
templates:
  ball: {material: hard, sphere: {radius: 0.005}}
particles:
  - {template: ball, position: [0, 0, 0]}
  - {template: ball, position: [0.008, 0, 0]}
)");
  const std::string cfg = (dir / "balls.yaml").string();
  const auto refused = runtest::run_command(fmt::format("'{}' run '{}' --out '{}'", kBin, cfg, (dir / "a").string()),
                                            dir / "log1.txt");
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.output.find("--allow-overlap"), std::string::npos) << refused.output;
  const auto blown = runtest::run_command(
      fmt::format("'{}' run '{}' --out '{}' --allow-overlap", kBin, cfg, (dir / "b").string()), dir / "log2.txt");
  EXPECT_EQ(blown.status, 4);
  EXPECT_NE(blown.output.find("warning:"), std::string::npos) << blown.output;
  EXPECT_NE(blown.output.find("error: the simulation blew up"), std::string::npos) << blown.output;
  EXPECT_TRUE(fs::exists(dir / "b/last_good_state.vtu"));
}

// soydem demo takes up to 2000 seeds on a lattice of 88 a layer: from 1849 seeds on its top
// layers lay above the 200 mm box's lid, outside the box, and would have stayed on the lid.
TEST(RunCli, DemoPlacesEverySeedInsideItsBox) {
  const fs::path dir = runtest::temp_dir("cli_demo_box");
  const auto r = runtest::run_command(
      fmt::format("'{}' demo --quiet --particles 2000 --duration 0.0001 --out '{}'", kBin, (dir / "out").string()),
      dir / "log.txt");
  ASSERT_EQ(r.status, 0) << r.output;
  const Scenario sc = load_scenario_file((dir / "out/scenario.yaml").string());
  const Simulation& sim = *sc.sim;
  ASSERT_EQ(sim.bodies().size(), 2000u);
  const auto& hi = sc.resolved["walls"][0]["hi"];
  const auto& lo = sc.resolved["walls"][0]["lo"];
  for (std::size_t i = 0; i < sim.bodies().size(); ++i) {
    const Vec3& p = sim.bodies().position[i];
    const double r_b = sim.templates()[sim.bodies().template_index[i]].bounding_radius;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(p[k] - r_b, lo[k].get<double>()) << "body " << i;
      EXPECT_LT(p[k] + r_b, hi[k].get<double>()) << "body " << i;
    }
  }
  // The default demo keeps its 200 mm box.
  const auto d = runtest::run_command(
      fmt::format("'{}' demo --quiet --particles 400 --duration 0.0001 --out '{}'", kBin, (dir / "d").string()),
      dir / "log2.txt");
  ASSERT_EQ(d.status, 0) << d.output;
  EXPECT_DOUBLE_EQ(load_scenario_file((dir / "d/scenario.yaml").string()).resolved["walls"][0]["hi"][2].get<double>(),
                   0.2);
}

}  // namespace
