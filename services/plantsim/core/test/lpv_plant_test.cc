#include "sintonia/plantsim/lpv_plant.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/plantsim/zoh.h"

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

void step(LpvPlant& plant, double u, double p) {
  const double in[2] = {u, p};
  plant.advance(in);
}

double y_of(const LpvPlant& plant) {
  double y[2];
  plant.outputs(y);
  return y[0];
}

double p_of(const LpvPlant& plant) {
  double y[2];
  plant.outputs(y);
  return y[1];
}

TEST(LpvPlant, UnitStepResponseAtPOneMatchesAnalyticSolution) {
  // ÿ + ẏ + y = 1, y(0) = ẏ(0) = 0: y = 1 − e^{−t/2}(cos ωd t + sin(ωd t)/(2ωd)), ωd = √3/2
  LpvPlant plant;
  const double wd = std::sqrt(3.0) / 2.0;
  double max_err = 0.0;
  for (int k = 0; k <= 500; ++k) {
    const double t = k * 0.2;
    const double y = 1.0 - std::exp(-t / 2) * (std::cos(wd * t) + std::sin(wd * t) / (2 * wd));
    max_err = std::max(max_err, std::abs(y_of(plant) - y));
    step(plant, 1.0, 1.0);
  }
  // RK4 with 40 substeps (h = 5 ms)
  EXPECT_LT(max_err, 1e-9);
}

TEST(LpvPlant, RungeKuttaMatchesExactZohForHeldP) {
  // with p held over each sample the plant is LTI within the sample: the matrix exponential is
  // the exact reference for the RK4 integrator, for any p sequence.
  LpvPlant plant;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double max_err = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double u = (k / 50) % 2 == 0 ? 1.0 : -1.0;  // square wave, period 20 s
    const double p = 1.0 + 0.6 * std::sin(2 * std::numbers::pi * k * 0.2 / 90.0);
    Eigen::Matrix2d a;
    a << 0, 1, -1, -p;
    const auto m = zoh_discretize<2, 1>(a, Eigen::Vector2d(0, 1), 0.2);
    x = m.ad * x + m.bd * u;
    step(plant, u, p);
    max_err = std::max(max_err, std::abs(plant.state()(0) - x(0)));
    ASSERT_EQ(p_of(plant), p);
  }
  // measured 2.6e-11 with 40 substeps (6.7e-9 with 10): O(h⁴)
  EXPECT_LT(max_err, 1e-9);
}

TEST(LpvPlant, POutputReportsTheHeldPInInputMode) {
  LpvPlant::Params prm;
  prm.p0 = 0.7;
  LpvPlant plant(prm);
  EXPECT_EQ(p_of(plant), 0.7);
  step(plant, 0.0, 1.3);
  EXPECT_EQ(p_of(plant), 1.3);
  plant.reset();
  EXPECT_EQ(p_of(plant), 0.7);
}

TEST(LpvPlant, ProfileModeEvaluatesPInsideTheSampleAndReportsPOfK) {
  LpvPlant::Params prm;
  prm.p_profile = SinusoidProfile::lpv_identification(0.2);
  LpvPlant plant(prm);
  prm.substeps = 1000;
  LpvPlant fine(prm);
  double max_err = 0.0;
  for (int k = 0; k < 1350; ++k) {
    ASSERT_DOUBLE_EQ(p_of(plant), prm.p_profile->at_sample(k));
    const double u = (k / 50) % 2 == 0 ? 1.0 : -1.0;
    step(plant, u, -99.0);  // the input p is ignored in profile mode
    step(fine, u, -99.0);
    max_err = std::max(max_err, std::abs(y_of(plant) - y_of(fine)));
  }
  // 40 vs 1000 substeps
  EXPECT_LT(max_err, 1e-9);
}

TEST(LpvPlant, LargerPDampsTheStepResponse) {
  // overshoot of ÿ + pẏ + y: e^{−πζ/√(1−ζ²)}, ζ = p/2
  for (double p : {0.6, 1.0, 1.4}) {
    LpvPlant plant;
    double peak = 0.0;
    for (int k = 0; k < 200; ++k) {
      step(plant, 1.0, p);
      peak = std::max(peak, y_of(plant));
    }
    const double zeta = p / 2;
    const double overshoot = std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
    // the peak time is not on the 0.2 s grid: the sampled peak is within 2e-3 of the true one
    EXPECT_NEAR(peak, 1.0 + overshoot, 2e-3) << p;
  }
}

TEST(LpvPlant, BadParametersThrowNamingTheField) {
  LpvPlant::Params prm;
  prm.ts_s = -0.2;
  EXPECT_THAT([&] { LpvPlant p(prm); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("ts_s")));
  prm = {};
  prm.substeps = 0;
  EXPECT_THAT([&] { LpvPlant p(prm); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("substeps")));
  prm = {};
  prm.y0 = std::nan("");
  EXPECT_THAT([&] { LpvPlant p(prm); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("y0")));
  prm = {};
  prm.p_profile = SinusoidProfile::lpv_test(0.1);
  EXPECT_THAT([&] { LpvPlant p(prm); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("p_profile.ts_s")));
}

}  // namespace
}  // namespace sintonia::plantsim

namespace sintonia::plantsim {
namespace {

TEST(LpvPlant, NoiseIsSeededZeroMeanAndIndependentAcrossSeeds) {
  // two experiments with the same excitation and independent noise (the IV set-up of methods §1)
  LpvPlant::Params prm;
  prm.noise_y = 0.05;
  prm.noise_seed = 1;
  LpvPlant a(prm), a2(prm);
  prm.noise_seed = 2;
  LpvPlant b(prm);
  const int n = 50000;
  double s_a = 0, s_aa = 0, s_ab = 0;
  for (int k = 0; k < n; ++k) {
    const double na = y_of(a) - a.state()(0);
    const double nb = y_of(b) - b.state()(0);
    ASSERT_EQ(y_of(a), y_of(a2));
    ASSERT_EQ(a.state()(0), b.state()(0));  // noise never feeds back into the state
    s_a += na;
    s_aa += na * na;
    s_ab += na * nb;
    const double u = (k / 50) % 2 == 0 ? 1.0 : -1.0;
    step(a, u, 1.0);
    step(a2, u, 1.0);
    step(b, u, 1.0);
  }
  const double sigma = 0.05;
  EXPECT_LT(std::abs(s_a / n), 4.5 * sigma / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(s_aa / n), sigma, 4.5 * sigma / std::sqrt(2.0 * n));
  // correlation of the two noise sequences: standard error 1/√N
  EXPECT_LT(std::abs(s_ab / n) / (sigma * sigma), 4.5 / std::sqrt(n));
}

}  // namespace
}  // namespace sintonia::plantsim
