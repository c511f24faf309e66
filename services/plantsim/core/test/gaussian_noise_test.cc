#include "sintonia/plantsim/gaussian_noise.h"

#include <cmath>

#include <gtest/gtest.h>

namespace sintonia::plantsim {
namespace {

TEST(GaussianNoise, SameSeedSameSequence) {
  GaussianNoise a(123), b(123), c(124);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.next();
    ASSERT_EQ(x, b.next());
    if (x != c.next()) ++differ;
  }
  EXPECT_EQ(differ, 1000);
  const double first = [] {
    GaussianNoise g(123);
    return g.next();
  }();
  a.reseed(123);
  EXPECT_EQ(a.next(), first);
}

TEST(GaussianNoise, SeedZeroWorks) {
  GaussianNoise g(0);
  double s2 = 0;
  for (int i = 0; i < 1000; ++i) {
    const double x = g.next();
    s2 += x * x;
  }
  EXPECT_GT(s2, 0.0);
}

TEST(GaussianNoise, MomentsAreThoseOfAStandardNormal) {
  GaussianNoise g(2026);
  const int n = 1000000;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = g.next();
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
  }
  // standard errors: mean 1/√N, variance √(2/N), skewness √(15/N), 4th moment √(96/N); 4.5 each
  EXPECT_LT(std::abs(s1 / n), 4.5 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 4.5 * std::sqrt(2.0 / n));
  EXPECT_LT(std::abs(s3 / n), 4.5 * std::sqrt(15.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 4.5 * std::sqrt(96.0 / n));
}

TEST(GaussianNoise, UniformIsStrictlyInsideTheUnitInterval) {
  GaussianNoise g(5);
  for (int i = 0; i < 100000; ++i) {
    const double u = g.next_uniform();
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
}

}  // namespace
}  // namespace sintonia::plantsim
