// Calibration sweeps (docs/sweeps.md): one rig parameter varied, the others fixed.
#include "rigs/rig_support.hpp"
#include "soydem/io/csv.hpp"

#include <fmt/core.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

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

nlohmann::json SweepResult::to_json() const {
  nlohmann::json j;
  j["rig"] = rig;
  j["param"] = param;
  j["unit"] = unit;
  j["metric"] = metric;
  j["tolerance"] = tolerance;
  j["stable_from"] = stable_from ? nlohmann::json(*stable_from) : nlohmann::json(nullptr);
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : points) pts.push_back({{"value", p.value}, {"result", p.result}, {"details", p.details}});
  j["points"] = pts;
  return j;
}

SweepResult run_sweep(const std::string& rig, const RigCommon& c, const RigParams& base, const std::string& param,
                      const std::vector<double>& values, double tolerance) {
  if (rig != "screening" && rig != "piling")
    throw Error(fmt::format("sweep: unknown rig '{}' (use screening or piling)", rig));
  if (values.empty()) throw Error("sweep: --values is empty");
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw Error(fmt::format("sweep: --tolerance must be a number greater than zero, got {}", tolerance));
  if (!base.has(param)) {
    std::string names;
    for (const auto& p : base.all()) names += (names.empty() ? "" : ", ") + p.name;
    throw Error(fmt::format("sweep {}: unknown parameter '{}' (known: {})", rig, param, names));
  }
  SweepResult r;
  r.rig = rig;
  r.param = param;
  r.tolerance = tolerance;
  r.metric = rig == "screening" ? "passing_percent" : "angle_mean_deg";
  for (const auto& p : base.all())
    if (p.name == param) r.unit = p.unit;
  for (std::size_t i = 0; i < values.size(); ++i) {
    RigParams p = base;
    p.set_value(param, values[i]);
    RigCommon ci = c;
    if (!c.out_dir.empty()) ci.out_dir = (std::filesystem::path(c.out_dir) / fmt::format("{}_{:02d}", param, i)).string();
    SweepPoint pt;
    pt.value = values[i];
    if (rig == "screening") {
      const ScreeningResult s = run_screening(ci, p);
      pt.result = s.passing_percent;
      pt.details = s.to_json(ci);
    } else {
      const PilingResult s = run_piling(ci, p);
      pt.result = s.angle_mean_deg;
      pt.details = s.to_json(ci);
      pt.details.erase("fit");
      for (const auto& w : s.warnings) fmt::print(stderr, "warning: sweep {} = {:g}: {}\n", param, values[i], w);
    }
    if (!c.quiet) fmt::print(stderr, "sweep {} = {:g}: {} = {:.3f}\n", param, values[i], r.metric, pt.result);
    r.points.push_back(std::move(pt));
  }
  std::vector<double> res;
  for (const auto& p : r.points) res.push_back(p.result);
  if (r.points.size() >= 2) r.stable_from = r.points[stable_from_index(res, tolerance)].value;
  return r;
}

void write_sweep_csv(const SweepResult& r, const std::string& path) {
  io::CsvWriter w(path, {r.param + (r.unit == "1" ? "" : " [" + r.unit + "]"), r.metric});
  for (const auto& p : r.points) w.row(std::vector<double>{p.value, p.result});
  w.finish();
}

namespace {

std::string axis_label(double v) { return fmt::format("{:.4g}", v); }

}  // namespace

void write_sweep_plot(const SweepResult& r, const std::string& path) {
  const int W = 900, H = 560, left = 90, right = 30, top = 60, bottom = 80;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  if (r.points.empty()) throw Error("sweep plot: no points");
  const double shown_scale = r.unit == "m" ? 1e3 : 1.0;  // lengths drawn in mm
  const std::string unit = r.unit == "m" ? "mm" : (r.unit == "1" ? "" : r.unit);
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : r.points) {
    x0 = std::min(x0, p.value * shown_scale);
    x1 = std::max(x1, p.value * shown_scale);
    y0 = std::min(y0, p.result);
    y1 = std::max(y1, p.result);
  }
  const double last = r.points.back().result;
  y0 = std::min(y0, last - r.tolerance);
  y1 = std::max(y1, last + r.tolerance);
  if (x1 - x0 < 1e-12) { x0 -= 1; x1 += 1; }
  const double ypad = 0.1 * (y1 - y0 + 1e-9);
  y0 -= ypad;
  y1 += ypad;
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * (W - left - right); };
  auto py = [&](double y) { return H - bottom - (y - y0) / (y1 - y0) * (H - top - bottom); };
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200), blue(180, 90, 30), green(60, 160, 60);
  // Tolerance band around the last result.
  cv::rectangle(img, cv::Point(left, static_cast<int>(py(last + r.tolerance))),
                cv::Point(W - right, static_cast<int>(py(last - r.tolerance))), cv::Scalar(225, 240, 225), cv::FILLED);
  for (int k = 0; k <= 5; ++k) {
    const double yv = y0 + (y1 - y0) * k / 5, xv = x0 + (x1 - x0) * k / 5;
    const int yy = static_cast<int>(py(yv)), xx = static_cast<int>(px(xv));
    cv::line(img, cv::Point(left, yy), cv::Point(W - right, yy), grey, 1);
    cv::putText(img, axis_label(yv), cv::Point(8, yy + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    cv::line(img, cv::Point(xx, H - bottom), cv::Point(xx, H - bottom + 6), black, 1);
    cv::putText(img, axis_label(xv), cv::Point(xx - 20, H - bottom + 24), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, cv::Point(left, top), cv::Point(W - right, H - bottom), black, 1);
  if (r.stable_from) {
    const int xx = static_cast<int>(px(*r.stable_from * shown_scale));
    cv::line(img, cv::Point(xx, top), cv::Point(xx, H - bottom), green, 2, cv::LINE_AA);
  }
  std::vector<cv::Point> pts;
  for (const auto& p : r.points) pts.emplace_back(static_cast<int>(px(p.value * shown_scale)), static_cast<int>(py(p.result)));
  cv::polylines(img, pts, false, blue, 2, cv::LINE_AA);
  for (const auto& q : pts) cv::circle(img, q, 5, blue, cv::FILLED, cv::LINE_AA);
  const std::string title =
      fmt::format("{} sweep: {} vs {}{}", r.rig, r.metric, r.param,
                  r.stable_from ? fmt::format("  -  stable from {:g}{} (tolerance {:g})", *r.stable_from * shown_scale,
                                              unit.empty() ? "" : " " + unit, r.tolerance)
                                : std::string());
  cv::putText(img, title, cv::Point(left, 35), cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  cv::putText(img, r.param + (unit.empty() ? "" : " [" + unit + "]"), cv::Point(W / 2 - 60, H - 25),
              cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw Error(fmt::format("sweep: cannot write '{}'", path));
}

}  // namespace soydem::rigs
