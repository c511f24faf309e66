// Independent verification: ARX identification, closed-loop prediction, and the refusal of a
// destabilising candidate on the quadcopter's velocity loop (docs/methods.md §1: on a cascade's slow
// outer loop L = Td(1-Td) can give an unstable PI where L = 1 gives a good one).
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/tuner/verification.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/reference_models.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::tuner {
namespace {

using signal::TransferFunction;

TEST(IdentifyArx, RecoversAnExactFirstOrderModel) {
  std::mt19937 gen(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> u(500), y(500, 0.0);
  for (auto& x : u) x = n(gen);
  for (std::size_t t = 1; t < u.size(); ++t) y[t] = 0.9 * y[t - 1] + 0.5 * u[t - 1];
  const ArxModel m = identify_arx(u, y, 1, 1, 1);
  EXPECT_NEAR(m.a(0), -0.9, 1e-12);
  EXPECT_NEAR(m.b(0), 0.5, 1e-12);
  EXPECT_LT(m.residual_rms, 1e-12);
  EXPECT_NEAR(m.g.dc_gain(), 5.0, 1e-10);
  EXPECT_THROW(identify_arx(u, std::vector<double>(499, 0.0), 1, 1), std::invalid_argument);
}

TEST(VerifyCandidate, AcceptsAStabilisingPAndRefusesAnUnstableOne) {
  // G = 0.5/(z - 0.9); C = k: T = 0.5k/(z - 0.9 + 0.5k). Td = 0.4/(z - 0.5) is met by k = 0.8.
  ArxModel m;
  m.na = m.nb = 1;
  m.g = TransferFunction({0.5}, {1.0, -0.9});
  const TransferFunction td({0.4}, {1.0, -0.5});
  const std::vector<double> r(200, 1.0);
  const auto good = verify_candidate(m, TransferFunction::gain(0.8), TransferFunction::gain(0.2), td, r);
  EXPECT_TRUE(good.ok) << good.reason;
  EXPECT_NEAR(good.max_pole_modulus, 0.5, 1e-12);
  EXPECT_NEAR(good.jmr_predicted_candidate, 0.0, 1e-20);
  EXPECT_GT(good.jmr_predicted_current, 1e-3);
  // k = 4: pole at 0.9 - 2 = -1.1.
  const auto bad = verify_candidate(m, TransferFunction::gain(4.0), TransferFunction::gain(0.2), td, r);
  EXPECT_FALSE(bad.ok);
  EXPECT_NEAR(bad.max_pole_modulus, 1.1, 1e-12);
  EXPECT_EQ(bad.reason.rfind("predicted closed loop unstable: pole -1.1+0j with |z| = 1.1", 0), 0u) << bad.reason;
  // k = 0.1 is stable but further from Td than the current 0.2.
  const auto worse = verify_candidate(m, TransferFunction::gain(0.1), TransferFunction::gain(0.2), td, r);
  EXPECT_FALSE(worse.ok);
  EXPECT_EQ(worse.reason.rfind("predicted J_MR ", 0), 0u) << worse.reason;
}

// A scheduled plant with two operating points: p = 0.1 for t < 400, p = 0.4 after, and
//   y(t) = 0.9 y(t-1) + 0.5 u(t-1) + 0.01  at p = 0.1 (G = 0.5/(z - 0.9)),
//   y(t) = 0.9 y(t-1) + 0.2 u(t-1) - 0.03  at p = 0.4 (G = 0.2/(z - 0.9)),
// each regime with its own equilibrium offset, driven by white noise (seed 5).
struct TwoRegimes {
  std::vector<double> u, y, p;
};

TwoRegimes two_regimes() {
  std::mt19937 gen(5);
  std::normal_distribution<double> n(0.0, 1.0);
  TwoRegimes d;
  d.u.resize(800);
  d.y.assign(800, 0.0);
  d.p.resize(800);
  for (auto& x : d.u) x = n(gen);
  for (std::size_t t = 0; t < 800; ++t) d.p[t] = t < 400 ? 0.1 : 0.4;
  for (std::size_t t = 1; t < 800; ++t)
    d.y[t] = d.p[t] < 0.25 ? 0.9 * d.y[t - 1] + 0.5 * d.u[t - 1] + 0.01 : 0.9 * d.y[t - 1] + 0.2 * d.u[t - 1] - 0.03;
  return d;
}

TEST(IdentifyLocalArx, RecoversEachRegimeWithItsInterceptFromTheRowsInRange) {
  const TwoRegimes d = two_regimes();
  const ArxModel lo = identify_local_arx(d.u, d.y, d.p, 0.0, 0.2, 1, 1);
  EXPECT_EQ(lo.rows, 399u);  // t = 1..399: row 400 has p(400) = 0.4
  EXPECT_NEAR(lo.a(0), -0.9, 1e-12);
  EXPECT_NEAR(lo.b(0), 0.5, 1e-12);
  EXPECT_NEAR(lo.intercept, 0.01, 1e-12);
  const ArxModel hi = identify_local_arx_auto(d.u, d.y, d.p, 0.3, 0.5, 6);
  EXPECT_EQ(hi.rows, 399u);  // t = 401..799: row 400's window holds p(399) = 0.1
  EXPECT_EQ(hi.na, 1u);
  EXPECT_NEAR(hi.a(0), -0.9, 1e-12);
  EXPECT_NEAR(hi.b(0), 0.2, 1e-12);
  EXPECT_NEAR(hi.intercept, -0.03, 1e-12);
  EXPECT_LT(hi.residual_rms, 1e-12);
  // One global model mixes the regimes: its residual is not small.
  EXPECT_GT(identify_arx(d.u, d.y, 1, 1).residual_rms, 1e-2);
}

TEST(IdentifyLocalArx, RejectsABadScheduleNamingIt) {
  const TwoRegimes d = two_regimes();
  auto message = [&](std::vector<double> p, double lo, double hi) {
    try {
      identify_local_arx(d.u, d.y, p, lo, hi, 1, 1);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(message(std::vector<double>(799, 0.1), 0.0, 1.0), "p must have as many samples as u (800, got 799)");
  std::vector<double> nan = d.p;
  nan[7] = std::nan("");
  EXPECT_EQ(message(nan, 0.0, 1.0), "p[7] is not finite");
  EXPECT_EQ(message(d.p, 0.3, 0.2), "p_lo must be < p_hi, both finite (got 0.3, 0.2)");
  EXPECT_EQ(message(d.p, 0.5, 0.6),
            "p: 0 regression rows lie in the schedule range, ARX(1,1) with an intercept needs >= 6");
}

// A P gain scheduled on p, k(p) = 0.8 + slope (p - 0.175), on two_regimes() with Td = 0.4/(z - 0.5).
// The two operating points are the bins [0.1, 0.25] and [0.25, 0.4], frozen at 0.175 and 0.325.
ScheduledVerificationOptions points(std::size_t n) {
  ScheduledVerificationOptions o;
  o.points = n;
  return o;
}

FrozenController scheduled_p(double slope) {
  return [slope](double p) { return TransferFunction::gain(0.8 + slope * (p - 0.175)); };
}

TEST(VerifyScheduledCandidate, AcceptsAGainThatMatchesTdAtEveryOperatingPoint) {
  // At 0.175 the local G = 0.5/(z - 0.9) with k = 0.8, at 0.325 G = 0.2/(z - 0.9) with k = 2: both
  // loops are exactly Td. The current gain 0.2 is stable and worse at both points.
  const TwoRegimes d = two_regimes();
  const TransferFunction td({0.4}, {1.0, -0.5});
  const std::vector<double> r(200, 1.0);
  const auto sv = verify_scheduled_candidate(d.u, d.y, d.p, scheduled_p(8.0),
                                             [](double) { return TransferFunction::gain(0.2); }, td, r,
                                             points(2));
  ASSERT_TRUE(sv.ok) << sv.reason;
  ASSERT_EQ(sv.points.size(), 2u);
  EXPECT_NEAR(sv.points[0].p, 0.175, 1e-15);
  EXPECT_NEAR(sv.points[0].p_lo, 0.1, 1e-15);
  EXPECT_NEAR(sv.points[1].p, 0.325, 1e-15);
  EXPECT_NEAR(sv.points[1].p_hi, 0.4, 1e-15);
  EXPECT_EQ(sv.points[0].model.rows, 399u);
  EXPECT_EQ(sv.points[1].model.rows, 399u);
  EXPECT_NEAR(sv.points[0].v.max_pole_modulus, 0.5, 1e-10);
  EXPECT_NEAR(sv.points[1].v.max_pole_modulus, 0.5, 1e-10);
  EXPECT_NEAR(sv.max_pole_modulus, 0.5, 1e-10);
  EXPECT_NEAR(sv.jmr_predicted_candidate, 0.0, 1e-18);
  // Current loops: 0.1/(z - 0.8) (DC 0.5) and 0.04/(z - 0.86) (DC 0.2857) against Td's 0.8, over
  // 200 samples of a unit step (the same recursion in Python: 0.0937722 and 0.268581).
  EXPECT_NEAR(sv.points[0].v.jmr_predicted_current, 0.0937722222, 1e-9);
  EXPECT_NEAR(sv.points[1].v.jmr_predicted_current, 0.2685809402, 1e-9);
  EXPECT_NEAR(sv.jmr_predicted_current,
              0.5 * (sv.points[0].v.jmr_predicted_current + sv.points[1].v.jmr_predicted_current), 1e-15);
}

TEST(VerifyScheduledCandidate, RefusesAGainUnstableAtOneOperatingPointNamingIt) {
  // k(0.325) = 0.8 + 80 * 0.15 = 12.8: pole 0.9 - 0.2 * 12.8 = -1.66 on the upper model; the lower
  // point (k = 0.8) is exact and is still reported.
  const TwoRegimes d = two_regimes();
  const TransferFunction td({0.4}, {1.0, -0.5});
  const std::vector<double> r(200, 1.0);
  const auto sv = verify_scheduled_candidate(d.u, d.y, d.p, scheduled_p(80.0),
                                             [](double) { return TransferFunction::gain(0.2); }, td, r,
                                             points(2));
  EXPECT_FALSE(sv.ok);
  ASSERT_EQ(sv.points.size(), 2u);
  EXPECT_TRUE(sv.points[0].v.ok) << sv.points[0].v.reason;
  EXPECT_NEAR(sv.points[0].v.jmr_predicted_candidate, 0.0, 1e-18);
  EXPECT_FALSE(sv.points[1].v.ok);
  EXPECT_NEAR(sv.points[1].v.max_pole_modulus, 1.66, 1e-10);
  EXPECT_NEAR(sv.max_pole_modulus, 1.66, 1e-10);
  EXPECT_EQ(sv.reason.rfind("at schedule 0.325 (local ARX(1,1) on [0.25, 0.4], 399 rows): predicted closed loop "
                            "unstable: pole -1.66+0j with |z| = 1.66 > ",
                            0),
            0u)
      << sv.reason;
}

TEST(VerifyScheduledCandidate, JudgesJmrOnTheMeanOverTheOperatingPoints) {
  const TwoRegimes d = two_regimes();
  const TransferFunction td({0.4}, {1.0, -0.5});
  const std::vector<double> r(200, 1.0);
  const FrozenController exact = scheduled_p(8.0);
  // Candidate k(0.175) = 0.9, k(0.325) = 2: a little worse than the current constant 0.8 at the lower
  // point (0.45/(z - 0.45): J_MR 3.68933e-4 against 0), exact at the upper one, where 0.8 gives
  // 0.16/(z - 0.74): 0.0361363 (Python, the same recursion). Mean 1.84467e-4 < 0.0180681: accepted.
  const auto better = verify_scheduled_candidate(d.u, d.y, d.p, [](double p) {
    return TransferFunction::gain(0.9 + (2.0 - 0.9) / 0.15 * (p - 0.175));
  }, [](double) { return TransferFunction::gain(0.8); }, td, r, points(2));
  ASSERT_TRUE(better.ok) << better.reason;
  EXPECT_NEAR(better.points[0].v.jmr_predicted_candidate, 3.6893306e-4, 1e-11);
  EXPECT_NEAR(better.points[0].v.jmr_predicted_current, 0.0, 1e-18);
  EXPECT_NEAR(better.points[1].v.jmr_predicted_current, 0.0361362836, 1e-9);
  EXPECT_NEAR(better.jmr_predicted_candidate, 0.5 * 3.6893306e-4, 1e-11);
  EXPECT_NEAR(better.jmr_predicted_current, 0.5 * 0.0361362836, 1e-9);
  // The constant 0.2 against the exact schedule: mean 0.181177 against 0, refused.
  const auto worse = verify_scheduled_candidate(d.u, d.y, d.p, [](double) { return TransferFunction::gain(0.2); },
                                                exact, td, r, points(2));
  EXPECT_FALSE(worse.ok);
  EXPECT_TRUE(worse.points[0].v.ok && worse.points[1].v.ok);  // both stable
  EXPECT_NEAR(worse.jmr_predicted_candidate, 0.1811765812, 1e-9);
  EXPECT_EQ(worse.reason.rfind(
                "predicted J_MR 0.181177 (mean over 2 operating points) is worse than the current gains' ", 0),
            0u)
      << worse.reason;
}

TEST(VerifyScheduledCandidate, RejectsAConstantScheduleAndZeroPoints) {
  const TwoRegimes d = two_regimes();
  const TransferFunction td({0.4}, {1.0, -0.5});
  const std::vector<double> r(200, 1.0);
  const auto c = scheduled_p(8.0);
  auto message = [&](const std::vector<double>& p, std::size_t n) {
    try {
      verify_scheduled_candidate(d.u, d.y, p, c, c, td, r, points(n));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(message(std::vector<double>(800, 0.2), 3),
            "p must vary over the data to verify a scheduled controller at several operating points (constant 0.2)");
  EXPECT_EQ(message(d.p, 0), "points must be >= 1 (got 0)");
  // Three bins on {0.1, 0.4}: the middle one, [0.2, 0.3], holds no data.
  EXPECT_EQ(message(d.p, 3), "p: 0 regression rows lie in the schedule range, ARX(1,1) with an intercept needs >= 6");
}

// The roll-axis cascade, outermost first: velocity (PI), angle (P), rate (P).
struct VelocityTrial {
  vrft::Experiment velocity_loop;  // u: angle reference (C3's output), y: velocity
  std::vector<double> r;
};

VelocityTrial velocity_trial(double c1, double c2, double c3_rho, double c3_varrho) {
  plantsim::QuadRollAxis plant;
  control::PiController c3(c3_rho, c3_varrho);
  control::PController angle(c2), rate(c1);
  const std::vector<vrft::Loop> loops{{&c3, 2, {}, {}, false}, {&angle, 1, {}, {}, false}, {&rate, 0, {}, {}, false}};
  VelocityTrial t;
  // The x5 pulse train of the thesis's velocity-loop trial.
  t.r = vrft::pulse_train({1.25, 2.5, 5.0, 10.0}, 0.5, plant.ts_s());
  const auto sim = vrft::simulate_closed_loop(plant, loops, t.r);
  EXPECT_FALSE(sim.diverged);
  t.velocity_loop.u = sim.loops[0].u;
  t.velocity_loop.y = sim.loops[0].y;
  return t;
}

TEST(VerifyCandidate, RefusesTheQuadVelocityPiTunedWithTdOneMinusTd) {
  const auto models = vrft::quadcopter_reference_models(0.0136, 0.0041, 5.0);
  const control::PiController pi_class;
  const auto beta = pi_class.basis();
  // Trial with the thesis's tuned inner loops and the P-only initial C3i = 0.1809.
  const VelocityTrial t = velocity_trial(0.08970, 5.1049, 0.1809, 0.0);
  const auto bad = vrft::design_standard({t.velocity_loop}, models.t3d, beta, vrft::Prefilter::td_one_minus_td());
  const auto good = vrft::design_standard({t.velocity_loop}, models.t3d, beta, vrft::Prefilter::unity());
  ASSERT_TRUE(bad.ok()) << bad.reason;
  ASSERT_TRUE(good.ok()) << good.reason;
  std::cout << "C3 with L = Td(1-Td): " << bad.rho(0) << " + " << bad.rho(1) << " z/(z-1)\n"
            << "C3 with L = 1:        " << good.rho(0) << " + " << good.rho(1) << " z/(z-1)\n";
  EXPECT_LT(bad.rho(1), 0.0);  // the negative integral gain

  // The verifier sees only the trial data: ARX(4,4) of angle reference -> velocity.
  const ArxModel model = identify_arx_auto(t.velocity_loop.u, t.velocity_loop.y, 6);
  const auto c_current = vrft::controller_transfer_function(beta, Eigen::Vector2d(0.1809, 0.0));
  const auto v_bad = verify_candidate(model, vrft::controller_transfer_function(beta, bad.rho), c_current,
                                      models.t3d, t.r);
  const auto v_good = verify_candidate(model, vrft::controller_transfer_function(beta, good.rho), c_current,
                                       models.t3d, t.r);
  std::cout << "verification L=Td(1-Td): ok=" << v_bad.ok << " max|p|=" << v_bad.max_pole_modulus << " "
            << v_bad.reason << "\nverification L=1: ok=" << v_good.ok << " max|p|=" << v_good.max_pole_modulus
            << " J_pred=" << v_good.jmr_predicted_candidate << " order=" << model.na
            << " current max|p|=" << v_good.current_max_pole_modulus << " J_cur=" << v_good.jmr_predicted_current << "\n";
  EXPECT_FALSE(v_bad.ok);
  EXPECT_GT(v_bad.max_pole_modulus, 1.0);
  EXPECT_EQ(v_bad.reason.rfind("predicted closed loop unstable", 0), 0u) << v_bad.reason;
  EXPECT_TRUE(v_good.ok) << v_good.reason;
  EXPECT_LT(v_good.jmr_predicted_candidate, v_good.jmr_predicted_current);
}

}  // namespace
}  // namespace sintonia::tuner
