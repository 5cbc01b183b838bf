// Checkpoint and resume: a run interrupted (signal, or a crash after a periodic checkpoint)
// and resumed must end bit for bit where the uninterrupted run ends, with the same CSV rows
// and the same .pvd series. Corrupt and mismatched checkpoints are refused.
#include "run_test_support.hpp"
#include "soydem/runner.hpp"
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <functional>
#include <cstring>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

const double kDuration = 0.05;
const double kSettledEnough = 0.045;  // the pile's bodies touch each other by then
const std::string kOutputs = "  trajectories: 0.004\n  contacts: 0.01\n  vtk: 0.01\n";

// A 0.01 s pile run in `dir` with a checkpoint every 0.005 s (and `outputs`): what the damage
// and resume tests start from.
void run_pile_with_checkpoints(const fs::path& dir, const std::string& outputs = "") {
  Scenario sc = load_scenario_text(runtest::pile_scenario(0.01, outputs), "pile.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  o.checkpoint_every = 0.005;
  Runner r(sc, o);
  r.run();
}

struct FinalState {
  std::vector<std::int64_t> id;
  std::vector<Vec3> position, velocity;
  std::vector<Quat> orientation;
  double time = 0;
  std::int64_t steps = 0, rebuilds = 0;
};

FinalState final_state(const Simulation& sim) {
  FinalState f;
  const BodyArrays& b = sim.bodies();
  f.id = b.id;
  f.position = b.position;
  f.velocity = b.velocity;
  f.orientation = b.orientation;
  f.time = sim.time();
  f.steps = sim.step_count();
  f.rebuilds = sim.neighbour_rebuilds();
  return f;
}

void expect_bit_identical(const FinalState& a, const FinalState& b) {
  ASSERT_EQ(a.id, b.id);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.rebuilds, b.rebuilds);
  EXPECT_EQ(std::memcmp(&a.time, &b.time, sizeof a.time), 0);
  for (std::size_t i = 0; i < a.id.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(a.position[i][c], b.position[i][c]) << "body " << a.id[i] << " position " << c;
      EXPECT_EQ(a.velocity[i][c], b.velocity[i][c]) << "body " << a.id[i] << " velocity " << c;
    }
    EXPECT_EQ(a.orientation[i].coeffs(), b.orientation[i].coeffs()) << "body " << a.id[i];
  }
}

// The uninterrupted reference run.
FinalState straight_run(const fs::path& dir) {
  Scenario sc = load_scenario_text(runtest::pile_scenario(kDuration, kOutputs), "pile.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  Runner r(sc, o);
  r.run();
  return final_state(*sc.sim);
}

FinalState resume_run(const fs::path& dir) {
  Scenario sc = load_scenario_text(runtest::pile_scenario(kDuration, kOutputs), "pile.yaml");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  Runner r(sc, o);
  r.resume(dir.string());
  const RunReport rep = r.run();
  EXPECT_TRUE(rep.resumed);
  EXPECT_EQ(rep.ended_by, "duration");
  return final_state(*sc.sim);
}

void expect_same_outputs(const fs::path& a, const fs::path& b) {
  for (const char* f : {"trajectories.csv", "contacts.csv", "series.pvd", "particles_00005.vtu"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    ASSERT_TRUE(fs::exists(b / f)) << f;
    EXPECT_EQ(runtest::read_text(a / f), runtest::read_text(b / f)) << f << " differs";
  }
  EXPECT_FALSE(fs::exists(b / "trajectories.csv.partial"));
}

TEST(RunCheckpoint, SignalThenResumeIsBitIdentical) {
  const fs::path ref = runtest::temp_dir("ck_ref"), dir = runtest::temp_dir("ck_sig");
  const FinalState want = straight_run(ref);
  {
    Scenario sc = load_scenario_text(runtest::pile_scenario(kDuration, kOutputs), "pile.yaml");
    RunOptions o;
    o.out_dir = dir.string();
    o.quiet = true;
    o.handle_signals = true;
    Runner r(sc, o);
    const std::int64_t stop_step = 1013;  // mid-run, after the paddle started, not a multiple of anything
    const RunReport rep = r.run({}, [&](const Simulation& s) {
      if (s.step_count() == stop_step) std::raise(SIGINT);
    });
    EXPECT_EQ(rep.signal, SIGINT);
    EXPECT_EQ(sc.sim->step_count(), stop_step);
    EXPECT_NE(rep.ended_by.find("SIGINT"), std::string::npos) << rep.ended_by;
    EXPECT_TRUE(fs::exists(dir / "checkpoint.bin"));
    EXPECT_LT(sc.sim->time(), 0.9 * kDuration);
    EXPECT_GT(sc.sim->time(), 0.011);  // the paddle is moving
  }
  // The handler is removed after the run: SIGINT's default action is back.
  struct sigaction now {};
  sigaction(SIGINT, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_DFL);

  expect_bit_identical(want, resume_run(dir));
  expect_same_outputs(ref, dir);
}

TEST(RunCheckpoint, CrashAfterPeriodicCheckpointResumesWithoutDuplicateRows) {
  const fs::path ref = runtest::temp_dir("ck_ref2"), dir = runtest::temp_dir("ck_crash");
  const FinalState want = straight_run(ref);
  double checkpoint_time = 0;
  {
    Scenario sc = load_scenario_text(runtest::pile_scenario(kDuration, kOutputs), "pile.yaml");
    RunOptions o;
    o.out_dir = dir.string();
    o.quiet = true;
    o.checkpoint_every = 0.015;
    Runner r(sc, o);
    // A crash (here: an exception) well after the checkpoint at 0.015 s: rows and frames
    // written after it are in the files and must be dropped by the resume.
    EXPECT_THROW(r.run({}, [&](const Simulation& s) {
                   if (s.time() > 0.026) throw std::runtime_error("simulated crash");
                 }),
                 std::runtime_error);
    checkpoint_time = read_checkpoint(dir.string()).path.empty() ? -1 : 0.015;
  }
  EXPECT_GT(checkpoint_time, 0);
  EXPECT_TRUE(fs::exists(dir / "trajectories.csv.partial"));
  expect_bit_identical(want, resume_run(dir));
  expect_same_outputs(ref, dir);
}

TEST(RunCheckpoint, InProcessSaveRestoreContinuesIdentically) {
  // Engine level: restore the state into a fresh Simulation from the same config.
  Scenario a = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  a.sim->run_until(0.021);
  const std::string bytes = a.sim->save_state();
  Scenario b = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  b.sim->restore_state(bytes);
  EXPECT_EQ(b.sim->save_state(), bytes);
  a.sim->run_until(0.04);
  b.sim->run_until(0.04);
  expect_bit_identical(final_state(*a.sim), final_state(*b.sim));
  EXPECT_EQ(a.sim->particle_contacts().size(), b.sim->particle_contacts().size());
}

TEST(RunCheckpoint, ContactWhoseKeyDoesNotNameItsSpheresIsRefused) {
  // The engine keeps a contact's key alone and derives its bodies and spheres from it, so a
  // state whose key disagrees with the spheres stored beside it must not be taken.
  Scenario a = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  a.sim->run_until(kSettledEnough);
  ASSERT_FALSE(a.sim->particle_contacts().empty());
  const ParticleContact c = a.sim->particle_contacts().front();
  std::string bytes = a.sim->save_state();
  char key_bytes[sizeof c.key];
  std::memcpy(key_bytes, &c.key, sizeof c.key);
  const std::size_t at = bytes.find(std::string(key_bytes, sizeof key_bytes));
  ASSERT_NE(at, std::string::npos);
  // The record: the key, then sphere a (an int). Another sphere of the same body for a.
  int sphere_a = 0;
  std::memcpy(&sphere_a, &bytes[at + sizeof c.key], sizeof sphere_a);
  ASSERT_EQ(sphere_a, c.sphere_a);
  const BodyArrays& b = a.sim->bodies();
  const int other = c.sphere_a + 1 < b.first_sphere[c.body_a + 1] ? c.sphere_a + 1 : c.sphere_a - 1;
  std::memcpy(&bytes[at + sizeof c.key], &other, sizeof other);
  Scenario r = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  try {
    r.sim->restore_state(bytes);
    FAIL() << "a contact key that names other spheres was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("contact key"), std::string::npos) << e.what();
  }
}

TEST(RunCheckpoint, ContactListAfterRestoreIsTheSame) {
  // particle_contacts() is derived from the engine's contact state and the sphere positions:
  // after a restore it lists the same contacts with the same numbers as the original.
  Scenario a = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  a.sim->run_until(kSettledEnough);
  Scenario b = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  b.sim->restore_state(a.sim->save_state());
  const auto& ca = a.sim->particle_contacts();
  const auto& cb = b.sim->particle_contacts();
  ASSERT_EQ(ca.size(), cb.size());
  ASSERT_FALSE(ca.empty());
  for (std::size_t i = 0; i < ca.size(); ++i) {
    EXPECT_EQ(ca[i].key, cb[i].key);
    EXPECT_EQ(ca[i].sphere_a, cb[i].sphere_a);
    EXPECT_EQ(ca[i].sphere_b, cb[i].sphere_b);
    EXPECT_EQ(ca[i].body_a, cb[i].body_a);
    EXPECT_EQ(ca[i].body_b, cb[i].body_b);
    EXPECT_EQ(ca[i].force, cb[i].force);
    EXPECT_EQ(ca[i].point, cb[i].point);
    EXPECT_EQ(ca[i].overlap, cb[i].overlap);
    EXPECT_EQ(ca[i].history.tangential, cb[i].history.tangential);
    EXPECT_GT(ca[i].overlap, 0.0);
  }
}

TEST(RunCheckpoint, EllipsoidPileContinuesBitForBitAfterARestore) {
  // An ellipsoid pair that touched at the last step starts its common normal from that step's
  // (ellipsoid_ellipsoid_contact's last_normal): the state keeps each pair's normal, so that the
  // restored run solves from the same start and ends where the uninterrupted one does. The pile
  // of the other tests, its clumps made true ellipsoids.
  const double duration = 0.2, settled = 0.12;  // the eggs lie on each other by then
  std::string eggs = runtest::pile_scenario(duration);
  const std::string bean = "bean: {material: grain, spheres: [[-0.002, 0, 0, 0.004], [0.002, 0, 0, 0.0035]]}";
  ASSERT_NE(eggs.find(bean), std::string::npos);
  eggs.replace(eggs.find(bean), bean.size(), "bean: {model: ellipsoid, size: {L: 11 mm, W: 7.4 mm, T: 6 mm}, material: grain}");
  Scenario a = load_scenario_text(eggs, "eggs.yaml");
  a.sim->run_until(settled);
  ASSERT_GE(a.sim->particle_contacts().size(), 4u);  // ellipsoid pairs touching at the restore
  Scenario b = load_scenario_text(eggs, "eggs.yaml");
  const std::string bytes = a.sim->save_state();
  b.sim->restore_state(bytes);
  EXPECT_TRUE(b.sim->save_state() == bytes);  // (not EXPECT_EQ: it would print the bytes)
  a.sim->run_until(duration);
  b.sim->run_until(duration);
  expect_bit_identical(final_state(*a.sim), final_state(*b.sim));
}

TEST(RunCheckpoint, RollingSpringsOfAnEpsdStateAreNotReportedUnderARollingLawWithoutThem) {
  // An EPSD state's rolling springs restored into a simulation whose rolling law keeps none
  // (CDT): the engine reuses its contact records from two steps before and does not write that
  // field, so the report must give zero rather than the restored springs carried forward.
  std::string epsd = runtest::pile_scenario(kDuration);
  const std::string cdt_line = "rolling: cdt";
  epsd.replace(epsd.find(cdt_line), cdt_line.size(), "rolling: epsd");
  Scenario a = load_scenario_text(epsd, "pile_epsd.yaml");
  a.sim->run_until(kSettledEnough);
  std::size_t springs = 0;
  for (const ParticleContact& c : a.sim->particle_contacts()) springs += c.history.rolling.norm() > 0;
  ASSERT_GT(springs, 0u) << "the EPSD pile has no rolling spring to carry";
  Scenario b = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  b.sim->restore_state(a.sim->save_state());
  for (int s = 0; s < 4; ++s) {
    b.sim->step();
    const auto& cb = b.sim->particle_contacts();
    ASSERT_FALSE(cb.empty());
    for (const ParticleContact& c : cb) ASSERT_EQ(c.history.rolling, Vec3::Zero()) << "step " << s << ", contact " << c.key;
  }
}

TEST(RunCheckpoint, WallContactsOutOfOrderAreSortedBackOnRestore) {
  // The wall pass finds each contact's history by walking the last step's list in wall_less
  // order; a state whose wall contacts come in another order (as an older writer may have left
  // them) is put back in order on restore (put_restored_lists_in_order), and then continues
  // exactly as the original. Two wall-contact records are swapped in the saved bytes.
  const double duration = 0.2, settled = 0.15;  // the clumps on the floor by then
  Scenario a = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
  a.sim->run_until(settled);
  const std::vector<WallContactState> saved = a.sim->wall_contacts();
  ASSERT_GE(saved.size(), 3u);
  std::string bytes = a.sim->save_state();
  // A record begins with body, sphere, group, shape (int) and feature (uint32).
  auto head = [](const WallContactState& c) {
    std::string h(5 * 4, '\0');
    std::memcpy(&h[0], &c.body, 4);
    std::memcpy(&h[4], &c.sphere, 4);
    std::memcpy(&h[8], &c.group, 4);
    std::memcpy(&h[12], &c.shape, 4);
    std::memcpy(&h[16], &c.feature, 4);
    return h;
  };
  const std::size_t at0 = bytes.find(head(saved[0]));
  ASSERT_NE(at0, std::string::npos);
  const std::size_t at1 = bytes.find(head(saved[1]), at0 + 1), at2 = bytes.find(head(saved[2]), at1 + 1);
  ASSERT_NE(at2, std::string::npos);
  const std::size_t record = at1 - at0;
  ASSERT_EQ(at2 - at1, record);
  ASSERT_EQ(record, 5 * 4 + 6 * 8 + 3 * 8 + 3 * 8 + 3 * 8 + 8);  // ints, history, force, torque, point, overlap
  const std::string first = bytes.substr(at0, record);
  bytes.replace(at0, record, bytes.substr(at1, record));
  bytes.replace(at1, record, first);
  Scenario b = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
  b.sim->restore_state(bytes);
  const auto& restored = b.sim->wall_contacts();
  ASSERT_EQ(restored.size(), saved.size());
  for (std::size_t i = 0; i < saved.size(); ++i) {
    EXPECT_EQ(restored[i].body, saved[i].body) << i;
    EXPECT_EQ(restored[i].sphere, saved[i].sphere) << i;
    EXPECT_EQ(restored[i].shape, saved[i].shape) << i;
    EXPECT_EQ(restored[i].feature, saved[i].feature) << i;
    EXPECT_EQ(restored[i].history.tangential, saved[i].history.tangential) << i;
  }
  a.sim->run_until(duration);
  b.sim->run_until(duration);
  expect_bit_identical(final_state(*a.sim), final_state(*b.sim));
}

TEST(RunCheckpoint, WallCandidatesOutOfOrderAreSortedBackOnRestore) {
  // The wall pass walks its candidates in the order of the contacts they give, and on two
  // threads splits them by body; a state whose candidates come in another order is put back in
  // that order on restore and continues exactly as the original. The saved candidates (and
  // their gaps) are reversed in the bytes: the array follows the starts of the wall contacts'
  // (body, group) runs, which the test finds from wall_contacts().
  const double duration = 0.2, settled = 0.15;  // the clumps on the floor by then
  Scenario a = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
  a.sim->run_until(settled);
  const std::vector<WallContactState>& wc = a.sim->wall_contacts();
  ASSERT_GE(wc.size(), 3u);
  std::vector<int> runs;
  for (std::size_t c = 0; c < wc.size(); ++c)
    if (c == 0 || wc[c].body != wc[c - 1].body || wc[c].group != wc[c - 1].group) runs.push_back(static_cast<int>(c));
  runs.push_back(static_cast<int>(wc.size()));
  ASSERT_GE(runs.size(), 3u);
  std::string bytes = a.sim->save_state();
  std::string runs_bytes(8 + 4 * runs.size(), '\0');
  const std::uint64_t n_runs = runs.size();
  std::memcpy(&runs_bytes[0], &n_runs, 8);
  std::memcpy(&runs_bytes[8], runs.data(), 4 * runs.size());
  const std::size_t at = bytes.find(runs_bytes);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes.find(runs_bytes, at + 1), std::string::npos);
  const std::size_t cand_at = at + runs_bytes.size();
  std::uint64_t n_cand = 0, n_gap = 0;
  std::memcpy(&n_cand, &bytes[cand_at], 8);
  ASSERT_GE(n_cand, wc.size() / 4);  // at least a candidate per sphere on a wall
  const std::size_t gap_at = cand_at + 8 + 12 * n_cand;
  std::memcpy(&n_gap, &bytes[gap_at], 8);
  ASSERT_EQ(n_gap, n_cand);
  auto reverse_records = [&](std::size_t first, std::size_t size) {
    for (std::size_t i = 0, j = n_cand - 1; i < j; ++i, --j)
      std::swap_ranges(bytes.begin() + static_cast<std::ptrdiff_t>(first + i * size),
                       bytes.begin() + static_cast<std::ptrdiff_t>(first + (i + 1) * size),
                       bytes.begin() + static_cast<std::ptrdiff_t>(first + j * size));
  };
  reverse_records(cand_at + 8, 12);
  reverse_records(gap_at + 8, 8);
  Scenario b = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
  b.sim->restore_state(bytes);
  EXPECT_EQ(b.sim->save_state(), a.sim->save_state());  // the candidates back in their order
  a.sim->run_until(duration);
  b.sim->run_until(duration);
  expect_bit_identical(final_state(*a.sim), final_state(*b.sim));
}

TEST(RunCheckpoint, ParticleCandidatesOutOfGapOrderAreSortedBackOnRestore) {
  // The force pass reads a body pair's candidates nearest first and stops at the first one
  // farther than the bodies have moved; a state whose candidates come in another order inside
  // a pair (key order, as an older writer left them) is put back in gap order on restore and
  // continues exactly as the original. Each pair's candidates are reversed in the saved bytes:
  // the five arrays (key, sphere a, sphere b, warm starts, gap) are found by their counts.
  const double duration = 0.2, settled = 0.15;  // the clumps on the floor, in a heap, by then
  Scenario a = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
  a.sim->run_until(settled);
  const std::uint64_t n = a.sim->candidate_pair_count();
  ASSERT_GT(n, 20u);
  std::string bytes = a.sim->save_state();
  auto count_at = [&](std::size_t at) {
    std::uint64_t v = ~std::uint64_t{0};
    if (at + 8 <= bytes.size()) std::memcpy(&v, &bytes[at], 8);
    return v;
  };
  std::size_t key_at = std::string::npos;
  for (std::size_t at = 0; at + 8 <= bytes.size(); ++at) {
    const std::size_t a_at = at + 8 + 8 * n, b_at = a_at + 8 + 4 * n, warm_at = b_at + 8 + 4 * n;
    if (count_at(at) == n && count_at(a_at) == n && count_at(b_at) == n && count_at(warm_at) == 0 &&
        count_at(warm_at + 8) == n) {
      ASSERT_EQ(key_at, std::string::npos) << "two places look like the candidate arrays";
      key_at = at;
    }
  }
  ASSERT_NE(key_at, std::string::npos) << "no candidate arrays (of clumps: no warm starts) in the saved state";
  const std::size_t a_at = key_at + 8 + 8 * n, b_at = a_at + 8 + 4 * n, gap_at = b_at + 8 + 4 * n + 8;
  std::vector<std::uint64_t> key(n);
  std::vector<double> gap(n);
  std::memcpy(key.data(), &bytes[key_at + 8], 8 * n);
  std::memcpy(gap.data(), &bytes[gap_at + 8], 8 * n);
  auto swap_records = [&](std::size_t first, std::size_t size, std::size_t i, std::size_t j) {
    std::swap_ranges(bytes.begin() + static_cast<std::ptrdiff_t>(first + i * size),
                     bytes.begin() + static_cast<std::ptrdiff_t>(first + (i + 1) * size),
                     bytes.begin() + static_cast<std::ptrdiff_t>(first + j * size));
  };
  std::size_t reversed = 0;
  for (std::size_t c0 = 0, c1 = 0; c0 < n; c0 = c1) {
    for (c1 = c0 + 1; c1 < n && (key[c1] >> 16) == (key[c0] >> 16); ++c1) ASSERT_LE(gap[c1 - 1], gap[c1]);
    for (std::size_t i = c0, j = c1 - 1; i < j; ++i, --j) {
      reversed += gap[i] != gap[j];
      swap_records(key_at + 8, 8, i, j);
      swap_records(a_at + 8, 4, i, j);
      swap_records(b_at + 8, 4, i, j);
      swap_records(gap_at + 8, 8, i, j);
    }
  }
  ASSERT_GE(reversed, 5u);  // the order changed for several pairs
  Scenario b = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
  b.sim->restore_state(bytes);
  EXPECT_TRUE(b.sim->save_state() == a.sim->save_state()) << "the candidates are not back in gap order";
  a.sim->run_until(duration);
  b.sim->run_until(duration);
  expect_bit_identical(final_state(*a.sim), final_state(*b.sim));
}

TEST(RunCheckpoint, SaveStateIntoAReusedBufferGivesTheSameBytesInPlace) {
  // What the runner does at every passed blow-up check: the buffer of the last good state is
  // overwritten, not reallocated, and holds exactly what save_state() returns.
  Scenario a = load_scenario_text(runtest::pile_scenario(kDuration), "pile.yaml");
  a.sim->run_until(0.021);
  const std::string bytes = a.sim->save_state();
  std::string buf(2 * bytes.size(), 'x');
  const char* storage = buf.data();
  a.sim->save_state(buf);
  EXPECT_EQ(buf, bytes);
  EXPECT_EQ(buf.data(), storage);
  // Arrays written in one piece keep the field-by-field layout: a body's x, y, z in a row.
  const Vec3& x = a.sim->bodies().position[3];
  const double xyz[3] = {x.x(), x.y(), x.z()};
  EXPECT_NE(bytes.find(std::string_view(reinterpret_cast<const char*>(xyz), sizeof xyz)), std::string::npos);
  // A smaller state into the same buffer: no stale bytes at the end.
  Scenario small = load_scenario_text(runtest::pile_scenario(kDuration, "", 2), "pile.yaml");
  small.sim->prepare();
  small.sim->save_state(buf);
  EXPECT_EQ(buf, small.sim->save_state());
  EXPECT_LT(buf.size(), bytes.size());
}

class CheckpointDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = runtest::temp_dir("ck_damage");
    run_pile_with_checkpoints(dir_);
    good_ = runtest::read_text(dir_ / "checkpoint.bin");
    ASSERT_GT(good_.size(), 1000u);
  }
  std::string resume_error(const std::string& bytes, double duration = 0.01) {
    runtest::write_text(dir_ / "checkpoint.bin", bytes);
    Scenario sc = load_scenario_text(runtest::pile_scenario(duration), "pile.yaml");
    RunOptions o;
    o.out_dir = dir_.string();
    o.quiet = true;
    Runner r(sc, o);
    try {
      r.resume(dir_.string());
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
  std::string good_;
};

TEST_F(CheckpointDamage, IntactCheckpointIsAccepted) { EXPECT_EQ(resume_error(good_), ""); }

TEST_F(CheckpointDamage, FlippedByteIsRefused) {
  for (std::size_t at : {std::size_t{3}, std::size_t{20}, good_.size() / 2, good_.size() - 3}) {
    std::string bad = good_;
    bad[at] ^= 0x10;
    const std::string msg = resume_error(bad);
    EXPECT_NE(msg.find((dir_ / "checkpoint.bin").string()), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("corrupt") != std::string::npos || msg.find("not a soydem checkpoint") != std::string::npos ||
                msg.find("truncated") != std::string::npos)
        << "byte " << at << ": " << msg;
  }
}

TEST_F(CheckpointDamage, TruncatedIsRefused) {
  for (std::size_t keep : {good_.size() - 1, good_.size() / 3, std::size_t{10}, std::size_t{0}}) {
    const std::string msg = resume_error(good_.substr(0, keep));
    EXPECT_NE(msg.find((dir_ / "checkpoint.bin").string()), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("truncated") != std::string::npos || msg.find("not a soydem checkpoint") != std::string::npos)
        << keep << ": " << msg;
  }
}

TEST_F(CheckpointDamage, DifferentConfigIsRefused) {
  const std::string msg = resume_error(good_, 0.02);
  EXPECT_NE(msg.find("different config"), std::string::npos) << msg;
  EXPECT_NE(msg.find((dir_ / "checkpoint.bin").string()), std::string::npos) << msg;
}

// A checkpoint of another soydem version: its stored config lacks a key this version adds with its
// default (here a wall's surface_velocity, as before conveyor belts), so the same config hashes
// differently. It was refused as "a different config", telling a user who had resumed with the
// stored config alone to do so; now it says which version problem it is, and the first line
// that differs. Written here by a Runner whose resolved config has the key taken out.
TEST(RunCheckpoint, OneFromAnotherVersionIsRefusedAsSuch) {
  const fs::path dir = runtest::temp_dir("ck_version");
  Scenario old_version = load_scenario_text(runtest::pile_scenario(0.01), "pile.yaml");
  old_version.resolved["walls"][0].erase("surface_velocity");
  RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  Runner writer(old_version, o);
  old_version.sim->prepare();
  writer.write_checkpoint();
  for (bool stored_alone : {true, false}) {
    const CheckpointFile f = read_checkpoint(dir.string());
    Scenario now = stored_alone ? load_scenario_text(f.config_text, f.path + " (stored config)")
                                : load_scenario_text(runtest::pile_scenario(0.01), "pile.yaml");
    Runner r(now, o);
    try {
      r.resume(dir.string());
      ADD_FAILURE() << "resumed a checkpoint of another version";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("was written by another version of soydem"), std::string::npos) << msg;
      EXPECT_NE(msg.find("this version reads '    \"surface_velocity\": [0, 0, 0]'"), std::string::npos) << msg;
      EXPECT_EQ(msg.find("different config"), std::string::npos) << msg;
    }
  }
}

TEST_F(CheckpointDamage, MissingCheckpointIsNamed) {
  fs::remove(dir_ / "checkpoint.bin");
  Scenario sc = load_scenario_text(runtest::pile_scenario(0.01), "pile.yaml");
  Runner r(sc, RunOptions{dir_.string(), true});
  try {
    r.resume(dir_.string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint.bin"), std::string::npos) << e.what();
  }
}

// The checkpoint reader opened its file its own way: a missing file said "cannot open the file"
// without the reason, and a directory in its place said "not a soydem checkpoint" (read as
// empty). It now reads through io::read_whole_file, as the scenario, STL and sphere-table readers
// do, and says it the same way.
TEST_F(CheckpointDamage, ACheckpointThatIsNoFileIsNamedWithTheReason) {
  const std::string ck = (dir_ / "checkpoint.bin").string();
  fs::remove(ck);
  auto error_of = [](const std::string& path) {
    try {
      read_checkpoint(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string m = error_of(ck);
  EXPECT_NE(m.find("checkpoint '" + ck + "': cannot open it: No such file or directory"), std::string::npos) << m;
  // Named by its folder (as soydem run --resume DIR does): the file in it, and a hint.
  m = error_of(dir_.string());
  EXPECT_NE(m.find("checkpoint '" + ck + "': cannot open it: No such file or directory (no checkpoint was written in '" +
                   dir_.string() + "'?)"),
            std::string::npos)
      << m;
  // A directory where the run's folder should hold the file.
  fs::create_directory(ck);
  m = error_of(dir_.string());
  EXPECT_NE(m.find("checkpoint '" + ck + "': is a directory"), std::string::npos) << m;
  fs::remove(ck);
}

// A device would be read for ever (/dev/zero: until memory runs out); refused before reading.
TEST(RunCheckpointFiles, ADeviceIsRefusedBeforeItIsRead) {
  try {
    read_checkpoint("/dev/zero");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint '/dev/zero': is a device, not a regular file"), std::string::npos)
        << e.what();
  }
}

// The CSV series a resume continues: a missing one, a directory or a pipe in its place said
// "is missing or shorter than the checkpoint records", whatever the reason. They are now named
// the way io::read_whole_file names the scenario's files, and a short file with its size.
class ResumeCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    run_ = runtest::temp_dir("ck_csv_run");
    run_pile_with_checkpoints(run_, "  trajectories: 0.004\n");
    ASSERT_TRUE(fs::exists(run_ / "checkpoint.bin"));
    ASSERT_TRUE(fs::exists(run_ / "trajectories.csv"));
  }
  // A copy of the finished run with trajectories.csv changed by `change`: what resuming it says.
  std::string resume_error(const std::string& name, const std::function<void(const fs::path&)>& change) {
    const fs::path dir = last_dir_ = runtest::temp_dir("ck_csv_" + name);
    fs::remove_all(dir);
    fs::copy(run_, dir, fs::copy_options::recursive);
    change(dir / "trajectories.csv");
    Scenario sc = load_scenario_text(runtest::pile_scenario(0.01, "  trajectories: 0.004\n"), "pile.yaml");
    Runner r(sc, RunOptions{dir.string(), true});
    try {
      r.resume(dir.string());
      r.run();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path run_, last_dir_;
};

TEST_F(ResumeCsv, AnIntactFileIsContinued) {
  EXPECT_EQ(resume_error("intact", [](const fs::path&) {}), "");
}

TEST_F(ResumeCsv, AFileThatIsNoneOrShortIsNamedWithTheReason) {
  // The message of the last resume_error: the file named and the problem.
  auto expect_said = [&](const std::string& m, const std::string& problem) {
    const std::string want = "cannot resume: CSV file '" + (last_dir_ / "trajectories.csv").string() + "': " + problem;
    EXPECT_NE(m.find(want), std::string::npos) << m << "\n  wanted: " << want;
  };
  expect_said(resume_error("missing", [](const fs::path& p) { fs::remove(p); }),
              "cannot open it: No such file or directory");
  expect_said(resume_error("directory",
                           [](const fs::path& p) {
                             fs::remove(p);
                             fs::create_directory(p);
                           }),
              "is a directory");
  expect_said(resume_error("pipe",
                           [](const fs::path& p) {
                             fs::remove(p);
                             ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0) << std::strerror(errno);
                           }),
              "is a pipe or socket, not a regular file");
  const std::size_t full = runtest::read_text(run_ / "trajectories.csv").size();
  expect_said(resume_error("short", [](const fs::path& p) { fs::resize_file(p, 10); }),
              fmt::format("10 bytes, shorter than the {} bytes the checkpoint records", full));
  expect_said(resume_error("header",
                           [](const fs::path& p) {
                             std::string t = runtest::read_text(p);
                             t[0] = 'T';
                             runtest::write_text(p, t);
                           }),
              "does not start with the expected header");
}

// One particle of the template `particle` (a YAML map) 4 mm above the floor mesh floor.stl,
// for `duration` seconds; `tail` is added at the end (outputs).
std::string one_particle_on_stl_floor(const std::string& particle, double duration, const std::string& tail = "") {
  return fmt::format(R"(simulation:
  duration: {}
  gravity: [0, 0, -9.81]
materials:
  grain: {{density: 1100, youngs_modulus: 1.0e7, poisson_ratio: 0.3}}
interactions:
  - {{materials: [grain, grain], restitution: 0.3, friction: 0.5}}
templates:
  p: {}
walls:
  - {{name: floor, type: stl, file: floor.stl, material: grain}}
particles:
  - {{template: p, position: [0, 0, 0.004]}}
)",
                     duration, particle) +
         tail;
}

// A wall mesh changed after the checkpoint was written: the state belongs to the old mesh. It
// went unnoticed (the config stores only the path); checkpoints now store each input file's hash.
class CheckpointInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = runtest::temp_dir("ck_inputs");
    write_floor(0.0);
    runtest::write_text(dir_ / "ball.yaml",
                        one_particle_on_stl_floor("{material: grain, sphere: {radius: 3 mm}}", 0.004,
                                                  "outputs:\n  directory: " + (dir_ / "out").string() +
                                                      "\n  checkpoint: 0.002\n"));
    Scenario sc = load_scenario_file((dir_ / "ball.yaml").string());
    ASSERT_EQ(sc.input_files.size(), 1u);
    EXPECT_EQ(sc.input_files[0].key, "walls.0.file");
    Runner r(sc, RunOptions{(dir_ / "out").string(), true});
    r.run();
    ASSERT_TRUE(fs::exists(dir_ / "out" / "checkpoint.bin"));
  }
  // A square floor of two triangles at height z.
  void write_floor(double z) {
    SurfaceMesh m;
    m.vertices = {Vec3(-0.05, -0.05, z), Vec3(0.05, -0.05, z), Vec3(0.05, 0.05, z), Vec3(-0.05, 0.05, z)};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    write_stl((dir_ / "floor.stl").string(), m, StlFormat::Binary);
  }
  std::string resume_error() {
    Scenario sc = load_scenario_file((dir_ / "ball.yaml").string());
    Runner r(sc, RunOptions{(dir_ / "out").string(), true});
    try {
      r.resume((dir_ / "out").string());
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(CheckpointInputs, UnchangedMeshResumes) {
  EXPECT_EQ(resume_error(), "");
  const CheckpointFile f = read_checkpoint((dir_ / "out").string());
  ASSERT_EQ(f.input_files.size(), 1u);
  EXPECT_EQ(f.input_files[0].path, fs::absolute(dir_ / "floor.stl").lexically_normal().string());
}

TEST_F(CheckpointInputs, MeshChangedSinceTheCheckpointIsRefused) {
  write_floor(-0.001);
  const std::string m = resume_error();
  EXPECT_NE(m.find("checkpoint '" + (dir_ / "out" / "checkpoint.bin").string() + "'"), std::string::npos) << m;
  EXPECT_NE(m.find("floor.stl' ('walls.0.file' of its config) has changed since the checkpoint was written"),
            std::string::npos)
      << m;
}

// A checkpoint of format 1 (four strings, no input files) is still resumed, without the check.
TEST_F(CheckpointInputs, FormatOneCheckpointIsStillRead) {
  const std::string v2 = runtest::read_text(dir_ / "out" / "checkpoint.bin");
  std::uint32_t version = 0;
  std::memcpy(&version, v2.data() + 8, 4);
  ASSERT_EQ(version, 2u);
  // Header: magic, version, config hash, payload length; then length-prefixed strings; checksum.
  std::size_t pos = 28;
  std::string payload;
  for (int k = 0; k < 4; ++k) {  // keep the first four strings
    std::uint64_t n = 0;
    std::memcpy(&n, v2.data() + pos, 8);
    payload += v2.substr(pos, 8 + n);
    pos += 8 + n;
  }
  std::string v1 = v2.substr(0, 28) + payload;
  const std::uint32_t one = 1;
  const std::uint64_t length = payload.size();
  std::memcpy(v1.data() + 8, &one, 4);
  std::memcpy(v1.data() + 20, &length, 8);
  const std::uint64_t sum = content_hash(v1);
  v1.append(reinterpret_cast<const char*>(&sum), 8);
  runtest::write_text(dir_ / "out" / "checkpoint.bin", v1);
  EXPECT_TRUE(read_checkpoint((dir_ / "out").string()).input_files.empty());
  write_floor(-0.001);  // not noticed: format 1 has no hashes
  EXPECT_EQ(resume_error(), "");
}

// `soydem run --resume DIR` loads the config stored in the checkpoint: its errors quoted lines of
// that stored text as if they were lines of the scenario file. They name the checkpoint now.
TEST_F(CheckpointInputs, StoredConfigErrorsNameTheCheckpoint) {
  fs::remove(dir_ / "floor.stl");
  const auto r = runtest::run_command(
      std::string("'") + SOYDEM_BINARY + "' run --resume '" + (dir_ / "out").string() + "' --quiet", dir_ / "log.txt");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("error: " + (dir_ / "out" / "checkpoint.bin").string() + " (stored config):"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("'walls.0.file'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the checkpoint holds the resolved config of '" + (dir_ / "ball.yaml").string() +
                          "' as the run began; line numbers count in that stored text"),
            std::string::npos)
      << r.output;
}

}  // namespace

namespace {

// A floor of two triangles (ASCII STL) and a two-sphere seed (sphere table in mm), as bytes.
const std::string kFloorStl = R"(solid floor
facet normal 0 0 1
 outer loop
  vertex -0.05 -0.05 0
  vertex 0.05 -0.05 0
  vertex 0.05 0.05 0
 endloop
endfacet
facet normal 0 0 1
 outer loop
  vertex -0.05 -0.05 0
  vertex 0.05 0.05 0
  vertex -0.05 0.05 0
 endloop
endfacet
endsolid floor
)";
const std::string kSeedCsv = "x,y,z,r\n-1,0,0,2\n1,0,0,1.8\n";

std::string seed_on_floor_yaml(const std::string& spheres_csv) {
  return one_particle_on_stl_floor("{material: grain, spheres_csv: '" + spheres_csv + "', unit: mm}", 0.002);
}

}  // namespace

// Checkpoints store each input file's hash, and a resume compares it with the file's hash now:
// the hash must stay the FNV-1a of the file's bytes as read (the numbers below are those a
// checkpoint written by earlier versions holds for these two files), or every checkpoint
// written before would be refused as "changed since".
TEST(RunCheckpointInputs, TheHashesAreThoseOfTheFilesBytes) {
  const fs::path dir = runtest::temp_dir("ck_input_hashes");
  runtest::write_text(dir / "floor.stl", kFloorStl);
  runtest::write_text(dir / "seed.csv", kSeedCsv);
  runtest::write_text(dir / "seed.yaml", seed_on_floor_yaml("seed.csv"));
  const Scenario sc = load_scenario_file((dir / "seed.yaml").string());
  ASSERT_EQ(sc.input_files.size(), 2u);
  EXPECT_EQ(sc.input_files[0].key, "templates.p.spheres_csv");
  EXPECT_EQ(sc.input_files[0].hash, content_hash(kSeedCsv));
  EXPECT_EQ(sc.input_files[0].hash, 0x05abcf4931e47230ull);
  EXPECT_EQ(sc.input_files[1].key, "walls.0.file");
  EXPECT_EQ(sc.input_files[1].hash, content_hash(kFloorStl));
  EXPECT_EQ(sc.input_files[1].hash, 0xb7e576f403bcf61eull);
  fs::remove_all(dir);
}

// A sphere table may come through a pipe (a named pipe, `<(...)`): it was read once to build the
// template and opened again to hash it, which waited for a second writer that never came (here
// one comes after 3 s with nothing: the hash was then that of no bytes). Read once, it is parsed
// and hashed from the same bytes.
TEST(RunCheckpointInputs, ASphereTableFromAPipeIsReadOnce) {
  const fs::path dir = runtest::temp_dir("ck_input_pipe");
  runtest::write_text(dir / "floor.stl", kFloorStl);
  const fs::path fifo = dir / "seed.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  runtest::write_text(dir / "seed.yaml", seed_on_floor_yaml("seed.fifo"));
  std::atomic<bool> loaded{false};
  std::thread writer([&] {
    // Nothing here blocks: an open for writing without a reader fails (ENXIO) and is tried again.
    const auto t0 = std::chrono::steady_clock::now();
    auto waited = [&] { return std::chrono::steady_clock::now() - t0; };
    int fd = -1;
    while (fd < 0 && waited() < std::chrono::seconds(20)) {
      fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd < 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (fd < 0) return;
    EXPECT_EQ(::write(fd, kSeedCsv.data(), kSeedCsv.size()), static_cast<ssize_t>(kSeedCsv.size()));
    ::close(fd);
    // A reader that opens the pipe again gets an empty writer after 3 s rather than waiting forever.
    const auto written = waited();
    while (!loaded && waited() - written < std::chrono::seconds(3))
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    while (!loaded && waited() < std::chrono::seconds(30)) {
      const int again = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (again >= 0) ::close(again);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  std::string error;
  std::uint64_t hash = 0;
  std::size_t spheres = 0;
  try {
    const Scenario sc = load_scenario_file((dir / "seed.yaml").string());
    spheres = sc.sim->spheres().size();
    if (!sc.input_files.empty()) hash = sc.input_files[0].hash;
  } catch (const Error& e) {
    error = e.what();
  }
  loaded = true;
  writer.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(spheres, 2u);
  EXPECT_EQ(hash, content_hash(kSeedCsv));
  fs::remove_all(dir);
}
