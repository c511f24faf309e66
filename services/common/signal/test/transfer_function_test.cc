#include "sintonia/signal/transfer_function.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

namespace sintonia::signal {
namespace {

TEST(TransferFunction, RelativeDegreeCountsDelayInPositivePowers) {
  EXPECT_EQ(TransferFunction({0.5}, {1.0, -0.9}).relative_degree(), 1);
  EXPECT_EQ(TransferFunction({1.0, 0.0}, {1.0, -1.0}).relative_degree(), 0);
  EXPECT_EQ(TransferFunction({1.0, 0.0, 0.0}, {1.0, -1.0}).relative_degree(), -1);
  EXPECT_FALSE(TransferFunction({1.0, 0.0, 0.0}, {1.0, -1.0}).is_proper());
  EXPECT_EQ(TransferFunction::shift(-3).relative_degree(), 3);
}

TEST(TransferFunction, FromZInverseMatchesPositivePowers) {
  // (0.5 z^-1)/(1 - 0.9 z^-1) == 0.5/(z - 0.9)
  const auto h = TransferFunction::from_z_inverse({0.0, 0.5}, {1.0, -0.9});
  EXPECT_EQ(h.relative_degree(), 1);
  EXPECT_NEAR(h.dc_gain(), 5.0, 1e-12);
  EXPECT_NEAR(std::abs(h.freq_response(0.3) - 0.5 / (std::polar(1.0, 0.3) - 0.9)), 0.0, 1e-12);
}

TEST(TransferFunction, PolesAndZerosFromCompanionMatrix) {
  const auto h = TransferFunction::from_zpk({0.5}, {{0.3, 0.4}, {0.3, -0.4}, 0.9}, 2.0);
  const auto p = h.poles();
  ASSERT_EQ(p.size(), 3);
  double max_abs = 0.0;
  for (int i = 0; i < 3; ++i) max_abs = std::max(max_abs, std::abs(p[i]));
  EXPECT_NEAR(max_abs, 0.9, 1e-12);
  ASSERT_EQ(h.zeros().size(), 1);
  EXPECT_NEAR(h.zeros()[0].real(), 0.5, 1e-12);
  EXPECT_TRUE(h.is_stable());
  EXPECT_FALSE(TransferFunction({1.0}, {1.0, -1.0}).is_stable());
}

TEST(TransferFunction, FeedbackOfPiAndPlantGivesReferenceModel) {
  const TransferFunction g({0.5}, {1.0, -0.9});
  const TransferFunction c({0.8, -0.72}, {1.0, -1.0});
  const auto t = TransferFunction::feedback(c * g).minreal(1e-9).normalized();
  ASSERT_EQ(t.den().size(), 2u);
  EXPECT_NEAR(t.den()[1], -0.6, 1e-12);
  ASSERT_EQ(t.num().size(), 1u);
  EXPECT_NEAR(t.num()[0], 0.4, 1e-12);
}

TEST(TransferFunction, ParallelAndSeriesCompose) {
  const TransferFunction a({1.0}, {1.0, -0.5});
  const TransferFunction b({2.0}, {1.0, 0.25});
  const std::complex<double> z = std::polar(1.0, 0.7);
  EXPECT_NEAR(std::abs((a + b).evaluate(z) - (a.evaluate(z) + b.evaluate(z))), 0.0, 1e-12);
  EXPECT_NEAR(std::abs((a * b).evaluate(z) - (a.evaluate(z) * b.evaluate(z))), 0.0, 1e-12);
  EXPECT_NEAR(std::abs((a - b).evaluate(z) - (a.evaluate(z) - b.evaluate(z))), 0.0, 1e-12);
}

TEST(TransferFunction, DcGainInfiniteWithIntegrator) {
  EXPECT_TRUE(std::isinf(TransferFunction({1.0, 0.0}, {1.0, -1.0}).dc_gain()));
}

TEST(TransferFunction, RejectsNonFiniteAndZeroDenominator) {
  EXPECT_THROW(TransferFunction({1.0}, {0.0}), std::invalid_argument);
  EXPECT_THROW(TransferFunction({NAN}, {1.0}), std::invalid_argument);
}

TEST(Butterworth2, UnitDcGainAndMinus3dbAtCutoff) {
  const auto h = butterworth2_lowpass(10.0, 1.0 / 0.0041);
  EXPECT_NEAR(h.dc_gain(), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(h.freq_response_hz(10.0, 1.0 / 0.0041)), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_TRUE(h.is_stable());
  EXPECT_THROW(butterworth2_lowpass(200.0, 243.9), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::signal
