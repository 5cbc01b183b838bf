// Synthetic front views of a drained piling box for the angle-measurement tests: two
// triangular heaps against the end walls, with exactly known slope angles.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace soydem::test {

struct ValleySpec {
  int width = 880;   // 220 mm at 4 px/mm
  int height = 800;  // 200 mm
  double left_deg = 30, right_deg = 30;
  double slot_start = 360, slot_end = 520;  // the slopes meet the floor here (px)
  double floor_px = 0;                      // material left on the floor (0 = slot empty)
  int margin = 0;                           // background border around the box
  unsigned char material = 255, background = 0;
};

inline double deg2rad(double d) { return d * 3.14159265358979323846 / 180.0; }

// A pixel is material when its centre (x = col + 0.5, y = rows - row - 0.5, y up from the
// floor) lies under one of the slopes or in the floor layer. Rasterised by hand because
// cv::fillPoly's edges are off by about 0.1 degree, more than these tests should hide.
inline cv::Mat make_valley(const ValleySpec& s) {
  cv::Mat img(s.height + 2 * s.margin, s.width + 2 * s.margin, CV_8UC1,
              cv::Scalar(s.background));
  const double tan_left = std::tan(deg2rad(s.left_deg));
  const double tan_right = std::tan(deg2rad(s.right_deg));
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col) {
      const double x = col + 0.5, y = s.height - row - 0.5;
      const bool material = y <= s.floor_px ||
                            (x <= s.slot_start && y <= (s.slot_start - x) * tan_left) ||
                            (x >= s.slot_end && y <= (x - s.slot_end) * tan_right);
      if (material) img.at<unsigned char>(row + s.margin, col + s.margin) = s.material;
    }
  return img;
}

// A mound: one heap high in the middle, sides of `deg` falling to both image edges (the
// opposite of a drained box), rasterised like make_valley.
inline cv::Mat make_mound(int width, int height, double deg) {
  cv::Mat img(height, width, CV_8UC1, cv::Scalar(0));
  const double t = std::tan(deg2rad(deg));
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) {
      const double x = col + 0.5, y = height - row - 0.5;
      if (y <= (width / 2.0 - std::abs(x - width / 2.0)) * t) img.at<unsigned char>(row, col) = 255;
    }
  return img;
}

// Gaussian noise of standard deviation sigma plus salt-and-pepper on a fraction of pixels.
inline cv::Mat add_noise(const cv::Mat& img, double sigma, double salt_pepper, unsigned seed) {
  cv::Mat noisy;
  img.convertTo(noisy, CV_32F);
  cv::Mat gauss(img.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(gauss, cv::RNG::NORMAL, 0, sigma);
  noisy += gauss;
  cv::Mat out;
  noisy.convertTo(out, CV_8U);  // saturates
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c) {
      const double p = u(gen);
      if (p < salt_pepper / 2)
        out.at<unsigned char>(r, c) = 0;
      else if (p < salt_pepper)
        out.at<unsigned char>(r, c) = 255;
    }
  return out;
}

}  // namespace soydem::test
