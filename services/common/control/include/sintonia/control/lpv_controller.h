#pragma once
// LPV controller in the error-multiplying ("velocity") form of the LPV thesis (eq. 27-28):
//
//   Q(z^-1) u(t) = sum_{i=0}^{n-1} b_i(p(t-i)) e(t-i),     b_i(p) = sum_j Theta_ij f_j(p),
//
// Q(z^-1) = 1 + q_1 z^-1 + ... (given in ascending powers of z^-1, q_0 = 1). Q = 1 - z^-1 and n = 3
// give the LPV PID. The gains multiply the error, not the state, so a frozen p gives exactly the LTI
// controller with the frozen gains (the thesis's §3.1) and gain changes are bumpless.
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/control/controller.h"

namespace sintonia::control {

/// Basis functions f_j of the scheduling variable, with names for reports.
struct ScheduleBasis {
  std::vector<std::function<double(double)>> functions;
  std::vector<std::string> names;
  /// {1, p, p^2, ..., p^degree}. Throws std::invalid_argument naming "degree" if degree < 0.
  static ScheduleBasis monomials(int degree);
  std::size_t size() const { return functions.size(); }
};

/// Range of the scheduling variable covered by the design data.
struct ScheduleRange {
  double min = -1e300;
  double max = 1e300;
  bool contains(double p) const { return p >= min && p <= max; }
};

class LpvController : public Controller {
 public:
  /// q: Q(z^-1) ascending, q[0] must be 1; n >= 1 delayed coefficients; theta is n x m (m = basis size)
  /// row-major in gains(): gains()[i*m + j] = Theta_ij.
  /// Throws std::invalid_argument naming "q", "n", "basis", "theta" or "range".
  LpvController(std::vector<double> q, std::size_t n, ScheduleBasis basis, Eigen::MatrixXd theta,
                ScheduleRange range = {});
  /// Q = 1 - z^-1, n = 3.
  static LpvController pid(ScheduleBasis basis, Eigen::MatrixXd theta, ScheduleRange range = {});

  std::string kind() const override { return "lpv"; }
  std::size_t num_params() const override { return gains_.size(); }
  std::span<const double> gains() const override { return gains_; }
  bool set_gains(std::span<const double> gains, bool bumpless) noexcept override;
  /// One step with the error e(t) and the scheduling value p(t). A p outside range() is used as is
  /// (the basis is evaluated, which extrapolates) and counted in out_of_range_count(): step() cannot throw.
  double step(double e, double p) noexcept override;
  void reset() noexcept override;

  /// b_i(p) for i = 0..n-1. Throws std::out_of_range naming "p" and the range if p is outside range().
  std::vector<double> coefficients_at(double p) const;
  Eigen::MatrixXd theta() const;
  const std::vector<double>& q() const { return q_; }
  std::size_t n() const { return n_; }
  const ScheduleBasis& basis() const { return basis_; }
  const ScheduleRange& range() const { return range_; }
  std::size_t out_of_range_count() const { return out_of_range_; }

 private:
  std::vector<double> q_;
  std::size_t n_;
  ScheduleBasis basis_;
  ScheduleRange range_;
  std::vector<double> gains_;   // Theta row-major
  std::vector<double> hist_;    // f_j(p(t-i)) e(t-i), n x m row-major, newest first
  std::vector<double> u_hist_;  // u(t-1), ...
  std::size_t out_of_range_ = 0;
};

}  // namespace sintonia::control
