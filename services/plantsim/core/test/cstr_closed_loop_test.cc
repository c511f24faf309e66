// The LPV thesis's CSTR comparison (§4.2) rerun on Cstr: its LPV, interpolated-LPV and LTI PID
// controllers on a reference from 0.1 to 0.4 and back in steps of 0.06. The thesis does not give
// the step length; with 6 s steps the costs come out at 1.48e-5 / 2.25e-5 / 2.88e-4 against the
// printed 1.17e-5 / 1.49e-5 / 1.56e-4 (step lengths of 3–10 s give 0.9–3.1e-5 for the LPV).
// What must hold whatever the step length: the ranking, and the LTI PID an order of magnitude
// behind.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/plantsim/cstr.h"

namespace sintonia::plantsim {
namespace {

// b_i(y) = Θ_i0 + Θ_i1·y + Θ_i2·y²; u(t) = u(t−1) + Σ_i b_i(y(t−i)) e(t−i)
using Theta = double[3][3];

constexpr Theta kLpvVrft = {{0.0516, -4.615, 11.87}, {-1.883, 5.186, -7.606}, {-9.141, 60.610, -92.05}};
constexpr Theta kInterpolated = {{-0.0065, -0.8249, 2.408}, {-0.5508, -3.144, 1.563}, {-10.25, 64.31, -92.08}};
constexpr Theta kLtiPid = {{0.2721, 0.0, 0.0}, {-1.8803, 0.0, 0.0}, {0.4939, 0.0, 0.0}};

// J = mean[(y − Td r)²] in deviations from the initial equilibrium y = r(0),
// Td = 0.0172(z + 0.88)/(z − 0.82)².
double closed_loop_j(const Theta& th, const std::vector<double>& r) {
  const double r0 = r[0];
  const double u0 = Cstr::equilibrium_input(r0);
  const Eigen::Vector2d x0 = Cstr::equilibrium(u0);
  Cstr::Params p;
  p.x1_0 = x0(0);
  p.x2_0 = x0(1);
  Cstr plant(p);
  double yd1 = 0, yd2 = 0, r1 = 0, r2 = 0, u1 = u0, e1 = 0, e2 = 0, y1 = r0, y2 = r0, j = 0;
  auto b = [&](int i, double y) { return th[i][0] + th[i][1] * y + th[i][2] * y * y; };
  for (double rk : r) {
    double y[1];
    plant.outputs(y);
    const double yd = 1.64 * yd1 - 0.6724 * yd2 + 0.0172 * (r1 + 0.88 * r2);
    yd2 = yd1;
    yd1 = yd;
    r2 = r1;
    r1 = rk - r0;
    j += (y[0] - r0 - yd) * (y[0] - r0 - yd);
    const double e = rk - y[0];
    const double u = u1 + b(0, y[0]) * e + b(1, y1) * e1 + b(2, y2) * e2;
    u1 = u;
    e2 = e1;
    e1 = e;
    y2 = y1;
    y1 = y[0];
    const double in[1] = {u};
    plant.advance(in);
  }
  return j / static_cast<double>(r.size());
}

TEST(CstrClosedLoop, ThesisControllersKeepTheirRanking) {
  std::vector<double> r;
  const double levels[] = {0.10, 0.16, 0.22, 0.28, 0.34, 0.40, 0.34, 0.28, 0.22, 0.16, 0.10};
  for (double v : levels) r.insert(r.end(), 60, v);  // 6 s per level
  const double lpv = closed_loop_j(kLpvVrft, r);
  const double interp = closed_loop_j(kInterpolated, r);
  const double lti = closed_loop_j(kLtiPid, r);
  EXPECT_LT(lpv, interp);
  EXPECT_LT(interp, lti);
  EXPECT_GT(lti / lpv, 10.0);   // thesis 13.3; measured 19.5
  EXPECT_GT(lpv, 0.5 * 1.17e-5);  // measured 1.48e-5: same order as the thesis's 1.17e-5
  EXPECT_LT(lpv, 2.0 * 1.17e-5);
}

}  // namespace
}  // namespace sintonia::plantsim
