// Exact zero-order-hold discretisation of a linear time-invariant system.
#pragma once

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

namespace sintonia::plantsim {

// x((k+1)T) = ad·x(kT) + bd·u(kT) for ẋ = a·x + b·u with u held constant over [kT, (k+1)T):
//   ad = e^{aT},  bd = ∫₀ᵀ e^{aσ} dσ · b.
// Both come from one matrix exponential of the augmented matrix [[a, b], [0, 0]]·T (Van Loan), so
// a singular a (integrators) needs no special case. Precondition: ts_s > 0 and finite (checked by
// the callers' Params::validate()). Not for real-time paths: call it at configuration.
template <int N, int M>
struct ZohModel {
  Eigen::Matrix<double, N, N> ad;
  Eigen::Matrix<double, N, M> bd;
};

template <int N, int M>
ZohModel<N, M> zoh_discretize(const Eigen::Matrix<double, N, N>& a,
                              const Eigen::Matrix<double, N, M>& b, double ts_s) {
  Eigen::Matrix<double, N + M, N + M> aug = Eigen::Matrix<double, N + M, N + M>::Zero();
  aug.template topLeftCorner<N, N>() = a * ts_s;
  aug.template topRightCorner<N, M>() = b * ts_s;
  const Eigen::Matrix<double, N + M, N + M> e = aug.exp();
  return ZohModel<N, M>{e.template topLeftCorner<N, N>(), e.template topRightCorner<N, M>()};
}

}  // namespace sintonia::plantsim
