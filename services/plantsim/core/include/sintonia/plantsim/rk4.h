// Fixed-step classical Runge–Kutta integration, used by the nonlinear / time-varying plants.
#pragma once

#include <Eigen/Dense>

namespace sintonia::plantsim {

// Integrates ẋ = f(t, x) from t0_s to t0_s + substeps·h_s with `substeps` classical RK4 steps of
// size h_s (global error O(h⁴)). f must be callable as f(double t_s, const Vector&) -> Vector.
// Fixed-size Eigen vectors: no allocation. Preconditions: substeps >= 1, h_s > 0.
template <int N, typename F>
Eigen::Matrix<double, N, 1> rk4_integrate(F&& f, double t0_s, Eigen::Matrix<double, N, 1> x,
                                          double h_s, int substeps) {
  using Vec = Eigen::Matrix<double, N, 1>;
  double t = t0_s;
  for (int i = 0; i < substeps; ++i) {
    const Vec k1 = f(t, x);
    const Vec k2 = f(t + 0.5 * h_s, Vec(x + 0.5 * h_s * k1));
    const Vec k3 = f(t + 0.5 * h_s, Vec(x + 0.5 * h_s * k2));
    const Vec k4 = f(t + h_s, Vec(x + h_s * k3));
    x += (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    // t from the index, not by accumulation, so that the last substep ends exactly at t0 + Ts
    t = t0_s + static_cast<double>(i + 1) * h_s;
  }
  return x;
}

}  // namespace sintonia::plantsim
