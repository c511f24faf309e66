// The LPV thesis's two cases on the plantsim plants: the LPV VRFT controller must beat an LTI PID
// designed by VRFT from the same data by at least 5x in closed-loop J (thesis: 21x and 13x).
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/lpv_controller.h"
#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/cstr_experiments.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/signal/filter.h"
#include "sintonia/signal/polynomial.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft {
namespace {

using signal::TransferFunction;

std::vector<double> square_wave(std::size_t n, double ts_s, double period_s, double lo, double hi) {
  std::vector<double> s(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * ts_s;
    s[k] = (static_cast<long>(std::floor(t / (period_s / 2.0))) % 2 == 0) ? hi : lo;
  }
  return s;
}

std::vector<double> sinusoid(std::size_t n, double ts_s, double period_s, double lo, double hi) {
  std::vector<double> s(n);
  for (std::size_t k = 0; k < n; ++k)
    s[k] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * std::sin(2.0 * std::numbers::pi * static_cast<double>(k) * ts_s / period_s);
  return s;
}

double closed_loop_j(plantsim::Plant& plant, control::LpvController& c, const TransferFunction& td,
                     const std::vector<double>& r, std::size_t schedule_output, const SimulationOptions& opt,
                     double y_offset, std::size_t* out_of_range = nullptr) {
  const std::vector<Loop> loops{{&c, 0, schedule_output, {}, false}};
  const auto sim = simulate_closed_loop(plant, loops, r, opt);
  EXPECT_FALSE(sim.diverged);
  std::vector<double> rd(r.size()), yd(r.size());
  for (std::size_t k = 0; k < r.size(); ++k) {
    rd[k] = r[k] - y_offset;
    yd[k] = sim.loops[0].y[k] - y_offset;
  }
  if (out_of_range) *out_of_range = sim.schedule_out_of_range;
  return j_mr(td, rd, yd);
}

TEST(LpvCase1, LpvPidBeatsLtiPidByFiveTimes) {
  // Data (§4.1): u a square wave of period 20 s, p a sinusoid 0.4..1.6 of period 90 s, 1350 samples
  // at 0.2 s, open loop. Design: Td = 0.0615(z+0.77)/(z-0.67)^2, L = Td(1-Td), f = {1, p}.
  plantsim::LpvPlant plant;
  const double ts = plant.ts_s();
  const std::size_t n = 1350;
  const auto u = square_wave(n, ts, 20.0, -1.0, 1.0);
  const auto p_in = sinusoid(n, ts, 90.0, 0.4, 1.6);
  const auto out = simulate_open_loop(plant, {u, p_in});
  Experiment e;
  e.u = u;
  e.y = out[0];
  e.p = out[1];  // the measured p, as the controller will see it
  const TransferFunction td({0.0615, 0.0615 * 0.77}, {1.0, -1.34, 0.4489});
  LpvStructure lpv;  // LPV PID, f = {1, p}
  LpvStructure lti;
  lti.basis = control::ScheduleBasis::monomials(0);  // constant gains: the LTI PID (velocity form)
  const VrftResult rl = design_lpv({e}, td, lpv);
  const VrftResult rt = design_lpv({e}, td, lti);
  ASSERT_TRUE(rl.ok()) << rl.reason;
  ASSERT_TRUE(rt.ok()) << rt.reason;
  std::cout << "case 1 Theta (LPV) =\n" << rl.theta << "\nLTI PID b = " << rt.theta.transpose() << "\n";

  // Test (§4.1): reference steps every 10 s, p a sinusoid 0.4..1.6 of period 80 s.
  const std::size_t nt = 800;
  const auto r = square_wave(nt, ts, 20.0, -1.0, 1.0);
  SimulationOptions opt;
  opt.exogenous_inputs[1] = sinusoid(nt, ts, 80.0, 0.4, 1.6);
  auto cl = make_lpv_controller(rl, lpv);
  auto ct = make_lpv_controller(rt, lti);
  std::size_t oor = 0;
  const double j_lpv = closed_loop_j(plant, cl, td, r, 1, opt, 0.0, &oor);
  const double j_lti = closed_loop_j(plant, ct, td, r, 1, opt, 0.0);
  std::cout << "case 1 J: LPV " << j_lpv << ", LTI PID " << j_lti << " (ratio " << j_lti / j_lpv << ")\n";
  EXPECT_LE(5.0 * j_lpv, j_lti);
  // The test's sinusoid reaches 0.4 and 1.6 exactly, the sampled data only nearly: those few
  // samples are (correctly) reported as extrapolation of the schedule.
  std::size_t expected_oor = 0;
  for (std::size_t k = 0; k + 1 < nt; ++k) {
    const double pk = opt.exogenous_inputs[1][k];  // the measured p at k+1
    if (pk < rl.schedule_range.min || pk > rl.schedule_range.max) ++expected_oor;
  }
  EXPECT_EQ(oor, expected_oor);
}

// The CSTR closed-loop test of §4.2 (plantsim::cstr_test_reference): 0.1 -> 0.4 -> 0.1 in jumps of
// 0.06, 10 s per level, from the equilibrium y = 0.1. J on deviations from it.
const TransferFunction kCstrTd({0.0172, 0.0172 * 0.88}, {1.0, -1.64, 0.6724});

plantsim::Cstr cstr_at_rest(double u0) {
  const Eigen::Vector2d x0 = plantsim::Cstr::equilibrium(u0);
  plantsim::Cstr::Params p;
  p.x1_0 = x0(0);
  p.x2_0 = x0(1);
  return plantsim::Cstr(p);
}

double cstr_closed_loop_j(control::LpvController& c, std::size_t* out_of_range = nullptr) {
  const auto r = plantsim::cstr_test_reference();
  const double u0 = plantsim::Cstr::equilibrium_input(r[0]);
  plantsim::Cstr plant = cstr_at_rest(u0);
  SimulationOptions opt;
  opt.input_offset = u0;
  return closed_loop_j(plant, c, kCstrTd, r, 0, opt, r[0], out_of_range);
}

TEST(LpvCstr, ThesisGainsReproduceThesisClosedLoopCost) {
  // Validates the plant, the controller class and the test harness: the thesis's own Theta, its
  // interpolated Theta and its LTI PID give J = 1.17e-5, 1.49e-5 and 1.56e-4 in the thesis; here
  // (9.3e-6, 1.3e-5, 1.59e-4) they must land within a factor of 2 and keep the >= 5x ratio.
  LpvStructure lpv;
  lpv.basis = control::ScheduleBasis::monomials(2);
  LpvStructure lti;
  lti.basis = control::ScheduleBasis::monomials(0);
  Eigen::MatrixXd th(3, 3), ti(3, 3);
  th << 0.0516, -4.615, 11.87, -1.883, 5.186, -7.606, -9.141, 60.610, -92.05;
  ti << -0.0065, -0.8249, 2.408, -0.5508, -3.144, 1.563, -10.25, 64.31, -92.08;
  Eigen::MatrixXd tl(3, 1);
  tl << 0.2721, -1.8803, 0.4939;
  auto cl = control::LpvController(lpv.q, lpv.n, lpv.basis, th, {0.1, 0.4});
  auto ci = control::LpvController(lpv.q, lpv.n, lpv.basis, ti, {0.1, 0.4});
  auto ct = control::LpvController(lti.q, lti.n, lti.basis, tl);
  const double j_lpv = cstr_closed_loop_j(cl);
  const double j_interp = cstr_closed_loop_j(ci);
  const double j_lti = cstr_closed_loop_j(ct);
  std::cout << "CSTR with the thesis's gains: J LPV " << j_lpv << ", interpolated " << j_interp << ", LTI PID "
            << j_lti << "\n";
  EXPECT_GT(j_lpv, 1.17e-5 / 2.0);
  EXPECT_LT(j_lpv, 1.17e-5 * 2.0);
  EXPECT_GT(j_interp, 1.49e-5 / 2.0);
  EXPECT_LT(j_interp, 1.49e-5 * 2.0);
  EXPECT_GT(j_lti, 1.56e-4 / 2.0);
  EXPECT_LT(j_lti, 1.56e-4 * 2.0);
  EXPECT_LE(5.0 * j_lpv, j_lti);
}

// Data (§4.2): input steps every 6 s making y visit 0.1..0.4, 3600 samples at 0.1 s, open loop
// (plantsim::cstr_identification_input: output levels in a zigzag of 0.025 steps). Regression in
// deviations from the initial equilibrium; the schedule is the absolute y.
Experiment cstr_identification_data() {
  const auto u = plantsim::cstr_identification_input();
  plantsim::Cstr plant = cstr_at_rest(u[0]);
  const auto y = simulate_open_loop(plant, {u})[0];
  Experiment e;
  e.p = y;
  for (std::size_t k = 0; k < u.size(); ++k) {
    e.u.push_back(u[k] - u[0]);
    e.y.push_back(y[k] - y[0]);
  }
  return e;
}

// J_VR(Theta) = mean[L(u - C_Theta ebar)]^2 over t = 0 .. N-2 (ebar(t) needs y(t+1)), with
// C_Theta ebar computed by stepping the controller class itself on (ebar(t), y(t)), L = Td(1 - Td).
// An independent check of the solver's cost, and the way to price the thesis's printed gains.
double cstr_j_vr(const Experiment& e, const control::LpvController& c0) {
  control::LpvController c = c0;
  c.reset();
  const TransferFunction& td = kCstrTd;
  const TransferFunction ebar_delayed(signal::poly_sub(td.den(), td.num()), {td.num()[0], td.num()[1], 0.0});
  const auto ed = signal::filter(ebar_delayed, e.y);  // ebar(t - 1)
  std::vector<double> miss(e.u.size() - 1);
  for (std::size_t k = 0; k + 1 < e.u.size(); ++k) miss[k] = e.u[k] - c.step(ed[k + 1], e.p[k]);
  const auto lm = signal::filter(td * (TransferFunction::gain(1.0) - td), miss);
  double acc = 0.0;
  for (double v : lm) acc += v * v;
  return acc / static_cast<double>(lm.size());
}

TEST(LpvCstr, ThesisGainsAreNearlyLeastSquaresOptimalOnTheIdentificationData) {
  // The thesis's printed Theta and LTI PID were fitted to its own (unprinted) data; on ours their
  // J_VR is 3.5 % and 11 % above the optimum (on steps to uniformly random levels: 13x and 1.6x).
  const Experiment e = cstr_identification_data();
  LpvStructure lpv;
  lpv.basis = control::ScheduleBasis::monomials(2);
  LpvStructure lti;
  lti.basis = control::ScheduleBasis::monomials(0);
  const VrftResult rl = design_lpv({e}, kCstrTd, lpv);
  const VrftResult rt = design_lpv({e}, kCstrTd, lti);
  ASSERT_TRUE(rl.ok()) << rl.reason;
  ASSERT_TRUE(rt.ok()) << rt.reason;
  Eigen::MatrixXd th(3, 3), tl(3, 1);
  th << 0.0516, -4.615, 11.87, -1.883, 5.186, -7.606, -9.141, 60.610, -92.05;
  tl << 0.2721, -1.8803, 0.4939;
  const double opt_lpv = cstr_j_vr(e, make_lpv_controller(rl, lpv));
  const double opt_lti = cstr_j_vr(e, make_lpv_controller(rt, lti));
  const double thesis_lpv = cstr_j_vr(e, control::LpvController(lpv.q, lpv.n, lpv.basis, th));
  const double thesis_lti = cstr_j_vr(e, control::LpvController(lti.q, lti.n, lti.basis, tl));
  std::cout << "CSTR J_VR: LPV optimum " << opt_lpv << ", thesis Theta " << thesis_lpv << "; LTI optimum " << opt_lti
            << ", thesis LTI PID " << thesis_lti << "\n";
  EXPECT_NEAR(opt_lpv, rl.diagnostics.j_vr, 0.02 * opt_lpv);  // the solver's own cost, other rows
  EXPECT_LE(opt_lpv, thesis_lpv);
  EXPECT_LE(opt_lti, thesis_lti);
  EXPECT_LT(thesis_lpv, 1.05 * opt_lpv);  // measured 1.035
  EXPECT_LT(thesis_lti, 1.15 * opt_lti);  // measured 1.11
}

// The thesis's 13x depends on the identification data, which it does not print (Fig. 10 is only a
// plot): on steps to uniformly random levels in [0.1, 0.4] (mean jump 0.1) both designs give
// J ~ 1e-4 (ratio 0.96-1.73 over 15 seeds); on the zigzag of 0.025 steps the thesis's own Theta is
// within 3.5 % of the least-squares optimum J_VR, so these data are the thesis's kind. Measured
// ratio on the zigzag against its step size: 0.02 -> 16.7, 0.025 -> 24.8, 0.03 -> 8.0, 0.0375 -> 3.6,
// 0.05 -> 3.3, 0.06 -> 1.4: the claim holds for small steps only (services/tuner/README.md).
TEST(LpvCstr, LpvPidScheduledOnOutputBeatsLtiPidByFiveTimes) {
  const Experiment e = cstr_identification_data();
  LpvStructure lpv;  // LPV PID, f = {1, y, y^2}
  lpv.basis = control::ScheduleBasis::monomials(2);
  LpvStructure lti;
  lti.basis = control::ScheduleBasis::monomials(0);
  const VrftResult rl = design_lpv({e}, kCstrTd, lpv);  // L = Td(1 - Td)
  const VrftResult rt = design_lpv({e}, kCstrTd, lti);
  ASSERT_TRUE(rl.ok()) << rl.reason;
  ASSERT_TRUE(rt.ok()) << rt.reason;
  EXPECT_NEAR(rl.schedule_range.min, 0.1, 1e-9);
  EXPECT_NEAR(rl.schedule_range.max, 0.4, 1e-3);
  std::cout << "CSTR Theta (LPV) =\n" << rl.theta << "\nLTI PID b = " << rt.theta.transpose() << "\n";

  auto cl = make_lpv_controller(rl, lpv);
  auto ct = make_lpv_controller(rt, lti);
  std::size_t oor = 0;
  const double j_lpv = cstr_closed_loop_j(cl, &oor);
  const double j_lti = cstr_closed_loop_j(ct);
  std::cout << "CSTR J: LPV " << j_lpv << ", LTI PID " << j_lti << " (ratio " << j_lti / j_lpv
            << "; thesis 1.17e-5, 1.56e-4, 13.3)\n";
  EXPECT_LE(5.0 * j_lpv, j_lti);
  // The reference dwells on the data's edges (0.1 at both ends, 0.4 in the middle): the loop
  // crosses them slightly while settling, and those samples are (correctly) counted as extrapolation.
  std::cout << "schedule range [" << rl.schedule_range.min << ", " << rl.schedule_range.max << "], " << oor
            << " closed-loop samples outside it\n";
  EXPECT_LT(oor, plantsim::cstr_test_reference().size() / 10);
}

}  // namespace
}  // namespace sintonia::vrft
