// Per-particle seed sizes: truncated normal statistics, ordering, reproducibility.
#include "soydem/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;

namespace {

struct Stats {
  double mean = 0, sd = 0, min = 1e300, max = -1e300;
};

Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) {
    s.mean += x;
    s.min = std::min(s.min, x);
    s.max = std::max(s.max, x);
  }
  s.mean /= v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / (v.size() - 1));
  return s;
}

// sd of a normal truncated at +-k sd, in units of the untruncated sd
double truncated_sd_factor(double k) {
  const double phi = std::exp(-0.5 * k * k) / std::sqrt(2 * kPi);
  return std::sqrt(1 - 2 * k * phi / std::erf(k / std::sqrt(2.0)));
}

}  // namespace

TEST(ShapesSizes, PortableNormalIsStandard) {
  std::mt19937_64 rng(1);
  PortableNormal normal;
  std::vector<double> v;
  for (int i = 0; i < 200000; ++i) v.push_back(normal(rng));
  const Stats s = stats(v);
  EXPECT_NEAR(s.mean, 0, 0.01);
  EXPECT_NEAR(s.sd, 1, 0.01);
  int beyond2 = 0;
  for (double x : v) beyond2 += std::abs(x) > 2;
  EXPECT_NEAR(beyond2 / 200000.0, 0.0455, 0.003);
  // the engine itself is specified by the standard (10000th output of the default seed)
  std::mt19937_64 standard;
  standard.discard(9999);
  EXPECT_EQ(standard(), 9981545732273789042ull);
}

TEST(ShapesSizes, MeanSdAndTruncation) {
  // Well-separated means so that ordering never swaps: each dimension is its own law.
  const SizeDistribution d{{10e-3, 6e-3, 3e-3}, 0.04, 2.5};
  SeedSizeSampler sampler(d, 2024);
  std::vector<double> L, W, T;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const SeedSize s = sampler.next();
    L.push_back(s.L);
    W.push_back(s.W);
    T.push_back(s.T);
  }
  const double f = truncated_sd_factor(2.5);
  EXPECT_NEAR(f, 0.9546, 1e-3);
  for (const auto& [v, mean] : {std::pair{&L, 10e-3}, std::pair{&W, 6e-3}, std::pair{&T, 3e-3}}) {
    const Stats s = stats(*v);
    const double sd = 0.04 * mean;
    EXPECT_NEAR(s.mean, mean, 4 * f * sd / std::sqrt(n));
    EXPECT_NEAR(s.sd / (f * sd), 1, 0.01);
    EXPECT_GE(s.min, mean - 2.5 * sd);
    EXPECT_LE(s.max, mean + 2.5 * sd);
    EXPECT_LT(s.min, mean - 2.3 * sd);  // the tails are really reached
    EXPECT_GT(s.max, mean + 2.3 * sd);
  }
}

TEST(ShapesSizes, PresetSamplesAreOrderedAndCloseToTheMean) {
  for (const auto& p : variety_presets()) {
    SeedSizeSampler sampler({p.size}, 7);
    std::vector<double> L;
    for (int i = 0; i < 20000; ++i) {
      const SeedSize s = sampler.next();
      ASSERT_GE(s.L, s.W);
      ASSERT_GE(s.W, s.T);
      L.push_back(s.L);
    }
    // sorting biases the mean of L up a little where L and W are close (S-42 most)
    const double bias = stats(L).mean / p.size.L - 1;
    EXPECT_GE(bias, -0.002) << p.name;
    EXPECT_LE(bias, 0.01) << p.name;
  }
}

TEST(ShapesSizes, ReproducibleBySeedAndRebuiltPerParticle) {
  const SizeDistribution d{find_variety("J-17").size};
  SeedSizeSampler a(d, 42), b(d, 42), c(d, 43);
  bool differs = false;
  for (int i = 0; i < 50; ++i) {
    const SeedSize sa = a.next(), sb = b.next(), sc = c.next();
    EXPECT_EQ(sa.L, sb.L);
    EXPECT_EQ(sa.T, sb.T);
    differs = differs || sa.L != sc.L;
    const auto m = build_model("yan-13", sa);
    const Aabb box = m.extents();
    EXPECT_NEAR(box.hi.x() - box.lo.x(), sa.L, 1e-15);
    EXPECT_NEAR(box.hi.z() - box.lo.z(), sa.T, 1e-15);
  }
  EXPECT_TRUE(differs);
}

TEST(ShapesSizes, InvalidDistributionsAreErrors) {
  EXPECT_THROW(SeedSizeSampler({{5e-3, 6e-3, 4e-3}}, 1), Error);
  EXPECT_THROW(SeedSizeSampler({{7e-3, 6e-3, 4e-3}, -0.1}, 1), Error);
  EXPECT_THROW(SeedSizeSampler({{7e-3, 6e-3, 4e-3}, 0.3, 5}, 1), Error);
  // The sampler's limit is the config's and the rigs' (it was 0.3 while they refused above 0.2).
  EXPECT_THROW(SeedSizeSampler({{7e-3, 6e-3, 4e-3}, 0.25, 2.5}, 1), Error);
  EXPECT_NO_THROW(SeedSizeSampler({{7e-3, 6e-3, 4e-3}, kMaxRelativeSd, 2.5}, 1));
  SeedSizeSampler fixed({{7e-3, 6e-3, 4e-3}, 0.0}, 1);
  EXPECT_EQ(fixed.next().W, 6e-3);
}
