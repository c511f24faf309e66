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

// Anti-windup. PI rho = 0.5, varrho = 0.25: u(k) = u(k-1) + 0.75 e(k) - 0.5 e(k-1); all numbers
// below are multiples of 0.25 and therefore exact in binary.
TEST(AntiWindup, PiClampedSequenceIsExact) {
  const std::vector<double> e{2.0, 2.0, 2.0, 0.0, 0.0, -1.0, -1.0};
  // Clamping only the output (no feedback): the stored u winds up to 2.5 and the applied output
  // stays at the limit for two samples after the error has vanished.
  PiController wound(0.5, 0.25);
  const std::vector<double> raw_expected{1.5, 2.0, 2.5, 1.5, 1.5, 0.75, 0.5};
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double u = wound.step(e[k]);
    EXPECT_EQ(u, raw_expected[k]) << "k = " << k;
    EXPECT_EQ(wound.last_output(), raw_expected[k]) << "k = " << k;
  }
  // With the clamped value fed back the integrator state never exceeds the limit, and the output
  // leaves the limit as soon as the error drops to 0.
  PiController aw(0.5, 0.25);
  const std::vector<double> applied_expected{1.0, 1.0, 1.0, 0.0, 0.0, -0.75, -1.0};
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double u = aw.step_clamped(e[k], -1.0, 1.0);
    EXPECT_EQ(u, applied_expected[k]) << "k = " << k;
    EXPECT_EQ(aw.last_output(), applied_expected[k]) << "integrator state, k = " << k;
  }
}

TEST(AntiWindup, SaturatedReplacesOnlyTheLastOutput) {
  PiController c(0.5, 0.25);
  EXPECT_EQ(c.step(2.0), 1.5);
  c.saturated(1.0);
  EXPECT_EQ(c.last_output(), 1.0);
  EXPECT_EQ(c.step(2.0), 1.0 + 1.5 - 1.0);  // u(k-1) = 1 (applied), e terms unchanged
}

TEST(AntiWindup, NoChangeWhenLimitsAreNotHit) {
  const auto e = test_signal(60);
  PidController a(0.7, 0.2, 0.05), b(0.7, 0.2, 0.05);
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double ua = a.step(e[k]);
    const double ub = b.step_clamped(e[k], -1e6, 1e6);
    ASSERT_EQ(ua, ub) << "k = " << k;  // bitwise identical
    b.saturated(ub);                   // feeding back the unclamped value changes nothing
    ASSERT_EQ(a.last_output(), b.last_output()) << "k = " << k;
  }
  PController p(2.0);
  EXPECT_EQ(p.step_clamped(3.0, -1.0, 1.0), 1.0);
  EXPECT_EQ(p.step(0.25), 0.5);  // a static controller has no history to wind up
  FeedbackGain g(2.0);
  EXPECT_EQ(g.step_clamped(3.0, -5.0, 5.0), 5.0);  // K y = 6 clamped
}

// Closed loop: y(k+1) = 0.9 y(k) + 0.1 u(k), r = 1, |u| <= 1.2 (the steady state needs u = 1).
// The PI (rho = 2, varrho = 0.5) saturates on the step. Unconstrained it overshoots to 1.110; clamped
// without feedback the wound-up integrator adds to that (peak 1.187); with anti-windup the peak is
// 1.0139 (values from this simulation; the test asserts the ordering and a 2 % bound). All settle at 1.
TEST(AntiWindup, ClosedLoopPiRecoversWithLessOvershoot) {
  auto run = [](bool anti_windup, double& peak, double limit = 1.2) {
    PiController c(2.0, 0.5);
    double y = 0.0;
    peak = 0.0;
    for (int k = 0; k < 400; ++k) {
      const double e = 1.0 - y;
      double u;
      if (limit <= 0.0) {
        u = c.step(e);
      } else if (anti_windup) {
        u = c.step_clamped(e, -limit, limit);
        EXPECT_LE(c.last_output(), limit) << "k = " << k;
        EXPECT_EQ(c.last_output(), u) << "k = " << k;
      } else {
        u = std::clamp(c.step(e), -limit, limit);
      }
      y = 0.9 * y + 0.1 * u;
      peak = std::max(peak, y);
    }
    return y;
  };
  double peak_wound = 0.0, peak_aw = 0.0, peak_linear = 0.0;
  EXPECT_NEAR(run(false, peak_wound), 1.0, 1e-9);
  EXPECT_NEAR(run(true, peak_aw), 1.0, 1e-9);
  EXPECT_NEAR(run(false, peak_linear, 0.0), 1.0, 1e-9);
  EXPECT_GT(peak_wound, peak_linear);  // windup makes the overshoot worse than the linear loop's
  EXPECT_LT(peak_aw, peak_linear);
  EXPECT_LT(peak_aw, 1.02);
}

TEST(AntiWindup, LpvVelocityFormContinuesFromTheAppliedValue) {
  Eigen::MatrixXd theta(3, 2);
  theta << 0.8, 0.1, -0.5, 0.05, 0.1, 0.0;
  auto free_run = LpvController::pid(ScheduleBasis::monomials(1), theta, {0.6, 1.4});
  auto aw = LpvController::pid(ScheduleBasis::monomials(1), theta, {0.6, 1.4});
  const auto e = test_signal(30);
  double prev_free = 0.0, prev_aw = 0.0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double p = 1.0 + 0.2 * std::sin(0.1 * static_cast<double>(k));
    const double uf = free_run.step(e[k], p);
    const double ua = aw.step(e[k], p);
    // Q = 1 - z^-1: both add the same increment to their own stored u(t-1).
    EXPECT_NEAR(ua - prev_aw, uf - prev_free, 1e-12) << "k = " << k;
    prev_free = uf;
    const double applied = std::clamp(ua, -0.3, 0.3);
    aw.saturated(applied);
    EXPECT_EQ(aw.last_output(), applied);
    prev_aw = applied;
  }
}

}  // namespace
}  // namespace sintonia::control
