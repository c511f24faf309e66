#include "sintonia/control/controller.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/lpv_controller.h"
#include "sintonia/signal/filter.h"

namespace sintonia::control {
namespace {

std::vector<double> test_signal(std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = std::sin(0.37 * static_cast<double>(k)) + 0.5 * std::cos(1.3 * static_cast<double>(k));
  return x;
}

// step() must equal filtering by transfer_function() from rest.
void expect_matches_transfer_function(LinearController& c) {
  const auto e = test_signal(40);
  const auto ref = signal::filter(c.transfer_function(), e);
  c.reset();
  for (std::size_t k = 0; k < e.size(); ++k) EXPECT_NEAR(c.step(e[k]), ref[k], 1e-12) << "k = " << k;
}

TEST(PiController, ThesisFormMatchesTransferFunction) {
  PiController c(0.72, 0.08);
  const auto tf = c.transfer_function();
  // rho + varrho z/(z-1) = (0.8 z - 0.72)/(z - 1)
  ASSERT_EQ(tf.num().size(), 2u);
  EXPECT_NEAR(tf.num()[0], 0.8, 1e-15);
  EXPECT_NEAR(tf.num()[1], -0.72, 1e-15);
  expect_matches_transfer_function(c);
}

TEST(PidController, StepMatchesTransferFunction) {
  PidController c(1.2, 0.3, 0.5);
  expect_matches_transfer_function(c);
  const auto b = c.basis();
  ASSERT_EQ(b.size(), 3u);
  const std::complex<double> z = std::polar(1.0, 0.4);
  EXPECT_NEAR(std::abs(b[2].evaluate(z) - (z - 1.0) / z), 0.0, 1e-12);
}

TEST(ResonantController, PolesOnUnitCircleAtF0ForTwoThreeFourPoles) {
  for (int n = 2; n <= 4; ++n) {
    std::vector<double> g(static_cast<std::size_t>(n) + 1, 0.1);
    ResonantController c(n, 60.0, 21600.0, g);
    const auto d = ResonantController::denominator(n, 60.0, 21600.0);
    EXPECT_NEAR(d[1], -1.99969540, 1e-8);
    const auto p = c.transfer_function().poles();
    int on_circle = 0;
    for (int i = 0; i < p.size(); ++i) {
      if (std::abs(std::abs(p[i]) - 1.0) < 1e-9) {
        ++on_circle;
        EXPECT_NEAR(std::abs(std::arg(p[i])), 2.0 * std::numbers::pi * 60.0 / 21600.0, 1e-9);
      }
    }
    EXPECT_EQ(on_circle, 2);
    expect_matches_transfer_function(c);
  }
  EXPECT_THROW(ResonantController(5, 60.0, 21600.0), std::invalid_argument);
  EXPECT_THROW(ResonantController(2, 60.0, 21600.0, {1.0}), std::invalid_argument);
}

TEST(LinearController, BumplessGainChangeKeepsOutputContinuous) {
  PiController c(0.5, 0.1);
  for (int k = 0; k < 50; ++k) c.step(1.0);
  const double before = c.step(1.0);  // 0.5 + 0.1*51
  EXPECT_NEAR(before, 0.5 + 0.1 * 51.0, 1e-12);
  const std::vector<double> g{2.0, 0.01};
  ASSERT_TRUE(c.set_gains(g, true));
  const double after = c.step(1.0);
  // Velocity form: u(k) = u(k-1) + (rho+varrho) e(k) - rho e(k-1) = before + 0.01.
  EXPECT_NEAR(after, before + 0.01, 1e-12);
}

TEST(LinearController, RejectsBadGainsAndKeepsOldOnes) {
  PiController c(0.5, 0.1);
  const std::vector<double> bad{1.0, NAN};
  EXPECT_FALSE(c.set_gains(bad, true));
  const std::vector<double> wrong{1.0};
  EXPECT_FALSE(c.set_gains(wrong, true));
  EXPECT_DOUBLE_EQ(c.gains()[0], 0.5);
  EXPECT_THROW(LinearController({{1.0, 0.0, 0.0}}, {1.0, -1.0}, {1.0}), std::invalid_argument);
}

TEST(FeedbackGain, ReturnsGainTimesMeasurement) {
  FeedbackGain k(3.37);
  EXPECT_DOUBLE_EQ(k.step(2.0), 6.74);
  const std::vector<double> g{4.0};
  EXPECT_TRUE(k.set_gains(g, true));
  EXPECT_DOUBLE_EQ(k.step(1.0), 4.0);
}

TEST(LpvController, FrozenScheduleEqualsLtiVelocityPid) {
  Eigen::MatrixXd theta(3, 2);
  theta << 4.391, -0.3075, -8.600, 1.487, 4.384, -1.178;
  auto c = LpvController::pid(ScheduleBasis::monomials(1), theta, {0.6, 1.4});
  const double p = 1.1;
  const auto b = c.coefficients_at(p);
  // Frozen p: u = (b0 + b1 z^-1 + b2 z^-2)/(1 - z^-1) e.
  const auto lti = signal::TransferFunction::from_z_inverse(b, {1.0, -1.0});
  const auto e = test_signal(30);
  const auto ref = signal::filter(lti, e);
  for (std::size_t k = 0; k < e.size(); ++k) EXPECT_NEAR(c.step(e[k], p), ref[k], 1e-12);
  EXPECT_EQ(c.out_of_range_count(), 0u);
}

TEST(LpvController, ScheduleOutOfRangeNamedAtUseTime) {
  auto c = LpvController::pid(ScheduleBasis::monomials(1), Eigen::MatrixXd::Ones(3, 2), {0.6, 1.4});
  try {
    c.coefficients_at(1.6);
    FAIL() << "expected std::out_of_range";
  } catch (const std::out_of_range& ex) {
    EXPECT_NE(std::string(ex.what()).find("p = 1.6"), std::string::npos) << ex.what();
  }
  c.step(1.0, 2.0);
  EXPECT_EQ(c.out_of_range_count(), 1u);
}

}  // namespace
}  // namespace sintonia::control
