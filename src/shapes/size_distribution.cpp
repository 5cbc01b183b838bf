// Reproducible per-particle seed sizes from truncated normal distributions.
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace soydem {

namespace {

// Uniform in (0, 1): the top 53 bits of one engine output, never exactly 0.
double open_uniform(std::mt19937_64& rng) {
  return (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

void check_spread(double relative_sd, double truncation_sd) {
  if (!std::isfinite(relative_sd) || relative_sd < 0 || relative_sd > kMaxRelativeSd)
    throw Error(fmt::format("size distribution: relative sd must be in [0, {:g}], got {}", kMaxRelativeSd,
                            relative_sd));
  if (!std::isfinite(truncation_sd) || truncation_sd < kMinTruncationSd)
    throw Error(fmt::format("size distribution: truncation must be >= {:g} sd, got {}", kMinTruncationSd,
                            truncation_sd));
  if (relative_sd * truncation_sd >= kMaxSpreadReach)
    throw Error(fmt::format("size distribution: relative sd x truncation must be < {:g} (sizes stay > 0)",
                            kMaxSpreadReach));
}

// 1 + relative_sd z, z a standard normal within +-truncation_sd.
double truncated_factor(std::mt19937_64& rng, PortableNormal& normal, double relative_sd, double truncation_sd) {
  if (relative_sd == 0) return 1;
  while (true) {  // acceptance >= 38 % for truncation >= 0.5 sd
    const double z = normal(rng);
    if (std::abs(z) <= truncation_sd) return 1 + relative_sd * z;
  }
}

}  // namespace

double PortableNormal::operator()(std::mt19937_64& rng) {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = open_uniform(rng), u2 = open_uniform(rng);
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * kPi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

SeedSizeSampler::SeedSizeSampler(const SizeDistribution& d, std::uint64_t seed)
    : dist_(d), rng_(seed) {
  check_seed_size(d.mean, "size distribution mean");
  check_spread(d.relative_sd, d.truncation_sd);
}

double SeedSizeSampler::truncated(double mean) {
  return mean * truncated_factor(rng_, normal_, dist_.relative_sd, dist_.truncation_sd);
}

ScaleSampler::ScaleSampler(double relative_sd, double truncation_sd, std::uint64_t seed)
    : relative_sd_(relative_sd), truncation_sd_(truncation_sd), rng_(seed) {
  check_spread(relative_sd, truncation_sd);
}

double ScaleSampler::next() { return truncated_factor(rng_, normal_, relative_sd_, truncation_sd_); }

SeedSize SeedSizeSampler::next() {
  double v[3] = {truncated(dist_.mean.L), truncated(dist_.mean.W), truncated(dist_.mean.T)};
  std::sort(v, v + 3, [](double a, double b) { return a > b; });
  return {v[0], v[1], v[2]};
}

}  // namespace soydem
