// Exact recovery for flexible, LPV, feedback-path and joint VRFT; IV against least squares.
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/control/lpv_controller.h"
#include "sintonia/signal/filter.h"
#include "sintonia/vrft/reference_models.h"
#include "sintonia/vrft/vrft.h"
#include "test_util.h"

namespace sintonia::vrft {
namespace {

using signal::Poly;
using signal::TransferFunction;
using testing::lti_experiment;
using testing::random_steps;

TEST(FlexibleVrft, RecoversGainAndStaticGainExactlyFromClosedLoopData) {
  // Td(k, z) = k (1-a)^2/(z-a)^2 with C = rho: the plant G = k Tbar / (rho (1 - k Tbar)) has this
  // ideal controller. Data from a closed loop with an initial P gain 0.05.
  const double a = 0.8699, k0 = 1.0269, rho0 = 0.0897;
  const TransferFunction tbar({(1 - a) * (1 - a)}, {1.0, -2 * a, a * a});
  const TransferFunction g = (1.0 / rho0) * (k0 * tbar) * (TransferFunction() - k0 * tbar).inverse();
  const TransferFunction s = TransferFunction::feedback(TransferFunction::gain(0.05), g);  // u/r
  const auto r = random_steps(3000, 21, 40);
  Experiment e;
  e.u = signal::filter(s, r);
  e.y = signal::filter(g, e.u);
  const VrftResult res = design_flexible({e}, tbar, control::PController().basis());
  ASSERT_TRUE(res.ok()) << res.reason;
  EXPECT_NEAR(res.rho(0), rho0, 1e-9);
  EXPECT_NEAR(res.k, k0, 1e-9);
  EXPECT_EQ(res.diagnostics.num_params, 2u);
}

TEST(FlexibleVrft, RejectsPrefilterThatDependsOnK) {
  const TransferFunction tbar({0.04}, {1.0, -1.6, 0.64});
  Experiment e = lti_experiment(TransferFunction({0.1}, {1.0, -0.9}), random_steps(200, 1));
  EXPECT_THROW(design_flexible({e}, tbar, control::PController().basis(), Prefilter::td_one_minus_td()),
               std::invalid_argument);
}

TEST(LpvVrft, RecoversThetaExactlyForPlantWhoseIdealControllerIsLpvPid) {
  // The LPV case-1 model and data shape: Td = 0.0615(z+0.77)/(z-0.67)^2, f = {1, p}, 1350 samples
  // at Ts = 0.2 s, p a sinusoid between 0.4 and 1.6 with period 90 s. The plant is defined through
  // its ideal controller: u = LPV-PID(Theta0) ebar and y = Td/(1-Td) ebar, i.e. the plant whose
  // closed loop with Theta0 is exactly Td. VRFT must return Theta0.
  const TransferFunction td = TransferFunction({0.0615, 0.0615 * 0.77}, {1.0, -1.34, 0.4489});
  Eigen::MatrixXd theta0(3, 2);
  theta0 << 4.391, -0.3075, -8.600, 1.487, 4.384, -1.178;
  const std::size_t n = 1350;
  std::vector<double> p(n);
  for (std::size_t k = 0; k < n; ++k) p[k] = 1.0 + 0.6 * std::sin(2 * std::numbers::pi * 0.2 * static_cast<double>(k) / 90.0);
  const auto ebar = random_steps(n, 4, 50);
  auto c0 = control::LpvController::pid(control::ScheduleBasis::monomials(1), theta0);
  Experiment e;
  e.p = p;
  for (std::size_t k = 0; k < n; ++k) e.u.push_back(c0.step(ebar[k], p[k]));
  const TransferFunction td_over(td.num(), signal::poly_sub(td.den(), td.num()));  // Td/(1-Td)
  e.y = signal::filter(td_over, ebar);
  LpvStructure s;  // Q = 1 - z^-1, n = 3, f = {1, p}
  const VrftResult r = design_lpv({e}, td, s);
  ASSERT_TRUE(r.ok()) << r.reason;
  ASSERT_EQ(r.theta.rows(), 3);
  ASSERT_EQ(r.theta.cols(), 2);
  EXPECT_LT((r.theta - theta0).cwiseAbs().maxCoeff(), 1e-8) << r.theta;
  EXPECT_DOUBLE_EQ(r.schedule_range.min, *std::min_element(p.begin(), p.end()));
  EXPECT_EQ(r.diagnostics.rows_dropped_per_experiment, 1u);
  const auto c = make_lpv_controller(r, s);
  EXPECT_THROW(c.coefficients_at(1.7), std::out_of_range);
}

TEST(FeedbackPathVrft, RecoversFeedbackGainExactly) {
  // u = r - K y around G = 0.5/(z - 0.9) with K = 0.3: Td = G/(1 + K G) = 0.5/(z - 0.75).
  const TransferFunction g({0.5}, {1.0, -0.9});
  const TransferFunction td({0.5}, {1.0, -0.75});
  const auto e = lti_experiment(g, random_steps(1500, 8));
  const VrftResult r = design_feedback_path({e}, td, control::FeedbackGain().basis());
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_NEAR(r.rho(0), 0.3, 1e-9);
}

TEST(FeedbackPathVrft, RecoversInductorCurrentGainOfLcFilter) {
  // A discretised LC filter (backward-Euler-like toy model at 21.6 kHz) with K_iL in the
  // feedback path: Td is the closed loop from the bridge command to i_L with K = 3.37.
  const double k0 = 3.37;
  const TransferFunction gi({0.0213, -0.0212}, {1.0, -1.98, 0.985});
  const TransferFunction td = TransferFunction::feedback(gi, TransferFunction::gain(k0));
  const auto e = lti_experiment(gi, random_steps(4000, 2, 3));
  const VrftResult r = design_feedback_path({e}, td, control::FeedbackGain().basis());
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_NEAR(r.rho(0), k0, 1e-8);
}

TEST(JointVrft, RecoversVoltageControllerAndCurrentGainFromOneExperiment) {
  // u = C_v (r - v) - K i_L, with v = Gv u and i_L = Gi u (one open-loop experiment).
  const TransferFunction gv({0.1}, signal::poly_mul({1.0, -0.9}, {1.0, -0.8}));
  const TransferFunction gi({0.2, -0.19}, signal::poly_mul({1.0, -0.9}, {1.0, -0.8}));
  const control::PiController cv(0.5, 0.05);
  const double k0 = 0.4;
  const TransferFunction loop = cv.transfer_function() * gv;
  const TransferFunction td = (loop * (TransferFunction() + loop + k0 * gi).inverse()).minreal(1e-9);
  auto e = lti_experiment(gv, random_steps(3000, 6));
  e.i_l = signal::filter(gi, e.u);
  const VrftResult r = design_joint_voltage_current({e}, td, control::PiController().basis(), Prefilter::unity());
  ASSERT_TRUE(r.ok()) << r.reason;
  ASSERT_EQ(r.rho.size(), 3);
  EXPECT_NEAR(r.rho(0), 0.5, 1e-8);
  EXPECT_NEAR(r.rho(1), 0.05, 1e-8);
  EXPECT_NEAR(r.rho(2), k0, 1e-8);
}

TEST(InstrumentalVariables, UnbiasedWhereLeastSquaresIsBiasedOver60NoisyRuns) {
  const TransferFunction g({0.5}, {1.0, -0.9});
  const TransferFunction td({0.4}, {1.0, -0.6});
  const auto basis = control::PiController().basis();
  const int runs = 60;
  std::mt19937 gen(2024);
  std::normal_distribution<double> noise(0.0, 0.5);  // y's standard deviation is about 2.3
  Eigen::MatrixXd ls(runs, 2), iv(runs, 2);
  for (int run = 0; run < runs; ++run) {
    const auto u = random_steps(3000, 100 + static_cast<std::uint32_t>(run), 10);
    const auto y0 = signal::filter(g, u);
    Experiment e;
    e.u = u;
    std::vector<double> y2(y0.size());
    e.y.resize(y0.size());
    for (std::size_t k = 0; k < y0.size(); ++k) {
      e.y[k] = y0[k] + noise(gen);
      y2[k] = y0[k] + noise(gen);
    }
    const VrftResult a = design_standard({e}, td, basis);
    Experiment instrumented = e;
    instrumented.y2 = y2;
    const VrftResult b = design_iv({instrumented}, td, basis);
    ASSERT_TRUE(a.ok() && b.ok());
    ls.row(run) = a.rho.transpose();
    iv.row(run) = b.rho.transpose();
    EXPECT_TRUE(std::isfinite(b.diagnostics.iv_condition_number));
  }
  const Eigen::Vector2d truth(0.72, 0.08);
  auto check = [&](const Eigen::MatrixXd& m, bool expect_unbiased) {
    const Eigen::RowVector2d mean = m.colwise().mean();
    const Eigen::RowVector2d sd = ((m.rowwise() - mean).array().square().colwise().sum() / (runs - 1)).sqrt();
    const Eigen::RowVector2d se = sd / std::sqrt(static_cast<double>(runs));
    std::cout << (expect_unbiased ? "IV" : "LS") << " mean " << mean << " sd " << sd << " (truth 0.72 0.08)\n";
    for (int j = 0; j < 2; ++j) {
      const double z = std::abs(mean(j) - truth(j)) / se(j);
      if (expect_unbiased) EXPECT_LT(z, 3.5) << "IV param " << j << " mean " << mean(j) << " se " << se(j);
      else EXPECT_GT(z, 6.0) << "LS param " << j << " mean " << mean(j) << " se " << se(j);
    }
  };
  check(iv, true);
  check(ls, false);
}

}  // namespace
}  // namespace sintonia::vrft
