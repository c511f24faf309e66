// Quadcopter roll axis (quadcopter thesis §3.3 / §4.1): sequential flexible VRFT of the rate loop
// C1 and then the angle loop C2 from closed-loop cascade trials, on the plantsim roll-axis model
// with the calibration of docs/methods.md §2 (b = 176 rad/s^2, T_m = 0.0136 s, T = 0.0041 s).
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/reference_models.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft {
namespace {

constexpr std::size_t kRate = 0, kAngle = 1;

// The standard reference of Fig. 7: rectangular roll-angle pulses of several widths.
std::vector<double> roll_reference(double ts_s) { return pulse_train({0.25, 0.5, 1.0, 2.0}, 0.2, ts_s); }

struct Trial {
  Experiment rate_loop;   // u: plant command, y: roll rate
  Experiment angle_loop;  // u: rate reference (C2's output), y: roll angle
  ClosedLoopResult sim;
};

Trial run_trial(plantsim::QuadRollAxis& plant, double c1, double c2, const std::vector<double>& r) {
  control::PController rate(c1), angle(c2);
  const std::vector<Loop> loops{{&angle, kAngle, {}, {}, false}, {&rate, kRate, {}, {}, false}};
  Trial t;
  t.sim = simulate_closed_loop(plant, loops, r);
  t.angle_loop.u = t.sim.loops[0].u;
  t.angle_loop.y = t.sim.loops[0].y;
  t.rate_loop.u = t.sim.loops[1].u;
  t.rate_loop.y = t.sim.loops[1].y;
  return t;
}

TEST(QuadcopterRollAxis, SequentialFlexibleVrftGivesThesisGains) {
  plantsim::QuadRollAxis plant;  // default Params: the thesis's calibration, no noise
  const auto models = quadcopter_reference_models(plant.params().t_m_s, plant.ts_s(), 5.0);
  const auto r = roll_reference(plant.ts_s());
  const control::PController p_class;

  // Trial 1 with the initial gains (C1i, C2i) = (0.04, 2.0): tune C1 (rate loop).
  const Trial t1 = run_trial(plant, 0.04, 2.0, r);
  ASSERT_FALSE(t1.sim.diverged);
  const VrftResult c1 = design_flexible({t1.rate_loop}, models.t1d_shape, p_class.basis());
  ASSERT_TRUE(c1.ok()) << c1.reason;

  // Trial 2 with (C1, C2i): tune C2 (angle loop; its plant is C2's output -> angle).
  const Trial t2 = run_trial(plant, c1.rho(0), 2.0, r);
  ASSERT_FALSE(t2.sim.diverged);
  const VrftResult c2 = design_flexible({t2.angle_loop}, models.t2d_shape, p_class.basis());
  ASSERT_TRUE(c2.ok()) << c2.reason;
  std::cout << "C1 = " << c1.rho(0) << " (k1 = " << c1.k << ", J_VR " << c1.diagnostics.j_vr << ")  C2 = "
            << c2.rho(0) << " (k2 = " << c2.k << ", J_VR " << c2.diagnostics.j_vr << ")\n";

  EXPECT_NEAR(c1.rho(0), 0.0897, 0.1 * 0.0897);
  EXPECT_NEAR(c1.k, 1.0, 0.1);
  EXPECT_NEAR(c2.rho(0), 5.10, 0.1 * 5.10);
  EXPECT_NEAR(c2.k, 1.0, 0.1);

  // Trial 3 validates: the tuned cascade follows k2*T2d better than the initial gains did.
  const Trial t3 = run_trial(plant, c1.rho(0), c2.rho(0), r);
  const auto td2 = c2.k * models.t2d_shape;
  const double j_initial = j_mr(td2, r, t1.angle_loop.y);
  const double j_tuned = j_mr(td2, r, t3.angle_loop.y);
  std::cout << "J_MR angle loop: initial " << j_initial << ", tuned " << j_tuned << "\n";
  EXPECT_LT(j_tuned, j_initial);
}

}  // namespace
}  // namespace sintonia::vrft
