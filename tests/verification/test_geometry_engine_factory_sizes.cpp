// Factories through a scenario config (issue #4): the sampled seed sizes follow the requested
// distribution, and nothing overlaps at the start.
//  - 1500 ellipsoid seeds with size_distribution {relative_sd: 0.04, truncation_sd: 2.5}
//    around L, W, T = 9, 7, 5 mm: each dimension is a normal truncated at +-2.5 sd (the sizes
//    are sorted L >= W >= T, which never reorders these: the truncated ranges do not meet).
//    An ellipsoid template keeps its semi-axes, so the sizes are read back exactly. Tests:
//    mean and standard deviation within 3 standard errors of the truncated normal's, every
//    size within the truncation bounds with the tails populated, and a Kolmogorov-Smirnov
//    test against the truncated normal's distribution function (fixed seed).
//  - `by: scale` grows any template as a whole: 2000 spheres of r = 3 mm with relative_sd 0.1,
//    truncation_sd 2 give radii that follow that truncated normal (same tests), each with the
//    mass and moment of inertia of a solid sphere of its radius; a two-sphere clump and a 5-ball
//    seed keep their shape (every length one factor times the template's), their mass grows
//    by that factor cubed and their moments by its fifth power, and agree with the mass
//    properties computed afresh from the scaled spheres.
//  - two factories over one region (seeds, then small spheres) give a mixture, not layers, with
//    either placement method: each kind's mean height within 5 % of the region's height of its
//    middle, and each kind found in the bottom and the top fifth.
//  - no two bounding spheres overlap; no particle touches a wall (a floor at the bottom of
//    the region and a sheet through its middle); the engine finds no touching contact.
#include "soydem/config.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace soydem;

namespace {

const char* kFactories = R"(simulation:
  duration: 0.01
  seed: 2024
materials:
  bean: {density: 1200, youngs_modulus: 2.0e8, poisson_ratio: 0.3}
  steel: {density: 7850, youngs_modulus: 2.0e11, poisson_ratio: 0.3}
interactions:
  - {materials: [bean, bean], restitution: 0.5, friction: 0.4}
  - {materials: [bean, steel], restitution: 0.5, friction: 0.4}
templates:
  seed: {material: bean, model: ellipsoid, size: {L: 9 mm, W: 7 mm, T: 5 mm}}
  ball: {material: bean, sphere: {radius: 3 mm}}
walls:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], material: steel}
  - {name: sheet, type: rectangle, center: [0.3, 0, 0.05], u: [0, 1, 0], v: [0, 0, 1], half_u: 0.1, half_v: 0.05,
     material: steel}
factories:
  - name: seeds
    template: seed
    count: 1500
    method: lattice
    region: {lo: [0, 0, 0], hi: [0.12, 0.12, 0.14]}
    size_distribution: {relative_sd: 0.04, truncation_sd: 2.5}
  - name: balls
    template: ball
    count: 300
    method: random
    region: {lo: [0.25, -0.03, 0], hi: [0.35, 0.03, 0.04]}
)";

// Standard normal distribution function.
double phi_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

struct Stats {
  double mean = 0, sd = 0, lo = 1e300, hi = -1e300, ks = 0;
};

// Sample statistics of `x`, and the Kolmogorov-Smirnov distance to the normal (mu, sigma)
// truncated at +-k sigma.
Stats stats(std::vector<double> x, double mu, double sigma, double k) {
  Stats s;
  const double n = static_cast<double>(x.size());
  for (double v : x) s.mean += v / n;
  for (double v : x) s.sd += (v - s.mean) * (v - s.mean) / (n - 1);
  s.sd = std::sqrt(s.sd);
  std::sort(x.begin(), x.end());
  s.lo = x.front();
  s.hi = x.back();
  const double f0 = phi_cdf(-k), norm = phi_cdf(k) - phi_cdf(-k);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = (phi_cdf((x[i] - mu) / sigma) - f0) / norm;
    s.ks = std::max({s.ks, std::abs(f - i / n), std::abs(f - (i + 1) / n)});
  }
  return s;
}

// Standard deviation of a normal truncated at +-k sigma, in units of sigma.
double truncated_sd_factor(double k) {
  const double pdf_k = std::exp(-0.5 * k * k) / std::sqrt(2 * kPi);
  return std::sqrt(1 - 2 * k * pdf_k / (phi_cdf(k) - phi_cdf(-k)));
}

// `x` drawn from the normal (mu, sigma) truncated at +-k sigma: mean and sd within 3 standard
// errors, every value within the bounds and the tails populated (beyond `tail` sigma), and a
// Kolmogorov-Smirnov distance below the 0.1 % critical value 1.95 / sqrt(n).
void expect_truncated_normal(const std::vector<double>& x, double mu, double sigma, double k, double tail,
                             const std::string& what) {
  const double n = static_cast<double>(x.size()), sigma_t = truncated_sd_factor(k) * sigma;
  const Stats s = stats(x, mu, sigma, k);
  std::printf("%s: mean %.5f mm (%.5f), sd %.5f mm (truncated normal %.5f), range [%.3f, %.3f] sd, KS D = %.4f\n",
              what.c_str(), 1e3 * s.mean, 1e3 * mu, 1e3 * s.sd, 1e3 * sigma_t, (s.lo - mu) / sigma, (s.hi - mu) / sigma,
              s.ks);
  EXPECT_LT(std::abs(s.mean - mu), 3 * sigma_t / std::sqrt(n)) << what;
  // Standard error of the sample sd, bounded by that of a normal: sigma / sqrt(2 n).
  EXPECT_LT(std::abs(s.sd - sigma_t), 3 * sigma_t / std::sqrt(2 * n)) << what;
  EXPECT_GE(s.lo, mu - k * sigma * (1 + 1e-12)) << what;
  EXPECT_LE(s.hi, mu + k * sigma * (1 + 1e-12)) << what;
  EXPECT_LT(s.lo, mu - tail * sigma) << what;
  EXPECT_GT(s.hi, mu + tail * sigma) << what;
  EXPECT_LT(s.ks, 1.95 / std::sqrt(n)) << what;
}

}  // namespace

TEST(FactoryFromConfig, SeedSizesFollowTheTruncatedNormal) {
  Scenario sc = load_scenario_text(kFactories, "factories.yaml");
  const Simulation& sim = *sc.sim;
  ASSERT_EQ(sim.bodies().size(), 1800u);
  std::vector<double> dims[3];
  for (std::size_t i = 0; i < sim.bodies().size(); ++i) {
    const BodyTemplate& t = sim.templates()[sim.bodies().template_index[i]];
    if (t.kind != ShapeKind::Ellipsoid) continue;
    Vec3 a = 2 * t.semi_axes;
    std::sort(a.data(), a.data() + 3, std::greater<>());
    for (int d = 0; d < 3; ++d) dims[d].push_back(a[d]);
  }
  ASSERT_EQ(dims[0].size(), 1500u);
  const double means[3] = {9e-3, 7e-3, 5e-3};
  const char* names[3] = {"L", "W", "T"};
  for (int d = 0; d < 3; ++d) expect_truncated_normal(dims[d], means[d], 0.04 * means[d], 2.5, 2, names[d]);
}

TEST(FactoryFromConfig, NoInitialOverlaps) {
  Scenario sc = load_scenario_text(kFactories, "factories.yaml");
  Simulation& sim = *sc.sim;
  const BodyArrays& b = sim.bodies();
  std::size_t pairs_close = 0;
  double worst = 1e300;  // smallest gap between bounding spheres, in metres
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double ri = sim.templates()[b.template_index[i]].bounding_radius;
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      const double rj = sim.templates()[b.template_index[j]].bounding_radius;
      const double gap = (b.position[i] - b.position[j]).norm() - ri - rj;
      worst = std::min(worst, gap);
      if (gap < 0.5e-3) ++pairs_close;
    }
  }
  std::printf("smallest gap between bounding spheres %.3g mm; %zu pairs closer than 0.5 mm\n", 1e3 * worst,
              pairs_close);
  EXPECT_GE(worst, 0.0);
  EXPECT_GT(pairs_close, 0u) << "the fill should be dense enough to test something";
  // The engine's own contact detection (exact ellipsoid geometry) agrees.
  sim.prepare();
  EXPECT_EQ(sim.touching_contact_count(), 0u);
  for (const auto& c : sim.wall_contacts()) EXPECT_LE(c.overlap, 0.0) << "body " << b.id[c.body];
  // The random fill straddles the sheet at x = 0.3: particles on both sides, none touching.
  int left = 0, right = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (sim.templates()[b.template_index[i]].kind == ShapeKind::Ellipsoid) continue;
    (b.position[i].x() < 0.3 ? left : right)++;
    EXPECT_GT(std::abs(b.position[i].x() - 0.3), 3e-3);
    EXPECT_GE(b.position[i].z(), 3e-3);
  }
  EXPECT_GT(left, 50);
  EXPECT_GT(right, 50);
}

TEST(FactoryFromConfig, SameSeedSamePlacementOtherSeedOther) {
  Scenario a = load_scenario_text(kFactories, "factories.yaml");
  Scenario b = load_scenario_text(kFactories, "factories.yaml");
  Scenario c = load_scenario_text(kFactories, "factories.yaml", {{"simulation.seed", "2025"}});
  ASSERT_EQ(a.sim->bodies().size(), b.sim->bodies().size());
  ASSERT_EQ(a.sim->bodies().size(), c.sim->bodies().size());
  std::size_t same_ab = 0, same_ac = 0;
  for (std::size_t i = 0; i < a.sim->bodies().size(); ++i) {
    same_ab += a.sim->bodies().position[i] == b.sim->bodies().position[i];
    same_ac += a.sim->bodies().position[i] == c.sim->bodies().position[i];
  }
  EXPECT_EQ(same_ab, a.sim->bodies().size());
  EXPECT_LT(same_ac, 10u);
}

namespace {

const char* kScaled = R"(simulation:
  duration: 0.01
  seed: 77
materials:
  bean: {density: 1200, youngs_modulus: 2.0e8, poisson_ratio: 0.3}
interactions:
  - {materials: [bean, bean], restitution: 0.5, friction: 0.4}
templates:
  ball: {material: bean, sphere: {radius: 3 mm}}
  pea: {material: bean, unit: mm, spheres: [[0, 0, 0, 3], [2.5, 0.5, 0, 2]]}
  seed: {material: bean, model: yan-5, variety: J-17}
factories:
  - {template: ball, count: 2000, method: lattice, region: {lo: [0, 0, 0], hi: [0.2, 0.2, 0.1]},
     size_distribution: {relative_sd: 0.1, truncation_sd: 2}}
  - {template: pea, count: 60, region: {lo: [0.3, 0, 0], hi: [0.4, 0.1, 0.1]},
     size_distribution: {relative_sd: 0.1}}
  - {template: seed, count: 40, region: {lo: [0.5, 0, 0], hi: [0.6, 0.1, 0.1]},
     size_distribution: {relative_sd: 0.1, by: scale}}
)";

const BodyTemplate& named(const Simulation& sim, const std::string& name) {
  for (const auto& t : sim.templates())
    if (t.name == name) return t;
  throw Error("no template " + name);
}

// Every body made from `base`: its template must be base grown by one factor s (each sphere's
// centre and radius, to rounding), mass s^3 and moments s^5 of base's; returns the factors.
std::vector<double> scale_factors(const Simulation& sim, const BodyTemplate& base, const std::string& prefix) {
  std::vector<double> factors;
  for (const auto& t : sim.templates()) {
    if (t.name.rfind(prefix + "#", 0) != 0) continue;
    const double s = t.spheres[0].radius / base.spheres[0].radius;
    EXPECT_EQ(t.spheres.size(), base.spheres.size()) << t.name;
    for (std::size_t k = 0; k < t.spheres.size(); ++k) {
      EXPECT_NEAR(t.spheres[k].radius, s * base.spheres[k].radius, 1e-15) << t.name;
      EXPECT_LT((t.spheres[k].center - s * base.spheres[k].center).norm(), 1e-15) << t.name;
    }
    EXPECT_NEAR(t.mass / base.mass, s * s * s, 1e-13) << t.name;
    for (int d = 0; d < 3; ++d)
      EXPECT_NEAR(t.principal_inertia[d] / base.principal_inertia[d], std::pow(s, 5), 1e-13) << t.name;
    EXPECT_NEAR(t.bounding_radius, s * base.bounding_radius, 1e-15) << t.name;
    EXPECT_EQ(t.material, base.material);
    factors.push_back(s);
  }
  return factors;
}

}  // namespace

TEST(FactoryFromConfig, ScaledSphereRadiiFollowTheTruncatedNormal) {
  Scenario sc = load_scenario_text(kScaled, "scaled.yaml");
  const Simulation& sim = *sc.sim;
  ASSERT_EQ(sim.bodies().size(), 2100u);
  std::vector<double> radii;
  const double rho = 1200, r0 = 3e-3;
  for (std::size_t i = 0; i < sim.bodies().size(); ++i) {
    const BodyTemplate& t = sim.templates()[sim.bodies().template_index[i]];
    if (t.name.rfind("ball#", 0) != 0) continue;
    ASSERT_EQ(t.spheres.size(), 1u);
    const double r = t.spheres[0].radius;
    const double m = rho * 4.0 / 3.0 * kPi * r * r * r;
    EXPECT_NEAR(t.mass, m, 1e-13 * m) << t.name;
    EXPECT_NEAR(t.principal_inertia.x(), 0.4 * m * r * r, 1e-13 * 0.4 * m * r * r) << t.name;
    EXPECT_EQ(t.principal_inertia.x(), t.principal_inertia.z()) << t.name;
    radii.push_back(r);
  }
  ASSERT_EQ(radii.size(), 2000u);
  expect_truncated_normal(radii, r0, 0.1 * r0, 2, 1.8, "radius");  // sd factor 0.8796
}

TEST(FactoryFromConfig, ScaledClumpsAndSeedsKeepTheirShape) {
  Scenario sc = load_scenario_text(kScaled, "scaled.yaml");
  const Simulation& sim = *sc.sim;
  for (const char* name : {"pea", "seed"}) {
    const BodyTemplate& base = named(sim, name);
    const std::vector<double> f = scale_factors(sim, base, name);
    ASSERT_EQ(f.size(), std::string(name) == "pea" ? 60u : 40u) << name;
    // The factors spread as asked (sd 0.1 truncated at 2.5 sd: 0.0955), not all one size.
    double mean = 0, var = 0;
    for (double v : f) mean += v / f.size();
    for (double v : f) var += (v - mean) * (v - mean) / (f.size() - 1);
    EXPECT_NEAR(mean, 1.0, 3 * 0.0955 / std::sqrt(f.size())) << name;
    EXPECT_GT(std::sqrt(var), 0.06) << name;
    EXPECT_LT(std::sqrt(var), 0.13) << name;
    for (double v : f) EXPECT_LE(std::abs(v - 1), 0.25 * (1 + 1e-12)) << name;
  }
  // The scaling law against mass properties computed afresh from the scaled spheres (the grid
  // integration of the union), for the smallest and the largest pea.
  const BodyTemplate& pea = named(sim, "pea");
  const std::vector<double> f = scale_factors(sim, pea, "pea");
  for (double s : {*std::min_element(f.begin(), f.end()), *std::max_element(f.begin(), f.end())}) {
    const std::vector<SubSphere> spheres = {{Vec3(0, 0, 0), 3e-3 * s}, {Vec3(2.5e-3 * s, 0.5e-3 * s, 0), 2e-3 * s}};
    const BodyTemplate fresh = make_body_template(model_from_sphere_table(spheres, "fresh"), 1200, 0);
    const double m = pea.mass * s * s * s;
    EXPECT_NEAR(fresh.mass, m, 5e-4 * m) << s;
    for (int d = 0; d < 3; ++d) {
      const double i = pea.principal_inertia[d] * std::pow(s, 5);
      EXPECT_NEAR(fresh.principal_inertia[d], i, 1e-3 * i) << s << " axis " << d;
    }
  }
}

TEST(FactoryFromConfig, FactoriesInOneRegionMix) {
  for (const char* method : {"random", "lattice"}) {
    const std::string text = fmt::format(R"(simulation: {{duration: 0.01}}
presets: [J-17]
templates:
  seed: {{material: soybean, model: yan-13, variety: J-17}}
  chaff: {{material: soybean, sphere: {{radius: 1.5 mm}}}}
walls:
  - {{type: box, lo: [0, 0, 0], hi: [0.06, 0.06, 0.12], material: galvanized-steel}}
factories:
  - {{template: seed, count: 250, method: {0}, region: {{lo: [0, 0, 0], hi: [0.06, 0.06, 0.12]}}}}
  - {{template: chaff, count: 400, method: {0}, region: {{lo: [0, 0, 0], hi: [0.06, 0.06, 0.12]}}}}
)",
                                         method);
    Scenario sc = load_scenario_text(text, "mix.yaml");
    const BodyArrays& b = sc.sim->bodies();
    ASSERT_EQ(b.size(), 650u) << method;
    double mean_z[2] = {0, 0};
    int n[2] = {0, 0}, bottom[2] = {0, 0}, top[2] = {0, 0};
    for (std::size_t i = 0; i < b.size(); ++i) {
      const int kind = sc.sim->templates()[b.template_index[i]].spheres.size() == 1 ? 1 : 0;
      const double z = b.position[i].z();
      mean_z[kind] += z;
      ++n[kind];
      bottom[kind] += z < 0.024;
      top[kind] += z > 0.096;
    }
    ASSERT_EQ(n[0], 250) << method;
    ASSERT_EQ(n[1], 400) << method;
    for (int k = 0; k < 2; ++k) {
      mean_z[k] /= n[k];
      std::printf("%s, %s: mean height %.1f mm (region middle 60), %d in the bottom fifth, %d in the top\n", method,
                  k ? "chaff" : "seeds", 1e3 * mean_z[k], bottom[k], top[k]);
      EXPECT_NEAR(mean_z[k], 0.06, 0.05 * 0.12) << method << " kind " << k;
      EXPECT_GT(bottom[k], n[k] / 10) << method << " kind " << k;
      EXPECT_GT(top[k], n[k] / 10) << method << " kind " << k;
    }
  }
}
