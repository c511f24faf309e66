// Data-quality gate: PE order on signals of known order, each rejection reason, a clean pass.
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/tuner/data_quality.h"

namespace sintonia::tuner {
namespace {

std::vector<double> tones(const std::vector<double>& w, std::size_t n) {
  std::vector<double> u(n, 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < w.size(); ++i) u[k] += std::sin(w[i] * static_cast<double>(k) + 0.3 * static_cast<double>(i));
  return u;
}

std::vector<double> random_pm1(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::bernoulli_distribution b(0.5);
  std::vector<double> u(n);
  for (auto& x : u) x = b(gen) ? 1.0 : -1.0;
  return u;
}

// y(t) = 0.9 y(t-1) + 0.5 u(t-1).
std::vector<double> first_order(const std::vector<double>& u) {
  std::vector<double> y(u.size(), 0.0);
  for (std::size_t t = 1; t < u.size(); ++t) y[t] = 0.9 * y[t - 1] + 0.5 * u[t - 1];
  return y;
}

TEST(PersistenceOfExcitation, OrderIsTwiceTheNumberOfSinusoids) {
  EXPECT_EQ(persistence_of_excitation_order(tones({0.2}, 1000), 20), 2u);
  EXPECT_EQ(persistence_of_excitation_order(tones({0.2, 0.7, 1.3}, 2000), 20), 6u);
}

TEST(PersistenceOfExcitation, ConstantIsOrderOneZeroIsOrderZero) {
  EXPECT_EQ(persistence_of_excitation_order(std::vector<double>(500, 2.5), 20), 1u);
  EXPECT_EQ(persistence_of_excitation_order(std::vector<double>(500, 0.0), 20), 0u);
}

TEST(PersistenceOfExcitation, RandomBinaryReachesTheSearchLimit) {
  EXPECT_EQ(persistence_of_excitation_order(random_pm1(4000, 7), 20), 20u);
}

TEST(DataQualityGate, PassesRichGapFreeData) {
  const auto u = random_pm1(1000, 3);
  const auto q = check_data_quality(u, first_order(u), 0, 1000, 1000);
  EXPECT_TRUE(q.ok) << q.reason;
  EXPECT_EQ(q.samples, 1000u);
  EXPECT_EQ(q.pe_order, 20u);
  EXPECT_EQ(q.regressor_rank, 4u);
  EXPECT_LT(q.regressor_condition_number, 2.0);
  EXPECT_NEAR(q.u_rms, 1.0, 1e-15);
}

TEST(DataQualityGate, RejectsNonFiniteNamingTheSample) {
  auto u = random_pm1(1000, 3);
  auto y = first_order(u);
  y[17] = std::numeric_limits<double>::quiet_NaN();
  const auto q = check_data_quality(u, y, 0, 1000, 1000);
  EXPECT_FALSE(q.ok);
  EXPECT_EQ(q.reason, "y[17] is not finite");
}

TEST(DataQualityGate, RejectsGapsUnlessAllowed) {
  const auto u = random_pm1(1000, 3);
  const auto y = first_order(u);
  const auto q = check_data_quality(u, y, 2, 1010, 1000);
  EXPECT_FALSE(q.ok);
  EXPECT_EQ(q.reason,
            "gap_count: the recorder reported 2 gap(s) (1000 of 1010 samples received); gaps are not allowed");
  DataQualityOptions allow;
  allow.allow_gaps = true;
  EXPECT_TRUE(check_data_quality(u, y, 2, 1010, 1000, allow).ok);
  // A tail that never came is missing without a gap between received samples: refused too.
  EXPECT_EQ(check_data_quality(u, y, 0, 1010, 1000).reason,
            "missing: 1000 of 1010 samples received; missing samples are not allowed");
  EXPECT_TRUE(check_data_quality(u, y, 0, 1010, 1000, allow).ok);
}

TEST(DataQualityGate, RejectsTooShortAndPoorlyExcited) {
  const auto u = random_pm1(150, 3);
  EXPECT_EQ(check_data_quality(u, first_order(u), 0, 150, 150).reason, "samples: 150 < min_samples 200");
  const std::vector<double> c(1000, 1.0);
  const auto q = check_data_quality(c, first_order(c), 0, 1000, 1000);
  EXPECT_FALSE(q.ok);
  EXPECT_EQ(q.pe_order, 1u);
  EXPECT_EQ(q.reason, "excitation: u is persistently exciting of order 1 < required 2");
}

TEST(DataQualityGate, RejectsAnIllConditionedRegressor) {
  // Noise-free first-order data in an ARX(2,2) regressor: y(t-1) = 0.9 y(t-2) + 0.5 u(t-2) makes
  // the columns exactly dependent, rank 3 of 4.
  const auto u = random_pm1(1000, 3);
  DataQualityOptions opt;
  opt.arx_na = 2;
  opt.arx_nb = 2;
  const auto q = check_data_quality(u, first_order(u), 0, 1000, 1000, opt);
  EXPECT_FALSE(q.ok);
  EXPECT_EQ(q.pe_order, 20u);
  EXPECT_EQ(q.regressor_rank, 3u);
  EXPECT_EQ(q.reason.rfind("conditioning: ARX(2,2) regressor condition number", 0), 0u) << q.reason;
}

TEST(DataQualityGate, RejectsLengthMismatch) {
  const auto q = check_data_quality(std::vector<double>(300, 1.0), std::vector<double>(299, 1.0), 0, 300, 300);
  EXPECT_EQ(q.reason, "y has 299 samples, u has 300 (must be equal)");
}

}  // namespace
}  // namespace sintonia::tuner
