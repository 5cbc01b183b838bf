// Dense-pile benchmark: N J-17 Yan-13B clumps (or single spheres of r = 3.3 mm) settled in a
// closed 220 x 48 x 200 mm box, Hertz-Mindlin with history + constant directional torque
// rolling friction, dt = 2e-6 s, J-17 soybean material for particles and walls (the LIGGGHTS
// anchor scenario). The settled state is computed once and cached; the timed part has no output.
// Prints particle-steps/s and sphere-steps/s for each thread count. --scaling times 1000, 4000
// and 16 000 clumps (a quarter-length box, the reference box, four reference beds side by side).
// See bench/README.md.
#include "soydem/factory.hpp"
#include "soydem/runner.hpp"
#include "soydem/shapes.hpp"
#include "soydem/shapes_wall.hpp"
#include "soydem/simulation.hpp"

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <omp.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

using namespace soydem;

namespace {

// The neighbour skin the beds are settled with, and the timed steps' default.
constexpr double kSettleSkinMm = 0.5;

struct Options {
  int clumps = 4000;
  std::string model = "yan-13";
  std::string law = "hertz";
  std::string settle_law;     // the law the cached bed was settled with (empty: --law)
  int steps = 2000;
  int warmup = 200;
  std::vector<int> threads{1, 2};
  double settle_time = 0.2;   // after the last insertion
  double settle_dt = 2e-6;
  std::string cache = "bench/cache";
  std::string state;          // explicit settled-state file (instead of the cache)
  double length = 1;          // box length along x in units of the reference 220 mm
  int tile = 1;               // the bed is `tile` copies of the settled clumps/tile bed along x
  double resettle_time = 0.02;  // after tiling
  int settle_threads = 1;
  bool scaling = false;
  int repeat = 3;
  bool prepare_only = false;
  bool json = false;
  double skin_mm = kSettleSkinMm;  // neighbour skin of the timed runs (settling: always kSettleSkinMm)

  double box_half_x() const { return 0.110 * length * tile; }
  const std::string& bed_law() const { return settle_law.empty() ? law : settle_law; }
};

struct State {
  std::vector<Vec3> x, v, w;
  std::vector<Quat> q;
};

std::unique_ptr<Simulation> make_sim(const Options& o, double dt, int threads, const std::string& law,
                                     double skin_mm = kSettleSkinMm) {
  SimulationSettings s;
  s.contact.normal = parse_normal_law(law, "--law");
  s.contact.rolling = RollingLaw::ConstantTorque;
  s.time_step = dt;
  s.threads = threads;
  s.skin = 1e-3 * skin_mm;
  auto sim = std::make_unique<Simulation>(s);
  const VarietyPreset& j17 = find_variety("J-17");
  // The anchor uses the soybean material and the soybean-soybean coefficients for walls too.
  const int soy = sim->materials().add(j17.soybean);
  sim->materials().set_pair(soy, soy, j17.soybean_soybean);
  BodyTemplate t = o.model == "sphere" ? make_sphere_template("sphere", 3.3e-3, j17.soybean.density, soy)
                                       : make_body_template(build_model(o.model, j17.size, "J-17"),
                                                            j17.soybean.density, soy);
  sim->add_template(t);
  WallGroup box;
  box.name = "box";
  box.material = soy;
  const double hx = o.box_half_x();
  box.shapes.push_back(std::make_shared<BoxShape>(Vec3(-hx, -0.024, 0.0), Vec3(hx, 0.024, 0.200)));
  sim->add_wall_group(box);
  return sim;
}

std::string cache_file(const Options& o) {
  std::string variant;
  if (o.length != 1) variant += fmt::format("_L{:g}", o.length);
  if (o.tile != 1) variant += fmt::format("_tile{}", o.tile);
  return fmt::format("{}/pile_{}_{}_{}{}.bin", o.cache, o.model, o.bed_law(), o.clumps, variant);
}

void save(const State& s, const std::string& path) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream f(path + ".tmp", std::ios::binary);
  const std::uint64_t n = s.x.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof n);
  for (std::size_t i = 0; i < n; ++i) {
    f.write(reinterpret_cast<const char*>(s.x[i].data()), 24);
    f.write(reinterpret_cast<const char*>(s.v[i].data()), 24);
    f.write(reinterpret_cast<const char*>(s.w[i].data()), 24);
    f.write(reinterpret_cast<const char*>(s.q[i].coeffs().data()), 32);
  }
  f.close();
  std::filesystem::rename(path + ".tmp", path);
}

bool load(State& s, const std::string& path, int n_expected) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  std::uint64_t n = 0;
  f.read(reinterpret_cast<char*>(&n), sizeof n);
  if (static_cast<int>(n) != n_expected) return false;
  s.x.resize(n);
  s.v.resize(n);
  s.w.resize(n);
  s.q.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    f.read(reinterpret_cast<char*>(s.x[i].data()), 24);
    f.read(reinterpret_cast<char*>(s.v[i].data()), 24);
    f.read(reinterpret_cast<char*>(s.w[i].data()), 24);
    f.read(reinterpret_cast<char*>(s.q[i].coeffs().data()), 32);
  }
  return static_cast<bool>(f);
}

State capture(const Simulation& sim) {
  State s;
  for (std::int64_t id = 0; id < static_cast<std::int64_t>(sim.bodies().size()); ++id) {
    const std::size_t i = sim.slot_of(id);
    s.x.push_back(sim.bodies().position[i]);
    s.v.push_back(sim.bodies().velocity[i]);
    s.w.push_back(sim.angular_velocity(i));
    s.q.push_back(sim.bodies().orientation[i]);
  }
  return s;
}

// The reference protocol: clumps are inserted at random positions and orientations (no
// overlap) with v0 = -1 m/s in chunks of up to 1000 every 5000 steps, into the free part of
// the box above the particles already in, then the bed settles for 100 000 steps, all at the
// timed step (2e-6 s): 0.26 s of simulated time in all. In a box of `length` times the
// reference length the chunks are `length` times 1000 (the same rate per floor area).
State settle(const Options& o) {
  auto sim = make_sim(o, o.settle_dt, o.settle_threads, o.bed_law());
  const double hx = o.box_half_x();
  const int chunk_max = std::max(1, static_cast<int>(std::lround(1000 * o.length)));
  const double r_bound = sim->templates()[0].bounding_radius;
  const double chunk_time = 5000 * o.settle_dt;
  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](const char* phase) {
    fmt::print(stderr, "{}: t = {:.3f} s, {} particles, KE = {:.3e} J, {} contacts, {:.0f} s wall\n", phase,
               sim->time(), sim->bodies().size(), sim->kinetic_energy(), sim->touching_contact_count(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  };
  std::uint64_t chunk = 0;
  while (static_cast<int>(sim->bodies().size()) < o.clumps) {
    double z_top = 0;
    for (const auto& x : sim->bodies().position) z_top = std::max(z_top, x.z());
    const double z0 = sim->bodies().size() == 0 ? 0.0 : z_top + 2 * r_bound;
    const int n = std::min(chunk_max, o.clumps - static_cast<int>(sim->bodies().size()));
    // A chunk needs room: random placement of the bounding spheres jams near 30 % of the space
    // next to walls, so wait until a fifth is enough.
    const double need = n * (4.0 / 3.0 * kPi * std::pow(r_bound, 3)) / 0.2 / (2 * hx * 0.048);
    if (0.200 - z0 >= need) {
      PlacementRequest req;
      req.radii.assign(n, r_bound);
      req.region.extend(Vec3(-hx, -0.024, z0));
      req.region.extend(Vec3(hx, 0.024, 0.200));
      req.seed = 42 + chunk++;
      req.what = "benchmark insertion";
      for (const Placement& p : place_particles(req)) sim->add_body(0, p.position, p.orientation, Vec3(0, 0, -1));
    }
    sim->run_until(sim->time() + chunk_time);
    report("inserting");
    if (sim->time() > 1.0) throw Error("benchmark insertion: the clumps do not fit the box");
  }
  const double t_end = sim->time() + o.settle_time;
  while (sim->time() < t_end - 0.5 * o.settle_dt) {
    sim->run_until(std::min(t_end, sim->time() + 0.02));
    report("settling");
  }
  return capture(*sim);
}

// Copies `tile` copies of the settled clumps/tile bed (cached, or settled first) side by side along
// x into a box `tile` times as long, and lets the joined bed settle again for resettle_time (the
// faces that were against the inner walls now lean on each other).
State get_state(const Options& o);
bool g_settled_here = false;  // a state was settled or tiled in this process: its peak memory hides the timed runs'

State tile_bed(const Options& o) {
  if (o.clumps % o.tile != 0)
    throw Error(fmt::format("--tile {}: {} particles are not a whole number of copies", o.tile, o.clumps));
  Options b = o;
  b.tile = 1;
  b.clumps = o.clumps / o.tile;
  b.state.clear();
  const State base = get_state(b);
  auto sim = make_sim(o, o.settle_dt, o.settle_threads, o.bed_law());
  const double len = 2 * b.box_half_x();
  for (int k = 0; k < o.tile; ++k) {
    const Vec3 shift((k - 0.5 * (o.tile - 1)) * len, 0, 0);
    for (std::size_t i = 0; i < base.x.size(); ++i)
      sim->add_body(0, base.x[i] + shift, base.q[i], base.v[i], base.w[i]);
  }
  sim->prepare();
  const auto t0 = std::chrono::steady_clock::now();
  const double t_end = o.resettle_time;
  while (sim->time() < t_end - 0.5 * o.settle_dt) {
    sim->run_until(std::min(t_end, sim->time() + 0.005));
    fmt::print(stderr, "re-settling {} tiles: t = {:.3f} s, KE = {:.3e} J, {} contacts, {:.0f} s wall\n", o.tile,
               sim->time(), sim->kinetic_energy(), sim->touching_contact_count(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return capture(*sim);
}

State get_state(const Options& o) {
  State st;
  if (!o.state.empty()) {
    if (!load(st, o.state, o.clumps))
      throw Error(fmt::format("--state {}: missing, unreadable or not {} particles", o.state, o.clumps));
  } else {
    const std::string cf = cache_file(o);
    if (!load(st, cf, o.clumps)) {
      fmt::print(stderr, "no cached settled state {}: {} (once)\n", cf, o.tile > 1 ? "tiling" : "settling");
      st = o.tile > 1 ? tile_bed(o) : settle(o);
      save(st, cf);
      g_settled_here = true;
    }
  }
  const double hx = o.box_half_x();
  for (const Vec3& x : st.x)
    if (!(std::abs(x.x()) < hx && std::abs(x.y()) < 0.024 && x.z() > 0 && x.z() < 0.200))
      throw Error(fmt::format("settled state: a particle at ({:g}, {:g}, {:g}) m is outside the {:g} mm long box "
                              "(wrong --length or --tile for this state?)",
                              x.x(), x.y(), x.z(), 2e3 * hx));
  return st;
}

struct Timing {
  int threads;
  double seconds, steps_per_s, particle_steps_per_s, sphere_steps_per_s;
  std::size_t contacts, candidates, wall_contacts;
  std::int64_t rebuilds;
  double z_max_mm, kinetic_energy;
  double cpu_user_s, cpu_sys_s, load_before, load_after;
};

// Peak resident memory of this process so far [bytes] (Linux: VmHWM).
double peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) * 1024.0;
  return 0;
}

double load_average() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}

// CPU seconds of this process (all threads), user and system.
std::pair<double, double> cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return {ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec, ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec};
}

Timing time_run(const Options& o, const State& st, int threads) {
  auto sim = make_sim(o, 2e-6, threads, o.law, o.skin_mm);
  for (std::size_t i = 0; i < st.x.size(); ++i) sim->add_body(0, st.x[i], st.q[i], st.v[i], st.w[i]);
  sim->prepare();
  for (int i = 0; i < o.warmup; ++i) sim->step();
  const std::int64_t rebuilds0 = sim->neighbour_rebuilds();
  const double load0 = load_average();
  const auto c0 = cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < o.steps; ++i) sim->step();
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto c1 = cpu_seconds();
  const std::size_t pp = sim->particle_contact_count();
  double z_max = 0;
  for (std::size_t k = 0; k < sim->spheres().size(); ++k)
    z_max = std::max(z_max, sim->spheres().position[k].z() + sim->spheres().radius[k]);
  return {threads, dt, o.steps / dt, o.steps * static_cast<double>(sim->bodies().size()) / dt,
          o.steps * static_cast<double>(sim->spheres().size()) / dt, pp, sim->candidate_pair_count(),
          sim->wall_contacts().size(), sim->neighbour_rebuilds() - rebuilds0, 1e3 * z_max, sim->kinetic_energy(),
          c1.first - c0.first, c1.second - c0.second, load0, load_average()};
}

// --- linear scaling: one child process per bed and repeat, so that each has its own peak RSS.

struct ScalePoint {
  int clumps;
  double length;
  int tile;
  const char* bed;
};

const ScalePoint kScalePoints[] = {
    {1000, 0.25, 1, "quarter-length box (55 mm), settled by the protocol (chunks of 250)"},
    {4000, 1, 1, "the reference box (220 mm), settled by the protocol"},
    {16000, 1, 4, "four settled 4000 beds side by side (880 mm box), re-settled"},
};

nlohmann::json run_child(const Options& o, const ScalePoint& p, int steps, bool prepare) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::string cmd = fmt::format(
      "'{}' --clumps {} --length {:g} --tile {} --model '{}' --law '{}' --settle-law '{}' --cache '{}' --threads 1 "
      "--steps {} --settle-time {:g} --resettle-time {:g} --skin {:g} --json{}",
      self, p.clumps, p.length, p.tile, o.model, o.law, o.bed_law(), o.cache, steps, o.settle_time, o.resettle_time,
      o.skin_mm, prepare ? " --prepare-only" : "");
  fmt::print(stderr, "[scaling] {}\n", cmd);
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) throw Error("--scaling: cannot start bench_pile");
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, f)) out.append(buf, n);
  const int rc = pclose(f);
  if (rc != 0) throw Error(fmt::format("--scaling: {} x {} failed (exit status {})", p.clumps, o.model, rc));
  try {
    return nlohmann::json::parse(out);
  } catch (const nlohmann::json::exception&) {
    throw Error(fmt::format("--scaling: the run for {} particles printed no JSON object", p.clumps));
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int scaling(const Options& o) {
  if (o.repeat < 1) throw Error("--repeat must be at least 1");
  for (const auto& p : kScalePoints) run_child(o, p, 0, true);  // settle / tile once, untimed
  if (o.prepare_only) return 0;
  const double load0 = load_average();
  std::vector<std::vector<nlohmann::json>> runs(std::size(kScalePoints));
  std::vector<int> steps;
  for (const auto& p : kScalePoints)
    steps.push_back(std::max(50, static_cast<int>(std::lround(o.steps * 4000.0 / p.clumps))));
  // Interleaved: 1000, 4000, 16000, 1000, ... so that a change of load hits every size alike.
  for (int r = 0; r < o.repeat; ++r)
    for (std::size_t k = 0; k < std::size(kScalePoints); ++k) runs[k].push_back(run_child(o, kScalePoints[k], steps[k], false));
  nlohmann::json out;
  out["model"] = o.model;
  out["law"] = o.law;
  out["threads"] = 1;
  out["repeats"] = o.repeat;
  out["load_average_1min_before"] = load0;
  std::vector<double> cpu_ns, wall_ns;
  for (std::size_t k = 0; k < std::size(kScalePoints); ++k) {
    const ScalePoint& p = kScalePoints[k];
    std::vector<double> c, w, loads;
    double rss = 0, rss0 = 0, spheres = 0;
    for (const auto& j : runs[k]) {
      const double ps = static_cast<double>(steps[k]) * p.clumps;
      c.push_back(1e9 * (j["soydem_cpu_user_s_1t"].get<double>() + j["soydem_cpu_sys_s_1t"].get<double>()) / ps);
      w.push_back(1e9 * j["soydem_seconds_1t"].get<double>() / ps);
      loads.push_back(j["soydem_load_average_before_1t"].get<double>());
      rss = std::max(rss, j["soydem_peak_rss_bytes"].get<double>());
      rss0 = j["soydem_rss_before_simulation_bytes"].get<double>();
      spheres = j["soydem_spheres"].get<double>();
    }
    cpu_ns.push_back(median(c));
    wall_ns.push_back(median(w));
    const nlohmann::json& last = runs[k].back();
    nlohmann::json e;
    e["clumps"] = p.clumps;
    e["spheres"] = spheres;
    e["bed"] = p.bed;
    e["box_length_mm"] = 220.0 * p.length * p.tile;
    e["timed_steps"] = steps[k];
    e["cpu_ns_per_particle_step"] = c;
    e["wall_ns_per_particle_step"] = w;
    e["load_average_1min_at_start"] = loads;
    e["median_cpu_ns_per_particle_step"] = cpu_ns.back();
    e["median_wall_ns_per_particle_step"] = wall_ns.back();
    e["sphere_sphere_contacts_per_particle"] = last["soydem_sphere_sphere_contacts"].get<double>() / p.clumps;
    e["wall_contacts"] = last["soydem_wall_contacts"];
    e["candidate_pairs_per_particle"] = last["soydem_candidate_pairs"].get<double>() / p.clumps;
    e["wall_contacts_per_particle"] = last["soydem_wall_contacts"].get<double>() / p.clumps;
    e["kinetic_energy_J"] = last["soydem_kinetic_energy_J"];
    e["rebuilds_in_timed_part"] = last["soydem_rebuilds"];
    e["peak_rss_bytes"] = rss;
    e["rss_before_simulation_bytes"] = rss0;
    e["peak_rss_kb_per_particle"] = (rss - rss0) / 1024.0 / p.clumps;
    e["peak_rss_kb_per_sphere"] = (rss - rss0) / 1024.0 / spheres;
    out["points"].push_back(e);
  }
  const std::size_t ref = 1;  // 4000
  bool within = true;
  for (std::size_t k = 0; k < cpu_ns.size(); ++k) {
    const double rel = cpu_ns[k] / cpu_ns[ref];
    out["points"][k]["cpu_relative_to_4000"] = rel;
    out["points"][k]["wall_relative_to_4000"] = wall_ns[k] / wall_ns[ref];
    within = within && std::abs(rel - 1) <= 0.2;
  }
  out["cpu_within_20_percent_of_4000"] = within;
  out["load_average_1min_after"] = load_average();
  if (o.json) {
    fmt::print("{}\n", out.dump(2));
    return 0;
  }
  fmt::print("\n{} ({}), 1 thread, median of {} interleaved runs; time per particle-step from CPU seconds (user + "
             "system) and wall clock\n",
             o.model, o.law, o.repeat);
  fmt::print("{:>7} {:>8} {:>6} {:>10} {:>7} {:>10} {:>8} {:>8} {:>8} {:>8} {:>9} {:>8}  {}\n", "N", "box mm",
             "steps", "CPU ns/ps", "vs 4000", "wall ns/ps", "cont./N", "wall/N", "cand./N", "RSS MB", "KB/part.",
             "KB/sph.", "load at start");
  for (const auto& e : out["points"]) {
    std::string loads;
    for (const auto& l : e["load_average_1min_at_start"]) loads += fmt::format("{:.2f} ", l.get<double>());
    fmt::print("{:>7} {:>8.0f} {:>6} {:>10.1f} {:>7.2f} {:>10.1f} {:>8.2f} {:>8.3f} {:>8.1f} {:>8.1f} {:>9.2f} {:>8.3f}  "
               "{}\n",
               e["clumps"].get<int>(), e["box_length_mm"].get<double>(), e["timed_steps"].get<int>(),
               e["median_cpu_ns_per_particle_step"].get<double>(), e["cpu_relative_to_4000"].get<double>(),
               e["median_wall_ns_per_particle_step"].get<double>(),
               e["sphere_sphere_contacts_per_particle"].get<double>(), e["wall_contacts_per_particle"].get<double>(),
               e["candidate_pairs_per_particle"].get<double>(), e["peak_rss_bytes"].get<double>() / 1e6,
               e["peak_rss_kb_per_particle"].get<double>(), e["peak_rss_kb_per_sphere"].get<double>(), loads);
  }
  fmt::print("CPU time per particle-step within +-20 % of the 4000 figure: {}; load average {:.2f} before, {:.2f} "
             "after\n",
             within ? "yes" : "no", load0, out["load_average_1min_after"].get<double>());
  return 0;
}

}  // namespace

SOYDEM_START_WITH_HUGE_PAGES();  // as the soydem program does

int main(int argc, char** argv) {
  soydem::return_freed_memory_promptly();  // as the soydem program does
  const double rss_start = peak_rss_bytes();  // the program and its libraries, before any particle
  Options o;
  CLI::App app{"soydem dense-pile benchmark"};
  app.add_option("--clumps", o.clumps, "Number of particles")->capture_default_str();
  app.add_option("--model", o.model, "yan-13 (or any model name) or sphere (r = 3.3 mm)")->capture_default_str();
  app.add_option("--law", o.law, "hertz or linear")->capture_default_str();
  app.add_option("--settle-law", o.settle_law, "Time on the bed settled with this law (default: --law)");
  app.add_option("--steps", o.steps, "Timed steps (--scaling: at 4000 particles; scaled as 1/N)")->capture_default_str();
  app.add_option("--warmup", o.warmup, "Untimed steps before the timed ones")->capture_default_str();
  app.add_option("--threads", o.threads, "Thread counts to time")->delimiter(',');
  app.add_option("--cache", o.cache, "Folder for the settled state")->capture_default_str();
  app.add_option("--state", o.state, "Settled-state file to time (instead of the cached one)");
  app.add_option("--settle-time", o.settle_time, "Simulated settling time [s]")->capture_default_str();
  app.add_option("--length", o.length, "Box length along x in units of 220 mm (insertion chunks scale with it)")
      ->capture_default_str();
  app.add_option("--tile", o.tile, "The bed is this many settled clumps/tile beds side by side along x")
      ->capture_default_str();
  app.add_option("--resettle-time", o.resettle_time, "Simulated settling time after tiling [s]")->capture_default_str();
  app.add_option("--settle-threads", o.settle_threads, "Threads for settling and tiling")->capture_default_str();
  app.add_flag("--scaling", o.scaling, "Time 1000, 4000 and 16000 clumps on 1 thread (see bench/README.md)");
  app.add_option("--repeat", o.repeat, "--scaling: interleaved runs per size")->capture_default_str();
  app.add_flag("--prepare-only", o.prepare_only, "Only settle (or tile) and cache the state");
  app.add_flag("--json", o.json, "One JSON object on standard output");
  app.add_option("--skin", o.skin_mm, "Neighbour skin of the timed steps [mm] (the bed is settled with 0.5)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    if (!(o.length > 0) || !std::isfinite(o.length)) throw Error("--length must be positive");
    if (o.tile < 1) throw Error("--tile must be at least 1");
    // A timing of no steps is 0/0: say so rather than print NaN rates.
    if (o.steps < 1 && !o.prepare_only) throw Error("--steps must be at least 1 (the timed steps)");
    if (o.warmup < 0) throw Error("--warmup must not be negative");
    if (!(o.skin_mm > 0) || !std::isfinite(o.skin_mm)) throw Error("--skin must be a positive length in mm");
    parse_normal_law(o.bed_law(), "--settle-law");
    if (o.scaling) return scaling(o);
    const State st = get_state(o);
    if (o.prepare_only) {
      if (o.json) fmt::print("{{\"clumps\": {}, \"prepared\": true}}\n", o.clumps);
      return 0;
    }
    // The program's own memory: its code paged in (a two-particle run steps through the same
    // engine code) and the settled state read, so that what is above it is what the particles take.
    if (!st.x.empty()) {
      std::size_t near = 0;  // body 0 and its nearest neighbour: a contact, likely
      for (std::size_t i = 1; i < st.x.size(); ++i)
        if (near == 0 || (st.x[i] - st.x[0]).squaredNorm() < (st.x[near] - st.x[0]).squaredNorm()) near = i;
      auto warm = make_sim(o, 2e-6, 1, o.law, o.skin_mm);
      warm->add_body(0, st.x[0], st.q[0], st.v[0], st.w[0]);
      if (near != 0) warm->add_body(0, st.x[near], st.q[near], st.v[near], st.w[near]);
      for (int i = 0; i < 10; ++i) warm->step();
    }
    const double rss_program = peak_rss_bytes();
    std::vector<Timing> res;
    for (int t : o.threads) {
      if (t < 1) throw Error(fmt::format("--threads: {} is not a thread count", t));
      res.push_back(time_run(o, st, t));
      const Timing& r = res.back();
      if (!o.json)
        fmt::print("soydem {} x {} ({}), {} thread(s): {:.1f} steps/s, {:.3g} particle-steps/s, {:.3g} sphere-steps/s; "
                   "{} sphere-sphere contacts, {} candidate pairs, {} wall contacts, {} rebuilds, bed top {:.1f} mm, "
                   "KE {:.2e} J; CPU {:.2f} s user + {:.2f} s system for {:.2f} s wall, load average {:.2f}\n",
                   o.clumps, o.model, o.law, r.threads, r.steps_per_s, r.particle_steps_per_s, r.sphere_steps_per_s,
                   r.contacts, r.candidates, r.wall_contacts, r.rebuilds, r.z_max_mm, r.kinetic_energy, r.cpu_user_s,
                   r.cpu_sys_s, r.seconds, r.load_before);
    }
    if (!o.json && !res.empty()) {
      const double spheres = o.clumps * (res[0].sphere_steps_per_s / res[0].particle_steps_per_s);
      const double rss = peak_rss_bytes();
      if (g_settled_here)
        fmt::print("peak resident memory {:.1f} MB, that of settling the bed in this run: run again (from the cached "
                   "state) for the memory of the timed runs\n",
                   rss / 1e6);
      else
        fmt::print("peak resident memory {:.1f} MB ({:.1f} MB the program's own, {:.1f} MB at its start): {:.2f} KB per "
                   "particle, {:.3f} KB per sphere above the program's own\n",
                   rss / 1e6, rss_program / 1e6, rss_start / 1e6, (rss - rss_program) / 1024.0 / o.clumps,
                   (rss - rss_program) / 1024.0 / spheres);
    }
    if (o.json) {
      nlohmann::json j;
      j["clumps"] = o.clumps;
      j["model"] = o.model;
      j["law"] = o.law;
      j["bed_settled_with"] = o.bed_law();
      j["box_length_mm"] = 2e3 * o.box_half_x();
      j["soydem_steps"] = o.steps;
      j["soydem_skin_m"] = 1e-3 * o.skin_mm;
      for (const auto& r : res) {
        j[fmt::format("soydem_particle_steps_per_s_{}t", r.threads)] = r.particle_steps_per_s;
        j[fmt::format("soydem_sphere_steps_per_s_{}t", r.threads)] = r.sphere_steps_per_s;
        j[fmt::format("soydem_seconds_{}t", r.threads)] = r.seconds;
        j[fmt::format("soydem_cpu_user_s_{}t", r.threads)] = r.cpu_user_s;
        j[fmt::format("soydem_cpu_sys_s_{}t", r.threads)] = r.cpu_sys_s;
        j[fmt::format("soydem_load_average_before_{}t", r.threads)] = r.load_before;
        j[fmt::format("soydem_load_average_after_{}t", r.threads)] = r.load_after;
      }
      if (!res.empty()) {
        j["soydem_spheres"] = static_cast<double>(o.clumps) * (res[0].sphere_steps_per_s / res[0].particle_steps_per_s);
        j["soydem_sphere_sphere_contacts"] = res.back().contacts;
        j["soydem_candidate_pairs"] = res.back().candidates;
        j["soydem_wall_contacts"] = res.back().wall_contacts;
        j["soydem_rebuilds"] = res.back().rebuilds;
        j["soydem_bed_top_mm"] = res.back().z_max_mm;
        j["soydem_kinetic_energy_J"] = res.back().kinetic_energy;
      }
      j["soydem_peak_rss_bytes"] = peak_rss_bytes();
      j["soydem_peak_rss_is_settling"] = g_settled_here;  // true: the settling's peak, not the timed runs' 
      j["soydem_rss_before_simulation_bytes"] = rss_program;  // code paged in, settled state read
      j["soydem_rss_at_program_start_bytes"] = rss_start;
      fmt::print("{}\n", j.dump(2));
    }
  } catch (const Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  return 0;
}
