// soydem demo: the built-in default run. Writes its scenario config next to the results,
// so a user can copy it and change it.
#include "cli/commands.hpp"
#include "cli/out_dir.hpp"
#include "cli/run_common.hpp"
#include "soydem/io/file_output.hpp"
#include "soydem/runner.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <random>

namespace soydem::cli {
namespace {

// J-17 Yan-13B seeds on a loose lattice above the floor of the piling box (220 x 48 mm),
// random orientations, settling under gravity. The box is 200 mm high, or higher when the
// lattice needs it (its 88 seeds a layer fill 200 mm at 21 layers, 1848 seeds: from 1849 on the
// top layers were placed above the lid, outside the box).
std::string demo_scenario(int particles, double duration, std::uint64_t seed, const std::string& out) {
  const double pitch = 0.0095;
  const int nx = 22, ny = 4;
  const int layers = (particles + nx * ny - 1) / (nx * ny);
  const double height = std::max(0.200, 0.006 + pitch * (layers - 1) + pitch);
  std::string y = fmt::format(R"(# soydem demo: {} J-17 soybean seeds (Yan-13B model) settling in a 220 x 48 mm box.
simulation:
  duration: {}
  seed: {}
contact:
  law: hertz
  rolling: cdt
presets: [J-17]
templates:
  seed: {{model: yan-13, variety: J-17, material: soybean}}
walls:
  - {{name: box, type: box, lo: [-0.110, -0.024, 0.0], hi: [0.110, 0.024, {:.3f}], material: organic-glass}}
outputs:
  directory: {}
  vtk: {}
  snapshots: [{}]
particles:
)",
                              particles, duration, seed, height, out, duration / 20, duration);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < particles; ++i) {
    const int ix = i % nx, iy = (i / nx) % ny, iz = i / (nx * ny);
    const double x = -0.100 + pitch * ix, yy = -0.0143 + pitch * iy, z = 0.006 + pitch * iz;
    // Uniform random rotation (Shoemake).
    const double u1 = u(rng), u2 = 2 * kPi * u(rng), u3 = 2 * kPi * u(rng);
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    y += fmt::format("  - {{template: seed, position: [{:.6f}, {:.6f}, {:.6f}], orientation: [{:.9f}, {:.9f}, {:.9f}, {:.9f}]}}\n",
                     x, yy, z, b * std::cos(u3), a * std::sin(u2), a * std::cos(u2), b * std::sin(u3));
  }
  return y;
}

struct DemoArgs {
  std::string out = "out/demo";
  int particles = 400;
  double duration = 0.25;
  std::uint64_t seed = 1;
  bool quiet = false;
};

CommandRegistrar reg("10-demo", [](CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand("demo", "Built-in default: soybean seeds settling in a box (VTK, PNG, summary)");
  cmd->add_option("--out", args->out, "Output folder")->capture_default_str();
  cmd->add_option("--particles", args->particles, "Number of seeds")->check(CLI::Range(1, 2000))->capture_default_str();
  cmd->add_option("--duration", args->duration, "Simulated time [s]")->check(number_in_range(1e-4, 10.0))->capture_default_str();
  cmd->add_option("--seed", args->seed, "Random seed (orientations): an integer 0 .. 2^62")
      ->check(seed_number())
      ->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress lines");
  cmd->callback([args]() {
    const std::string text = demo_scenario(args->particles, args->duration, args->seed, args->out);
    prepare_out_dir(args->out, "--out");
    const std::string cfg = args->out + "/scenario.yaml";
    io::write_file_atomically(cfg, text);
    Scenario sc = load_scenario_file(cfg);
    RunOptions opt;
    opt.quiet = args->quiet;
    opt.handle_signals = true;  // Ctrl-C: checkpoint, then 'soydem run --resume DIR' continues
    Runner runner(sc, opt);
    const RunReport r = run_to_end(runner, sc, "demo");
    fmt::print("soydem demo: {} seeds, {:.3g} s simulated in {:.1f} s wall ({:.3g} particle-steps/s)\n",
               sc.sim->bodies().size(), r.simulated_time, r.wall_time, r.particle_steps_per_s);
    fmt::print("  scenario   {}  (copy it, change it, run it with: soydem run {})\n", cfg, cfg);
    fmt::print("  ParaView   {}/series.pvd\n", args->out);
    fmt::print("  picture    {}/snapshot_{:.4f}s.png\n", args->out, args->duration);
    fmt::print("  summary    {}/summary.json\n", args->out);
  });
});

}  // namespace
}  // namespace soydem::cli
