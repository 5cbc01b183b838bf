// Bad command-line input to the soydem program: every case exits with status 2 and a message
// naming the option (docs/running.md), before any simulation runs; and a closed output pipe
// does not lose a run's results.
#include "unit/run_test_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <regex>

namespace fs = std::filesystem;

namespace {

// Two 3 mm steel balls dropped on a plane: a run of a few thousand steps.
const std::string kTwoBalls = R"(simulation:
  duration: 2.0e-3
  gravity: [0, 0, -9.81]
contact:
  law: hertz
  rolling: cdt
materials:
  steel: {density: 7850, youngs_modulus: 2.0e8, poisson_ratio: 0.3}
interactions:
  - {materials: [steel, steel], restitution: 0.6, friction: 0.3, rolling_friction: 0.02}
templates:
  ball: {material: steel, sphere: {radius: 3 mm}}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: steel}
particles:
  - {template: ball, position: [0, 0, 0.01]}
  - {template: ball, position: [0.01, 0, 0.01]}
)";

class CliInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = runtest::temp_dir(std::string("cli_input_") +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    runtest::write_text(dir_ / "balls.yaml", kTwoBalls);
    runtest::write_text(dir_ / "afile", "not a folder\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  runtest::CommandResult soydem(const std::string& args) {
    return runtest::run_command(std::string("'") + SOYDEM_BINARY + "' " + args, dir_ / "log.txt");
  }
  std::string cfg() const { return "'" + (dir_ / "balls.yaml").string() + "'"; }
  std::string afile() const { return "'" + (dir_ / "afile").string() + "'"; }
  // Status 2, the message names `what`, no internal error and no sign of a simulation.
  void expect_refused(const std::string& args, const std::vector<std::string>& what) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = soydem(args);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    for (const auto& w : what) EXPECT_NE(r.output.find(w), std::string::npos) << args << ": no '" << w << "' in\n" << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("error:"), r.output.rfind("error:")) << "one error line: " << r.output;
    EXPECT_LT(s, 20.0) << args << ": refused only after " << s << " s";
  }
  fs::path dir_;
};

// The quick rigs, kept tiny so that a case that is wrongly accepted still ends soon.
const std::string kTiny = " --quick --threads 1 --no-vtk --no-pictures";

TEST_F(CliInput, ClosedOutputPipeDoesNotLoseTheRun) {
  // Progress lines on every step into a pipe whose reader left after one byte.
  for (const std::string extra : {"--progress-every 0 2>&1", "--quiet --json"}) {
    const fs::path out = dir_ / "out";
    fs::remove_all(out);
    const std::string cmd = "'" + std::string(SOYDEM_BINARY) + "' run " + cfg() + " --threads 1 --out '" +
                            out.string() + "' " + extra + " | head -c 1 >/dev/null; echo \"soydem status ${PIPESTATUS[0]}\"";
    const auto r = runtest::run_command("bash -c '" + std::regex_replace(cmd, std::regex("'"), "'\\''") + "'",
                                        dir_ / "pipe.txt");
    EXPECT_NE(r.output.find("soydem status 0\n"), std::string::npos) << extra << ": " << r.output;
    EXPECT_TRUE(fs::exists(out / "summary.json")) << extra << ": " << r.output;
    const auto j = nlohmann::json::parse(runtest::read_text(out / "summary.json"), nullptr, false);
    ASSERT_TRUE(j.is_object()) << extra;
    EXPECT_EQ(j.value("ended_by", ""), "duration") << extra;
  }
}

// Standard error or standard output on a full disk (/dev/full): fmt::print threw on the failed
// write, the run died with "internal error" (exit 3), or crashed printing that, and lost its
// results. Progress lines that cannot be written are dropped; a report that cannot be written
// is an error after the results are saved.
TEST_F(CliInput, FullStandardStreamsDoNotLoseTheRun) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  struct Case {
    std::string redirect;
    int status;
    const char* message;
  };
  for (const Case& c : {Case{"--progress-every 0 2>/dev/full", 0, nullptr},
                        Case{">/dev/full", 2, "error: cannot write to standard output: No space left on device"},
                        Case{"--json >/dev/full", 2, "error: cannot write to standard output: No space left on device"}}) {
    const fs::path out = dir_ / "out";
    fs::remove_all(out);
    const auto r = runtest::run_command("{ '" + std::string(SOYDEM_BINARY) + "' run " + cfg() + " --threads 1 --out '" +
                                            out.string() + "' " + c.redirect + "; }",
                                        dir_ / "full.txt");
    EXPECT_EQ(r.status, c.status) << c.redirect << ": " << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << c.redirect << ": " << r.output;
    if (c.message) EXPECT_NE(r.output.find(c.message), std::string::npos) << c.redirect << ": " << r.output;
    const auto j = nlohmann::json::parse(runtest::read_text(out / "summary.json"), nullptr, false);
    ASSERT_TRUE(j.is_object()) << c.redirect << ": " << r.output;
    EXPECT_EQ(j.value("ended_by", ""), "duration") << c.redirect;
  }
}

// A result file that cannot be written (here trajectories.csv on a full device): an error naming
// the file and the reason, exit status 2, no internal error; summary.json says how the run ended.
TEST_F(CliInput, AResultFileThatCannotBeWrittenIsNamed) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  // Rows every 0.1 ms fail when the file is finished at the end, every 1 us during the steps.
  for (const char* interval : {"1.0e-4", "1.0e-6"}) {
    SCOPED_TRACE(interval);
    const fs::path out = dir_ / "out";
    fs::remove_all(out);
    fs::create_directories(out);
    runtest::write_text(dir_ / "traj.yaml", kTwoBalls + "outputs:\n  trajectories: " + interval + "\n  contacts: 1.0e-4\n");
    fs::create_symlink("/dev/full", out / "trajectories.csv.partial");
    const auto r =
        soydem("run '" + (dir_ / "traj.yaml").string() + "' --threads 1 --quiet --out '" + out.string() + "'");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("error: '" + (out / "trajectories.csv").string() + "': cannot write: No space left on device"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    // The run stopped there; summary.json says how, and the other file is finished.
    const auto j = nlohmann::json::parse(runtest::read_text(out / "summary.json"), nullptr, false);
    ASSERT_TRUE(j.is_object()) << r.output;
    EXPECT_EQ(j.value("ended_by", "").rfind("error: '" + (out / "trajectories.csv").string() + "': cannot write", 0), 0u)
        << j.value("ended_by", "");
    EXPECT_TRUE(fs::exists(out / "contacts.csv"));
  }
}

TEST_F(CliInput, ParseErrorsExitWith2AndSaySo) {
  expect_refused("run " + cfg() + " --threads abc", {"--threads", "abc"});
  expect_refused("run " + cfg() + " --checkpoint-every -1", {"--checkpoint-every", "-1", "greater than 0"});
  expect_refused("run " + cfg() + " --progress-every nan", {"--progress-every", "nan"});
  expect_refused("run " + cfg() + " --no-such-option", {"--no-such-option"});
  expect_refused("run " + cfg() + " --view sideways", {"--view", "sideways"});
  expect_refused("runn " + cfg(), {"unknown command 'runn'", "run", "demo", "piling", "angle"});
  expect_refused("", {"name a command", "run", "demo"});
  const auto r = soydem("run " + cfg() + " --checkpoint-every -1");
  EXPECT_LT(r.output.size(), 200u) << r.output;  // no 300-digit bound
  // Help and version still exit 0.
  for (const std::string ok : {"--help", "run --help", "angle --help", "--version"}) {
    const auto h = soydem(ok);
    EXPECT_EQ(h.status, 0) << ok << ": " << h.output;
    EXPECT_EQ(h.output.find("error"), std::string::npos) << ok << ": " << h.output;
  }
}

TEST_F(CliInput, UnusableOutputFolderIsRefusedBeforeTheRun) {
  const std::string below_file = "'" + (dir_ / "afile" / "sub").string() + "'";
  for (const std::string& out : {afile(), below_file}) {
    const std::string name = out.find("sub") != std::string::npos ? "afile/sub" : "afile";
    expect_refused("run " + cfg() + " --out " + out, {"--out", name});
    expect_refused("demo --particles 1 --duration 0.001 --quiet --out " + out, {"--out", name});
    expect_refused("screening" + kTiny + " --particles 2 --out " + out, {"--out", name});
    expect_refused("piling" + kTiny + " --particles 2 --out " + out, {"--out", name});
    expect_refused("sweep screening --param incline --values 9,13deg" + kTiny + " --particles 2 --out " + out,
                   {"--out", name});
    expect_refused("contacts-on-deck" + kTiny + " --particles 1 --out " + out, {"--out", name});
  }
  // outputs.directory from the config, when no --out is given.
  runtest::write_text(dir_ / "to_file.yaml",
                      kTwoBalls + "outputs:\n  directory: '" + (dir_ / "afile").string() + "'\n");
  expect_refused("run '" + (dir_ / "to_file.yaml").string() + "'", {"outputs.directory", "afile"});
}

// An empty file or folder name was taken for the option not given: `--export-config ''` ran the
// whole rig instead of writing its scenario, `--out ''` ran a rig writing no results (or a
// scenario into outputs.directory), `--png ''` drew nothing, all with exit status 0.
TEST_F(CliInput, AnEmptyFileOrFolderNameIsRefused) {
  expect_refused("piling" + kTiny + " --particles 2 --export-config ''", {"--export-config", "file or folder name"});
  expect_refused("screening" + kTiny + " --particles 2 --out ''", {"--out", "file or folder name"});
  expect_refused("sweep screening --param incline --values 9,13deg" + kTiny + " --particles 2 --out ''", {"--out"});
  expect_refused("contacts-on-deck" + kTiny + " --particles 1 --out ''", {"--out"});
  expect_refused("run " + cfg() + " --out ''", {"--out", "file or folder name"});
  for (const std::string opt : {"--csv", "--png", "--vtk"})
    expect_refused("model --variety J-17 " + opt + " ''", {opt, "file or folder name"});
  expect_refused("angle " + afile() + " --debug-image ''", {"--debug-image", "file or folder name"});
}

TEST_F(CliInput, ContactsOnDeckWritesItsSummaryIntoOut) {
  const fs::path out = dir_ / "deck";
  const auto r = soydem("contacts-on-deck" + kTiny + " --particles 1 --run-time 0.05 --json --out '" + out.string() +
                        "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(runtest::read_text(out / "summary.json"), nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.output;
  EXPECT_EQ(j.value("particles", 0), 1);
  EXPECT_TRUE(j.contains("histogram"));
}

TEST_F(CliInput, PilingFrontViewTooLargeIsRefusedBeforeTheRun) {
  const auto r = soydem("piling" + kTiny + " --pixels-per-mm 1000");
  expect_refused("piling" + kTiny + " --pixels-per-mm 1000", {"--pixels-per-mm", "at most"});
  // The maximum it names is accepted (the check is the same for --export-config) and just
  // above it is not.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("at most ([0-9.]+)"))) << r.output;
  const double most = std::stod(m[1]);
  EXPECT_GT(most, 10.0);
  const std::string cfg_out = "'" + (dir_ / "p.yaml").string() + "'";
  auto ok = soydem("piling --quick --pixels-per-mm " + fmt::format("{:.3f}", most) + " --export-config " + cfg_out);
  EXPECT_EQ(ok.status, 0) << ok.output;
  expect_refused("piling --quick --pixels-per-mm " + fmt::format("{:.3f}", most + 0.002) + " --export-config " + cfg_out,
                 {"--pixels-per-mm"});
  expect_refused("piling" + kTiny + " --pixels-per-mm inf", {"--pixels-per-mm"});
}

TEST_F(CliInput, ReleasePointOffTheDeckIsRefused) {
  for (const std::string x : {"10", "-1", "0", "250mm"})
    expect_refused("contacts-on-deck" + kTiny + " --particles 1 --release-x " + x, {"--release-x", "250 mm"});
  const auto ok = soydem("contacts-on-deck" + kTiny + " --particles 1 --run-time 0.02 --release-x 100mm");
  EXPECT_EQ(ok.status, 0) << ok.output;
}

TEST_F(CliInput, SweepToleranceConflictsAndValueOrder) {
  const std::string sweep = "sweep screening --param incline" + kTiny + " --particles 2 --out '" + dir_.string() + "'";
  expect_refused(sweep + " --values 9,13deg --tolerance -1", {"--tolerance", "-1"});
  expect_refused(sweep + " --values 9,13deg --tolerance nan", {"--tolerance", "nan"});
  expect_refused(sweep + " --values 9,13deg --tolerance 0", {"--tolerance"});
  expect_refused(sweep + " --values 9,13deg --incline 9", {"--incline", "--param incline"});
  expect_refused(sweep + " --values 7,7deg", {"--values", "twice"});
  expect_refused(sweep + " --values 5,7,5deg", {"--values", "twice"});
  expect_refused(sweep + " --values 9,5,7deg", {"--values", "sorted"});
  expect_refused(sweep + " --values 5,9,7deg", {"--values", "sorted"});
  // A value without a unit takes the unit of the last value that has one, wherever it stands
  // (docs/sweeps.md): 7.8mm,7.8 is 7.8 mm twice (the second was 7.8 in the unit of the list's
  // last item, none, so metres); 8mm,7,7.5 is 8, 7, 7.5 mm, out of order (it was 8 mm, 7 m, 7.5 m).
  const std::string aperture =
      "sweep screening --param aperture" + kTiny + " --particles 2 --out '" + dir_.string() + "'";
  expect_refused(aperture + " --values 7.8mm,7.8", {"--values", "7.8 mm is given twice"});
  expect_refused(aperture + " --values 8mm,7,7.5", {"--values", "sorted", "7.5 mm after 7 mm"});
}

TEST_F(CliInput, NegativeSeedAndBadDemoDurationAreRefusedAtTheOption) {
  for (const std::string cmd : {"screening" + kTiny, "piling" + kTiny, "contacts-on-deck" + kTiny,
                                std::string("demo --quiet --particles 1 --duration 0.001"),
                                "sweep piling --param box-length --values 100,110mm" + kTiny}) {
    expect_refused(cmd + " --seed -5 --out '" + (dir_ / "o").string() + "'", {"--seed", "-5"});
    const auto r = soydem(cmd + " --seed -5 --out '" + (dir_ / "o").string() + "'");
    EXPECT_EQ(r.output.find("18446744073709551"), std::string::npos) << r.output;
  }
  expect_refused("demo --quiet --seed 99999999999999999999 --out '" + (dir_ / "o").string() + "'", {"--seed"});
  for (const std::string d : {"nan", "inf", "-1", "0"}) {
    expect_refused("demo --quiet --particles 1 --duration " + d + " --out '" + (dir_ / "o").string() + "'",
                   {"--duration", d});
    const auto r = soydem("demo --quiet --particles 1 --duration " + d + " --out '" + (dir_ / "o").string() + "'");
    EXPECT_EQ(r.output.find("scenario.yaml"), std::string::npos) << r.output;
  }
}

}  // namespace
