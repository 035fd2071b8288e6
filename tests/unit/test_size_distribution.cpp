// The bulk grains' size laws (core/size_distribution.hpp): their draws against their closed-form
// moments and bounds, and the closed form of the truncated normal's variance against a
// quadrature.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "granlift/core/size_distribution.hpp"

namespace granlift {
namespace {

struct Sample {
  double mean = 0, variance = 0, mean_cube = 0, lo = 1e9, hi = -1e9;
};

Sample draw_many(const SizeDistribution &law, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto next = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  Sample s;
  double sum = 0, sum2 = 0, sum3 = 0;
  for (int k = 0; k < n; ++k) {
    const double x = law.draw(next);
    sum += x, sum2 += x * x, sum3 += x * x * x;
    s.lo = std::min(s.lo, x), s.hi = std::max(s.hi, x);
  }
  s.mean = sum / n;
  s.variance = sum2 / n - s.mean * s.mean;
  s.mean_cube = sum3 / n;
  return s;
}

// Each sample moment within 5 standard errors of the closed form (n = 400,000).
void expect_moments(const SizeDistribution &law, const Sample &s, int n) {
  const double var = law.variance(), sd = std::sqrt(var);
  EXPECT_NEAR(s.mean, 1.0, 5 * sd / std::sqrt(n));
  // The variance of a sample variance is about (mu4 - var^2) / n <= 2 var^2 / n for these
  // light-tailed laws.
  EXPECT_NEAR(s.variance, var, 5 * var * std::sqrt(2.0 / n));
  EXPECT_NEAR(s.mean_cube, law.mean_cube(), 5 * 3 * sd / std::sqrt(n));
  EXPECT_GE(s.lo, law.smallest());
  EXPECT_LE(s.hi, law.largest());
}

TEST(SizeDistribution, UniformDrawsHaveTheirClosedFormMomentsAndOneNumberEach) {
  const SizeDistribution law{SizeLaw::uniform, 0.2, 2};
  EXPECT_DOUBLE_EQ(law.variance(), 0.04 / 3.0);
  EXPECT_DOUBLE_EQ(law.mean_cube(), 1.04);
  EXPECT_DOUBLE_EQ(law.largest(), 1.2);
  const int n = 400000;
  const Sample s = draw_many(law, n, 11);
  expect_moments(law, s, n);
  EXPECT_GT(s.hi, 1.199);  // the whole range is reached
  EXPECT_LT(s.lo, 0.801);
  // d (1 + p (2u - 1)), u the next number: the draws of the pouring before this law existed.
  double u = 0.25;
  EXPECT_EQ(law.draw([&] { return u; }), 1.0 + 0.2 * (2.0 * 0.25 - 1.0));
  EXPECT_EQ(SizeDistribution{}.draw([&] { return u; }), 1.0);  // monodisperse
}

TEST(SizeDistribution, TruncatedNormalOfTheExperimentsBeadsHasItsClosedFormMoments) {
  const double s = 30.0 / 530.0; // 530 +- 30 um, cut at 2 standard deviations
  const SizeDistribution law{SizeLaw::truncated_normal, s, 2.0};
  // <z^2> of the truncated standard normal by Simpson's rule on [-c, c].
  const int m = 2000;
  double num = 0, den = 0;
  for (int k = 0; k <= m; ++k) {
    const double z = -2.0 + 4.0 * k / m, w = (k == 0 || k == m) ? 1 : (k % 2 ? 4 : 2);
    const double phi = std::exp(-0.5 * z * z);
    num += w * z * z * phi, den += w * phi;
  }
  EXPECT_NEAR(law.shape_variance(), num / den, 1e-10);
  EXPECT_NEAR(law.shape_variance(), 0.7737, 1e-4);
  EXPECT_NEAR(std::sqrt(law.variance()), 0.0498, 1e-4);  // about 26 um of 530
  EXPECT_DOUBLE_EQ(law.largest(), 1.0 + 2.0 * s);
  const int n = 400000;
  const Sample sample = draw_many(law, n, 12);
  expect_moments(law, sample, n);
  EXPECT_GT(sample.hi, 1.0 + 1.99 * s);
  EXPECT_LT(sample.lo, 1.0 - 1.99 * s);
}

TEST(SizeDistribution, TruncatedNormalWithAWideCutIsTheNormal) {
  const SizeDistribution law{SizeLaw::truncated_normal, 0.1, 5.0};
  EXPECT_NEAR(law.shape_variance(), 1.0, 2e-5);
  const int n = 400000;
  expect_moments(law, draw_many(law, n, 13), n);
}

} // namespace
} // namespace granlift
