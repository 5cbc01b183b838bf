// Piling-angle measurement on a front-view image: grey -> median -> threshold (Otsu or fixed)
// -> opening/closing -> keep the large connected components -> upper outline per column ->
// split into two slopes -> exclude the slope ends -> robust line fit (Huber) per slope.
#include "soydem/angle.hpp"

#include <fmt/core.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace soydem {
namespace {

// `text` when the caller's user has soydem angle's options, else nothing.
std::string hint(const AngleOptions& o, const char* text) { return o.option_hints ? text : ""; }

int odd_at_least_3(double v) {
  int k = std::max(3, static_cast<int>(std::lround(v)));
  return k % 2 == 1 ? k : k + 1;
}

// Scale-aware default aperture: about 1/150 of the shorter image side.
int auto_aperture(const cv::Mat& m) { return odd_at_least_3(std::min(m.rows, m.cols) / 150.0); }

void validate(const AngleOptions& o, const std::string& source) {
  auto bad = [&](const std::string& what) {
    throw Error(fmt::format("{}: angle option {}", source, what));
  };
  if (o.threshold && (*o.threshold < 0 || *o.threshold > 255))
    bad(fmt::format("threshold (--threshold) must be 0..255 or otsu, got {}", *o.threshold));
  if (o.median_px < 0 || o.median_px > kMaxAperturePx || (o.median_px > 1 && o.median_px % 2 == 0))
    bad(fmt::format("median_px (--median) must be 0 (auto), 1 (off) or an odd number 3..{}, got {}",
                    kMaxAperturePx, o.median_px));
  if (o.morph_px < 0 || o.morph_px > kMaxAperturePx)
    bad(fmt::format("morph_px (--morph) must be 0 (auto), 1 (off) or 2..{}, got {}", kMaxAperturePx,
                    o.morph_px));
  if (!(o.min_component_fraction > 0 && o.min_component_fraction <= 1))
    bad(fmt::format("min_component_fraction must be in (0, 1], got {}",
                    o.min_component_fraction));
  for (auto [name, f] : {std::pair{"exclude_wall_fraction (--exclude)", o.exclude_wall_fraction},
                         std::pair{"exclude_slot_fraction (--exclude)", o.exclude_slot_fraction}})
    if (!(f >= 0 && f <= 0.45)) bad(fmt::format("{} must be in [0, 0.45], got {}", name, f));
  if (!(o.pixel_aspect >= kMinPixelAspect && o.pixel_aspect <= kMaxPixelAspect))
    bad(fmt::format("pixel_aspect (--pixel-aspect) must be in [{:g}, {:g}], got {}", kMinPixelAspect,
                    kMaxPixelAspect, o.pixel_aspect));
  if (o.min_points < 2) bad(fmt::format("min_points must be >= 2, got {}", o.min_points));
}

cv::Mat to_grey8(const cv::Mat& image, const std::string& source) {
  cv::Mat depth8;
  if (image.depth() == CV_8U)
    depth8 = image;
  else if (image.depth() == CV_16U)
    image.convertTo(depth8, CV_8U, 1.0 / 257.0);
  else {
    cv::Mat clean = image.clone();
    if (clean.depth() == CV_32F || clean.depth() == CV_64F) cv::patchNaNs(clean, 0);
    cv::normalize(clean, depth8, 0, 255, cv::NORM_MINMAX, CV_8U);
  }
  cv::Mat grey;
  switch (depth8.channels()) {
    case 1: grey = depth8.clone(); break;
    case 3: cv::cvtColor(depth8, grey, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(depth8, grey, cv::COLOR_BGRA2GRAY); break;
    default:
      throw Error(fmt::format("{}: images with {} channels are not supported (need 1, 3 or 4)",
                              source, depth8.channels()));
  }
  return grey;
}

// Keeps every 8-connected component at least `fraction` of the largest one: once the slot
// has drained, the two heaps are separate components and both are wanted; specks are not.
cv::Mat keep_large_components(const cv::Mat& binary, double fraction, int& kept) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  int largest = 0;
  for (int i = 1; i < n; ++i) largest = std::max(largest, stats.at<int>(i, cv::CC_STAT_AREA));
  std::vector<unsigned char> keep(n, 0);
  kept = 0;
  for (int i = 1; i < n; ++i)
    if (largest > 0 && stats.at<int>(i, cv::CC_STAT_AREA) >= fraction * largest) {
      keep[i] = 255;
      ++kept;
    }
  cv::Mat mask(binary.size(), CV_8UC1);
  for (int r = 0; r < binary.rows; ++r) {
    const int* lab = labels.ptr<int>(r);
    unsigned char* out = mask.ptr<unsigned char>(r);
    for (int c = 0; c < binary.cols; ++c) out[c] = keep[lab[c]];
  }
  return mask;
}

std::vector<double> running_median(const std::vector<double>& v, int first, int last, int window) {
  std::vector<double> out(v.size(), 0.0);
  const int half = window / 2;
  std::vector<double> buf;
  for (int c = first; c <= last; ++c) {
    const int a = std::max(first, c - half), b = std::min(last, c + half);
    buf.assign(v.begin() + a, v.begin() + b + 1);
    std::nth_element(buf.begin(), buf.begin() + buf.size() / 2, buf.end());
    out[c] = buf[buf.size() / 2];
  }
  return out;
}

struct Run {
  int start, end;  // inclusive
};

// Fits one slope. `toward_wall` is -1 for the left slope (wall at small x), +1 for the right.
// `no_slope` explains (in an error) why the slope has no room, when the caller knows.
SlopeFit fit_slope(const char* side, int wall, int slot, int toward_wall,
                   const std::vector<int>& outline_row, int rows, const AngleOptions& o,
                   const std::string& source, const std::string& no_slope) {
  SlopeFit fit;
  fit.wall_column = wall;
  fit.slot_column = slot;
  const double length = std::abs(slot - wall);
  // Columns along the slope from slot to wall: [slot + ex_slot*L, wall - ex_wall*L].
  const double from_slot = o.exclude_slot_fraction * length;
  const double from_wall = o.exclude_wall_fraction * length;
  int lo, hi;
  if (toward_wall < 0) {
    lo = static_cast<int>(std::ceil(wall + from_wall));
    hi = static_cast<int>(std::floor(slot - from_slot));
  } else {
    lo = static_cast<int>(std::ceil(slot + from_slot));
    hi = static_cast<int>(std::floor(wall - from_wall));
  }
  std::vector<cv::Point2f> pts;
  for (int c = std::max(lo, 0); c <= hi && c < static_cast<int>(outline_row.size()); ++c)
    if (outline_row[c] >= 0)
      pts.emplace_back(static_cast<float>(c * o.pixel_aspect),
                       static_cast<float>(rows - outline_row[c]));  // y up
  fit.points = static_cast<int>(pts.size());
  fit.first_fit_column = lo;
  fit.last_fit_column = hi;
  if (fit.points < o.min_points)
    throw Error(fmt::format(
        "{}: the {} slope has only {} outline point{} (columns {}..{} after excluding {:.0f}% at "
        "the wall and {:.0f}% at the slot; at least {} needed){}{}",
        source, side, fit.points, fit.points == 1 ? "" : "s", lo, hi, 100 * o.exclude_wall_fraction,
        100 * o.exclude_slot_fraction, o.min_points, no_slope,
        hint(o, "; check --crop, --threshold, --invert and --exclude (--debug-image shows the outline)")));

  cv::Vec4f line;
  cv::fitLine(pts, line, cv::DIST_HUBER, 0, 0.01, 0.01);
  double vx = line[0], vy = line[1];
  const double x0 = line[2], y0 = line[3];
  if (vx < 0) vx = -vx, vy = -vy;
  const double rising_right_deg = std::atan2(vy, vx) * 180.0 / kPi;
  fit.angle_deg = toward_wall > 0 ? rising_right_deg : -rising_right_deg;

  double mean_y = 0;
  for (const auto& p : pts) mean_y += p.y;
  mean_y /= pts.size();
  double ss_tot = 0, ss_res = 0, ss_perp = 0;
  const bool vertical = vx < 1e-12;
  for (const auto& p : pts) {
    const double perp = -vy * (p.x - x0) + vx * (p.y - y0);
    ss_perp += perp * perp;
    const double e = vertical ? perp : p.y - (y0 + vy / vx * (p.x - x0));
    ss_res += e * e;
    ss_tot += (p.y - mean_y) * (p.y - mean_y);
  }
  fit.rms_residual_px = std::sqrt(ss_perp / pts.size());
  // A perfectly flat, perfectly fitted outline has no variance to explain: call it R^2 = 1.
  fit.r_squared = ss_tot > 0 ? 1.0 - ss_res / ss_tot : (ss_res < 1e-12 ? 1.0 : 0.0);

  if (!std::isfinite(fit.angle_deg) || !std::isfinite(fit.r_squared) || !std::isfinite(fit.rms_residual_px))
    throw Error(fmt::format(
        "{}: the line fitted to the {} slope is degenerate (angle {}, R^2 {}, rms {} px over {} points){}",
        source, side, fit.angle_deg, fit.r_squared, fit.rms_residual_px, fit.points,
        hint(o, "; check --pixel-aspect, --crop and --threshold")));

  auto row_at = [&](int c) {
    const double x = c * o.pixel_aspect;
    const double y = vertical ? y0 : y0 + vy / vx * (x - x0);
    return cv::Point2d(c, rows - y);
  };
  fit.line_start = row_at(lo);
  fit.line_end = row_at(hi);
  return fit;
}

}  // namespace

AngleResult measure_piling_angle(const cv::Mat& image, const AngleOptions& o,
                                 const std::string& source) {
  validate(o, source);
  if (image.empty()) throw Error(fmt::format("{}: the image is empty", source));
  AngleResult result;
  result.analysed = cv::Rect(0, 0, image.cols, image.rows);
  if (o.crop) {
    const cv::Rect& c = *o.crop;
    if (c.width <= 0 || c.height <= 0 || c.x < 0 || c.y < 0 || c.x + c.width > image.cols ||
        c.y + c.height > image.rows)
      throw Error(fmt::format(
          "{}: crop (--crop) x={},y={},w={},h={} is not inside the {}x{} image", source, c.x, c.y,
          c.width, c.height, image.cols, image.rows));
    result.analysed = c;
  }
  const double pixels = static_cast<double>(result.analysed.width) * result.analysed.height;
  if (pixels > kMaxAnglePixels)
    throw Error(fmt::format(
        "{}: the {} is {} x {} = {:.3g} pixels, more than the 10^8 the measurement analyses (its "
        "clean-up takes minutes above that){}",
        source, o.crop ? "crop (--crop)" : "image", result.analysed.width, result.analysed.height, pixels,
        hint(o, "; crop it to the inner box with --crop or scale the image down (a photo of the box needs "
                "a few million pixels)")));
  cv::Mat grey = to_grey8(image(result.analysed), source);

  const int median = o.median_px == 0 ? auto_aperture(grey) : o.median_px;
  if (median > 1) cv::medianBlur(grey, grey, median);

  cv::Mat binary;
  int type = o.invert ? cv::THRESH_BINARY_INV : cv::THRESH_BINARY;
  if (!o.threshold) type |= cv::THRESH_OTSU;
  result.otsu = !o.threshold;
  result.threshold = cv::threshold(grey, binary, o.threshold.value_or(0), 255, type);

  const int morph = o.morph_px == 0 ? auto_aperture(grey) : o.morph_px;
  if (morph > 1) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(morph, morph));
    cv::morphologyEx(binary, binary, cv::MORPH_OPEN, kernel);
    cv::morphologyEx(binary, binary, cv::MORPH_CLOSE, kernel);
  }
  int components = 0;
  result.binary = keep_large_components(binary, o.min_component_fraction, components);
  if (components == 0)
    throw Error(fmt::format(
        "{}: no material found (threshold {:.0f}{}, material {} than the threshold){}", source,
        result.threshold, result.otsu ? " by Otsu" : "", o.invert ? "darker" : "brighter",
        hint(o, "; try --invert, --threshold or --crop")));

  const int rows = result.binary.rows, cols = result.binary.cols;
  result.outline_row.assign(cols, -1);
  int columns_left = cols;
  for (int r = 0; r < rows && columns_left > 0; ++r) {
    const unsigned char* p = result.binary.ptr<unsigned char>(r);
    for (int c = 0; c < cols; ++c)
      if (p[c] && result.outline_row[c] < 0) {
        result.outline_row[c] = r;
        --columns_left;
      }
  }
  const int with_outline = cols - columns_left;
  const int at_top = static_cast<int>(
      std::count(result.outline_row.begin(), result.outline_row.end(), 0));
  if (2 * at_top > with_outline)
    throw Error(fmt::format(
        "{}: material reaches the top edge of the image in {} of {} columns, so the background "
        "was probably taken as material or the crop cuts the heaps off{}",
        source, at_top, with_outline, hint(o, "; try --invert, --threshold or --crop")));

  // Height profile (y up, pixels) and the columns holding material.
  std::vector<double> height(cols, 0.0);
  for (int c = 0; c < cols; ++c)
    if (result.outline_row[c] >= 0) height[c] = rows - result.outline_row[c];
  int first = 0, last = cols - 1;
  while (height[first] == 0) ++first;
  while (height[last] == 0) --last;

  // The valley floor (or empty slot) is the band of columns within a small tolerance of the
  // lowest smoothed height; the median smoothing ignores single-column gaps between seeds.
  const std::vector<double> smooth =
      running_median(height, first, last, odd_at_least_3(cols / 100.0));
  const auto [lo_it, hi_it] = std::minmax_element(smooth.begin() + first, smooth.begin() + last + 1);
  const double band = *lo_it + std::max(2.0, 0.05 * (*hi_it - *lo_it));
  std::vector<Run> low_runs;
  for (int c = first; c <= last; ++c) {
    if (smooth[c] > band) continue;
    if (!low_runs.empty() && low_runs.back().end == c - 1)
      low_runs.back().end = c;
    else
      low_runs.push_back({c, c});
  }
  auto distance = [](const Run& run, int c) {
    return c < run.start ? run.start - c : (c > run.end ? c - run.end : 0);
  };
  int left_slot, right_slot;
  if (o.split == SplitRule::valley) {
    const int centre = (first + last) / 2;
    const Run* best = &low_runs.front();
    for (const Run& run : low_runs)
      if (distance(run, centre) < distance(*best, centre)) best = &run;
    result.split_column = (best->start + best->end) / 2;
    left_slot = best->start;
    right_slot = best->end;
  } else {
    result.split_column = cols / 2;
    left_slot = right_slot = result.split_column;
    for (const Run& run : low_runs)
      if (distance(run, result.split_column) == 0) left_slot = run.start, right_slot = run.end;
  }

  // A low part of the outline that reaches an end of the material leaves no slope on that
  // side: a level layer, a single heap, or a mound (high in the middle), whose valley-rule
  // split falls at an edge.
  auto no_slope = [&](const char* side, bool at_end) -> std::string {
    if (!at_end) return "";
    return fmt::format(
        ": the low part of the outline (columns {}..{}, where the two slopes should meet) reaches the {} end of the "
        "material (column {}), so there is no {} slope: the image shows a level layer, a single heap or a mound "
        "(high in the middle) rather than the two slopes of a drained box{}",
        left_slot, right_slot, side, side[0] == 'l' ? first : last, side,
        hint(o, "; a mound is measured with --split-centre (split at the image centre, its sides get negative angles)"));
  };
  result.left = fit_slope("left", first, left_slot, -1, result.outline_row, rows, o, source,
                          no_slope("left", left_slot <= first));
  result.right = fit_slope("right", last, right_slot, +1, result.outline_row, rows, o, source,
                           no_slope("right", right_slot >= last));
  result.angle_mean_deg = 0.5 * (result.left.angle_deg + result.right.angle_deg);
  return result;
}

cv::Mat read_angle_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error(fmt::format("image file '{}' does not exist", path));
  if (std::filesystem::is_directory(path, ec))
    throw Error(fmt::format("image file '{}' is a directory", path));
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    // A header announcing more pixels than OpenCV decodes (2^30) gave OpenCV's own assertion text.
    if (e.err.find("CV_IO_MAX_IMAGE_PIXELS") != std::string::npos)
      throw Error(fmt::format("cannot read image '{}': its header announces more pixels than OpenCV decodes (at most "
                              "2^30 = 1073741824); a damaged file, or an image far larger than a photo of the box",
                              path));
    throw Error(fmt::format("cannot read image '{}': {}", path, e.what()));
  }
  if (image.empty())
    throw Error(fmt::format("cannot read image '{}': not readable or not an image format "
                            "OpenCV can decode",
                            path));
  return image;
}

cv::Mat draw_angle_debug(const AngleResult& result) {
  cv::Mat out;
  if (result.binary.empty()) return out;
  cv::cvtColor(result.binary, out, cv::COLOR_GRAY2BGR);
  const int thick = std::max(1, out.cols / 400);
  const cv::Scalar green(0, 200, 0), orange(0, 140, 255), red(0, 0, 255), blue(255, 80, 0);
  auto fitted = [&](int c) {
    return (c >= result.left.first_fit_column && c <= result.left.last_fit_column) ||
           (c >= result.right.first_fit_column && c <= result.right.last_fit_column);
  };
  for (int c = 0; c < static_cast<int>(result.outline_row.size()); ++c)
    if (result.outline_row[c] >= 0)
      cv::circle(out, cv::Point(c, result.outline_row[c]), thick, fitted(c) ? green : orange,
                 cv::FILLED);
  cv::line(out, cv::Point(result.split_column, 0), cv::Point(result.split_column, out.rows - 1),
           blue, thick);
  for (const SlopeFit* f : {&result.left, &result.right})
    cv::line(out, cv::Point(cvRound(f->line_start.x), cvRound(f->line_start.y)),
             cv::Point(cvRound(f->line_end.x), cvRound(f->line_end.y)), red, 2 * thick,
             cv::LINE_AA);
  const double scale = std::max(0.4, out.cols / 1200.0);
  cv::putText(out,
              fmt::format("left {:.2f}  right {:.2f}  mean {:.2f} deg", result.left.angle_deg,
                          result.right.angle_deg, result.angle_mean_deg),
              cv::Point(10, static_cast<int>(10 + 25 * scale)), cv::FONT_HERSHEY_SIMPLEX, scale,
              red, thick, cv::LINE_AA);
  return out;
}

void write_angle_debug_image(const std::string& path, const AngleResult& result) {
  const cv::Mat picture = draw_angle_debug(result);
  bool ok = false;
  try {
    ok = !picture.empty() && cv::imwrite(path, picture);
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("cannot write debug image '{}': {}", path, e.what()));
  }
  if (!ok) throw Error(fmt::format("cannot write debug image '{}'", path));
}

nlohmann::json angle_result_to_json(const AngleResult& r) {
  auto side = [](const SlopeFit& f) {
    return nlohmann::json{{"angle_deg", f.angle_deg},
                          {"r_squared", f.r_squared},
                          {"rms_residual_px", f.rms_residual_px},
                          {"points", f.points},
                          {"wall_column", f.wall_column},
                          {"slot_column", f.slot_column},
                          {"first_fit_column", f.first_fit_column},
                          {"last_fit_column", f.last_fit_column},
                          {"line_start", {f.line_start.x, f.line_start.y}},
                          {"line_end", {f.line_end.x, f.line_end.y}}};
  };
  return nlohmann::json{
      {"angle_left_deg", r.left.angle_deg},
      {"angle_right_deg", r.right.angle_deg},
      {"angle_mean_deg", r.angle_mean_deg},
      {"threshold", r.threshold},
      {"otsu", r.otsu},
      {"split_column", r.split_column},
      {"analysed",
       {{"x", r.analysed.x}, {"y", r.analysed.y}, {"width", r.analysed.width},
        {"height", r.analysed.height}}},
      {"fit", {{"left", side(r.left)}, {"right", side(r.right)}}}};
}

}  // namespace soydem
