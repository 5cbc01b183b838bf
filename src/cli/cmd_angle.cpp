// `soydem angle PHOTO`: piling angle of a front-view photograph or rendered snapshot.
#include "cli/commands.hpp"
#include "soydem/angle.hpp"

#include <fmt/core.h>

#include <charconv>
#include <sstream>

namespace soydem::cli {
namespace {

std::optional<int> parse_threshold(const std::string& text) {
  if (text == "otsu" || text == "Otsu" || text == "OTSU") return std::nullopt;
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < 0 || value > 255)
    throw Error(fmt::format("--threshold must be 'otsu' or an integer 0..255, got '{}'", text));
  return value;
}

cv::Rect parse_crop(const std::string& text) {
  int v[4];
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (int i = 0; i < 4; ++i) {
    const auto [next, ec] = std::from_chars(p, end, v[i]);
    const bool separator_ok = i < 3 ? (next != end && *next == ',') : next == end;
    if (ec != std::errc() || !separator_ok)
      throw Error(fmt::format("--crop must be x,y,w,h (four integers, pixels), got '{}'", text));
    p = next + 1;
  }
  if (v[0] < 0 || v[1] < 0 || v[2] <= 0 || v[3] <= 0)
    throw Error(fmt::format("--crop x,y must be >= 0 and w,h > 0, got '{}'", text));
  return {v[0], v[1], v[2], v[3]};
}

struct AngleArgs {
  std::string photo;
  std::string threshold = "otsu";
  bool invert = false;
  std::string crop;
  double exclude = 0.1;
  bool split_centre = false;
  double pixel_aspect = 1.0;
  int median_px = 0;
  int morph_px = 0;
  double min_r2 = 0.5;
  bool json = false;
  std::string debug_image;
};

void run_angle(const AngleArgs& a) {
  AngleOptions options;
  options.threshold = parse_threshold(a.threshold);
  options.invert = a.invert;
  if (!a.crop.empty()) options.crop = parse_crop(a.crop);
  if (!(a.exclude >= 0 && a.exclude <= 0.45))
    throw Error(fmt::format("--exclude must be a fraction in [0, 0.45], got {}", a.exclude));
  options.exclude_wall_fraction = options.exclude_slot_fraction = a.exclude;
  options.split = a.split_centre ? SplitRule::centre : SplitRule::valley;
  options.pixel_aspect = a.pixel_aspect;
  options.median_px = a.median_px;
  options.morph_px = a.morph_px;

  if (!(a.min_r2 >= 0 && a.min_r2 <= 1)) throw Error(fmt::format("--min-r2 must be in [0, 1], got {}", a.min_r2));

  const cv::Mat image = read_angle_image(a.photo);
  const AngleResult result = measure_piling_angle(image, options, a.photo);
  if (!a.debug_image.empty()) write_angle_debug_image(a.debug_image, result);
  // An outline that is no straight slope (noise, clutter, the wrong threshold) still gives a
  // line; its R^2 says the line means nothing. Such a result is refused rather than printed.
  for (const auto& [name, f] : {std::pair{"left", &result.left}, std::pair{"right", &result.right}})
    if (!(f->r_squared >= a.min_r2))
      throw Error(fmt::format(
          "{}: the {} slope is not a straight line: R^2 = {:.3f} (at least {:g} needed, --min-r2), angle {:.2f} deg, "
          "rms {:.2f} px over {} points; check --crop, --threshold and --invert with --debug-image",
          a.photo, name, f->r_squared, a.min_r2, f->angle_deg, f->rms_residual_px, f->points));

  if (a.json) {
    fmt::print("{}\n", angle_result_to_json(result).dump(2));
    return;
  }
  fmt::print("{}: threshold {:.0f}{}, analysed {}x{} at ({}, {})\n", a.photo, result.threshold,
             result.otsu ? " (Otsu)" : "", result.analysed.width, result.analysed.height,
             result.analysed.x, result.analysed.y);
  fmt::print("{:<6} {:>10} {:>8} {:>10} {:>7}\n", "side", "angle deg", "R^2", "rms px", "points");
  for (const auto& [name, f] : {std::pair{"left", &result.left}, std::pair{"right", &result.right}})
    fmt::print("{:<6} {:>10.2f} {:>8.4f} {:>10.2f} {:>7}\n", name, f->angle_deg, f->r_squared,
               f->rms_residual_px, f->points);
  fmt::print("{:<6} {:>10.2f}\n", "mean", result.angle_mean_deg);
}

const CommandRegistrar registrar("angle", [](CLI::App& app) {
  auto args = std::make_shared<AngleArgs>();
  CLI::App* cmd = app.add_subcommand(
      "angle", "Measure the piling angle (left, right, mean) on a front-view photo or snapshot");
  cmd->add_option("PHOTO", args->photo, "Image file (PNG, JPEG, TIFF, ...)")->required();
  cmd->add_option("--threshold", args->threshold,
                  "Grey threshold 0..255, or 'otsu' (default) for the automatic one");
  cmd->add_flag("--invert", args->invert, "Material is dark on a light background");
  cmd->add_option("--crop", args->crop, "Analyse only x,y,w,h (pixels), e.g. the inner box");
  cmd->add_option("--exclude", args->exclude,
                  "Fraction of each slope dropped at the wall and at the slot end (default 0.1)");
  cmd->add_flag("--split-centre", args->split_centre,
                "Split the slopes at the image centre instead of the valley");
  cmd->add_option("--pixel-aspect", args->pixel_aspect,
                  "Physical pixel width / height, 0.01..100 (default 1, square pixels)");
  cmd->add_option("--median", args->median_px, "Median filter aperture: 0 auto (default), 1 off, odd 3..255");
  cmd->add_option("--morph", args->morph_px, "Opening/closing kernel size: 0 auto (default), 1 off, 2..255");
  cmd->add_option("--min-r2", args->min_r2,
                  "Refuse the result (exit 2) when a slope's fit has R^2 below this, 0..1 (default 0.5)");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of the table");
  cmd->add_option("--debug-image", args->debug_image,
                  "Write the binarised image with outline and fitted lines to this file")
      ->check(non_empty_path());
  cmd->callback([args] { run_angle(*args); });
});

}  // namespace
}  // namespace soydem::cli
