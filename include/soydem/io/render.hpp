// PNG snapshots of a run: an orthographic picture of the spheres (shaded discs, Lambert
// lighting, correct occlusion with a per-pixel depth test), coloured by a scalar through a
// colour map (with a colour bar) or by an integer category (body, material), optional wall
// surfaces as translucent shaded polygons and/or feature-edge outlines, and a title line.
// Plain data in, so it does not depend on the engine's classes. See docs/output.md.
#pragma once

#include "soydem/geometry.hpp"
#include "soydem/types.hpp"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace soydem::io {

struct Scene {
  std::vector<Vec3> centers;
  std::vector<double> radii;
  // True-ellipsoid particles: centre, orientation (principal frame -> world), semi-axes.
  std::vector<Vec3> ellipsoid_centers;
  std::vector<Quat> ellipsoid_orientations;
  std::vector<Vec3> ellipsoid_semi_axes;
  // Colouring: one value per particle, spheres first, then ellipsoids.
  std::vector<double> scalar;       // empty, or per particle: coloured by the colour map
  std::string scalar_label;         // shown on the colour bar, e.g. "|v| [m/s]"
  std::vector<int> category;        // empty, or per particle: categorical palette
  std::vector<SurfaceMesh> walls;   // world coordinates
  // Optional, one per wall: true for a finite patch of an infinite surface (a plane), which is
  // drawn but does not frame the picture. Empty: every wall is bounded.
  std::vector<bool> wall_unbounded;
  std::string title;                // e.g. "t = 0.25 s"
};

enum class ColorMap { Viridis, Plasma, Inferno, Turbo, Jet };

// Colours are BGR (OpenCV's order).
struct ViewSpec {
  // Orthographic camera: `direction` points from the camera into the scene; `up` is
  // projected to the picture's vertical. Presets: front() (from -y), side() (from +x), top().
  Vec3 direction{0, 1, 0};
  Vec3 up{0, 0, 1};

  // Framing: `bounds` (a world box, shown exactly) or, unset, fit to the particles if
  // fit_particles and to the bounded walls if fit_walls, with margin_fraction of the larger
  // extent on each side. With nothing to fit, the particles, then all walls, are used.
  std::optional<Aabb> bounds;
  bool fit_particles = true;
  bool fit_walls = false;
  double margin_fraction = 0.05;
  // Scale: pixels_per_metre > 0 fixes it; otherwise the scene area is `width` pixels wide.
  double pixels_per_metre = 0;
  int width = 800;
  int max_pixels = 10000;  // per side; a larger picture is an Error (bad scale)

  // Sphere colours.
  ColorMap colormap = ColorMap::Viridis;
  std::optional<double> scalar_min, scalar_max;  // unset: the data's range
  bool colour_bar = true;
  cv::Scalar sphere_colour{180, 130, 70};        // when neither scalar nor category is given
  cv::Scalar background{255, 255, 255};

  // Lambert lighting: colour * (ambient + (1 - ambient) * max(0, n . light)); `light` is in
  // camera axes (x right, y up, z towards the viewer), normalised by the renderer.
  Vec3 light{-0.4, 0.5, 1.0};
  double ambient = 0.3;

  // Walls.
  bool wall_fill = true;
  double wall_alpha = 0.25;
  cv::Scalar wall_colour{160, 160, 160};
  bool wall_outline = true;
  cv::Scalar outline_colour{60, 60, 60};
  double feature_angle_deg = 30;  // outline edges where the surface bends more than this

  static ViewSpec front();  // camera at -y looking +y, z up: x to the right
  static ViewSpec side();   // camera at +x looking -x, z up: y to the right
  static ViewSpec top();    // camera at +z looking -z, y up: x to the right
};

// Where the world lands in a rendered picture.
struct Projection {
  Vec3 right{1, 0, 0}, up{0, 0, 1}, direction{0, 1, 0};  // orthonormal camera axes
  double u_min = 0, v_max = 0;   // world coordinates (along right, up) of the scene's top-left
  double pixels_per_metre = 1;
  int x_offset = 0, y_offset = 0;  // scene area's top-left pixel in the image
  int scene_width = 0, scene_height = 0;
  // Continuous pixel coordinates: pixel (i, j) covers [i, i+1) x [j, j+1).
  cv::Point2d to_pixel(const Vec3& p) const;
  double depth(const Vec3& p) const { return p.dot(direction); }  // larger = farther
};

struct RenderedImage {
  cv::Mat image;  // CV_8UC3, BGR
  Projection projection;
};

RenderedImage render_image(const Scene& scene, const ViewSpec& view);

// Renders and writes a PNG (atomically: temporary file + rename). Errors name the path.
void render_scene(const Scene& scene, const ViewSpec& view, const std::string& png_path);

// Encodes by the extension (.png, .jpg) and writes atomically.
void write_image(const cv::Mat& image, const std::string& path);

// The colour (BGR) of t in [0, 1] in the map (t clamped), as OpenCV's applyColorMap gives it.
cv::Vec3b colormap_colour(ColorMap map, double t);
// The categorical palette (Tableau 10), cycled for indices beyond 9.
cv::Vec3b category_colour(int index);

}  // namespace soydem::io
