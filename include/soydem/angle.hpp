// Piling-angle measurement the paper's way: a front view of the piling box (looking along y,
// across its width) is binarised, the upper outline of the material is extracted column by
// column, split into the left and right slopes, and a straight line is fitted to each slope
// with its ends (near the wall and near the slot) excluded. Works on rendered simulation
// snapshots (render_front_view) and on photographs of a lab test. See
// docs/piling-angle-measurement.md.
#pragma once

#include "soydem/types.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace soydem {

// The part of the x-z plane (metres) that a front view shows: usually the inner box.
struct FrontViewWindow {
  double x_min = 0, x_max = 0;
  double z_min = 0, z_max = 0;
};

// The largest image render_front_view makes, in pixels.
inline constexpr double kMaxFrontViewPixels = 1e8;

// Columns and rows of the front view of `window` at `pixels_per_metre` (each side rounded up:
// the size render_front_view makes).
std::pair<double, double> front_view_pixels(const FrontViewWindow& window, double pixels_per_metre);

// Orthographic projection along y of spheres (centres, radii in metres) into an 8-bit
// single-channel image: material 255 (white) on background 0 (black). Column 0 is x_min,
// row 0 is z_max (image "up" is +z). Pixels are square (pixels_per_metre in both
// directions). Spheres partly outside the window are clipped. Throws Error for mismatched
// sizes, a non-positive scale/radius, an empty window or an image larger than 10^8 pixels.
cv::Mat render_front_view(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                          const FrontViewWindow& window, double pixels_per_metre);

// Adds ellipsoids to an image made by render_front_view with the same window and scale
// (start from render_front_view({}, {}, window, ppm) for ellipsoids alone). Each has a
// centre, a rotation (principal frame -> world) and semi-axes (metres); its projection along
// y is the ellipse that bounds its shadow. Throws Error for mismatched sizes, non-positive
// semi-axes or an image whose size does not match the window and scale.
void draw_front_view_ellipsoids(cv::Mat& image, const std::vector<Vec3>& centers,
                                const std::vector<Mat3>& rotations,
                                const std::vector<Vec3>& semi_axes, const FrontViewWindow& window,
                                double pixels_per_metre);

// Where the left and right slopes are separated.
enum class SplitRule {
  valley,  // the middle of the low band (valley floor / empty slot) nearest the image centre
  centre,  // the middle column of the analysed image (crop = inner box, slot in the middle)
};

// The largest analysed region (the crop, or the whole image) measure_piling_angle accepts, in
// pixels: the automatic clean-up apertures grow with the image side, so the time grows faster
// than the pixel count (10^8 px: about 12 s and 0.85 GB; 4*10^8 px took minutes).
inline constexpr double kMaxAnglePixels = 1e8;

// Limits of the options (measure_piling_angle refuses values outside them): filter and kernel
// apertures up to 255 px, pixel aspect 1/100 .. 100.
inline constexpr int kMaxAperturePx = 255;
inline constexpr double kMinPixelAspect = 0.01, kMaxPixelAspect = 100.0;

struct AngleOptions {
  std::optional<int> threshold;  // fixed grey threshold 0..255; empty = Otsu
  bool invert = false;           // material is dark on a light background
  std::optional<cv::Rect> crop;  // analyse only this rectangle (x, y, width, height) in pixels
  int median_px = 0;             // median-filter aperture before thresholding; 0 = auto, 1 = off, odd 3..255
  int morph_px = 0;              // opening+closing kernel diameter; 0 = auto, 1 = off, 2..255
  // Connected components smaller than this fraction of the largest one are dropped (the two
  // heaps are separate components once the slot has drained, so both must be kept).
  double min_component_fraction = 0.1;
  double exclude_wall_fraction = 0.1;  // fraction of each slope's length dropped at the wall
  double exclude_slot_fraction = 0.1;  // ... and at the slot end
  SplitRule split = SplitRule::valley;
  // Physical width / height of one pixel (1 = square pixels), 0.01 .. 100. Image x is
  // multiplied by this.
  double pixel_aspect = 1.0;
  int min_points = 10;  // fewest outline points a side may be fitted with
  // Error messages end with the `soydem angle` options to try (--crop, --threshold, ...);
  // off for callers that have no such options (the piling rig's rendered front view).
  bool option_hints = true;
};

struct SlopeFit {
  double angle_deg = 0;  // > 0 when the slope rises towards its wall
  double r_squared = 0;  // of the outline heights about the fitted line
  double rms_residual_px = 0;  // RMS perpendicular distance of the points from the line
  int points = 0;              // outline points used in the fit
  int wall_column = 0, slot_column = 0;  // extent of the slope (analysed-image columns)
  int first_fit_column = 0, last_fit_column = 0;  // the part fitted after the exclusions
  // The fitted line at first/last_fit_column, in analysed-image pixel coordinates (x right,
  // y down), for drawing.
  cv::Point2d line_start, line_end;
};

struct AngleResult {
  SlopeFit left, right;
  double angle_mean_deg = 0;
  double threshold = 0;  // grey level used (material is > threshold, or <= with invert)
  bool otsu = true;
  int split_column = 0;
  cv::Rect analysed;  // the analysed region in input-image pixels (the crop, or all of it)
  cv::Mat binary;     // cleaned material mask of the analysed region, 255 = material
  std::vector<int> outline_row;  // per column: row of the topmost material pixel, -1 if none
};

// Measures both slopes of the image. `source` names the image in error messages.
// Throws Error for an empty image, a crop outside the image, an analysed region larger than
// kMaxAnglePixels, invalid options, no material,
// material filling the image top (wrong --invert?), a side with too few outline points, or a
// degenerate line fit (a non-finite angle, R^2 or residual).
AngleResult measure_piling_angle(const cv::Mat& image, const AngleOptions& options,
                                 const std::string& source = "image");

// Reads a photograph (any format OpenCV decodes); throws Error naming the file.
cv::Mat read_angle_image(const std::string& path);

// The binarised image (grey) with the outline (fitted part green, excluded part orange), the
// fitted lines (red), the split column (blue) and the angles written on it; BGR.
cv::Mat draw_angle_debug(const AngleResult& result);
// Writes draw_angle_debug(result) to `path`; throws Error if it cannot be written.
void write_angle_debug_image(const std::string& path, const AngleResult& result);

// {"angle_left_deg", "angle_right_deg", "angle_mean_deg", "threshold", "otsu",
//  "split_column", "analysed": {x,y,width,height}, "fit": {"left": {...}, "right": {...}}}
nlohmann::json angle_result_to_json(const AngleResult& result);

}  // namespace soydem
