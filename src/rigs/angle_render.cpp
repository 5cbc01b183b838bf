// Front view of spheres for the piling-angle measurement (orthographic projection along y).
#include "soydem/angle.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace soydem {

namespace {

cv::Size checked_image_size(const FrontViewWindow& window, double pixels_per_metre) {
  if (!(pixels_per_metre > 0) || !std::isfinite(pixels_per_metre))
    throw Error(fmt::format("render_front_view: pixels_per_metre must be > 0, got {}",
                            pixels_per_metre));
  const double width_m = window.x_max - window.x_min;
  const double height_m = window.z_max - window.z_min;
  if (!(width_m > 0) || !(height_m > 0) || !std::isfinite(width_m) || !std::isfinite(height_m))
    throw Error(fmt::format(
        "render_front_view: empty window x [{}, {}], z [{}, {}] (need x_max > x_min, z_max > z_min)",
        window.x_min, window.x_max, window.z_min, window.z_max));
  const auto [cols, rows] = front_view_pixels(window, pixels_per_metre);
  if (cols * rows > kMaxFrontViewPixels)
    throw Error(fmt::format("render_front_view: a {:.0f} x {:.0f} pixel image is too large; "
                            "lower pixels_per_metre",
                            cols, rows));
  return {static_cast<int>(cols), static_cast<int>(rows)};
}

// Paints the pixels of `row` whose centres lie in [x_lo, x_hi] (pixel units).
void fill_span(cv::Mat& image, int row, double x_lo, double x_hi) {
  const int c0 = std::max(0, static_cast<int>(std::ceil(x_lo - 0.5)));
  const int c1 = std::min(image.cols - 1, static_cast<int>(std::floor(x_hi - 0.5)));
  if (c1 >= c0) std::fill_n(image.ptr<unsigned char>(row) + c0, c1 - c0 + 1, 255);
}

}  // namespace

std::pair<double, double> front_view_pixels(const FrontViewWindow& window, double pixels_per_metre) {
  return {std::ceil((window.x_max - window.x_min) * pixels_per_metre - 1e-9),
          std::ceil((window.z_max - window.z_min) * pixels_per_metre - 1e-9)};
}

cv::Mat render_front_view(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                          const FrontViewWindow& window, double pixels_per_metre) {
  if (centers.size() != radii.size())
    throw Error(fmt::format("render_front_view: {} centres but {} radii", centers.size(),
                            radii.size()));
  cv::Mat image(checked_image_size(window, pixels_per_metre), CV_8UC1, cv::Scalar(0));

  // Discs are filled by hand, one row span at a time, with every pixel whose centre lies
  // inside the projected circle: cv::circle also paints its outline, which makes discs about
  // half a pixel too large. Pixel (row, col) has its centre at col + 0.5, row + 0.5.
  for (std::size_t i = 0; i < centers.size(); ++i) {
    const double r = radii[i];
    if (!(r > 0) || !std::isfinite(r) || !centers[i].allFinite())
      throw Error(fmt::format("render_front_view: sphere {} has radius {} or a non-finite centre",
                              i, r));
    const double cx = (centers[i].x() - window.x_min) * pixels_per_metre;
    const double cy = (window.z_max - centers[i].z()) * pixels_per_metre;
    const double r_px = r * pixels_per_metre;
    const int row_lo = std::max(0, static_cast<int>(std::ceil(cy - r_px - 0.5)));
    const int row_hi = std::min(image.rows - 1, static_cast<int>(std::floor(cy + r_px - 0.5)));
    for (int row = row_lo; row <= row_hi; ++row) {
      const double dy = row + 0.5 - cy;
      const double half = std::sqrt(std::max(0.0, r_px * r_px - dy * dy));
      fill_span(image, row, cx - half, cx + half);
    }
  }
  return image;
}

void draw_front_view_ellipsoids(cv::Mat& image, const std::vector<Vec3>& centers,
                                const std::vector<Mat3>& rotations,
                                const std::vector<Vec3>& semi_axes, const FrontViewWindow& window,
                                double pixels_per_metre) {
  if (centers.size() != rotations.size() || centers.size() != semi_axes.size())
    throw Error(fmt::format("draw_front_view_ellipsoids: {} centres, {} rotations, {} semi-axes",
                            centers.size(), rotations.size(), semi_axes.size()));
  const cv::Size size = checked_image_size(window, pixels_per_metre);
  if (image.size() != size || image.type() != CV_8UC1)
    throw Error(fmt::format("draw_front_view_ellipsoids: the image must be {}x{} 8-bit grey "
                            "for this window and scale",
                            size.width, size.height));
  for (std::size_t i = 0; i < centers.size(); ++i) {
    const Vec3& a = semi_axes[i];
    if (!(a.array() > 0).all() || !a.allFinite() || !centers[i].allFinite() ||
        !rotations[i].allFinite())
      throw Error(fmt::format("draw_front_view_ellipsoids: ellipsoid {} has semi-axes ({}, {}, {}) "
                              "or a non-finite centre/rotation",
                              i, a.x(), a.y(), a.z()));
    // Ellipsoid: d^T M d <= 1 with M = R diag(1/a^2) R^T (pixel units). Its shadow along y
    // is the ellipse u^T S u <= 1, u = (dx, dz), S the Schur complement of M_yy in M.
    const Vec3 a_px = a * pixels_per_metre;
    const Mat3 M = rotations[i] * a_px.cwiseInverse().cwiseAbs2().asDiagonal() *
                   rotations[i].transpose();
    const double sxx = M(0, 0) - M(0, 1) * M(1, 0) / M(1, 1);
    const double sxz = M(0, 2) - M(0, 1) * M(1, 2) / M(1, 1);
    const double szz = M(2, 2) - M(2, 1) * M(1, 2) / M(1, 1);
    const double det = sxx * szz - sxz * sxz;
    if (!(det > 0) || !(sxx > 0)) continue;  // degenerate (cannot happen for a valid rotation)
    const double half_height = std::sqrt(sxx / det);  // extent in z: sqrt((S^-1)_zz)
    const double cx = (centers[i].x() - window.x_min) * pixels_per_metre;
    const double cy = (window.z_max - centers[i].z()) * pixels_per_metre;
    const int row_lo = std::max(0, static_cast<int>(std::ceil(cy - half_height - 0.5)));
    const int row_hi = std::min(image.rows - 1, static_cast<int>(std::floor(cy + half_height - 0.5)));
    for (int row = row_lo; row <= row_hi; ++row) {
      const double dz = cy - (row + 0.5);  // image rows grow downwards, z upwards
      const double disc = sxz * sxz * dz * dz - sxx * (szz * dz * dz - 1);
      if (disc < 0) continue;
      const double root = std::sqrt(disc);
      fill_span(image, row, cx + (-sxz * dz - root) / sxx, cx + (-sxz * dz + root) / sxx);
    }
  }
}

}  // namespace soydem
