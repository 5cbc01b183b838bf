// Built-in particle models: Yan (decoded Table 1), the comparison models (reconstructions)
// and the ellipsoid descriptor. Rules are documented in docs/models.md.
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <map>
#include <utility>

namespace soydem {

void check_seed_size(const SeedSize& s, const std::string& context) {
  const bool finite = std::isfinite(s.L) && std::isfinite(s.W) && std::isfinite(s.T);
  if (!finite || !(s.T > 0) || s.W < s.T || s.L < s.W) {
    throw Error(fmt::format(
        "{}: a seed size needs L >= W >= T > 0 (got L = {} mm, W = {} mm, T = {} mm)", context,
        s.L * 1e3, s.W * 1e3, s.T * 1e3));
  }
  // "mass must be > 0 (got inf)" named no size.
  if (s.T < kMinSeedDimension || s.L > kMaxSeedDimension)
    throw Error(fmt::format("{}: L, W and T must lie within {:g} mm .. {:g} mm (got L = {:g} mm, W = {:g} mm, T = {:g} mm)",
                            context, kMinSeedDimension * 1e3, kMaxSeedDimension * 1e3, s.L * 1e3, s.W * 1e3,
                            s.T * 1e3));
}

double sphericity(const SeedSize& s) { return std::cbrt(s.L * s.W * s.T) / s.L; }

double ellipsoid_volume(const Vec3& e) { return 4.0 / 3.0 * kPi * e.x() * e.y() * e.z(); }

namespace {

// Root s > -1 of sum_i (r_i z_i / (s + r_i))^2 = 1 (r_i >= 1, z_i > 0) by bisection; this is
// the Lagrange condition of the closest point on an ellipse/ellipsoid in scaled variables.
template <int N>
double closest_point_root(const std::array<double, N>& r, const std::array<double, N>& z) {
  auto g = [&](double s) {
    double sum = 0;
    for (int i = 0; i < N; ++i) {
      const double t = r[i] * z[i] / (s + r[i]);
      sum += t * t;
    }
    return sum - 1;
  };
  double zmin = z[0];
  double norm = 0;
  for (int i = 0; i < N; ++i) {
    if (r[i] == 1.0) zmin = std::min(zmin, z[i]);
    norm += (r[i] * z[i]) * (r[i] * z[i]);
  }
  double lo = zmin - 1;          // g(lo) >= 0
  double hi = std::sqrt(norm) - 1;  // g(hi) <= 0
  if (hi < lo) std::swap(lo, hi);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    if (g(mid) > 0) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

// Closest-point distance for an ellipse with e0 >= e1 > 0 and a point y0, y1 >= 0.
double ellipse_distance(double e0, double e1, double y0, double y1) {
  if (y1 > 0) {
    if (y0 > 0) {
      const std::array<double, 2> r{(e0 / e1) * (e0 / e1), 1.0};
      const std::array<double, 2> z{y0 / e0, y1 / e1};
      const double s = closest_point_root<2>(r, z);
      const double x0 = r[0] * y0 / (s + r[0]);
      const double x1 = y1 / (s + 1);
      return std::hypot(x0 - y0, x1 - y1);
    }
    return std::abs(y1 - e1);
  }
  const double denom = e0 * e0 - e1 * e1;
  if (e0 * y0 < denom) {  // the nearest point leaves the axis
    const double q = e0 * y0 / denom;
    const double x0 = e0 * q, x1 = e1 * std::sqrt(std::max(0.0, 1 - q * q));
    return std::hypot(x0 - y0, x1);
  }
  return std::abs(y0 - e0);
}

}  // namespace

double distance_to_ellipsoid_surface(const Vec3& p, const Vec3& semi_axes) {
  // Sort the axes e0 >= e1 >= e2 and fold the point into the first octant.
  std::array<std::pair<double, double>, 3> ax{{{semi_axes.x(), std::abs(p.x())},
                                               {semi_axes.y(), std::abs(p.y())},
                                               {semi_axes.z(), std::abs(p.z())}}};
  std::sort(ax.begin(), ax.end(), [](auto& u, auto& v) { return u.first > v.first; });
  const double e0 = ax[0].first, e1 = ax[1].first, e2 = ax[2].first;
  const double y0 = ax[0].second, y1 = ax[1].second, y2 = ax[2].second;
  if (y2 > 0) {
    if (y1 > 0) {
      if (y0 > 0) {
        const std::array<double, 3> r{(e0 / e2) * (e0 / e2), (e1 / e2) * (e1 / e2), 1.0};
        const std::array<double, 3> z{y0 / e0, y1 / e1, y2 / e2};
        const double s = closest_point_root<3>(r, z);
        const Vec3 x(r[0] * y0 / (s + r[0]), r[1] * y1 / (s + r[1]), y2 / (s + 1));
        return (x - Vec3(y0, y1, y2)).norm();
      }
      return ellipse_distance(e1, e2, y1, y2);
    }
    if (y0 > 0) return ellipse_distance(e0, e2, y0, y2);
    return std::abs(y2 - e2);
  }
  // On the plane of the two largest axes the nearest point may leave that plane.
  const double d0 = e0 * e0 - e2 * e2, d1 = e1 * e1 - e2 * e2;
  if (e0 * y0 < d0 && e1 * y1 < d1) {
    const double q0 = e0 * y0 / d0, q1 = e1 * y1 / d1;
    const double disc = 1 - q0 * q0 - q1 * q1;
    if (disc > 0) {
      const Vec3 x(e0 * q0, e1 * q1, e2 * std::sqrt(disc));
      return (x - Vec3(y0, y1, 0)).norm();
    }
  }
  return ellipse_distance(e0, e1, y0, y1);
}

double sphere_protrusion(const SubSphere& s, const Vec3& e) {
  const Vec3 q = s.center.cwiseQuotient(e);
  const double d = distance_to_ellipsoid_surface(s.center, e);
  return q.squaredNorm() <= 1 ? s.radius - d : s.radius + d;
}

Aabb ParticleModel::extents() const {
  Aabb box;
  if (ellipsoid || spheres.empty()) {
    box.extend(-semi_axes());
    box.extend(semi_axes());
    return box;
  }
  for (const auto& s : spheres) {
    box.extend(s.center - Vec3::Constant(s.radius));
    box.extend(s.center + Vec3::Constant(s.radius));
  }
  return box;
}

// ---------------------------------------------------------------------------------------
// Yan (Table 1)
// ---------------------------------------------------------------------------------------

double yan_r6_closed_form(double /*a*/, double c) {
  // With s = sqrt(a^2 - c^2) the table's terms reduce to c^4/(9 s^2), c^2 and a^2c^2/(9 s^2):
  // r^2 = c^2 (1 - 1/9). The ball at x = s/3 touching the a-c ellipse, whatever a is.
  return c * std::sqrt(8.0) / 3.0;
}

double yan_r6_table_formula(double a, double c) {
  const double s = std::sqrt(a * a - c * c);
  const double t1 = a * a * s / (3 * (a * a - c * c)) - s / 3;
  const double t3 = a * c * s / (3 * (a * a - c * c));
  return std::sqrt(t1 * t1 + c * c - t3 * t3);
}

std::vector<SubSphere> yan_spheres(double a, double b, double c, int n) {
  if (n != 5 && n != 9 && n != 13) throw Error(fmt::format("Yan model: {} balls (5, 9 or 13)", n));
  std::vector<SubSphere> s;
  auto add = [&](double x, double y, double r) { s.push_back({Vec3(x, y, 0), r}); };
  const double xo = a - c * c / a, yo = b - c * c / b;
  add(0, 0, c);                       // 1
  add(xo, 0, c * c / a);              // 2
  add(-xo, 0, c * c / a);             // 3
  add(0, yo, c * c / b);              // 4
  add(0, -yo, c * c / b);             // 5
  if (n == 5) return s;
  const double x6 = std::sqrt(std::max(0.0, a * a - c * c)) / 3;
  const double y8 = std::sqrt(std::max(0.0, b * b - c * c)) / 3;
  add(x6, 0, yan_r6_closed_form(a, c));   // 6
  add(-x6, 0, yan_r6_closed_form(a, c));  // 7
  add(0, y8, yan_r6_closed_form(b, c));   // 8
  add(0, -y8, yan_r6_closed_form(b, c));  // 9
  if (n == 9) return s;
  add(xo / 2, yo / 2, c * c / b);     // 10
  add(xo / 2, -yo / 2, c * c / b);    // 11
  add(-xo / 2, -yo / 2, c * c / b);   // 12
  add(-xo / 2, yo / 2, c * c / b);    // 13
  return s;
}

namespace {

double inscribed_radius(const Vec3& centre, const Vec3& e) {
  return distance_to_ellipsoid_surface(centre, e);
}

// Centre ball, k equally spaced balls on each half of the x and y axes, and for 13 balls
// four diagonal balls at half the outer axis centres: the Yan layout with plain spacing.
std::vector<Vec3> layout_centres(int n, double xo, double yo, double xi, double yi) {
  std::vector<Vec3> c{Vec3::Zero(), {xo, 0, 0}, {-xo, 0, 0}, {0, yo, 0}, {0, -yo, 0}};
  if (n >= 9) {
    for (const Vec3& p : {Vec3(xi, 0, 0), Vec3(-xi, 0, 0), Vec3(0, yi, 0), Vec3(0, -yi, 0)})
      c.push_back(p);
  }
  if (n == 13) {
    for (const Vec3& p : {Vec3(xo / 2, yo / 2, 0), Vec3(xo / 2, -yo / 2, 0),
                          Vec3(-xo / 2, -yo / 2, 0), Vec3(-xo / 2, yo / 2, 0)})
      c.push_back(p);
  }
  return c;
}

std::vector<SubSphere> lv_spheres(const Vec3& e, int n) {
  const double a = e.x(), b = e.y();
  const int k = n == 5 ? 1 : 2;  // balls per half axis
  const double xo = a * k / (k + 1), yo = b * k / (k + 1);
  const double xi = a / (k + 1), yi = b / (k + 1);
  std::vector<SubSphere> s;
  for (const Vec3& p : layout_centres(n, xo, yo, xi, yi)) s.push_back({p, inscribed_radius(p, e)});
  return s;
}

std::vector<SubSphere> xu_spheres(const Vec3& e, int n) {
  const double a = e.x(), b = e.y(), c = e.z();
  const double xo = a - c, yo = b - c;  // tips at +-a and +-b
  std::vector<SubSphere> s;
  for (const Vec3& p : layout_centres(n, xo, yo, xo / 2, yo / 2)) s.push_back({p, c});
  return s;
}

std::vector<SubSphere> four_ball_spheres(const Vec3& e) {
  const double a = e.x(), c = e.z();
  const double ro = c * c / a, xo = a - ro, xi = xo / 3;
  std::vector<SubSphere> s;
  s.push_back({Vec3(-xo, 0, 0), ro});
  s.push_back({Vec3(-xi, 0, 0), inscribed_radius(Vec3(-xi, 0, 0), e)});
  s.push_back({Vec3(xi, 0, 0), inscribed_radius(Vec3(xi, 0, 0), e)});
  s.push_back({Vec3(xo, 0, 0), ro});
  return s;
}

std::string normalise_model_key(const std::string& name) {
  std::string k;
  for (char ch : name) {
    if (ch == '-' || ch == '_' || ch == ' ') continue;
    k += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  }
  if (k.size() >= 2 && k.back() == 'b' && std::isdigit(static_cast<unsigned char>(k[k.size() - 2])))
    k.pop_back();
  return k;
}

}  // namespace

const std::vector<std::string>& model_names() {
  static const std::vector<std::string> names{"1b",    "4b",    "yan-5", "yan-9",
                                              "yan-13", "lv-5",  "lv-9",  "lv-13",
                                              "xu-5",  "xu-9",  "xu-13", "ellipsoid"};
  return names;
}

std::string canonical_model_name(const std::string& name) {
  const std::string key = normalise_model_key(name);
  for (const auto& canonical : model_names())
    if (normalise_model_key(canonical) == key) return canonical;
  std::string list;
  for (const auto& n : model_names()) list += (list.empty() ? "" : ", ") + n;
  throw Error(fmt::format("unknown particle model '{}'; valid models: {} (case and a trailing "
                          "'B' are ignored, e.g. Yan-13B)",
                          name, list));
}

std::string model_label(const std::string& canonical) {
  if (canonical == "1b") return "1B";
  if (canonical == "4b") return "4B";
  if (canonical == "ellipsoid") return "Ellipsoid";
  if (canonical == "user") return "User";
  const auto dash = canonical.find('-');
  if (dash == std::string::npos) return canonical;
  std::string family = canonical.substr(0, dash);
  family[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(family[0])));
  return family + "-" + canonical.substr(dash + 1) + "B";
}

ParticleModel build_model(const std::string& name, const SeedSize& size,
                          const std::string& variety) {
  const std::string key = canonical_model_name(name);
  check_seed_size(size, "model " + model_label(key));
  ParticleModel m;
  m.name = key;
  m.label = model_label(key);
  m.variety = variety;
  m.L = size.L;
  m.W = size.W;
  m.T = size.T;
  const Vec3 e = size.semi_axes();
  const double a = e.x(), b = e.y(), c = e.z();
  const int n = key.find('-') != std::string::npos ? std::stoi(key.substr(key.find('-') + 1)) : 0;

  if (key == "ellipsoid") {
    m.ellipsoid = true;
    m.rule = "true ellipsoid with semi-axes L/2, W/2, T/2 (its own contact detection)";
  } else if (key == "1b") {
    m.spheres = {{Vec3::Zero(), std::cbrt(size.L * size.W * size.T) / 2}};
    m.rule = "one sphere of the ellipsoid's volume, D = (L W T)^(1/3)";
  } else if (key == "4b") {
    m.spheres = four_ball_spheres(e);
    m.reconstruction = true;
    m.rule = "assumed reconstruction: four balls on the length axis, centres equally spaced; "
             "outer balls r = c^2/a with tips at +-a, inner balls the largest inside the ellipsoid";
  } else if (key.rfind("yan-", 0) == 0) {
    m.spheres = yan_spheres(a, b, c, n);
    m.rule = "Yan et al. 2021 Table 1 (decoded): balls 1-" + std::to_string(n);
  } else if (key.rfind("lv-", 0) == 0) {
    m.spheres = lv_spheres(e, n);
    m.reconstruction = true;
    m.rule = std::string("assumed reconstruction: Yan layout with centres equally spaced on "
                         "each half axis (") +
             (n == 5 ? "a/2, b/2" : "a/3, 2a/3, b/3, 2b/3") +
             (n == 13 ? ", diagonals at half the outer centres" : "") +
             "), each radius the largest that fits inside the ellipsoid";
  } else if (key.rfind("xu-", 0) == 0) {
    m.spheres = xu_spheres(e, n);
    m.reconstruction = true;
    m.rule = std::string("assumed reconstruction: equal radii r = c = T/2, outer tips at +-a and "
                         "+-b") +
             (n >= 9 ? ", inner axis balls half-way" : "") +
             (n == 13 ? ", diagonals at half the outer centres" : "") +
             " (extents L, W, T; balls may poke out of the ellipsoid)";
  }

  // 1B and the equal-radius Xu balls poke out by design; elsewhere it is worth a warning.
  const bool may_poke_out = key == "1b" || key.rfind("xu-", 0) == 0;
  for (std::size_t i = 0; i < m.spheres.size() && !may_poke_out; ++i) {
    const double out = sphere_protrusion(m.spheres[i], e);
    if (out > 1e-9 * a)
      m.warnings.push_back(fmt::format("ball {} pokes {:.4f} mm out of the ellipsoid", i + 1,
                                       out * 1e3));
  }
  return m;
}

}  // namespace soydem
