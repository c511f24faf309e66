#include "sintonia/control/lpv_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sintonia::control {

ScheduleBasis ScheduleBasis::monomials(int degree) {
  if (degree < 0) throw std::invalid_argument("degree must be >= 0 (got " + std::to_string(degree) + ")");
  ScheduleBasis b;
  for (int k = 0; k <= degree; ++k) {
    b.functions.emplace_back([k](double p) { return std::pow(p, k); });
    b.names.push_back(k == 0 ? "1" : (k == 1 ? "p" : "p^" + std::to_string(k)));
  }
  return b;
}

LpvController::LpvController(std::vector<double> q, std::size_t n, ScheduleBasis basis, Eigen::MatrixXd theta,
                             ScheduleRange range)
    : q_(std::move(q)), n_(n), basis_(std::move(basis)), range_(range) {
  if (q_.empty() || q_[0] != 1.0) throw std::invalid_argument("q must start with q[0] = 1 (Q(z^-1) monic)");
  for (double c : q_)
    if (!std::isfinite(c)) throw std::invalid_argument("q coefficients must be finite");
  if (n_ < 1) throw std::invalid_argument("n must be >= 1 (got 0)");
  if (basis_.functions.empty()) throw std::invalid_argument("basis must have at least one function");
  if (basis_.names.size() != basis_.functions.size()) basis_.names.resize(basis_.functions.size(), "f");
  if (!(range_.min <= range_.max)) throw std::invalid_argument("range must have min <= max");
  const auto m = static_cast<Eigen::Index>(basis_.size());
  if (theta.size() == 0) theta = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_), m);
  if (theta.rows() != static_cast<Eigen::Index>(n_) || theta.cols() != m || !theta.allFinite())
    throw std::invalid_argument("theta must be a finite " + std::to_string(n_) + " x " + std::to_string(m) +
                                " matrix (got " + std::to_string(theta.rows()) + " x " + std::to_string(theta.cols()) +
                                ")");
  gains_.resize(n_ * basis_.size());
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t j = 0; j < basis_.size(); ++j)
      gains_[i * basis_.size() + j] = theta(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  hist_.assign(gains_.size(), 0.0);
  u_hist_.assign(q_.size() - 1, 0.0);
}

LpvController LpvController::pid(ScheduleBasis basis, Eigen::MatrixXd theta, ScheduleRange range) {
  return LpvController({1.0, -1.0}, 3, std::move(basis), std::move(theta), range);
}

bool LpvController::set_gains(std::span<const double> gains, bool bumpless) noexcept {
  if (gains.size() != gains_.size()) return false;
  for (double g : gains)
    if (!std::isfinite(g)) return false;
  std::copy(gains.begin(), gains.end(), gains_.begin());
  if (!bumpless) reset();
  return true;
}

double LpvController::step(double e, double p) noexcept {
  if (!range_.contains(p)) ++out_of_range_;
  const std::size_t m = basis_.size();
  // Shift the product history by one row (newest first).
  for (std::size_t k = hist_.size(); k-- > m;) hist_[k] = hist_[k - m];
  for (std::size_t j = 0; j < m; ++j) hist_[j] = basis_.functions[j](p) * e;
  double u = 0.0;
  for (std::size_t k = 0; k < hist_.size(); ++k) u += gains_[k] * hist_[k];
  for (std::size_t i = 0; i < u_hist_.size(); ++i) u -= q_[i + 1] * u_hist_[i];
  if (!u_hist_.empty()) {
    for (std::size_t i = u_hist_.size() - 1; i > 0; --i) u_hist_[i] = u_hist_[i - 1];
    u_hist_[0] = u;
  }
  return u;
}

void LpvController::reset() noexcept {
  std::fill(hist_.begin(), hist_.end(), 0.0);
  std::fill(u_hist_.begin(), u_hist_.end(), 0.0);
  out_of_range_ = 0;
}

std::vector<double> LpvController::coefficients_at(double p) const {
  if (!range_.contains(p))
    throw std::out_of_range("p = " + std::to_string(p) + " is outside the schedule range [" +
                            std::to_string(range_.min) + ", " + std::to_string(range_.max) + "] of the design data");
  const std::size_t m = basis_.size();
  std::vector<double> b(n_, 0.0);
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t j = 0; j < m; ++j) b[i] += gains_[i * m + j] * basis_.functions[j](p);
  return b;
}

Eigen::MatrixXd LpvController::theta() const {
  const std::size_t m = basis_.size();
  Eigen::MatrixXd t(static_cast<Eigen::Index>(n_), static_cast<Eigen::Index>(m));
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t j = 0; j < m; ++j) t(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = gains_[i * m + j];
  return t;
}

}  // namespace sintonia::control
