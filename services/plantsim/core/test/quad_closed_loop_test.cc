// Closed-loop checks of the quadcopter model against the thesis's tuned cascade: the model is a
// fair stand-in for the vehicle only if the thesis's gains behave on it as the thesis reports.
#include <cmath>

#include <gtest/gtest.h>

#include "sintonia/plantsim/quad_roll_axis.h"

namespace sintonia::plantsim {
namespace {

constexpr double kC1 = 0.08970;  // rate P gain (thesis eq. 22)
constexpr double kC2 = 5.1049;   // angle P gain (eq. 23)

// y = k(1 − a)²/(z − a)² r, the thesis's rate/angle reference models (eqs. 20–21)
struct SecondOrderModel {
  double k, a;
  double y1 = 0, y2 = 0, r1 = 0, r2 = 0;
  double step(double r) {
    const double y = 2 * a * y1 - a * a * y2 + k * (1 - a) * (1 - a) * r2;
    y2 = y1;
    y1 = y;
    r2 = r1;
    r1 = r;
    return y;
  }
};

// J_MR of the rate loop with a P gain c1 on 10 pulses of 100 samples (0.41 s).
double rate_loop_jmr(double c1) {
  QuadRollAxis q;
  SecondOrderModel td{1.02692, 0.8699};
  double j = 0;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const double r = ((k / 100) % 2 == 0) ? 1.0 : 0.0;
    double y[3];
    q.outputs(y);
    const double e = y[0] - td.step(r);
    j += e * e;
    const double u[1] = {c1 * (r - y[0])};
    q.advance(u);
  }
  return j / n;
}

double angle_loop_jmr(double c2) {
  QuadRollAxis q;
  SecondOrderModel td{1.01560, 0.9566};
  double j = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const double r = ((k / 300) % 2 == 0) ? 0.2 : 0.0;
    double y[3];
    q.outputs(y);
    const double e = y[1] - td.step(r);
    j += e * e;
    const double u[1] = {kC1 * (c2 * (r - y[1]) - y[0])};
    q.advance(u);
  }
  return j / n;
}

TEST(QuadClosedLoop, ThesisRateGainIsNearTheModelMatchingOptimum) {
  double best_c = 0, best_j = 1e9;
  for (int i = 0; i <= 120; ++i) {
    const double c = 0.06 + 0.0005 * i;
    const double j = rate_loop_jmr(c);
    if (j < best_j) {
      best_j = j;
      best_c = c;
    }
  }
  // measured: optimum 0.0919 (J 4.62e-4); J(0.0897) = 4.94e-4
  EXPECT_NEAR(best_c, kC1, 0.05 * kC1);
  EXPECT_LT(rate_loop_jmr(kC1), 1.1 * best_j);
}

TEST(QuadClosedLoop, ThesisAngleGainTracksTheAngleReferenceModel) {
  // measured: J(5.1049) = 1.86e-5 for 0.2 rad pulses (model optimum 5.349, J 1.35e-5);
  // J(4.0) = 2.24e-4 and J(6.0) = 4.31e-5
  const double j = angle_loop_jmr(kC2);
  EXPECT_LT(j, 2.5e-5);
  EXPECT_LT(j, angle_loop_jmr(4.0));
  EXPECT_LT(j, angle_loop_jmr(6.0));
}

// The velocity loop closed around the rate and angle loops, PI C3 = kp + ki·z/(z − 1).
struct VelocityRun {
  double jmr;
  double worst_end_error;  // |e| at the end of each 1500-sample pulse
};

VelocityRun velocity_loop(double kp, double ki) {
  QuadRollAxis q;
  const double zp = std::pow(0.9566, 0.2);     // z_p3 = a₂^(1/5)
  const double zz = zp + 0.39040 * (1 - zp);   // z_z3 for 5 % overshoot (Annex A)
  const double g = (1 - zp) * (1 - zp) / (1 - zz);
  double y1 = 0, y2 = 0, r1 = 0, r2 = 0, integral = 0, j = 0, worst = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double r = ((k / 1500) % 2 == 0) ? 1.0 : 0.0;
    double y[3];
    q.outputs(y);
    const double yd = 2 * zp * y1 - zp * zp * y2 + g * (r1 - zz * r2);
    y2 = y1;
    y1 = yd;
    r2 = r1;
    r1 = r;
    j += (y[2] - yd) * (y[2] - yd);
    const double e = r - y[2];
    integral += e;
    const double angle_ref = kp * e + ki * integral;
    const double u[1] = {kC1 * (kC2 * (angle_ref - y[1]) - y[0])};
    q.advance(u);
    if (k % 1500 == 1499) worst = std::max(worst, std::abs(e));
  }
  return {j / n, worst};
}

TEST(QuadClosedLoop, ThesisVelocityPiRemovesTheOffsetAndBeatsTheInitialP) {
  const VelocityRun pi = velocity_loop(0.2361, 0.001273);  // eq. 27
  const VelocityRun p = velocity_loop(0.1809, 0.0);        // C3i, eq. 26
  // measured: PI J 2.03e-2, end error 1.0e-4; P J 2.49e-2, end error 0.121
  EXPECT_LT(pi.jmr, p.jmr);
  EXPECT_LT(pi.worst_end_error, 1e-3);
  EXPECT_GT(p.worst_end_error, 0.1);
}

}  // namespace
}  // namespace sintonia::plantsim
