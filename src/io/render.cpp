#include "soydem/io/render.hpp"

#include "soydem/io/file_output.hpp"

#include <fmt/core.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>

namespace soydem::io {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

int cv_colormap(ColorMap m) {
  switch (m) {
    case ColorMap::Viridis: return cv::COLORMAP_VIRIDIS;
    case ColorMap::Plasma: return cv::COLORMAP_PLASMA;
    case ColorMap::Inferno: return cv::COLORMAP_INFERNO;
    case ColorMap::Turbo: return cv::COLORMAP_TURBO;
    case ColorMap::Jet: return cv::COLORMAP_JET;
  }
  return cv::COLORMAP_VIRIDIS;
}

// The 256 colours of a map, taken from OpenCV once.
const cv::Mat& colormap_table(ColorMap m) {
  static const std::array<cv::Mat, 5> tables = [] {
    std::array<cv::Mat, 5> t;
    cv::Mat ramp(256, 1, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(i) = static_cast<unsigned char>(i);
    for (int k = 0; k < 5; ++k) cv::applyColorMap(ramp, t[k], cv_colormap(static_cast<ColorMap>(k)));
    return t;
  }();
  return tables[static_cast<int>(m)];
}

// Tableau 10 (the 2016 palette), as RGB hex; converted to BGR on use.
constexpr std::array<unsigned, 10> kTableau10 = {0x4E79A7, 0xF28E2B, 0xE15759, 0x76B7B2, 0x59A14F,
                                                 0xEDC948, 0xB07AA1, 0xFF9DA7, 0x9C755F, 0xBAB0AC};

struct Camera {
  Vec3 right, up, dir;
};

Camera make_camera(const ViewSpec& v) {
  const double dn = v.direction.norm();
  if (!(dn > 0) || !std::isfinite(dn)) throw Error("view: direction must be a non-zero finite vector");
  Camera c;
  c.dir = v.direction / dn;
  Vec3 up = v.up - v.up.dot(c.dir) * c.dir;
  if (!(up.norm() > 1e-9 * std::max(1.0, v.up.norm())) || !up.allFinite())
    throw Error("view: the up vector must not be parallel to the view direction");
  c.up = up.normalized();
  c.right = c.dir.cross(c.up);
  return c;
}

struct Range {
  double lo = kInf, hi = -kInf;
  void add(double a) {
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  bool empty() const { return lo > hi; }
};

std::string ascii_only(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) out += (ch >= 0x20 && ch < 0x7f) ? static_cast<char>(ch) : '?';
  return out;
}

// Liang-Barsky clip of segment p0-p1 (with depths) to [0,w] x [0,h].
bool clip_segment(cv::Point2d& p0, double& z0, cv::Point2d& p1, double& z1, double w, double h) {
  double t0 = 0, t1 = 1;
  const double dx = p1.x - p0.x, dy = p1.y - p0.y;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {p0.x, w - p0.x, p0.y, h - p0.y};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0) {
      if (q[k] < 0) return false;
      continue;
    }
    const double r = q[k] / p[k];
    if (p[k] < 0) t0 = std::max(t0, r);
    else t1 = std::min(t1, r);
    if (t0 > t1) return false;
  }
  const cv::Point2d a = p0, b = p1;
  const double za = z0, zb = z1;
  p0 = a + t0 * (b - a);
  p1 = a + t1 * (b - a);
  z0 = za + t0 * (zb - za);
  z1 = za + t1 * (zb - za);
  return true;
}

class Canvas {
 public:
  Canvas(int w, int h, const cv::Scalar& bg)
      : w_(w), h_(h), rgb_(static_cast<std::size_t>(w) * h * 3), z_(static_cast<std::size_t>(w) * h, kInf) {
    for (std::size_t i = 0; i < z_.size(); ++i)
      for (int c = 0; c < 3; ++c) rgb_[3 * i + c] = static_cast<float>(bg[c]);
  }
  int width() const { return w_; }
  int height() const { return h_; }
  double& z(int x, int y) { return z_[static_cast<std::size_t>(y) * w_ + x]; }
  void blend(int x, int y, const cv::Vec3d& colour, double alpha) {
    float* px = &rgb_[(static_cast<std::size_t>(y) * w_ + x) * 3];
    for (int c = 0; c < 3; ++c) px[c] = static_cast<float>(alpha * colour[c] + (1 - alpha) * px[c]);
  }
  void copy_to(cv::Mat& image, int x_off, int y_off) const {
    for (int y = 0; y < h_; ++y)
      for (int x = 0; x < w_; ++x) {
        const float* px = &rgb_[(static_cast<std::size_t>(y) * w_ + x) * 3];
        image.at<cv::Vec3b>(y + y_off, x + x_off) =
            cv::Vec3b(cv::saturate_cast<uchar>(px[0]), cv::saturate_cast<uchar>(px[1]),
                      cv::saturate_cast<uchar>(px[2]));
      }
  }

 private:
  int w_, h_;
  std::vector<float> rgb_;
  std::vector<double> z_;
};

struct Renderer {
  const Scene& scene;
  const ViewSpec& view;
  Projection proj;
  Vec3 light;  // camera axes, unit

  cv::Point2d scene_px(const Vec3& p) const {
    return {(p.dot(proj.right) - proj.u_min) * proj.pixels_per_metre,
            (proj.v_max - p.dot(proj.up)) * proj.pixels_per_metre};
  }

  double lambert(double nx, double ny, double nz) const {
    return view.ambient + (1 - view.ambient) * std::max(0.0, nx * light.x() + ny * light.y() + nz * light.z());
  }

  void draw_sphere(Canvas& cv, const Vec3& centre, double r, const cv::Vec3d& base) const {
    const cv::Point2d c = scene_px(centre);
    const double R = r * proj.pixels_per_metre;
    const double depth_c = proj.depth(centre);
    const int x0 = std::max(0, static_cast<int>(std::floor(c.x - R - 1)));
    const int x1 = std::min(cv.width() - 1, static_cast<int>(std::ceil(c.x + R + 1)));
    const int y0 = std::max(0, static_cast<int>(std::floor(c.y - R - 1)));
    const int y1 = std::min(cv.height() - 1, static_cast<int>(std::ceil(c.y + R + 1)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double dx = x + 0.5 - c.x, dy = y + 0.5 - c.y;
        const double d = std::hypot(dx, dy);
        const double coverage = std::clamp(R + 0.5 - d, 0.0, 1.0);  // anti-aliased rim
        if (coverage <= 0) continue;
        double nx = 0, ny = 0;
        if (R > 0) {
          const double scale = 1.0 / std::max(R, d);  // rim pixels: normal in the image plane
          nx = dx * scale;
          ny = -dy * scale;
        }
        const double nz = std::sqrt(std::max(0.0, 1 - nx * nx - ny * ny));
        const double depth = depth_c - r * nz;
        double& zb = cv.z(x, y);
        if (depth >= zb) continue;
        cv.blend(x, y, base * lambert(nx, ny, nz), coverage);
        if (coverage >= 0.5) zb = depth;
      }
  }

  // Ray cast per pixel: the orthographic ray x = o + t d meets |L (x - c)| = 1 with
  // L = diag(1/a) R^T; the silhouette is the ellipse u^T C^-1 u = 1, C = P R diag(a^2) R^T P^T.
  void draw_ellipsoid(Canvas& cv, const Vec3& centre, const Mat3& R, const Vec3& a,
                      const cv::Vec3d& base) const {
    const Mat3 L = a.cwiseInverse().asDiagonal() * R.transpose();
    const Mat3 M = R * a.cwiseAbs2().asDiagonal() * R.transpose();
    Eigen::Matrix<double, 3, 2> P;
    P.col(0) = proj.right;
    P.col(1) = proj.up;
    const Eigen::Matrix2d C = P.transpose() * M * P;
    const Eigen::Matrix2d Cinv = C.inverse();
    const Vec3 B = L * proj.direction;
    const double BB = B.squaredNorm();
    const double s = proj.pixels_per_metre;
    const cv::Point2d c = scene_px(centre);
    const double hx = std::sqrt(C(0, 0)) * s, hy = std::sqrt(C(1, 1)) * s;
    const double depth_c = proj.depth(centre);
    const int x0 = std::max(0, static_cast<int>(std::floor(c.x - hx - 1)));
    const int x1 = std::min(cv.width() - 1, static_cast<int>(std::ceil(c.x + hx + 1)));
    const int y0 = std::max(0, static_cast<int>(std::floor(c.y - hy - 1)));
    const int y1 = std::min(cv.height() - 1, static_cast<int>(std::ceil(c.y + hy + 1)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d u((x + 0.5 - c.x) / s, -(y + 0.5 - c.y) / s);  // metres, up positive
        const double rho = std::sqrt(std::max(0.0, u.dot(Cinv * u)));
        double coverage = 1;
        if (rho > 0.5) {  // distance to the silhouette, first order, in pixels
          const double grad = (Cinv * u).norm() / rho;
          coverage = std::clamp(0.5 + (1 - rho) / grad * s, 0.0, 1.0);
        }
        if (coverage <= 0) continue;
        const Vec3 A = L * (u.x() * proj.right + u.y() * proj.up);
        const double AB = A.dot(B);
        const double disc = std::max(0.0, AB * AB - BB * (A.squaredNorm() - 1));
        const double t = (-AB - std::sqrt(disc)) / BB;
        const Vec3 q = A + t * B;
        Vec3 n = R * q.cwiseQuotient(a);
        if (!(n.norm() > 0)) continue;
        n.normalize();
        const double depth = depth_c + t;
        double& zb = cv.z(x, y);
        if (depth >= zb) continue;
        cv.blend(x, y, base * lambert(n.dot(proj.right), n.dot(proj.up), -n.dot(proj.direction)), coverage);
        if (coverage >= 0.5) zb = depth;
      }
  }

  void fill_triangle(Canvas& cv, std::array<cv::Point2d, 3> p, std::array<double, 3> z,
                     const cv::Vec3d& colour) const {
    auto edge = [](const cv::Point2d& a, const cv::Point2d& b, double x, double y) {
      return (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
    };
    double area = edge(p[0], p[1], p[2].x, p[2].y);
    if (!(std::abs(area) > 1e-12)) return;  // edge-on: only its outline shows
    if (area < 0) {
      std::swap(p[1], p[2]);
      std::swap(z[1], z[2]);
      area = -area;
    }
    // A pixel centre exactly on an edge belongs to one side only (shared edges run in opposite
    // directions in their two triangles), so translucent neighbours are not blended twice.
    auto owns = [](double w, const cv::Point2d& a, const cv::Point2d& b) {
      const double ex = b.x - a.x, ey = b.y - a.y;
      return w > 0 || (w == 0 && (ey > 0 || (ey == 0 && ex < 0)));
    };
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x, p[1].x, p[2].x}))));
    const int x1 = std::min(cv.width() - 1, static_cast<int>(std::ceil(std::max({p[0].x, p[1].x, p[2].x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y, p[1].y, p[2].y}))));
    const int y1 = std::min(cv.height() - 1, static_cast<int>(std::ceil(std::max({p[0].y, p[1].y, p[2].y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = edge(p[1], p[2], px, py), w1 = edge(p[2], p[0], px, py),
                     w2 = edge(p[0], p[1], px, py);
        if (!owns(w0, p[1], p[2]) || !owns(w1, p[2], p[0]) || !owns(w2, p[0], p[1])) continue;
        const double depth = (w0 * z[0] + w1 * z[1] + w2 * z[2]) / area;
        if (depth < cv.z(x, y)) cv.blend(x, y, colour, view.wall_alpha);
      }
  }

  void draw_line(Canvas& cv, const Vec3& a, const Vec3& b, const cv::Vec3d& colour) const {
    cv::Point2d p0 = scene_px(a), p1 = scene_px(b);
    double z0 = proj.depth(a), z1 = proj.depth(b);
    if (!clip_segment(p0, z0, p1, z1, cv.width(), cv.height())) return;
    const int steps = static_cast<int>(std::ceil(std::max(std::abs(p1.x - p0.x), std::abs(p1.y - p0.y)))) + 1;
    const double tolerance = 1.5 / proj.pixels_per_metre;  // a line on a surface is not hidden by it
    for (int k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      const int x = static_cast<int>(std::floor(p0.x + t * (p1.x - p0.x)));
      const int y = static_cast<int>(std::floor(p0.y + t * (p1.y - p0.y)));
      if (x < 0 || y < 0 || x >= cv.width() || y >= cv.height()) continue;
      if (z0 + t * (z1 - z0) <= cv.z(x, y) + tolerance) cv.blend(x, y, colour, 1.0);
    }
  }

  void draw_walls(Canvas& cv) const {
    const cv::Vec3d wall(view.wall_colour[0], view.wall_colour[1], view.wall_colour[2]);
    const cv::Vec3d line(view.outline_colour[0], view.outline_colour[1], view.outline_colour[2]);
    const double cos_feature = std::cos(view.feature_angle_deg * kPi / 180);
    for (const SurfaceMesh& m : scene.walls) {
      std::vector<Vec3> normals(m.triangles.size(), Vec3::Zero());
      for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        const auto& tri = m.triangles[t];
        const Vec3 &a = m.vertices[tri[0]], &b = m.vertices[tri[1]], &c = m.vertices[tri[2]];
        const Vec3 n = (b - a).cross(c - a);
        if (n.norm() > 0) normals[t] = n.normalized();
        if (!view.wall_fill || normals[t].isZero()) continue;
        const Vec3& nw = normals[t];
        const double nx = nw.dot(proj.right), ny = nw.dot(proj.up), nz = -nw.dot(proj.direction);
        const double s = std::max(lambert(nx, ny, nz), lambert(-nx, -ny, -nz));  // two-sided
        fill_triangle(cv, {scene_px(a), scene_px(b), scene_px(c)},
                      {proj.depth(a), proj.depth(b), proj.depth(c)}, wall * s);
      }
      if (!view.wall_outline) continue;
      // Feature edges: boundary edges and folds. Vertices are merged by position first,
      // because meshes read from STL repeat every vertex.
      std::map<std::array<double, 3>, int> by_position;
      std::vector<int> welded(m.vertices.size());
      for (std::size_t i = 0; i < m.vertices.size(); ++i) {
        const Vec3& v = m.vertices[i];
        welded[i] = by_position.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, static_cast<int>(i))
                        .first->second;
      }
      std::map<std::pair<int, int>, std::vector<int>> edges;
      for (std::size_t t = 0; t < m.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) {
          int a = welded[m.triangles[t][k]], b = welded[m.triangles[t][(k + 1) % 3]];
          if (a == b) continue;
          edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(t));
        }
      for (const auto& [e, tris] : edges) {
        bool feature = tris.size() != 2;
        if (!feature) feature = std::abs(normals[tris[0]].dot(normals[tris[1]])) < cos_feature;
        if (feature) draw_line(cv, m.vertices[e.first], m.vertices[e.second], line);
      }
    }
  }
};

void check_scene(const Scene& s) {
  const std::size_t n = s.centers.size();
  if (s.radii.size() != n)
    throw Error(fmt::format("render: {} sphere centres but {} radii", n, s.radii.size()));
  for (std::size_t i = 0; i < n; ++i) {
    if (!s.centers[i].allFinite()) throw Error(fmt::format("render: centre {} is not finite", i));
    if (!(s.radii[i] >= 0) || !std::isfinite(s.radii[i]))
      throw Error(fmt::format("render: radius {} at index {} is not a finite value >= 0", s.radii[i], i));
  }
  if (!s.wall_unbounded.empty() && s.wall_unbounded.size() != s.walls.size())
    throw Error(fmt::format("render: {} walls but {} wall_unbounded flags", s.walls.size(), s.wall_unbounded.size()));
  const std::size_t ne = s.ellipsoid_centers.size();
  if (s.ellipsoid_orientations.size() != ne || s.ellipsoid_semi_axes.size() != ne)
    throw Error(fmt::format("render: {} ellipsoid centres, {} orientations, {} semi-axes", ne,
                            s.ellipsoid_orientations.size(), s.ellipsoid_semi_axes.size()));
  for (std::size_t i = 0; i < ne; ++i) {
    if (!s.ellipsoid_centers[i].allFinite())
      throw Error(fmt::format("render: ellipsoid centre {} is not finite", i));
    if (!(s.ellipsoid_semi_axes[i].minCoeff() > 0) || !s.ellipsoid_semi_axes[i].allFinite())
      throw Error(fmt::format("render: ellipsoid {} has a semi-axis that is not > 0", i));
    if (!(std::abs(s.ellipsoid_orientations[i].norm() - 1) < 1e-6))
      throw Error(fmt::format("render: ellipsoid {} orientation is not a unit quaternion", i));
  }
  const std::size_t particles = n + ne;
  if (!s.scalar.empty()) {
    if (s.scalar.size() != particles)
      throw Error(fmt::format("render: {} scalar values for {} particles", s.scalar.size(), particles));
    for (std::size_t i = 0; i < particles; ++i)
      if (!std::isfinite(s.scalar[i]))
        throw Error(fmt::format("render: scalar '{}' is {} at index {}", s.scalar_label, s.scalar[i], i));
  }
  if (!s.category.empty() && s.category.size() != particles)
    throw Error(fmt::format("render: {} categories for {} particles", s.category.size(), particles));
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    const SurfaceMesh& m = s.walls[w];
    for (const Vec3& v : m.vertices)
      if (!v.allFinite()) throw Error(fmt::format("render: wall {} has a non-finite vertex", w));
    for (const auto& t : m.triangles)
      for (int k : t)
        if (k < 0 || static_cast<std::size_t>(k) >= m.vertices.size())
          throw Error(fmt::format("render: wall {} has a triangle with vertex {} of {}", w, k,
                                  m.vertices.size()));
  }
}

}  // namespace

ViewSpec ViewSpec::front() {
  ViewSpec v;
  v.direction = {0, 1, 0};
  v.up = {0, 0, 1};
  return v;
}
ViewSpec ViewSpec::side() {
  ViewSpec v;
  v.direction = {-1, 0, 0};
  v.up = {0, 0, 1};
  return v;
}
ViewSpec ViewSpec::top() {
  ViewSpec v;
  v.direction = {0, 0, -1};
  v.up = {0, 1, 0};
  return v;
}

cv::Point2d Projection::to_pixel(const Vec3& p) const {
  return {x_offset + (p.dot(right) - u_min) * pixels_per_metre,
          y_offset + (v_max - p.dot(up)) * pixels_per_metre};
}

cv::Vec3b colormap_colour(ColorMap map, double t) {
  if (!std::isfinite(t)) t = 0;
  const int i = static_cast<int>(std::lround(std::clamp(t, 0.0, 1.0) * 255));
  return colormap_table(map).at<cv::Vec3b>(i);
}

cv::Vec3b category_colour(int index) {
  const int n = static_cast<int>(kTableau10.size());
  const unsigned rgb = kTableau10[((index % n) + n) % n];
  return cv::Vec3b(rgb & 0xff, (rgb >> 8) & 0xff, (rgb >> 16) & 0xff);
}

RenderedImage render_image(const Scene& scene, const ViewSpec& view) {
  check_scene(scene);
  if (!(view.ambient >= 0 && view.ambient <= 1)) throw Error("view: ambient must be in [0, 1]");
  if (!(view.wall_alpha >= 0 && view.wall_alpha <= 1)) throw Error("view: wall_alpha must be in [0, 1]");
  if (!(view.light.norm() > 0) || !view.light.allFinite()) throw Error("view: light must be a non-zero vector");
  const Camera cam = make_camera(view);

  // Framing, in camera coordinates u (right) and v (up).
  Range u, v;
  if (view.bounds) {
    const Aabb& b = *view.bounds;
    if (b.empty() || !b.lo.allFinite() || !b.hi.allFinite()) throw Error("view: bounds are empty or not finite");
    for (int k = 0; k < 8; ++k) {
      const Vec3 corner((k & 1) ? b.hi.x() : b.lo.x(), (k & 2) ? b.hi.y() : b.lo.y(), (k & 4) ? b.hi.z() : b.lo.z());
      u.add(corner.dot(cam.right));
      v.add(corner.dot(cam.up));
    }
  } else {
    auto fit_particles = [&] {
      for (std::size_t i = 0; i < scene.centers.size(); ++i) {
        const double cu = scene.centers[i].dot(cam.right), cvv = scene.centers[i].dot(cam.up), r = scene.radii[i];
        u.add(cu - r), u.add(cu + r), v.add(cvv - r), v.add(cvv + r);
      }
      for (std::size_t i = 0; i < scene.ellipsoid_centers.size(); ++i) {
        // Support function of the ellipsoid: half extent along w is sqrt(w^T M w).
        const Mat3 R = scene.ellipsoid_orientations[i].normalized().toRotationMatrix();
        const Mat3 M = R * scene.ellipsoid_semi_axes[i].cwiseAbs2().asDiagonal() * R.transpose();
        const Vec3& c = scene.ellipsoid_centers[i];
        const double hu = std::sqrt(cam.right.dot(M * cam.right)), hv = std::sqrt(cam.up.dot(M * cam.up));
        u.add(c.dot(cam.right) - hu), u.add(c.dot(cam.right) + hu);
        v.add(c.dot(cam.up) - hv), v.add(c.dot(cam.up) + hv);
      }
    };
    auto fit_walls = [&](bool unbounded_too) {
      for (std::size_t w = 0; w < scene.walls.size(); ++w) {
        if (!unbounded_too && w < scene.wall_unbounded.size() && scene.wall_unbounded[w]) continue;
        const SurfaceMesh& m = scene.walls[w];
        for (const auto& t : m.triangles)
          for (int k : t) u.add(m.vertices[k].dot(cam.right)), v.add(m.vertices[k].dot(cam.up));
      }
    };
    if (view.fit_particles) fit_particles();
    if (view.fit_walls) fit_walls(false);
    if (u.empty()) fit_particles();  // walls only, but none bounded
    if (u.empty()) fit_walls(true);  // no particles either: what walls there are
    if (u.empty()) u = {-0.5, 0.5}, v = {-0.5, 0.5};  // nothing to show: a blank 1 m frame
    double extent = std::max(u.hi - u.lo, v.hi - v.lo);
    if (!(extent > 0)) extent = 1e-3;
    const double margin = std::max(0.0, view.margin_fraction) * extent;
    const double pad_u = margin + (u.hi - u.lo > 0 ? 0 : extent / 2);
    const double pad_v = margin + (v.hi - v.lo > 0 ? 0 : extent / 2);
    u = {u.lo - pad_u, u.hi + pad_u};
    v = {v.lo - pad_v, v.hi + pad_v};
  }
  const double du = u.hi - u.lo, dv = v.hi - v.lo;
  if (!(du > 0) || !(dv > 0)) throw Error("view: the framed region has zero size in the picture plane");
  double scale = view.pixels_per_metre;
  if (scale <= 0) {
    if (view.width < 1) throw Error(fmt::format("view: width {} must be >= 1 pixel", view.width));
    scale = view.width / du;
  }
  const double wd = std::ceil(du * scale - 1e-9), hd = std::ceil(dv * scale - 1e-9);
  if (!std::isfinite(scale) || wd > view.max_pixels || hd > view.max_pixels)
    throw Error(fmt::format("view: the picture would be {} x {} pixels (limit {}); lower pixels_per_metre or width",
                            wd, hd, view.max_pixels));
  const int W = std::max(1, static_cast<int>(wd)), H = std::max(1, static_cast<int>(hd));

  const bool by_scalar = !scene.scalar.empty();
  const bool bar = by_scalar && view.colour_bar;
  const int title_h = scene.title.empty() ? 0 : 30;
  const int bar_w = bar ? 110 : 0;
  const int scene_h_total = bar ? std::max(H, 140) : H;

  Renderer r{scene, view, {}, view.light.normalized()};
  r.proj.right = cam.right;
  r.proj.up = cam.up;
  r.proj.direction = cam.dir;
  r.proj.u_min = u.lo;
  r.proj.v_max = v.hi;
  r.proj.pixels_per_metre = scale;
  r.proj.x_offset = 0;
  r.proj.y_offset = title_h;
  r.proj.scene_width = W;
  r.proj.scene_height = H;

  // Sphere colours.
  double smin = 0, smax = 1;
  if (by_scalar) {
    const auto [lo, hi] = std::minmax_element(scene.scalar.begin(), scene.scalar.end());
    smin = view.scalar_min.value_or(scene.scalar.empty() ? 0 : *lo);
    smax = view.scalar_max.value_or(scene.scalar.empty() ? 1 : *hi);
    if (!std::isfinite(smin) || !std::isfinite(smax) || smin > smax)
      throw Error(fmt::format("view: colour range [{}, {}] is not a valid range", smin, smax));
  }
  const std::size_t n_spheres = scene.centers.size();
  const std::size_t n = n_spheres + scene.ellipsoid_centers.size();
  auto centre_of = [&](std::size_t i) -> const Vec3& {
    return i < n_spheres ? scene.centers[i] : scene.ellipsoid_centers[i - n_spheres];
  };
  std::vector<cv::Vec3d> colour(n);
  for (std::size_t i = 0; i < n; ++i) {
    cv::Vec3b c;
    if (by_scalar) c = colormap_colour(view.colormap, smax > smin ? (scene.scalar[i] - smin) / (smax - smin) : 0.5);
    else if (!scene.category.empty()) c = category_colour(scene.category[i]);
    else c = cv::Vec3b(cv::saturate_cast<uchar>(view.sphere_colour[0]), cv::saturate_cast<uchar>(view.sphere_colour[1]),
                       cv::saturate_cast<uchar>(view.sphere_colour[2]));
    colour[i] = cv::Vec3d(c[0], c[1], c[2]);
  }

  // Farthest first, so rims blend over what lies behind; the depth test settles the rest
  // (interpenetrating sub-spheres of one seed).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> depth(n);
  for (std::size_t i = 0; i < n; ++i) depth[i] = r.proj.depth(centre_of(i));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return depth[a] > depth[b]; });

  Canvas canvas(W, H, view.background);
  for (std::size_t i : order) {
    if (i < n_spheres) {
      r.draw_sphere(canvas, scene.centers[i], scene.radii[i], colour[i]);
    } else {
      const std::size_t e = i - n_spheres;
      r.draw_ellipsoid(canvas, scene.ellipsoid_centers[e],
                       scene.ellipsoid_orientations[e].normalized().toRotationMatrix(),
                       scene.ellipsoid_semi_axes[e], colour[i]);
    }
  }
  r.draw_walls(canvas);

  RenderedImage out;
  out.image = cv::Mat(title_h + scene_h_total, W + bar_w, CV_8UC3, view.background);
  canvas.copy_to(out.image, 0, title_h);
  out.projection = r.proj;

  const double luminance = 0.114 * view.background[0] + 0.587 * view.background[1] + 0.299 * view.background[2];
  const cv::Scalar text = luminance > 128 ? cv::Scalar(0, 0, 0) : cv::Scalar(255, 255, 255);
  if (title_h > 0)
    cv::putText(out.image, ascii_only(scene.title), {8, 21}, cv::FONT_HERSHEY_SIMPLEX, 0.6, text, 1, cv::LINE_AA);
  if (bar) {
    const int x0 = W + 14, x1 = x0 + 18;
    const int y0 = title_h + 30, y1 = title_h + scene_h_total - 20;  // top = max, bottom = min
    for (int y = y0; y <= y1; ++y) {
      const cv::Vec3b c = colormap_colour(view.colormap, static_cast<double>(y1 - y) / (y1 - y0));
      cv::line(out.image, {x0, y}, {x1, y}, cv::Scalar(c[0], c[1], c[2]));
    }
    cv::rectangle(out.image, {x0 - 1, y0 - 1}, {x1 + 1, y1 + 1}, text);
    cv::putText(out.image, fmt::format("{:.3g}", smax), {x1 + 5, y0 + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, text, 1, cv::LINE_AA);
    cv::putText(out.image, fmt::format("{:.3g}", smin), {x1 + 5, y1 + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, text, 1, cv::LINE_AA);
    if (!scene.scalar_label.empty())
      cv::putText(out.image, ascii_only(scene.scalar_label), {W + 6, title_h + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  text, 1, cv::LINE_AA);
  }
  return out;
}

void write_image(const cv::Mat& image, const std::string& path) {
  if (image.empty()) throw Error(fmt::format("'{}': empty image", path));
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw Error(fmt::format("'{}': picture files must end in .png or .jpg", path));
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(ext, image, bytes);
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("'{}': cannot encode the picture: {}", path, e.what()));
  }
  if (!ok) throw Error(fmt::format("'{}': cannot encode the picture", path));
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void render_scene(const Scene& scene, const ViewSpec& view, const std::string& png_path) {
  write_image(render_image(scene, view).image, png_path);
}

}  // namespace soydem::io
