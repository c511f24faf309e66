// UPS (UPS thesis §4.2): K_iL by feedback-path VRFT from the open-loop multi-sine trial, then the
// resonant voltage controller by standard VRFT from a second trial with the current loop closed,
// on the plantsim LC inverter loaded with 5 ohm (Y0 = 0.2 S).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/plantsim/ups_inverter.h"
#include "sintonia/signal/polynomial.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/reference_models.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft {
namespace {

constexpr double kFs = 21600.0;
constexpr std::size_t kVout = 0, kIl = 1;

// Eq. 42: u = 10 (sin 2 pi 10 t + sin 2 pi 60 t + ... + sin 2 pi 300 t), 1 s.
std::vector<double> multisine() {
  std::vector<double> u(static_cast<std::size_t>(kFs));
  for (std::size_t k = 0; k < u.size(); ++k) {
    double s = 0.0;
    for (double f : {10.0, 60.0, 100.0, 150.0, 200.0, 300.0}) s += std::sin(2.0 * std::numbers::pi * f * static_cast<double>(k) / kFs);
    u[k] = 10.0 * s;
  }
  return u;
}

plantsim::UpsInverter loaded_inverter(double v0_v = 0.0, double i0_a = 0.0) {
  plantsim::UpsInverter::Params p;
  p.load = plantsim::LoadStepSchedule(0.2);
  p.v0_v = v0_v;
  p.i0_a = i0_a;
  return plantsim::UpsInverter(p);
}

// The UPS recipe's steady-state rows: the first 0.1 s of a trial are not solved.
Options steady_state() {
  Options o;
  o.skip_initial_rows = 2160;
  return o;
}

double k_il(plantsim::UpsInverter& plant, const std::vector<double>& u, double p0, const Options& opt = {}) {
  const auto out = simulate_open_loop(plant, {u, std::vector<double>(u.size(), 0.0)});
  Experiment e;
  e.u = u;
  e.y = out[kIl];
  const auto ti = ups_current_model_as_printed(ups_reference_model(p0, 60.0, kFs).td, 300e-6, 0.2);
  const VrftResult r = design_feedback_path({e}, ti, control::FeedbackGain().basis(), Prefilter::td_squared(), opt);
  EXPECT_TRUE(r.ok()) << r.reason;
  return r.rho(0);
}

TEST(UpsInverter, InductorCurrentGainMatchesThesisWithItsPrintedModel) {
  auto plant = loaded_inverter();
  const auto u = multisine();
  const double k60 = k_il(plant, u, 0.60), k85 = k_il(plant, u, 0.85), k93 = k_il(plant, u, 0.93);
  std::cout << "K_iL(0.60) = " << k60 << " (thesis 3.955), K_iL(0.85) = " << k85 << " (thesis 3.37), K_iL(0.93) = "
            << k93 << " (thesis 0.758)\n";
  EXPECT_NEAR(k60, 3.955, 0.05 * 3.955);
  EXPECT_NEAR(k85, 3.37, 0.10 * 3.37);
  EXPECT_GT(k60, k85);  // the gain falls as the pole moves out, as in the thesis's Fig. 18
  EXPECT_GT(k85, k93);
}

TEST(UpsInverter, ResonantFourPoleDesignWithCurrentLoopTracks60Hz) {
  auto plant = loaded_inverter();
  const auto u = multisine();
  const double p0 = 0.60;
  const double k = k_il(plant, u, p0);
  // Trial 2: voltage loop open, current loop closed (u_bridge = u - K i_L).
  control::FeedbackGain kg(k);
  const auto trial = simulate_closed_loop(plant, {{&kg, kIl, {}, {}, true}}, u);
  Experiment e;
  e.u = u;
  for (const auto& y : trial.plant_outputs) e.y.push_back(y[kVout]);
  const auto td = ups_reference_model(p0, 60.0, kFs).td;
  Options opt;
  opt.reject_bad_zeros = true;  // the thesis's acceptance rule
  control::ResonantController shape(4, 60.0, kFs);
  const VrftResult r = design_standard({e}, td, shape.basis(), Prefilter::td_one_minus_td(), opt);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_TRUE(r.diagnostics.warnings.empty());
  // Closed loop on the reference 127 sqrt(2) sin(2 pi 60 t), 0.2 s.
  control::ResonantController cv(4, 60.0, kFs, std::vector<double>(r.rho.data(), r.rho.data() + r.rho.size()));
  control::FeedbackGain k2(k);
  std::vector<double> ref(4320);
  for (std::size_t i = 0; i < ref.size(); ++i)
    ref[i] = 127.0 * std::sqrt(2.0) * std::sin(2.0 * std::numbers::pi * 60.0 * static_cast<double>(i) / kFs);
  const auto sim = simulate_closed_loop(plant, {{&cv, kVout, {}, {}, false}, {&k2, kIl, {}, {}, true}}, ref);
  ASSERT_FALSE(sim.diverged);
  const double j = j_mr(td, ref, sim.loops[0].y);
  // The bridge command over the first cycle (start-up from rest) and over the last two cycles.
  double u_first = 0.0, u_steady = 0.0;
  const auto& ub = sim.loops[1].u;
  for (std::size_t i = 0; i < ub.size(); ++i) {
    if (i < 360) u_first = std::max(u_first, std::abs(ub[i]));
    if (i >= ub.size() - 720) u_steady = std::max(u_steady, std::abs(ub[i]));
  }
  std::cout << "UPS C(z; 4 poles; 0.60) with K_iL = " << k << ": J_MR = " << j << " V^2, max |u| first cycle "
            << u_first << " V, last two cycles " << u_steady << " V\n";
  EXPECT_LT(j, 0.1);           // RMS deviation from Td r below 0.32 V on a 180 V peak
  EXPECT_LT(u_steady, 260.0);  // no DC-bus saturation in steady state (the start-up transient does clip)
}

// Trial 2 (voltage loop open, current loop closed with gain k) on the loaded inverter from the
// state (v0_v, i0_a), and the resonant VRFT of num_poles poles with L = Td(1-Td).
VrftResult resonant_design(double k, double p0, int num_poles, double v0_v, double i0_a, const Options& opt) {
  auto plant = loaded_inverter(v0_v, i0_a);
  const auto u = multisine();
  control::FeedbackGain kg(k);
  const auto trial = simulate_closed_loop(plant, {{&kg, kIl, {}, {}, true}}, u);
  Experiment e;
  e.u = u;
  for (const auto& y : trial.plant_outputs) e.y.push_back(y[kVout]);
  Options o = opt;
  o.reject_bad_zeros = true;
  const auto beta = control::ResonantController(num_poles, 60.0, kFs).basis();
  return design_standard({e}, ups_reference_model(p0, 60.0, kFs).td, beta, Prefilter::td_one_minus_td(), o);
}

double min_real_zero(const VrftResult& r) {
  double m = 1e300;
  for (const auto& z : r.diagnostics.controller_zeros) m = std::min(m, z.real());
  return m;
}

// Solved from its first sample, the design leans on the multisine's start-up from rest: 1 V left
// on the capacitor (a live loop leaves a 127 V sine) turns the thesis's four-pole design from
// zeros 0.58 +- 0.21j, 0.93 +- 0.06j into one with a zero at -0.280, which the thesis rejects.
TEST(UpsInverter, ResonantDesignFromTheFirstSampleDependsOnTheInitialState) {
  const VrftResult rest = resonant_design(3.94636, 0.60, 4, 0.0, 0.0, {});
  ASSERT_TRUE(rest.ok()) << rest.reason;
  EXPECT_NEAR(rest.rho(0), 134.658, 1e-3);
  EXPECT_NEAR(min_real_zero(rest), 0.5758, 1e-4);
  const VrftResult one_volt = resonant_design(3.94636, 0.60, 4, 1.0, 0.0, {});
  EXPECT_EQ(one_volt.status, Status::kRejected);
  EXPECT_NEAR(min_real_zero(one_volt), -0.2796, 1e-4);
}

// Without the first 0.1 s, K_iL and the resonant gains are the same from rest and from the state a
// running loop leaves (150 V, 10 A): the free response has decayed, and the fit is the one the
// multisine's six tones give. For p0 = 0.60 three poles keep every zero in the right half of the
// disc, four do not (a zero at 1.498: six tones at or below 300 Hz do not pin five parameters at
// 21.6 kHz); the recipe's two poles need p0 = 0.90 (the thesis's range for second-trial designs
// is 0.88 to 0.96).
TEST(UpsInverter, SteadyStateRowsMakeTheDesignIndependentOfTheInitialState) {
  const auto u = multisine();
  auto rest = loaded_inverter();
  auto running = loaded_inverter(150.0, 10.0);
  const double k60 = k_il(rest, u, 0.60, steady_state());
  EXPECT_NEAR(k60, 3.94851, 1e-5);
  EXPECT_NEAR(k_il(running, u, 0.60, steady_state()), k60, 1e-5);
  const double k90 = k_il(rest, u, 0.90, steady_state());
  EXPECT_NEAR(k90, 2.44755, 1e-5);
  for (auto [v0, i0] : {std::pair{0.0, 0.0}, std::pair{150.0, 10.0}}) {
    const VrftResult three = resonant_design(k60, 0.60, 3, v0, i0, steady_state());
    ASSERT_TRUE(three.ok()) << three.reason;
    EXPECT_NEAR(three.rho(0), 58.8092, 1e-3);
    EXPECT_NEAR(three.rho(3), -21.4399, 1e-3);
    EXPECT_NEAR(min_real_zero(three), 0.4107, 1e-4);
    const VrftResult four = resonant_design(k60, 0.60, 4, v0, i0, steady_state());
    EXPECT_EQ(four.status, Status::kRejected);
    EXPECT_NEAR(four.diagnostics.controller_zeros.cwiseAbs().maxCoeff(), 1.4983, 1e-4);
    const VrftResult two = resonant_design(k90, 0.90, 2, v0, i0, steady_state());
    ASSERT_TRUE(two.ok()) << two.reason;
    EXPECT_NEAR(two.rho(0), 3.68082, 1e-4);
    EXPECT_NEAR(two.rho(1), -7.19789, 1e-4);
    EXPECT_NEAR(two.rho(2), 3.52997, 1e-4);
    EXPECT_NEAR(two.diagnostics.controller_zeros.cwiseAbs().maxCoeff(), 0.9793, 1e-4);
  }
}

// The ideal controller C* = Td / (G (1 - Td)) for the sampled plant with the current loop closed
// (u = r - K i_L, K = 3.946, 5 ohm; G from the exact ZOH of the plantsim core), written as
// Td_num G_den / (G_num (Td_den - Td_num)) so that (z - p0)^4 cancels exactly. Its zeros are the
// plant's poles, Td's zeros z0 (double) and 0; its poles are the resonant pair (1 - Td vanishes
// at 60 Hz), two more of 1 - Td, and G's ZOH sampling zero near -1: no resonant class of 2, 3 or 4
// poles (poles only on the pair and at 0) contains it, so the fit depends on the excitation.
TEST(UpsInverter, IdealControllerHasThePlantsSamplingZeroAsAPole) {
  plantsim::UpsInverter::Params p;
  const auto [ad, bd] = plantsim::UpsInverter::discretize(p, 0.2);
  const double k = 3.94636;
  Eigen::Matrix2d a = ad;  // state [i_L, v_C]
  a.col(0) -= bd.col(0) * k;
  const double b0 = bd(0, 0), b1 = bd(1, 0);
  // G = [0 1] (zI - A)^-1 b = (b1 z + a10 b0 - a00 b1) / (z^2 - tr(A) z + det(A))
  const signal::Poly g_num{b1, a(1, 0) * b0 - a(0, 0) * b1}, g_den{1.0, -a.trace(), a.determinant()};
  const auto td = ups_reference_model(0.60, 60.0, kFs).td;
  const TransferFunction c_star(signal::poly_mul(td.num(), g_den),
                                signal::poly_mul(g_num, signal::poly_sub(td.den(), td.num())));
  EXPECT_EQ(c_star.relative_degree(), 0);
  EXPECT_EQ(c_star.den_degree(), 5);
  const Eigen::VectorXcd zeros = c_star.zeros(), poles = c_star.poles();
  auto has = [](const Eigen::VectorXcd& v, std::complex<double> want, double tol) {
    for (const auto& x : v)
      if (std::abs(x - want) < tol) return true;
    return false;
  };
  EXPECT_TRUE(has(zeros, {0.8900, 0.0221}, 1e-4));   // the plant's poles (the LC with K_iL and 5 ohm)
  EXPECT_TRUE(has(zeros, {0.7780, 0.0}, 1e-3));      // Td's double zero z0
  EXPECT_TRUE(has(zeros, {0.0, 0.0}, 1e-9));
  const double w = 2.0 * std::numbers::pi * 60.0 / kFs;
  EXPECT_TRUE(has(poles, std::polar(1.0, w), 1e-6));  // the internal model
  EXPECT_TRUE(has(poles, {-0.9898, 0.0}, 1e-4));     // the ZOH sampling zero of G
  EXPECT_TRUE(has(poles, {0.7444, 0.0}, 1e-4));
  EXPECT_TRUE(has(poles, {0.1741, 0.0}, 1e-4));
}

}  // namespace
}  // namespace sintonia::vrft
