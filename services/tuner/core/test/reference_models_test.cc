#include "sintonia/vrft/reference_models.h"

#include <algorithm>
#include <vector>

#include "sintonia/signal/filter.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

namespace sintonia::vrft {
namespace {

TEST(QuadcopterModels, SeedNumbersFromTmAndT) {
  const auto m = quadcopter_reference_models(0.0136, 0.0041, 5.0);
  EXPECT_NEAR(m.p_m, 0.7397, 5e-5);
  EXPECT_NEAR(m.a1, 0.8699, 5e-5);
  EXPECT_NEAR(m.a2, 0.9566, 5e-5);
  EXPECT_NEAR(m.z_p3, 0.99117, 5e-6);
  EXPECT_NEAR(m.k3, 0.39040, 5e-6);
  EXPECT_NEAR(m.z_z3, 0.99462, 5e-6);
  EXPECT_NEAR(m.t3_gain, 0.014485, 5e-7);
  EXPECT_NEAR(m.t3d.dc_gain(), 1.0, 1e-12);
  EXPECT_NEAR(m.t1d_shape.dc_gain(), 1.0, 1e-12);
  EXPECT_NEAR(m.t2d_shape.dc_gain(), 1.0, 1e-12);
}

TEST(AnnexA, OvershootOfSolvedKIsTheTarget) {
  const double k = annex_a_k_for_overshoot(0.99117, 5.0);
  EXPECT_NEAR(annex_a_overshoot_percent(k, 0.99117), 5.0, 1e-9);
  EXPECT_THROW(annex_a_overshoot_percent(1.5, 0.9), std::invalid_argument);
  EXPECT_THROW(annex_a_k_for_overshoot(0.9, 0.0), std::invalid_argument);
}

TEST(AnnexA, BoundIsAboveTheIntegerStepResponsePeak) {
  // Eq. 36 treats n as real, so it bounds the sampled step response's overshoot from above.
  const auto m = quadcopter_reference_models(0.0136, 0.0041, 5.0);
  const std::vector<double> step(20000, 1.0);
  const auto y = signal::filter(m.t3d, step);
  const double peak = *std::max_element(y.begin(), y.end());
  EXPECT_LE(100.0 * (peak - 1.0), 5.0 + 1e-9);
  EXPECT_GT(100.0 * (peak - 1.0), 4.9);
}

TEST(UpsReferenceModel, P075GivesSeedZerosGainAndUnitResponseAt60Hz) {
  const auto m = ups_reference_model(0.75, 60.0, 21600.0);
  EXPECT_NEAR(m.z0, 0.86713, 5e-6);
  EXPECT_NEAR(m.k, 0.21960, 5e-6);
  const std::complex<double> h = m.td.freq_response_hz(60.0, 21600.0);
  EXPECT_NEAR(std::abs(h), 1.0, 1e-12);
  EXPECT_NEAR(std::arg(h), 0.0, 1e-12);
  EXPECT_EQ(m.td.relative_degree(), 1);
  EXPECT_TRUE(m.td.is_stable());
}

TEST(UpsReferenceModel, UnitGainZeroPhaseForEveryPole) {
  for (double p0 : {0.5, 0.6, 0.85, 0.88, 0.93}) {
    const auto m = ups_reference_model(p0, 60.0, 21600.0);
    const auto h = m.td.freq_response_hz(60.0, 21600.0);
    EXPECT_NEAR(std::abs(h), 1.0, 1e-10) << p0;
    EXPECT_NEAR(std::arg(h), 0.0, 1e-10) << p0;
  }
  EXPECT_THROW(ups_reference_model(1.2), std::invalid_argument);
}

TEST(UpsCurrentModel, CapacitorPlusLoadCurrent) {
  const auto m = ups_reference_model(0.75);
  const auto ti = ups_current_model(m.td, 300e-6, 21600.0, 0.2);
  const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * 60.0 / 21600.0);
  const std::complex<double> expect = (300e-6 * 21600.0 * (z - 1.0) / z + 0.2) * m.td.evaluate(z);
  EXPECT_NEAR(std::abs(ti.evaluate(z) - expect), 0.0, 1e-12);
  EXPECT_THROW(ups_current_model(m.td, 300e-6, 21600.0, -1.0), std::invalid_argument);
}

TEST(SecondOrderModel, UnitGainAndRequestedOvershoot) {
  const double ts = 0.01;
  const auto td = second_order_model(1.0, 0.1, ts);
  EXPECT_NEAR(td.dc_gain(), 1.0, 1e-12);
  std::vector<double> b, a;
  td.z_inverse_coefficients(b, a);
  double y1 = 0, y2 = 0, peak = 0;
  for (int k = 0; k < 2000; ++k) {
    const double y = b[0] + b[1] + b[2] - a[1] * y1 - a[2] * y2;  // unit step input
    y2 = y1;
    y1 = y;
    peak = std::max(peak, y);
  }
  EXPECT_NEAR(peak - 1.0, 0.1, 0.01);  // sampled peak of a continuous 10 % design
  const auto tz = second_order_model(1.0, 0.0, ts, 0.5, 1);
  EXPECT_NEAR(tz.dc_gain(), 1.0, 1e-12);
  EXPECT_EQ(tz.relative_degree(), 2);
  EXPECT_THROW(second_order_model(-1.0, 0.1, ts), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::vrft
