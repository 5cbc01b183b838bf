#include "soydem/io/render.hpp"

#include "support/shell.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace soydem;
using namespace soydem::io;

namespace {

// The unit box [0,1]^3 at 200 px/m: a 200 x 200 picture in every axis view.
ViewSpec unit_view(ViewSpec v) {
  Aabb b;
  b.lo = Vec3(0, 0, 0);
  b.hi = Vec3(1, 1, 1);
  v.bounds = b;
  v.pixels_per_metre = 200;
  v.ambient = 1;  // flat colours unless a test wants shading
  return v;
}

struct Disc {
  double area = 0, cx = 0, cy = 0;
};

// A black sphere on white: 1 - value/255 is the covered fraction of each pixel.
Disc measure_dark(const cv::Mat& img) {
  Disc d;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double f = 1 - img.at<cv::Vec3b>(y, x)[1] / 255.0;
      d.area += f;
      d.cx += f * (x + 0.5);
      d.cy += f * (y + 0.5);
    }
  d.cx /= d.area;
  d.cy /= d.area;
  return d;
}

Scene one_black_sphere(const Vec3& c, double r) {
  Scene s;
  s.centers = {c};
  s.radii = {r};
  return s;
}

ViewSpec black(ViewSpec v) {
  v.sphere_colour = cv::Scalar(0, 0, 0);
  return v;
}

void expect_colour(const cv::Vec3b& got, const cv::Vec3b& want, int tol, const std::string& what) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], tol) << what << " channel " << c;
}

cv::Vec3b bgr_of_hex(unsigned rgb) { return cv::Vec3b(rgb & 0xff, (rgb >> 8) & 0xff, rgb >> 16); }

using RenderTest = soydem::testing::TempDirTest;

}  // namespace

TEST_F(RenderTest, FrontViewSphereIsDiscOfRightRadiusAndPlace) {
  // Front: x to the right, z up. Centre (0.3, *, 0.6) -> pixel (60, 80); r = 0.1 m -> 20 px.
  const auto img = render_image(one_black_sphere({0.3, 0.5, 0.6}, 0.1), black(unit_view(ViewSpec::front())));
  ASSERT_EQ(img.image.cols, 200);
  ASSERT_EQ(img.image.rows, 200);
  const Disc d = measure_dark(img.image);
  EXPECT_NEAR(d.area, kPi * 20 * 20, 0.005 * kPi * 400);
  EXPECT_NEAR(d.cx, 60, 0.05);
  EXPECT_NEAR(d.cy, 80, 0.05);
  EXPECT_EQ(img.image.at<cv::Vec3b>(80, 60), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(img.image.at<cv::Vec3b>(80, 60 + 22), cv::Vec3b(255, 255, 255));
  const cv::Point2d p = img.projection.to_pixel({0.3, 0.5, 0.6});
  EXPECT_DOUBLE_EQ(p.x, 60);
  EXPECT_DOUBLE_EQ(p.y, 80);
}

TEST_F(RenderTest, SideAndTopViewsMapTheRightAxes) {
  const Vec3 c(0.2, 0.7, 0.35);
  // Side (camera at +x): y to the right, z up.
  Disc d = measure_dark(render_image(one_black_sphere(c, 0.05), black(unit_view(ViewSpec::side()))).image);
  EXPECT_NEAR(d.cx, 0.7 * 200, 0.05);
  EXPECT_NEAR(d.cy, (1 - 0.35) * 200, 0.05);
  EXPECT_NEAR(d.area, kPi * 100, 0.01 * kPi * 100);
  // Top (camera at +z): x to the right, y up.
  d = measure_dark(render_image(one_black_sphere(c, 0.05), black(unit_view(ViewSpec::top()))).image);
  EXPECT_NEAR(d.cx, 0.2 * 200, 0.05);
  EXPECT_NEAR(d.cy, (1 - 0.7) * 200, 0.05);
  // Any direction: looking along -y from +y, z up, x runs to the LEFT.
  ViewSpec back;
  back.direction = {0, -1, 0};
  back.up = {0, 0, 1};
  d = measure_dark(render_image(one_black_sphere(c, 0.05), black(unit_view(back))).image);
  EXPECT_NEAR(d.cx, 200 - 0.2 * 200, 0.05);
  EXPECT_NEAR(d.cy, (1 - 0.35) * 200, 0.05);
}

TEST_F(RenderTest, NearerSphereIsDrawnOverFartherInEitherInputOrder) {
  // Both at the same height; B is nearer the front camera (smaller y) and overlaps A at x = 0.5.
  for (bool near_first : {false, true}) {
    Scene s;
    const Vec3 a(0.42, 0.6, 0.5), b(0.58, 0.2, 0.5);
    s.centers = near_first ? std::vector<Vec3>{b, a} : std::vector<Vec3>{a, b};
    s.radii = {0.12, 0.12};
    s.category = near_first ? std::vector<int>{1, 0} : std::vector<int>{0, 1};
    const auto img = render_image(s, unit_view(ViewSpec::front())).image;
    // Pixel at x = 0.5 m (px 100), z = 0.5 (px 100): inside both discs.
    expect_colour(img.at<cv::Vec3b>(100, 100), bgr_of_hex(0xF28E2B), 0, "overlap shows B");
    expect_colour(img.at<cv::Vec3b>(100, 70), bgr_of_hex(0x4E79A7), 0, "A alone");
  }
}

TEST_F(RenderTest, InterpenetratingSpheresIntersectByDepth) {
  // Equal spheres side by side, centres 0.1 apart, A nearer by 0.05. On the line between
  // them the visible surface switches from A to B where A's surface depth exceeds B's:
  // depth_A(x) = yA - sqrt(r^2 - (x - xA)^2); with r = 0.1 that is at x ~ 0.5 + 0.04.
  Scene s;
  s.centers = {{0.45, 0.45, 0.5}, {0.55, 0.5, 0.5}};
  s.radii = {0.1, 0.1};
  s.category = {0, 1};
  const auto img = render_image(s, unit_view(ViewSpec::front())).image;
  auto who = [&](double x) { return img.at<cv::Vec3b>(100, static_cast<int>(x * 200)); };
  // Solve yA - sqrt(r^2-(x-xA)^2) = yB - sqrt(r^2-(x-xB)^2) numerically.
  double lo = 0.46, hi = 0.64;
  auto f = [](double x) { return (0.45 - std::sqrt(0.01 - std::pow(x - 0.45, 2))) - (0.5 - std::sqrt(0.01 - std::pow(x - 0.55, 2))); };
  for (int k = 0; k < 60; ++k) ((f(lo) < 0) == (f((lo + hi) / 2) < 0) ? lo : hi) = (lo + hi) / 2;
  const double x_switch = lo;
  EXPECT_EQ(who(x_switch - 0.02), category_colour(0));
  EXPECT_EQ(who(x_switch + 0.02), category_colour(1));
  EXPECT_GT(x_switch, 0.52);  // plain painter's order would switch at A's rim (0.55)... or never
}

TEST_F(RenderTest, LambertShading) {
  ViewSpec v = unit_view(ViewSpec::front());
  v.ambient = 0.2;
  v.light = {0, 0, 1};  // from the viewer
  v.sphere_colour = cv::Scalar(200, 100, 50);
  // Centre on a pixel centre so that pixel (72, 80) sits at rho = 12/20 = 0.6 exactly.
  Scene s = one_black_sphere({60.5 / 200, 0.5, 1 - 80.5 / 200}, 0.1);
  auto img = render_image(s, v).image;
  expect_colour(img.at<cv::Vec3b>(80, 60), cv::Vec3b(200, 100, 50), 0, "centre");
  const double shade = 0.2 + 0.8 * std::sqrt(1 - 0.36);
  expect_colour(img.at<cv::Vec3b>(80, 72), cv::Vec3b(200 * shade + 0.5, 100 * shade + 0.5, 50 * shade + 0.5), 1, "rho 0.6");
  // Light from the left: the left side is lit (n.L = 0.6), the right side only ambient.
  v.light = {-1, 0, 0};
  img = render_image(s, v).image;
  const double left = 0.2 + 0.8 * 0.6;
  expect_colour(img.at<cv::Vec3b>(80, 48), cv::Vec3b(200 * left + 0.5, 100 * left + 0.5, 50 * left + 0.5), 1, "left");
  expect_colour(img.at<cv::Vec3b>(80, 72), cv::Vec3b(40, 20, 10), 1, "right");
}

TEST_F(RenderTest, ColourMapEndpointsAndColourBar) {
  Scene s;
  s.centers = {{0.25, 0.5, 0.5}, {0.75, 0.5, 0.5}};
  s.radii = {0.1, 0.1};
  s.scalar = {2, 7};
  s.scalar_label = "|v| [m/s]";
  const auto r = render_image(s, unit_view(ViewSpec::front()));
  const cv::Mat& img = r.image;
  // Published viridis ends: #440154 and #FDE725.
  const cv::Vec3b lo = bgr_of_hex(0x440154), hi = bgr_of_hex(0xFDE725);
  expect_colour(img.at<cv::Vec3b>(100, 50), lo, 3, "min");
  expect_colour(img.at<cv::Vec3b>(100, 150), hi, 3, "max");
  // The bar sits right of the 200 px scene: max at its top, min at its bottom.
  ASSERT_GT(img.cols, 200);
  ASSERT_GE(img.rows, 140);
  int bar_x = -1;
  for (int x = 200; x < img.cols && bar_x < 0; ++x)
    if (img.at<cv::Vec3b>(img.rows / 2, x) != cv::Vec3b(255, 255, 255) &&
        img.at<cv::Vec3b>(img.rows / 2, x + 3) != cv::Vec3b(255, 255, 255))
      bar_x = x + 5;
  ASSERT_GT(bar_x, 0);
  // From the middle of the bar up and down to its black frame.
  int top = img.rows / 2, bottom = img.rows / 2;
  while (top > 0 && img.at<cv::Vec3b>(top - 1, bar_x) != cv::Vec3b(0, 0, 0)) --top;
  while (bottom + 1 < img.rows && img.at<cv::Vec3b>(bottom + 1, bar_x) != cv::Vec3b(0, 0, 0)) ++bottom;
  EXPECT_GT(bottom - top, 60);
  expect_colour(img.at<cv::Vec3b>(top, bar_x), hi, 3, "bar top");
  expect_colour(img.at<cv::Vec3b>(bottom, bar_x), lo, 3, "bar bottom");
  // A fixed range: 4.5 in [2, 7] is the middle of the map (viridis 0.5 = #21918C).
  ViewSpec v = unit_view(ViewSpec::front());
  v.scalar_min = 0;
  v.scalar_max = 9;
  s.scalar = {4.5, 9};
  const auto mid = render_image(s, v).image;
  expect_colour(mid.at<cv::Vec3b>(100, 50), bgr_of_hex(0x21918C), 4, "mid");
  v.scalar_min = 10;
  EXPECT_THROW(render_image(s, v), Error);
}

TEST_F(RenderTest, CategoricalPaletteIsTableau10Cycled) {
  EXPECT_EQ(category_colour(0), bgr_of_hex(0x4E79A7));
  EXPECT_EQ(category_colour(4), bgr_of_hex(0x59A14F));
  EXPECT_EQ(category_colour(10), category_colour(0));
  EXPECT_EQ(category_colour(-1), category_colour(9));
  EXPECT_NE(category_colour(1), category_colour(2));
}

TEST_F(RenderTest, TranslucentWallsRespectDepth) {
  ViewSpec v = unit_view(ViewSpec::front());
  v.wall_alpha = 0.5;
  v.wall_outline = false;
  v.wall_colour = cv::Scalar(0, 0, 255);
  v.sphere_colour = cv::Scalar(255, 0, 0);
  // A square x in [0, 0.5], z in [0, 0.5]; its diagonal passes through pixel centres.
  auto square_at = [](double y) {
    return SurfaceMesh{{{0, y, 0}, {0.5, y, 0}, {0.5, y, 0.5}, {0, y, 0.5}}, {{0, 1, 2}, {0, 2, 3}}};
  };
  Scene s = one_black_sphere({0.25, 0.5, 0.25}, 0.05);  // pixel (50, 150)
  s.walls = {square_at(0.2)};                            // in front of the sphere
  cv::Mat img = render_image(s, v).image;
  expect_colour(img.at<cv::Vec3b>(150, 50), cv::Vec3b(128, 0, 128), 1, "sphere seen through the wall");
  expect_colour(img.at<cv::Vec3b>(120, 20), cv::Vec3b(128, 128, 255), 1, "wall over background");
  expect_colour(img.at<cv::Vec3b>(50, 150), cv::Vec3b(255, 255, 255), 0, "outside the wall");
  // Every wall pixel is blended exactly once, the shared diagonal included.
  for (int y = 101; y < 200; ++y)
    for (int x = 0; x < 100; ++x) {
      const Vec3 p((x + 0.5) / 200, 0, 1 - (y + 0.5) / 200);
      if (std::hypot(p.x() - 0.25, p.z() - 0.25) < 0.06) continue;  // the sphere
      ASSERT_EQ(img.at<cv::Vec3b>(y, x), cv::Vec3b(128, 128, 255)) << x << "," << y;
    }
  s.walls = {square_at(0.8)};  // behind the sphere
  img = render_image(s, v).image;
  expect_colour(img.at<cv::Vec3b>(150, 50), cv::Vec3b(255, 0, 0), 0, "sphere in front of the wall");
  expect_colour(img.at<cv::Vec3b>(120, 20), cv::Vec3b(128, 128, 255), 1, "wall over background");
}

TEST_F(RenderTest, OutlineDrawsBoundaryNotCoplanarDiagonal) {
  ViewSpec v = unit_view(ViewSpec::front());
  v.wall_fill = false;
  v.outline_colour = cv::Scalar(0, 0, 0);
  Scene s;
  s.walls = {SurfaceMesh{{{0.1, 0.5, 0.1}, {0.9, 0.5, 0.1}, {0.9, 0.5, 0.9}, {0.1, 0.5, 0.9}}, {{0, 1, 2}, {0, 2, 3}}}};
  const cv::Mat img = render_image(s, v).image;
  EXPECT_EQ(img.at<cv::Vec3b>(180, 100), cv::Vec3b(0, 0, 0));   // bottom edge z = 0.1
  EXPECT_EQ(img.at<cv::Vec3b>(100, 20), cv::Vec3b(0, 0, 0));    // left edge x = 0.1
  EXPECT_EQ(img.at<cv::Vec3b>(100, 100), cv::Vec3b(255, 255, 255));  // diagonal: not a feature
  // Folded 90 degrees, the shared edge is a feature and is drawn.
  s.walls = {SurfaceMesh{{{0.1, 0.1, 0.5}, {0.9, 0.1, 0.5}, {0.9, 0.9, 0.5}, {0.1, 0.5, 0.9}}, {{0, 1, 2}, {0, 2, 3}}}};
  const cv::Mat fold = render_image(s, v).image;
  EXPECT_EQ(fold.at<cv::Vec3b>(100, 100), cv::Vec3b(0, 0, 0));  // edge (0.1,.,0.5)-(0.9,.,0.5)
}

TEST_F(RenderTest, FitToSceneKeepsMarginAndWidth) {
  Scene s;
  s.centers = {{0, 0, 0}, {1, 0, 0}};
  s.radii = {0.1, 0.1};
  ViewSpec v = black(ViewSpec::front());
  v.width = 400;
  v.ambient = 1;
  const auto r = render_image(s, v);
  // u in [-0.1, 1.1] plus 5 % of 1.2 each side: 1.32 m over 400 px.
  const double scale = 400 / 1.32;
  EXPECT_EQ(r.image.cols, 400);
  EXPECT_EQ(r.image.rows, static_cast<int>(std::ceil(0.32 * scale)));
  EXPECT_NEAR(r.projection.pixels_per_metre, scale, 1e-9);
  const cv::Point2d a = r.projection.to_pixel(s.centers[0]);
  EXPECT_NEAR(a.x, 0.16 * scale, 1e-9);
  EXPECT_NEAR(a.y, 0.16 * scale, 1e-9);
  const Disc d = measure_dark(r.image);
  EXPECT_NEAR(d.area, 2 * kPi * std::pow(0.1 * scale, 2), 0.01 * d.area);
  EXPECT_NEAR(d.cx, 200, 0.1);
}

// fit_particles / fit_walls choose the frame; a wall flagged unbounded (a plane's patch) is
// drawn but frames nothing.
TEST_F(RenderTest, FramingToParticlesWallsOrBothSkipsUnboundedWalls) {
  Scene s;
  s.centers = {{0, 0, 0}};
  s.radii = {0.1};
  SurfaceMesh wall, plane;
  wall.vertices = {{-1, 0, 0}, {1, 0, 0}, {1, 0, 0.5}};  // u in [-1, 1], v in [0, 0.5]
  wall.triangles = {{0, 1, 2}};
  plane.vertices = {{-5, 0, -5}, {5, 0, -5}, {5, 0, 5}};
  plane.triangles = {{0, 1, 2}};
  s.walls = {wall, plane};
  s.wall_unbounded = {false, true};
  ViewSpec v = black(ViewSpec::front());
  v.width = 400;
  auto extent_u = [&](bool particles, bool walls) {
    v.fit_particles = particles;
    v.fit_walls = walls;
    return 400 / render_image(s, v).projection.pixels_per_metre;  // framed width, m
  };
  EXPECT_NEAR(extent_u(true, false), 0.2 * 1.1, 1e-9);   // the sphere, 5 % margins
  EXPECT_NEAR(extent_u(false, true), 2.0 * 1.1, 1e-9);   // the wall, not the plane
  EXPECT_NEAR(extent_u(true, true), 2.0 * 1.1, 1e-9);
  s.walls = {plane};
  s.wall_unbounded = {true};
  EXPECT_NEAR(extent_u(false, true), 0.2 * 1.1, 1e-9);   // no bounded wall: the particles
  s.centers.clear();
  s.radii.clear();
  EXPECT_NEAR(extent_u(false, true), 10.0 * 1.1, 1e-9);  // nothing else: the plane's patch
  s.wall_unbounded = {true, false};
  EXPECT_THROW(render_image(s, v), Error);  // one flag per wall
}

TEST_F(RenderTest, TitleStripShiftsTheScene) {
  Scene s = one_black_sphere({0.3, 0.5, 0.6}, 0.1);
  s.title = "t = 0.25 s";
  const auto r = render_image(s, black(unit_view(ViewSpec::front())));
  EXPECT_EQ(r.projection.y_offset, 30);
  EXPECT_EQ(r.image.rows, 230);
  int dark = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 200; ++x) dark += r.image.at<cv::Vec3b>(y, x)[0] < 128;
  EXPECT_GT(dark, 30);  // the text is there
  const Disc d = measure_dark(r.image(cv::Rect(0, 30, 200, 200)));
  EXPECT_NEAR(d.cx, 60, 0.05);
  EXPECT_NEAR(d.cy, 80, 0.05);
}

TEST_F(RenderTest, PngRoundTrip) {
  Scene s;
  s.centers = {{0.3, 0.5, 0.6}, {0.6, 0.4, 0.4}};
  s.radii = {0.1, 0.15};
  s.scalar = {0, 1};
  s.title = "roundtrip";
  s.walls = {SurfaceMesh{{{0, 0.9, 0}, {1, 0.9, 0}, {1, 0.9, 1}}, {{0, 1, 2}}}};
  ViewSpec v = unit_view(ViewSpec::front());
  v.ambient = 0.3;
  const fs::path p = dir / "pics" / "frame_0001.png";
  render_scene(s, v, p.string());
  const cv::Mat back = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  const cv::Mat expected = render_image(s, v).image;
  ASSERT_EQ(back.type(), CV_8UC3);
  ASSERT_EQ(back.size(), expected.size());
  EXPECT_EQ(cv::norm(back, expected, cv::NORM_INF), 0);
}

TEST_F(RenderTest, BadPathsAreErrorsNamingThem) {
  fs::create_directories(dir);
  std::ofstream(dir / "file") << "x";
  const Scene s = one_black_sphere({0.5, 0.5, 0.5}, 0.1);
  const std::string bad = (dir / "file" / "x.png").string();
  try {
    render_scene(s, unit_view(ViewSpec::front()), bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  EXPECT_THROW(render_scene(s, unit_view(ViewSpec::front()), (dir / "x.bmpx").string()), Error);
}

TEST_F(RenderTest, BadScenesAndViewsAreErrors) {
  Scene s = one_black_sphere({0.5, 0.5, 0.5}, 0.1);
  s.scalar = {std::numeric_limits<double>::quiet_NaN()};
  try {
    render_image(s, unit_view(ViewSpec::front()));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index 0"), std::string::npos) << e.what();
  }
  s.scalar.clear();
  s.radii = {0.1, 0.2};
  EXPECT_THROW(render_image(s, unit_view(ViewSpec::front())), Error);
  s.radii = {0.1};
  ViewSpec v = unit_view(ViewSpec::front());
  v.up = {0, 2, 0};  // parallel to the direction
  EXPECT_THROW(render_image(s, v), Error);
  v = unit_view(ViewSpec::front());
  v.pixels_per_metre = 1e6;  // a 10^6 px picture
  EXPECT_THROW(render_image(s, v), Error);
  s.walls = {SurfaceMesh{{{0, 0, 0}}, {{0, 1, 2}}}};
  EXPECT_THROW(render_image(s, unit_view(ViewSpec::front())), Error);
}

TEST_F(RenderTest, EmptySceneIsBlankNotAnError) {
  const auto r = render_image(Scene{}, ViewSpec::front());
  EXPECT_EQ(r.image.cols, 800);
  EXPECT_EQ(cv::norm(r.image, cv::Mat(r.image.size(), CV_8UC3, cv::Scalar(255, 255, 255)), cv::NORM_INF), 0);
}

namespace {
struct Moments {
  double area = 0, cx = 0, cy = 0, sxx = 0, syy = 0, sxy = 0;
};
// Area, centroid and central second moments of the dark region (coverage-weighted).
Moments dark_moments(const cv::Mat& img) {
  Moments m;
  const Disc d = measure_dark(img);
  m.area = d.area, m.cx = d.cx, m.cy = d.cy;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double f = 1 - img.at<cv::Vec3b>(y, x)[1] / 255.0;
      const double dx = x + 0.5 - d.cx, dy = y + 0.5 - d.cy;
      m.sxx += f * dx * dx, m.syy += f * dy * dy, m.sxy += f * dx * dy;
    }
  m.sxx /= m.area, m.syy /= m.area, m.sxy /= m.area;
  return m;
}
}  // namespace

TEST_F(RenderTest, EllipsoidSilhouetteMatchesTheProjectedEllipse) {
  // Semi-axes 0.2, 0.1, 0.05, turned 30 degrees about y (the front camera's axis): the
  // outline is the ellipse with semi-axes 0.2 and 0.05 (x and z) turned by 30 degrees in
  // the picture. A uniform ellipse of shape matrix C has area pi sqrt(det C) and second
  // moments C / 4.
  const double ang = 30 * kPi / 180;
  Scene s;
  s.ellipsoid_centers = {{0.5, 0.5, 0.5}};
  s.ellipsoid_orientations = {Quat(Eigen::AngleAxisd(ang, Vec3::UnitY()))};
  s.ellipsoid_semi_axes = {{0.2, 0.1, 0.05}};
  const auto img = render_image(s, black(unit_view(ViewSpec::front()))).image;
  const Moments m = dark_moments(img);
  const double a = 0.2 * 200, c = 0.05 * 200;
  EXPECT_NEAR(m.area, kPi * a * c, 0.01 * kPi * a * c);
  EXPECT_NEAR(m.cx, 100, 0.05);
  EXPECT_NEAR(m.cy, 100, 0.05);
  // Rotation about +y takes x towards -z; in pixels (y down) the long axis rises to the right
  // by... a direction (cos, sin) in (x, z) is (cos, -sin) in pixels; x -> (cos, -sin(ang))
  // in (x, z) world -> (cos, +sin) in pixels.
  const double co = std::cos(ang), si = std::sin(ang);
  const double cxx = a * a * co * co + c * c * si * si, cyy = a * a * si * si + c * c * co * co;
  const double cxy = (a * a - c * c) * co * si;
  EXPECT_NEAR(m.sxx, cxx / 4, 0.02 * cxx / 4);
  EXPECT_NEAR(m.syy, cyy / 4, 0.03 * cyy / 4);
  EXPECT_NEAR(m.sxy, cxy / 4, 0.02 * std::abs(cxy) / 4);
}

TEST_F(RenderTest, EllipsoidShadingDepthAndFit) {
  // Long axis along the view direction (y): the outline is a circle of radius 0.1 (axes b
  // and c after turning x to y), lit fully at the centre by a light from the viewer.
  ViewSpec v = unit_view(ViewSpec::front());
  v.ambient = 0.2;
  v.light = {0, 0, 1};
  v.sphere_colour = cv::Scalar(200, 100, 50);
  Scene s;
  s.ellipsoid_centers = {{60.5 / 200, 0.5, 1 - 80.5 / 200}};
  s.ellipsoid_orientations = {Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()))};  // x -> y
  s.ellipsoid_semi_axes = {{0.3, 0.1, 0.1}};
  cv::Mat img = render_image(s, v).image;
  expect_colour(img.at<cv::Vec3b>(80, 60), cv::Vec3b(200, 100, 50), 0, "centre");
  // At screen offset x = 0.6 b the ray meets x^2/b^2 + y^2/a^2 = 1 at y = -0.8 a; the normal
  // is along (x / b^2, y / a^2) = (0.6 / b, -0.8 / a), so its component towards the viewer
  // is (0.8 / a) / |.|: smaller than a sphere's 0.8 because the ellipsoid is long in depth.
  const double nz = (0.8 / 0.3) / std::hypot(0.6 / 0.1, 0.8 / 0.3);
  const double shade = 0.2 + 0.8 * nz;
  expect_colour(img.at<cv::Vec3b>(80, 72), cv::Vec3b(200 * shade + 0.5, 100 * shade + 0.5, 50 * shade + 0.5), 1, "rho 0.6");
  // An ellipsoid in front of a sphere covers it, and one behind is covered.
  Scene d;
  d.centers = {{0.5, 0.5, 0.5}};
  d.radii = {0.1};
  d.ellipsoid_centers = {{0.5, 0.3, 0.5}};
  d.ellipsoid_orientations = {Quat::Identity()};
  d.ellipsoid_semi_axes = {{0.15, 0.15, 0.05}};
  d.category = {0, 1};  // sphere, then ellipsoid
  img = render_image(d, unit_view(ViewSpec::front())).image;
  EXPECT_EQ(img.at<cv::Vec3b>(100, 100), category_colour(1));
  EXPECT_EQ(img.at<cv::Vec3b>(100 - 15, 100), category_colour(0));  // above the flat ellipsoid
  d.ellipsoid_centers = {{0.5, 0.7, 0.5}};
  img = render_image(d, unit_view(ViewSpec::front())).image;
  EXPECT_EQ(img.at<cv::Vec3b>(100, 100), category_colour(0));
  EXPECT_EQ(img.at<cv::Vec3b>(100, 100 + 25), category_colour(1));  // beside the sphere
  // Fit-to-scene frames the ellipsoid by its true extent (support function).
  Scene f;
  f.ellipsoid_centers = {{0, 0, 0}};
  f.ellipsoid_orientations = {Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()))};  // x -> -z
  f.ellipsoid_semi_axes = {{0.3, 0.2, 0.1}};
  ViewSpec fv = ViewSpec::front();
  fv.margin_fraction = 0;
  fv.width = 100;
  const auto r = render_image(f, fv);
  EXPECT_NEAR(r.projection.pixels_per_metre, 100 / 0.2, 1e-9);  // extent along x: 2 * 0.1
  EXPECT_EQ(r.image.rows, 300);                                 // along z: 2 * 0.3
  EXPECT_THROW(render_image(Scene{{}, {}, {{0, 0, 0}}, {Quat::Identity()}, {{0.1, 0, 0.1}}}, fv), Error);
  f.scalar = {1, 2};  // one particle, two values
  EXPECT_THROW(render_image(f, fv), Error);
}
