// The LPV thesis's closed-loop comparison (§4.1) rerun on LpvPlant: its three PID controllers,
// reference steps every 10 s, p sinusoidal between 0.4 and 1.6 with period 80 s. The plant is a
// faithful copy of the thesis's only if the three costs come back as printed.
#include <cmath>

#include <gtest/gtest.h>

#include "sintonia/plantsim/lpv_plant.h"

namespace sintonia::plantsim {
namespace {

// b_i(p) = theta[i][0] + theta[i][1]·p; u(t) = u(t−1) + Σ_i b_i(p(t−i)) e(t−i) (eq. 27–28)
using Theta = double[3][2];

// J = mean[(y − Td r)²], Td = 0.0615(z + 0.77)/(z − 0.67)², over n samples of a ±1 reference
// switching every 10 s. The controller schedules on the plant's measured "p" output.
double closed_loop_j(const Theta& th, bool profile_mode, int n) {
  LpvPlant::Params prm;
  if (profile_mode) prm.p_profile = SinusoidProfile::lpv_test(0.2);
  LpvPlant plant(prm);
  const SinusoidProfile p_of_k = SinusoidProfile::lpv_test(0.2);
  double yd1 = 0, yd2 = 0, r1 = 0, r2 = 0, u1 = 0, e1 = 0, e2 = 0, p1 = 1, p2 = 1, j = 0;
  for (int k = 0; k < n; ++k) {
    const double r = ((k / 50) % 2 == 0) ? 1.0 : -1.0;
    double y[2];
    plant.outputs(y);
    const double p = y[1];
    const double yd = 1.34 * yd1 - 0.4489 * yd2 + 0.0615 * (r1 + 0.77 * r2);
    yd2 = yd1;
    yd1 = yd;
    r2 = r1;
    r1 = r;
    j += (y[0] - yd) * (y[0] - yd);
    const double e = r - y[0];
    const double u = u1 + (th[0][0] + th[0][1] * p) * e + (th[1][0] + th[1][1] * p1) * e1 +
                     (th[2][0] + th[2][1] * p2) * e2;
    u1 = u;
    e2 = e1;
    e1 = e;
    p2 = p1;
    p1 = p;
    // input mode: the exogenous p(k) is held over the sample; profile mode ignores it
    const double in[2] = {u, p_of_k.at_sample(k)};
    plant.advance(in);
  }
  return j / n;
}

constexpr Theta kLpvVrft = {{4.391, -0.3075}, {-8.600, 1.487}, {4.384, -1.178}};
constexpr Theta kInterpolated = {{4.290, -0.1909}, {-8.404, 1.250}, {4.286, -1.057}};
constexpr Theta kLtiPid = {{4.134, 0.0}, {-7.475, 0.0}, {3.516, 0.0}};

TEST(LpvClosedLoop, ThesisControllersReproduceThePrintedCostsInProfileMode) {
  // 400 samples = 80 s, one period of p. Measured: 7.10e-4, 6.96e-4, 1.52e-2; the thesis prints
  // 7.12e-4, 6.98e-4, 1.52e-2 (three digits, so 1 % is the tolerance the print allows and more).
  EXPECT_NEAR(closed_loop_j(kLpvVrft, true, 400), 7.12e-4, 0.01 * 7.12e-4);
  EXPECT_NEAR(closed_loop_j(kInterpolated, true, 400), 6.98e-4, 0.01 * 6.98e-4);
  EXPECT_NEAR(closed_loop_j(kLtiPid, true, 400), 1.52e-2, 0.01 * 1.52e-2);
}

TEST(LpvClosedLoop, InputModeWithHeldPGivesTheSameRanking) {
  // p held per sample and the "p" output one sample late: measured 7.15e-4, 6.99e-4, 1.52e-2
  const double lpv = closed_loop_j(kLpvVrft, false, 400);
  const double interp = closed_loop_j(kInterpolated, false, 400);
  const double lti = closed_loop_j(kLtiPid, false, 400);
  EXPECT_NEAR(lpv, 7.12e-4, 0.02 * 7.12e-4);
  EXPECT_NEAR(interp, 6.98e-4, 0.02 * 6.98e-4);
  EXPECT_NEAR(lti, 1.52e-2, 0.02 * 1.52e-2);
  EXPECT_LT(interp, lpv);
  EXPECT_GT(lti, 20 * lpv);
}

}  // namespace
}  // namespace sintonia::plantsim
