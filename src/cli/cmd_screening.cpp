// soydem screening: the self-flow screening test (docs/rig-screening.md).
#include "cli/rig_options.hpp"

#include <fmt/core.h>

namespace soydem::cli {
namespace {

void print_screening(const rigs::ScreeningResult& r, const rigs::RigCommon& c, const rigs::RigParams& p) {
  fmt::print("self-flow screening: {} {}, {} contact, multi-contact {}\n", find_variety(c.variety).name,
             model_label(canonical_model_name(c.model)), c.contact, c.multi_contact);
  fmt::print("  incline {:g} deg, aperture {:g} mm, {} seeds\n", p.get("incline"), p.get("aperture") * 1e3,
             r.particles);
  fmt::print("  zone            count   percent\n");
  for (int z = 0; z < 5; ++z)
    fmt::print("  {:<14} {:6} {:8.2f} %\n", z < 4 ? fmt::format("{} (passed)", z + 1) : std::string("5 (on deck)"),
               r.zones_count[z], r.zones_percent[z]);
  fmt::print("  {:<14} {:6} {:8.2f} %\n", "passing",
             r.zones_count[0] + r.zones_count[1] + r.zones_count[2] + r.zones_count[3], r.passing_percent);
  fmt::print("  settled: {} at t = {:.3f} s; flow ended by: {}\n", r.settle_ended_by, r.settle_time_s, r.ended_by);
  fmt::print("  simulated {:.3f} s in {} steps (dt {:.3g} s), wall time {:.1f} s\n", r.simulated_time_s, r.steps,
             r.time_step_s, r.wall_time_s);
  fmt::print("{}", rig_output_line(c, {"summary.json", "snapshot_settled.png", "snapshot_mid.png", "snapshot_end.png",
                                         "series.pvd"}));
}

CommandRegistrar reg("40-screening", [](CLI::App& app) {
  auto a = std::make_shared<RigCliArgs>();
  CLI::App* cmd = app.add_subcommand("screening", "Self-flow screening test: zones 1-5 and percentage passing");
  add_rig_common_options(cmd, *a, "out-screening");
  add_rig_param_options(cmd, *a, rigs::screening_params("J-17", false));
  cmd->callback([a]() {
    rigs::RigParams p = rigs::screening_params(a->common.variety, a->common.quick);
    apply_rig_values(*a, p);
    if (!a->export_config.empty()) {
      write_text_file(a->export_config, rigs::screening_config(a->common, p));
      return;
    }
    const StopSignals stop_signals;  // SIGINT/SIGTERM: StoppedBySignal from the run (exit 128 + signal)
    prepare_rig_out_dir(*a);
    const rigs::ScreeningResult r = rigs::run_screening(a->common, p);
    if (a->json) fmt::print("{}\n", r.to_json(a->common).dump(2));
    else print_screening(r, a->common, p);
    exit_for_late_stop_signal("screening");
  });
});

}  // namespace
}  // namespace soydem::cli
