// Calibration sweeps (docs/sweeps.md): one rig parameter varied, the others fixed.
#include "rigs/rig_support.hpp"
#include "soydem/io/csv.hpp"
#include "soydem/io/text.hpp"

#include <fmt/core.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <new>

namespace soydem::rigs {

std::size_t stable_from_index(const std::vector<double>& results, double tolerance) {
  if (results.empty()) return 0;
  const double last = results.back();
  std::size_t first = results.size() - 1;
  for (std::size_t i = results.size(); i-- > 0;) {
    if (std::abs(results[i] - last) > tolerance) break;
    first = i;
  }
  return first;
}

std::size_t SweepResult::failed() const {
  return static_cast<std::size_t>(
      std::count_if(points.begin(), points.end(), [](const SweepPoint& p) { return p.failed(); }));
}

std::size_t SweepResult::unreliable() const {
  return static_cast<std::size_t>(std::count_if(points.begin(), points.end(),
                                                [](const SweepPoint& p) { return p.has_result() && !p.reliable; }));
}

nlohmann::json SweepResult::to_json() const {
  nlohmann::json j;
  j["rig"] = rig;
  j["param"] = param;
  j["unit"] = unit;
  j["metric"] = metric;
  j["tolerance"] = tolerance;
  j["stable_from"] = stable_from ? nlohmann::json(*stable_from) : nlohmann::json(nullptr);
  j["failed"] = failed();
  j["unreliable"] = unreliable();
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : points)
    pts.push_back({{"value", p.value},
                   {"result", p.has_result() ? nlohmann::json(p.result) : nlohmann::json(nullptr)},
                   {"reliable", p.has_result() ? nlohmann::json(p.reliable) : nlohmann::json(nullptr)},
                   {"details", p.details},
                   {"error", p.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.error)},
                   {"interrupted", p.interrupted}});
  j["points"] = pts;
  if (signal != 0) {
    const bool during = !points.empty() && points.back().interrupted;
    j["interrupted"] = {{"signal", stop_signal_name(signal)},
                        {"during", during ? nlohmann::json(points.back().value) : nlohmann::json(nullptr)},
                        {"not_run", not_run}};
  } else {
    j["interrupted"] = nullptr;
  }
  j["out_of_memory"] = out_of_memory.empty() ? nlohmann::json(nullptr)
                                             : nlohmann::json{{"error", out_of_memory}, {"not_run", not_run}};
  return j;
}

namespace {

// The rig's own run of one point; `label` ("incline = 9") names it in warnings.
SweepPoint run_rig_point(const std::string& rig, const RigCommon& c, const RigParams& p, const std::string& label) {
  SweepPoint pt;
  if (rig == "screening") {
    const ScreeningResult s = run_screening(c, p);
    pt.result = s.passing_percent;
    pt.details = s.to_json(c);
  } else {
    const PilingResult s = run_piling(c, p);
    pt.result = s.angle_mean_deg;
    pt.reliable = s.reliable;
    pt.details = s.to_json(c);
    pt.details.erase("fit");
    for (const auto& w : s.warnings) fmt::print(stderr, "warning: sweep {}: {}\n", label, w);
  }
  return pt;
}

}  // namespace

SweepResult run_sweep(const std::string& rig, const RigCommon& c, const RigParams& base, const std::string& param,
                      const std::vector<double>& values, double tolerance, const SweepPointRun& run_point) {
  if (rig != "screening" && rig != "piling")
    throw Error(fmt::format("sweep: unknown rig '{}' (use screening or piling)", shown(rig)));
  if (values.empty()) throw Error("sweep: --values is empty");
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw Error(fmt::format("sweep: --tolerance must be a number greater than zero, got {}", tolerance));
  if (!base.has(param)) {
    std::string names;
    for (const auto& p : base.all()) names += (names.empty() ? "" : ", ") + p.name;
    throw Error(fmt::format("sweep {}: unknown parameter '{}' (known: {})", rig, shown(param), names));
  }
  SweepResult r;
  r.rig = rig;
  r.param = param;
  r.tolerance = tolerance;
  r.metric = rig == "screening" ? "passing_percent" : "angle_mean_deg";
  for (const auto& p : base.all())
    if (p.name == param) r.unit = p.unit;
  auto point_params = [&](double value) {
    RigParams p = base;
    p.set_value(param, value);
    return p;
  };
  auto named = [&](double value) { return fmt::format("{} = {}", param, format_param_value(value, r.unit)); };
  // A value the rig refuses is a bad argument: said before any point runs, not after hours of them.
  for (double v : values) {
    try {
      if (rig == "screening") screening_config(c, point_params(v));
      else piling_config(c, point_params(v));
    } catch (const Error& e) {
      throw Error(fmt::format("sweep {}: {}: {}", rig, named(v), e.what()));
    }
  }
  // SIGINT/SIGTERM stop the sweep (docs/sweeps.md): between points too, not only in a run.
  StopSignals signals(c.handle_signals);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (const int sig = stop_signal(); sig != 0) {  // came after the last point's run, or before the first
      r.signal = sig;
      r.not_run.assign(values.begin() + static_cast<std::ptrdiff_t>(i), values.end());
      fmt::print(stderr, "sweep {}: stopped by {} before {}\n", rig, stop_signal_name(sig), named(values[i]));
      break;
    }
    const RigParams p = point_params(values[i]);
    RigCommon ci = c;
    if (!c.out_dir.empty()) ci.out_dir = (std::filesystem::path(c.out_dir) / fmt::format("{}_{:02d}", param, i)).string();
    SweepPoint pt;
    // A point that fails (no angle measured, a blow-up, an output that cannot be written) is
    // recorded and the sweep goes on; memory that runs out would run out again: it stops.
    try {
      pt = run_point ? run_point(ci, p) : run_rig_point(rig, ci, p, named(values[i]));
    } catch (const StoppedBySignal& e) {
      pt = SweepPoint();
      pt.interrupted = true;
      pt.error = fmt::format("interrupted: {}", e.what());
      pt.error_brief = fmt::format("interrupted by {}, no result", stop_signal_name(e.signal()));
      r.signal = e.signal();
    } catch (const OutOfMemoryError& e) {
      pt = SweepPoint();
      pt.error = e.what();
      pt.error_brief = "out of memory";
      r.out_of_memory = fmt::format("sweep {} stopped at {}: {}", rig, named(values[i]), e.what());
    } catch (const std::bad_alloc&) {
      // Outside the runner's steps (the rig's set-up: its seeds, their mass properties), which
      // turns its own into OutOfMemoryError: the same stop, the points so far written.
      pt = SweepPoint();
      pt.error = "out of memory while setting up the run";
      pt.error_brief = "out of memory";
      r.out_of_memory = fmt::format("sweep {} stopped at {}: {}", rig, named(values[i]), pt.error);
    } catch (const RigRunError& e) {
      pt = SweepPoint();
      pt.error = *e.what() ? e.what() : "the run failed (no message)";
      pt.error_brief = e.brief().empty() ? pt.error : e.brief();
    } catch (const Error& e) {
      pt = SweepPoint();
      pt.error = pt.error_brief = *e.what() ? e.what() : "the run failed (no message)";
    }
    pt.value = values[i];
    // Once per failed point, short: the full error goes into the CSV and JSON (it used to be
    // printed here, in the final error and, with --json, in the JSON on standard output).
    if (pt.interrupted || !r.out_of_memory.empty())
      fmt::print(stderr, "sweep {}: {}; the sweep stops\n", named(values[i]), pt.error_brief);
    else if (pt.failed())
      fmt::print(stderr, "sweep {}: failed ({}); going on with the next value\n", named(values[i]), pt.error_brief);
    else if (!c.quiet) fmt::print(stderr, "sweep {}: {} = {:.3f}\n", named(values[i]), r.metric, pt.result);
    r.points.push_back(std::move(pt));
    if (r.signal != 0 || !r.out_of_memory.empty()) {
      r.not_run.assign(values.begin() + static_cast<std::ptrdiff_t>(i) + 1, values.end());
      break;
    }
  }
  if (r.signal == 0) r.signal = stop_signal();  // after the last point's run: every point finished
  // "Stable from" over the points with a reliable result: an angle that is no piling angle says
  // nothing about where the piling angle stops changing (it used to count, and could be named
  // as the value from which the sweep is stable, or be the last result the band is around).
  std::vector<double> res, ran;
  for (const auto& p : r.points)
    if (p.counts_for_stability()) {
      res.push_back(p.result);
      ran.push_back(p.value);
    }
  if (res.size() >= 2) r.stable_from = ran[stable_from_index(res, tolerance)];
  return r;
}

void write_sweep_csv(const SweepResult& r, const std::string& path) {
  io::CsvWriter w(path, {r.param + (r.unit == "1" ? "" : " [" + r.unit + "]"), r.metric, "error", "reliable"});
  for (const auto& p : r.points) {
    if (!p.has_result()) w.row({p.value, std::string(), p.error, std::string()});
    else w.row({p.value, p.result, std::string(), p.reliable ? "true" : "false"});
  }
  w.finish();
}

namespace {

std::string axis_label(double v) { return fmt::format("{:.4g}", v); }

}  // namespace

std::string sweep_plot_note(const SweepResult& r) {
  std::string notes;
  // "Every point" only when each one failed: an interrupted point did not fail.
  if (r.failed() > 0)
    notes = r.failed() == r.points.size() ? fmt::format("every point failed ({}): no result to plot", r.failed())
                                          : fmt::format("x: {} of {} points failed (no result)", r.failed(), r.points.size());
  if (r.unreliable() > 0)
    notes += fmt::format("{}o: {} unreliable (not in 'stable from')", notes.empty() ? "" : "   ", r.unreliable());
  if (r.signal != 0)
    notes += fmt::format("{}stopped by {}{}", notes.empty() ? "" : "   ", stop_signal_name(r.signal),
                         r.not_run.empty() ? std::string() : fmt::format(", {} not run", r.not_run.size()));
  return notes;
}

void write_sweep_plot(const SweepResult& r, const std::string& path) {
  const int W = 900, H = 560, left = 90, right = 30, top = 60, bottom = 80;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto [shown_scale, unit] = shown_unit(r.unit);  // lengths drawn in mm
  std::vector<const SweepPoint*> ran, stable;  // every point with a result; those with a reliable one
  for (const auto& p : r.points)
    if (p.has_result()) ran.push_back(&p);
  for (const auto& p : r.points)
    if (p.counts_for_stability()) stable.push_back(&p);
  // The x axis spans every value (failed ones too), the y axis the results of the points that ran.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : r.points) {
    x0 = std::min(x0, p.value * shown_scale);
    x1 = std::max(x1, p.value * shown_scale);
  }
  for (const SweepPoint* p : ran) {
    y0 = std::min(y0, p->result);
    y1 = std::max(y1, p->result);
  }
  if (r.points.empty()) { x0 = 0; x1 = 1; }
  if (x1 - x0 < 1e-12) { x0 -= 1; x1 += 1; }
  // The band is around the last reliable result (the reference of "stable from").
  const double last = stable.empty() ? 0.0 : stable.back()->result;
  if (ran.empty()) { y0 = 0; y1 = 1; }
  else {
    const double ref = stable.empty() ? ran.back()->result : last;  // a tolerance's height at least
    y0 = std::min(y0, ref - r.tolerance);
    y1 = std::max(y1, ref + r.tolerance);
  }
  const double ypad = 0.1 * (y1 - y0 + 1e-9);
  y0 -= ypad;
  y1 += ypad;
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * (W - left - right); };
  auto py = [&](double y) { return H - bottom - (y - y0) / (y1 - y0) * (H - top - bottom); };
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200), blue(180, 90, 30), green(60, 160, 60), red(40, 40, 220),
      orange(0, 140, 255);
  // Tolerance band around the last reliable result.
  if (!stable.empty())
    cv::rectangle(img, cv::Point(left, static_cast<int>(py(last + r.tolerance))),
                  cv::Point(W - right, static_cast<int>(py(last - r.tolerance))), cv::Scalar(225, 240, 225),
                  cv::FILLED);
  for (int k = 0; k <= 5; ++k) {
    const double yv = y0 + (y1 - y0) * k / 5, xv = x0 + (x1 - x0) * k / 5;
    const int yy = static_cast<int>(py(yv)), xx = static_cast<int>(px(xv));
    if (!ran.empty()) {  // no result: no scale to label
      cv::line(img, cv::Point(left, yy), cv::Point(W - right, yy), grey, 1);
      cv::putText(img, axis_label(yv), cv::Point(8, yy + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    }
    cv::line(img, cv::Point(xx, H - bottom), cv::Point(xx, H - bottom + 6), black, 1);
    cv::putText(img, axis_label(xv), cv::Point(xx - 20, H - bottom + 24), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, cv::Point(left, top), cv::Point(W - right, H - bottom), black, 1);
  if (r.stable_from) {
    const int xx = static_cast<int>(px(*r.stable_from * shown_scale));
    cv::line(img, cv::Point(xx, top), cv::Point(xx, H - bottom), green, 2, cv::LINE_AA);
  }
  // The curve through the reliable results; an unreliable one is a hollow orange circle off it.
  auto at = [&](const SweepPoint& p) {
    return cv::Point(static_cast<int>(px(p.value * shown_scale)), static_cast<int>(py(p.result)));
  };
  std::vector<cv::Point> pts;
  for (const SweepPoint* p : stable) pts.push_back(at(*p));
  if (pts.size() >= 2) cv::polylines(img, pts, false, blue, 2, cv::LINE_AA);
  for (const auto& q : pts) cv::circle(img, q, 5, blue, cv::FILLED, cv::LINE_AA);
  for (const SweepPoint* p : ran)
    if (!p->reliable) cv::circle(img, at(*p), 6, orange, 2, cv::LINE_AA);
  // A failed point has no result: a red cross on the x axis at its value (an interrupted one: grey).
  for (const auto& p : r.points) {
    if (p.has_result()) continue;
    const int xx = static_cast<int>(px(p.value * shown_scale)), yy = H - bottom - 10;
    const cv::Scalar colour = p.interrupted ? cv::Scalar(128, 128, 128) : red;
    cv::line(img, cv::Point(xx - 7, yy - 7), cv::Point(xx + 7, yy + 7), colour, 2, cv::LINE_AA);
    cv::line(img, cv::Point(xx - 7, yy + 7), cv::Point(xx + 7, yy - 7), colour, 2, cv::LINE_AA);
  }
  const std::string title =
      fmt::format("{} sweep: {} vs {}{}", r.rig, r.metric, r.param,
                  r.stable_from ? fmt::format("  -  stable from {:g}{} (tolerance {:g})", *r.stable_from * shown_scale,
                                              unit.empty() ? "" : " " + unit, r.tolerance)
                                : std::string());
  cv::putText(img, title, cv::Point(left, 30), cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  const std::string notes = sweep_plot_note(r);
  if (!notes.empty())
    cv::putText(img, notes, cv::Point(left, 50), cv::FONT_HERSHEY_SIMPLEX, 0.5, r.failed() > 0 ? red : orange, 1,
                cv::LINE_AA);
  cv::putText(img, r.param + (unit.empty() ? "" : " [" + unit + "]"), cv::Point(W / 2 - 60, H - 25),
              cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw Error(fmt::format("sweep: cannot write '{}'", path));
}

}  // namespace soydem::rigs
