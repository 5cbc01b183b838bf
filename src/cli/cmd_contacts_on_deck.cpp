// soydem contacts-on-deck: contact points per particle-deck collision (docs/rig-screening.md).
#include "cli/rig_options.hpp"
#include "soydem/io/file_output.hpp"

#include <fmt/core.h>

#include <filesystem>

namespace soydem::cli {
namespace {

CommandRegistrar reg("44-contacts-on-deck", [](CLI::App& app) {
  auto a = std::make_shared<RigCliArgs>();
  auto count = std::make_shared<int>(3);
  CLI::App* cmd = app.add_subcommand(
      "contacts-on-deck", "Single seeds released on the screening deck: sub-spheres touching per collision");
  add_rig_common_options(cmd, *a, "",
                         "Output folder for summary.json (default: none; this command writes no VTK or PNG)");
  cmd->add_option("--particles", *count, "Number of seeds, released one at a time")->capture_default_str();
  add_rig_param_options(cmd, *a, rigs::deck_contact_params("J-17", false));
  cmd->callback([=]() {
    rigs::RigParams p = rigs::deck_contact_params(a->common.variety, a->common.quick);
    apply_rig_values(*a, p);
    if (!a->export_config.empty()) {
      write_text_file(a->export_config, rigs::deck_contact_config(a->common, p, 0));
      return;
    }
    const StopSignals stop_signals;  // SIGINT/SIGTERM: the finished seeds' results, then exit 128 + signal
    prepare_rig_out_dir(*a);
    const rigs::DeckContactResult r = rigs::run_deck_contacts(a->common, p, *count);
    // Stopped by a signal: what the finished seeds gave, printed and written as usual, then said.
    const auto say_if_stopped = [&] {
      if (r.signal == 0) return exit_for_late_stop_signal("contacts-on-deck");
      std::fflush(stdout);
      fmt::print(stderr,
                 "soydem contacts-on-deck: stopped by {} at seed {} of {}; the results above are over the {} "
                 "seed(s) that had finished\n",
                 stop_signal_name(r.signal), r.particles + 1, r.requested, r.particles);
      throw CLI::RuntimeError(128 + r.signal);
    };
    const std::string summary = r.to_json(a->common).dump(2);
    if (!a->common.out_dir.empty())
      io::write_file_atomically((std::filesystem::path(a->common.out_dir) / "summary.json").string(), summary + "\n");
    if (a->json) {
      fmt::print("{}\n", summary);
      return say_if_stopped();
    }
    fmt::print("contacts on the deck: {} {}, {} seeds, {} collisions\n", find_variety(a->common.variety).name,
               model_label(canonical_model_name(a->common.model)), r.particles, r.collisions);
    fmt::print("  contact points  collisions  percent\n");
    for (std::size_t k = 1; k < r.histogram.size(); ++k)
      fmt::print("  {:14}  {:10}  {:6.1f} %\n", k, r.histogram[k],
                 r.collisions ? 100.0 * r.histogram[k] / r.collisions : 0.0);
    fmt::print("  simulated {:.3f} s in total, wall time {:.1f} s\n", r.simulated_time_s, r.wall_time_s);
    say_if_stopped();
  });
});

}  // namespace
}  // namespace soydem::cli
