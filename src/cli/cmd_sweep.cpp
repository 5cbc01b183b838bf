// soydem sweep screening|piling --param NAME --values LIST: calibration sweeps (docs/sweeps.md).
#include "cli/rig_options.hpp"
#include "soydem/io/file_output.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>
#include <sstream>

namespace soydem::cli {
namespace {

// "5,7,9,11deg": an item without a unit takes the unit of the last item that has one
// ("6.6mm,7.0,7.4": all mm; only the list's last item was looked at, so 7.0 and 7.4 were metres).
std::vector<double> parse_values(const std::string& list, const std::string& unit) {
  std::vector<std::string> items;
  std::stringstream ss(list);
  for (std::string it; std::getline(ss, it, ',');) {
    it.erase(0, it.find_first_not_of(" \t"));
    it.erase(it.find_last_not_of(" \t") + 1);
    if (it.empty()) throw Error(fmt::format("--values '{}': empty item", list));
    items.push_back(it);
  }
  if (items.empty()) throw Error("--values: give a comma-separated list, e.g. 5,7,9,11deg");
  auto has_unit = [](const std::string& it) {
    return !it.empty() && !std::isdigit(static_cast<unsigned char>(it.back())) && it.back() != '.';
  };
  std::string suffix;
  for (auto it = items.rbegin(); it != items.rend() && suffix.empty(); ++it) {
    if (!has_unit(*it)) continue;
    std::size_t k = it->size();
    while (k > 0 && !std::isdigit(static_cast<unsigned char>((*it)[k - 1])) && (*it)[k - 1] != '.') --k;
    suffix = it->substr(k);
  }
  std::vector<double> v;
  for (auto& it : items) v.push_back(rigs::parse_param_value(has_unit(it) ? it : it + suffix, unit, "--values"));
  // "Stable from" reads the results in the order given: the values must run one way, each once.
  auto shown = [&](double x) { return rigs::format_param_value(x, unit); };
  for (std::size_t i = 1; i < v.size(); ++i)
    if (std::find(v.begin(), v.begin() + i, v[i]) != v.begin() + i)
      throw Error(fmt::format("--values '{}': {} is given twice; give each value once", list, shown(v[i])));
  for (std::size_t i = 2; i < v.size(); ++i)
    if ((v[i] > v[i - 1]) != (v[1] > v[0]))
      throw Error(fmt::format("--values '{}': the values must be sorted (all increasing or all decreasing), "
                              "because 'stable from' reads the results in the order given; {} after {} breaks it",
                              list, shown(v[i]), shown(v[i - 1])));
  return v;
}

void print_table(const rigs::SweepResult& r, const std::string& base) {
  const auto [shown, u] = rigs::shown_unit(r.unit);
  fmt::print("{} sweep over {} ({}):\n", r.rig, r.param, r.metric);
  fmt::print("  {:>12}  {:>14}\n", r.param + (u.empty() ? "" : " [" + u + "]"), r.metric);
  for (const auto& pt : r.points) {
    if (pt.interrupted) fmt::print("  {:12.4g}  {:>14}\n", pt.value * shown, "interrupted");
    else if (pt.failed()) fmt::print("  {:12.4g}  {:>14}\n", pt.value * shown, "failed");
    else fmt::print("  {:12.4g}  {:14.3f}{}\n", pt.value * shown, pt.result, pt.reliable ? "" : "  unreliable");
  }
  const char* over = r.unreliable() > 0 ? " reliable" : "";
  if (r.stable_from)
    fmt::print("  stable from {:g}{} (all later{} results within {:g} of the last{})\n", *r.stable_from * shown,
               u.empty() ? "" : " " + u, over, r.tolerance, r.failed() > 0 ? " that ran" : "");
  // How the points without a result that counts were treated (docs/sweeps.md).
  if (r.unreliable() > 0)
    fmt::print("  {} unreliable point{} (the rig's warnings above) left out of 'stable from'{}\n", r.unreliable(),
               r.unreliable() == 1 ? "" : "s",
               r.stable_from ? "" : ": fewer than two points with a reliable result, no 'stable from'");
  fmt::print("  wrote {}.csv, {}.png, {}.json\n", base, base, base);
}

// The sweep's error when points failed (after every point has run): the failed values, and
// where their errors are (each was printed, short, when its point failed).
std::string failure_message(const rigs::SweepResult& r, const std::string& out_dir, const std::string& base) {
  std::string values;
  for (const auto& pt : r.points)
    if (pt.failed()) values += (values.empty() ? "" : ", ") + rigs::format_param_value(pt.value, r.unit);
  std::string m = fmt::format("sweep {} over {}: ", r.rig, r.param);
  if (r.failed() == r.points.size())
    m += fmt::format("every point failed ({} of {}: {} = {}), so there is no result; each one's error in full (the "
                     "`error` field) is in {}.csv and {}.json",
                     r.failed(), r.points.size(), r.param, values, base, base);
  else
    m += fmt::format("{} of {} points failed ({} = {}); the others' results, and each failed point's error in full "
                     "(the `error` field), are in {}.csv and {}.json",
                     r.failed(), r.points.size(), r.param, values, base, base);
  m += fmt::format("; each point's run is in {}/{}_NN", out_dir, r.param);
  return m;
}

// The sweep's message when SIGINT/SIGTERM stopped it: where, what was written, what did not run.
std::string stop_message(const rigs::SweepResult& r, const std::string& base) {
  auto shown = [&](double v) { return rigs::format_param_value(v, r.unit); };
  const bool during = !r.points.empty() && r.points.back().interrupted;
  std::string m = fmt::format("soydem sweep: stopped by {} ", stop_signal_name(r.signal));
  if (during) m += fmt::format("during {} = {} (kept as interrupted, no result)", r.param, shown(r.points.back().value));
  else if (!r.points.empty()) m += fmt::format("after {} = {} had finished", r.param, shown(r.points.back().value));
  else m += "before the first point";
  const std::size_t finished = r.points.size() - (during ? 1 : 0);
  m += fmt::format("; {} finished point{} ({} failed) in {}.csv, {}.json and {}.png", finished, finished == 1 ? "" : "s",
                   r.failed(), base, base, base);
  if (!r.not_run.empty()) {
    std::string list;
    for (double v : r.not_run) list += (list.empty() ? "" : ", ") + shown(v);
    m += fmt::format("; not run: {} = {}", r.param, list);
  }
  return m;
}

CommandRegistrar reg("43-sweep", [](CLI::App& app) {
  auto a = std::make_shared<RigCliArgs>();
  auto rig = std::make_shared<std::string>();
  auto param = std::make_shared<std::string>();
  auto values = std::make_shared<std::string>();
  auto tolerance = std::make_shared<double>(0);  // 0: the rig's default
  CLI::App* cmd = app.add_subcommand("sweep", "Run a rig over a list of values of one parameter; table, CSV, plot");
  cmd->add_option("rig", *rig, "screening or piling")->required()->check(CLI::IsMember({"screening", "piling"}));
  cmd->add_option("--param", *param,
                  "Parameter: incline, aperture, box-length, box-width, particles, or any rig parameter")
      ->required();
  cmd->add_option("--values", *values, "Comma-separated values, e.g. 5,7,9,11deg or 6.6,7.0,7.4,7.8mm")->required();
  CLI::Option* tol_opt = cmd->add_option("--tolerance", *tolerance,
                                         "'Stable' band around the last result, a number > 0 (default: 2 percentage "
                                         "points for screening, 1 deg for piling)")
                             ->check(positive_number());
  add_rig_common_options(cmd, *a, "out-sweep");
  // Parameters of both rigs; the chosen rig rejects the ones it does not have.
  rigs::RigParams all = rigs::screening_params("J-17", false);
  const rigs::RigParams piling = rigs::piling_params("J-17", false);  // named: all() returns a reference into it
  for (const auto& p : piling.all())
    if (!all.has(p.name)) all.add(p);
  add_rig_param_options(cmd, *a, all);
  cmd->callback([=]() {
    if (a->values.count(*param))
      throw Error(fmt::format("--{0}: the swept parameter (--param {0}) takes its values from --values; "
                              "drop --{0}", *param));
    rigs::RigParams p = *rig == "screening" ? rigs::screening_params(a->common.variety, a->common.quick)
                                            : rigs::piling_params(a->common.variety, a->common.quick);
    for (const auto& [k, v] : a->values)
      if (!p.has(k)) throw Error(fmt::format("--{}: not a parameter of the {} rig", k, *rig));
    apply_rig_values(*a, p);
    if (!p.has(*param)) p.get(*param);  // throws the list of known names
    if (!a->export_config.empty()) throw Error("sweep: --export-config is for one run (use screening or piling)");
    std::string unit;
    for (const auto& q : p.all())
      if (q.name == *param) unit = q.unit;
    const std::vector<double> v = parse_values(*values, unit);
    const double tol = tol_opt->count() > 0 ? *tolerance : (*rig == "screening" ? 2.0 : 1.0);
    // SIGINT/SIGTERM from here on stop the sweep cleanly, the finished points written (the
    // points' runs and run_sweep use this one; docs/sweeps.md "Stopping a sweep").
    const StopSignals stop_signals;
    rigs::RigCommon c = a->common;
    prepare_rig_out_dir(*a);
    c.vtk = false;  // one VTK series per point would be large; a single run gives it
    const rigs::SweepResult r = rigs::run_sweep(*rig, c, p, *param, v, tol);
    std::filesystem::create_directories(c.out_dir);
    const std::string base = (std::filesystem::path(c.out_dir) / fmt::format("sweep_{}_{}", *rig, *param)).string();
    rigs::write_sweep_csv(r, base + ".csv");
    rigs::write_sweep_plot(r, base + ".png");
    io::write_file_atomically(base + ".json", r.to_json().dump(2) + "\n");
    if (a->json) fmt::print("{}\n", r.to_json().dump(2));
    else print_table(r, base);
    if (r.signal != 0) {
      std::fflush(stdout);
      fmt::print(stderr, "{}\n", stop_message(r, base));
      throw CLI::RuntimeError(128 + r.signal);
    }
    if (!r.out_of_memory.empty())
      throw OutOfMemoryError(fmt::format("{}; the points before it are in {}.csv and {}.json{}", r.out_of_memory, base,
                                         base, r.not_run.empty() ? "" : fmt::format(" ({} not run)", r.not_run.size())));
    if (r.failed() > 0) throw Error(failure_message(r, c.out_dir, base));
  });
});

}  // namespace
}  // namespace soydem::cli
