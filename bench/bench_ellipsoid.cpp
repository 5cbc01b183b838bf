// Microbenchmark of the ellipsoid contact queries on soybean-sized seeds (J-17 axes).
// Not a test: nothing is asserted. Google Benchmark when available, else a plain timer.
#include "soydem/ellipsoid.hpp"

#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

namespace {

using namespace soydem;

const Vec3 kAxes(3.8e-3, 3.4e-3, 2.785e-3);

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Quat q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized().toRotationMatrix();
}

// Pairs in contact (overlap ~ 0..3 % of c) with random orientations.
std::vector<std::pair<Ellipsoid, Ellipsoid>> make_pairs(int n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::pair<Ellipsoid, Ellipsoid>> pairs;
  while (static_cast<int>(pairs.size()) < n) {
    Ellipsoid a{Vec3::Zero(), random_rotation(rng), kAxes};
    Ellipsoid b{Vec3::Zero(), random_rotation(rng), kAxes};
    const Vec3 dir = Vec3(g(rng), g(rng), g(rng)).normalized();
    double lo = 0, hi = 2 * kAxes.x();
    const double target = 0.03 * kAxes.z() * u(rng);
    for (int it = 0; it < 60; ++it) {
      b.center = 0.5 * (lo + hi) * dir;
      (ellipsoid_ellipsoid_contact(a, b, 1.0).overlap > target ? lo : hi) = 0.5 * (lo + hi);
    }
    pairs.emplace_back(a, b);
  }
  return pairs;
}

}  // namespace

#if defined(SOYDEM_HAVE_BENCHMARK) && __has_include(<benchmark/benchmark.h>)
#include <benchmark/benchmark.h>

static void BM_PairCold(benchmark::State& state) {
  const auto pairs = make_pairs(256);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = pairs[i++ % pairs.size()];
    benchmark::DoNotOptimize(ellipsoid_ellipsoid_contact(p.first, p.second));
  }
}
BENCHMARK(BM_PairCold);

static void BM_PairWarm(benchmark::State& state) {
  const auto pairs = make_pairs(256);
  std::vector<double> lambda(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k)
    lambda[k] = ellipsoid_ellipsoid_contact(pairs[k].first, pairs[k].second).warm_start;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % pairs.size();
    benchmark::DoNotOptimize(ellipsoid_ellipsoid_contact(pairs[k].first, pairs[k].second, 0.0, lambda[k]));
  }
}
BENCHMARK(BM_PairWarm);

// A pair in contact at the last step, moved by a time step's 10 um since: its last normal passed
// (the engine's case for touching pairs), so no Perram-Wertheim solve.
static void BM_PairLastNormal(benchmark::State& state) {
  auto pairs = make_pairs(256);
  std::vector<Vec3> normal(pairs.size());
  std::vector<double> lambda(pairs.size());
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const EllipsoidContact c = ellipsoid_ellipsoid_contact(pairs[k].first, pairs[k].second);
    normal[k] = c.normal;
    lambda[k] = c.warm_start;
    pairs[k].second.center += 1e-5 * Vec3(g(rng), g(rng), g(rng)).normalized();
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % pairs.size();
    benchmark::DoNotOptimize(
        ellipsoid_ellipsoid_contact(pairs[k].first, pairs[k].second, 0.0, lambda[k], normal[k]));
  }
}
BENCHMARK(BM_PairLastNormal);

static void BM_PairRejectedByPw(benchmark::State& state) {
  auto pairs = make_pairs(256);
  for (auto& p : pairs) p.second.center *= 1.15;  // inside the bounding spheres, apart
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = pairs[i++ % pairs.size()];
    benchmark::DoNotOptimize(ellipsoid_ellipsoid_contact(p.first, p.second));
  }
}
BENCHMARK(BM_PairRejectedByPw);

static void BM_Plane(benchmark::State& state) {
  const auto pairs = make_pairs(256);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = pairs[i++ % pairs.size()];
    benchmark::DoNotOptimize(ellipsoid_plane_contact(p.first, Vec3(0, 0, -2.7e-3), Vec3::UnitZ()));
  }
}
BENCHMARK(BM_Plane);

static void BM_Sphere(benchmark::State& state) {
  const auto pairs = make_pairs(256);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = pairs[i++ % pairs.size()];
    benchmark::DoNotOptimize(ellipsoid_sphere_contact(p.first, p.second.center, 3.3e-3));
  }
}
BENCHMARK(BM_Sphere);

static void BM_Triangle(benchmark::State& state) {
  const auto pairs = make_pairs(256);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = pairs[i++ % pairs.size()];
    benchmark::DoNotOptimize(ellipsoid_triangle_contact(p.first, Vec3(-1e-3, -1e-3, -3e-3),
                                                        Vec3(4e-3, 0, -2.5e-3), Vec3(0, 4e-3, -2.6e-3)));
  }
}
BENCHMARK(BM_Triangle);

// Seeds lying flat-ish across a 7 mm hole, random yaw and small tilt: shallow rim contacts.
static std::vector<Ellipsoid> make_seeds_over_hole(int n) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Ellipsoid> seeds;
  for (int k = 0; k < n; ++k) {
    const Mat3 rot = (Eigen::AngleAxisd(2 * kPi * u(rng), Vec3::UnitZ()) *
                      Eigen::AngleAxisd(0.2 * (u(rng) - 0.5), Vec3::UnitX()))
                         .toRotationMatrix();
    seeds.push_back({Vec3(0.3e-3 * (u(rng) - 0.5), 0.3e-3 * (u(rng) - 0.5), 1.0e-3), rot, kAxes});
  }
  return seeds;
}

static void BM_Rim(benchmark::State& state) {
  const auto seeds = make_seeds_over_hole(256);
  std::vector<EllipsoidContact> out;
  std::size_t i = 0, contacts = 0;
  for (auto _ : state) {
    out.clear();
    ellipsoid_circle_contacts(seeds[i++ % seeds.size()], Vec3::Zero(), Vec3::UnitZ(),
                              Vec3::UnitX(), 3.5e-3, 1e-4, out);
    contacts += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["contacts_per_call"] = double(contacts) / double(i);
}
BENCHMARK(BM_Rim);

static void BM_HoleWall(benchmark::State& state) {
  auto seeds = make_seeds_over_hole(256);
  for (auto& s : seeds) s.center.z() = -0.5e-3;
  std::vector<EllipsoidContact> out;
  std::size_t i = 0;
  for (auto _ : state) {
    out.clear();
    ellipsoid_cylinder_inner_contacts(seeds[i++ % seeds.size()], Vec3::Zero(), Vec3::UnitZ(),
                                      3.9e-3, 1e-4, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_HoleWall);

BENCHMARK_MAIN();

#else

int main() {
  const auto pairs = make_pairs(256);
  const int reps = 200;
  double sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r)
    for (const auto& p : pairs) sink += ellipsoid_ellipsoid_contact(p.first, p.second).overlap;
  const auto t1 = std::chrono::steady_clock::now();
  const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / (reps * pairs.size());
  std::printf("ellipsoid-ellipsoid contact (cold): %.1f ns per call (checksum %g)\n", ns, sink);
  return 0;
}

#endif
