// soydem piling: the piling-angle test (docs/rig-piling.md).
#include "cli/rig_options.hpp"

#include <fmt/core.h>

namespace soydem::cli {
namespace {

void print_piling(const rigs::PilingResult& r, const rigs::RigCommon& c, const rigs::RigParams& p) {
  fmt::print("piling angle: {} {}, {} contact, multi-contact {}\n", find_variety(c.variety).name,
             model_label(canonical_model_name(c.model)), c.contact, c.multi_contact);
  fmt::print("  box {:g} x {:g} x {:g} mm, slot {:g} mm, {} seeds ({} left in the box)\n", p.get("box-length") * 1e3,
             p.get("box-width") * 1e3, p.get("box-height") * 1e3, p.get("slot-length") * 1e3, r.particles,
             r.particles_left);
  fmt::print("  slope    angle [deg]   R^2     rms [px]  points\n");
  fmt::print("  left     {:10.2f}   {:6.3f}   {:7.2f}  {:6}\n", r.angle_left_deg, r.fit.left.r_squared,
             r.fit.left.rms_residual_px, r.fit.left.points);
  fmt::print("  right    {:10.2f}   {:6.3f}   {:7.2f}  {:6}\n", r.angle_right_deg, r.fit.right.r_squared,
             r.fit.right.rms_residual_px, r.fit.right.points);
  fmt::print("  mean     {:10.2f}{}\n", r.angle_mean_deg,
             r.reliable ? "" : "   UNRELIABLE (see the warning below)");
  for (const auto& w : r.warnings) fmt::print("  warning: {}\n", w);
  fmt::print("  settled: {} at t = {:.3f} s; draining ended by: {}\n", r.settle_ended_by, r.settle_time_s, r.ended_by);
  fmt::print("  simulated {:.3f} s in {} steps (dt {:.3g} s), wall time {:.1f} s\n", r.simulated_time_s, r.steps,
             r.time_step_s, r.wall_time_s);
  if (!r.front_view_png.empty()) fmt::print("  images: {}, {}\n", r.front_view_png, r.fit_png);
  fmt::print("{}", rig_output_line(c, {"summary.json", "front_view.png", "front_view_fit.png", "snapshot_settled.png",
                                      "snapshot_mid.png", "snapshot_end.png", "series.pvd"}));
}

CommandRegistrar reg("41-piling", [](CLI::App& app) {
  auto a = std::make_shared<RigCliArgs>();
  CLI::App* cmd = app.add_subcommand("piling", "Piling-angle test: angle of the left and right slopes");
  add_rig_common_options(cmd, *a, "out-piling");
  add_rig_param_options(cmd, *a, rigs::piling_params("J-17", false));
  cmd->callback([a]() {
    rigs::RigParams p = rigs::piling_params(a->common.variety, a->common.quick);
    apply_rig_values(*a, p);
    if (!a->export_config.empty()) {
      write_text_file(a->export_config, rigs::piling_config(a->common, p));
      return;
    }
    const StopSignals stop_signals;  // SIGINT/SIGTERM: StoppedBySignal from the run (exit 128 + signal)
    prepare_rig_out_dir(*a);
    const rigs::PilingResult r = rigs::run_piling(a->common, p);
    if (a->json) {
      fmt::print("{}\n", r.to_json(a->common).dump(2));
      for (const auto& w : r.warnings) fmt::print(stderr, "warning: {}\n", w);
    } else {
      print_piling(r, a->common, p);
    }
    exit_for_late_stop_signal("piling");
  });
});

}  // namespace
}  // namespace soydem::cli
