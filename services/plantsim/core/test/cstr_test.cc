#include "sintonia/plantsim/cstr.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

void step(Cstr& c, double u) {
  const double in[1] = {u};
  c.advance(in);
}

double y_of(const Cstr& c) {
  double y[1];
  c.outputs(y);
  return y[0];
}

TEST(Cstr, EquilibriumSolvesTheSteadyStateEquations) {
  // u = 2: 2x₁² + 2x₁ − 2 = 0 ⇒ x₁ = (√5 − 1)/2, x₂ = x₁²/2
  const Eigen::Vector2d e = Cstr::equilibrium(2.0);
  EXPECT_NEAR(e(0), (std::sqrt(5.0) - 1) / 2, 1e-15);
  EXPECT_NEAR(e(1), (3 - std::sqrt(5.0)) / 4, 1e-15);
  for (double u : {0.05, 0.5, 1.0, 4.0, 20.0}) {
    const Eigen::Vector2d x = Cstr::equilibrium(u);
    EXPECT_NEAR(-2 * x(0) * x(0) + (1 - x(0)) * u, 0.0, 1e-14) << u;
    EXPECT_NEAR(x(0) * x(0) - x(1) * u, 0.0, 1e-14) << u;
  }
  EXPECT_DOUBLE_EQ(Cstr::equilibrium(1.0)(0), 0.5);
  EXPECT_DOUBLE_EQ(Cstr::equilibrium(1.0)(1), 0.25);
}

TEST(Cstr, ConstantInputConvergesToTheAnalyticEquilibrium) {
  for (double u : {0.3, 2.0, 5.0}) {
    Cstr c;
    for (int k = 0; k < 2000; ++k) step(c, u);  // 200 s, far beyond the slowest time constant
    const Eigen::Vector2d e = Cstr::equilibrium(u);
    EXPECT_NEAR(c.state()(0), e(0), 1e-12) << u;
    EXPECT_NEAR(y_of(c), e(1), 1e-12) << u;
  }
}

TEST(Cstr, DefaultInitialStateIsTheEquilibriumOfUOne) {
  Cstr c;
  for (int k = 0; k < 100; ++k) step(c, 1.0);
  EXPECT_NEAR(y_of(c), 0.25, 1e-15);
}

TEST(Cstr, OutputSpansTheThesisRange) {
  // y → 0.5 as u → 0 and y → 0 as u → ∞; y = 0.1 and y = 0.4 are reachable
  EXPECT_NEAR(Cstr::equilibrium(1e-8)(1), 0.5, 1e-4);
  EXPECT_LT(Cstr::equilibrium(1e4)(1), 1e-3);
  EXPECT_GT(Cstr::equilibrium(0.1)(1), 0.4);
  EXPECT_LT(Cstr::equilibrium(10.0)(1), 0.1);
}

TEST(Cstr, RungeKuttaMatchesFineReference) {
  Cstr coarse;  // 40 substeps
  Cstr::Params fp;
  fp.substeps = 2000;
  Cstr fine(fp);
  const double levels[] = {0.2, 3.0, 0.5, 1.5, 0.12, 4.0};
  double max_err = 0.0;
  for (int k = 0; k < 3600; ++k) {
    const double u = levels[(k / 60) % 6];  // a step every 6 s, as in the thesis's data
    step(coarse, u);
    step(fine, u);
    max_err = std::max(max_err, std::abs(y_of(coarse) - y_of(fine)));
  }
  // measured 4.7e-11 against 2000 substeps (1.3e-8 with 10 substeps)
  EXPECT_LT(max_err, 1e-9);
}

TEST(Cstr, NegativeFlowIsClippedToZero) {
  Cstr c;
  step(c, -1.0);
  EXPECT_EQ(c.clipped_count(), 1);
  Cstr ref;
  step(ref, 0.0);
  EXPECT_EQ(y_of(c), y_of(ref));
}

TEST(Cstr, BadParametersThrowNamingTheField) {
  Cstr::Params p;
  p.ts_s = 0;
  EXPECT_THAT([&] { Cstr c(p); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("ts_s")));
  p = {};
  p.u_min = -1;
  EXPECT_THAT([&] { Cstr c(p); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("u_min")));
  p = {};
  p.x1_0 = std::nan("");
  EXPECT_THAT([&] { Cstr c(p); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("x1_0")));
  EXPECT_THROW(Cstr::equilibrium(0.0), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::plantsim

namespace sintonia::plantsim {
namespace {

TEST(Cstr, NoiseIsSeededAndZeroMean) {
  Cstr::Params p;
  p.noise_y = 0.002;
  p.noise_seed = 11;
  Cstr a(p), b(p);
  const int n = 50000;
  double s = 0, s2 = 0;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(y_of(a), y_of(b));
    const double e = y_of(a) - a.state()(1);
    s += e;
    s2 += e * e;
    step(a, 1.0);
    step(b, 1.0);
  }
  EXPECT_LT(std::abs(s / n), 4.5 * 0.002 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(s2 / n), 0.002, 4.5 * 0.002 / std::sqrt(2.0 * n));
  p.noise_y = -1;
  EXPECT_THAT([&] { Cstr c(p); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("noise_y")));
}

}  // namespace
}  // namespace sintonia::plantsim
