// Independent verification: ARX identification, closed-loop prediction, and the refusal of a
// destabilising candidate on the quadcopter's velocity loop (methods.md §1: on a cascade's slow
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
