#include "sintonia/control/controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace sintonia::control {
namespace {

std::string num_str(double v) { return std::to_string(v); }

bool all_finite(std::span<const double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

}  // namespace

LinearController::LinearController(std::vector<Poly> numerator_basis, Poly den, std::vector<double> gains) {
  if (numerator_basis.empty()) throw std::invalid_argument("numerator_basis must not be empty");
  den = signal::poly_trim(den);
  if (!all_finite(den) || signal::poly_is_zero(den))
    throw std::invalid_argument("den must be a nonzero polynomial with finite coefficients");
  const double d0 = den[0];
  for (double& c : den) c /= d0;
  const std::size_t len = den.size();
  for (std::size_t i = 0; i < numerator_basis.size(); ++i) {
    Poly n = signal::poly_trim(numerator_basis[i]);
    if (!all_finite(n)) throw std::invalid_argument("numerator_basis[" + std::to_string(i) + "] must be finite");
    if (n.size() > len)
      throw std::invalid_argument("numerator_basis[" + std::to_string(i) + "] has degree " +
                                  std::to_string(n.size() - 1) + " > deg den = " + std::to_string(len - 1) +
                                  " (improper controller)");
    Poly padded(len - n.size(), 0.0);
    for (double c : n) padded.push_back(c / d0);
    basis_.push_back(std::move(padded));
  }
  den_ = std::move(den);
  if (gains.empty()) gains.assign(basis_.size(), 0.0);
  if (gains.size() != basis_.size() || !all_finite(gains))
    throw std::invalid_argument("gains must have " + std::to_string(basis_.size()) + " finite values (got " +
                                std::to_string(gains.size()) + ")");
  gains_ = std::move(gains);
  num_.assign(len, 0.0);
  e_hist_.assign(len, 0.0);
  u_hist_.assign(len - 1, 0.0);
  rebuild_numerator();
}

void LinearController::rebuild_numerator() noexcept {
  std::fill(num_.begin(), num_.end(), 0.0);
  for (std::size_t i = 0; i < basis_.size(); ++i)
    for (std::size_t j = 0; j < num_.size(); ++j) num_[j] += gains_[i] * basis_[i][j];
}

bool LinearController::set_gains(std::span<const double> gains, bool bumpless) noexcept {
  if (gains.size() != gains_.size() || !all_finite(gains)) return false;
  std::copy(gains.begin(), gains.end(), gains_.begin());
  rebuild_numerator();
  if (!bumpless) reset();
  return true;
}

double LinearController::step(double e, double p) noexcept {
  (void)p;
  // Direct form I; with len-1 = order n: u(k) = sum b_i e(k-i) - sum_{i>=1} a_i u(k-i).
  for (std::size_t i = e_hist_.size() - 1; i > 0; --i) e_hist_[i] = e_hist_[i - 1];
  e_hist_[0] = e;
  double u = 0.0;
  for (std::size_t i = 0; i < num_.size(); ++i) u += num_[i] * e_hist_[i];
  for (std::size_t i = 0; i < u_hist_.size(); ++i) u -= den_[i + 1] * u_hist_[i];
  if (!u_hist_.empty()) {
    for (std::size_t i = u_hist_.size() - 1; i > 0; --i) u_hist_[i] = u_hist_[i - 1];
    u_hist_[0] = u;
  }
  return u;
}

void LinearController::reset() noexcept {
  std::fill(e_hist_.begin(), e_hist_.end(), 0.0);
  std::fill(u_hist_.begin(), u_hist_.end(), 0.0);
}

void LinearController::initialize_output(double u0) noexcept {
  std::fill(e_hist_.begin(), e_hist_.end(), 0.0);
  std::fill(u_hist_.begin(), u_hist_.end(), u0);
}

std::vector<TransferFunction> LinearController::basis() const {
  std::vector<TransferFunction> b;
  for (const auto& n : basis_) b.emplace_back(n, den_);
  return b;
}

TransferFunction LinearController::transfer_function() const {
  Poly n(den_.size(), 0.0);
  for (std::size_t i = 0; i < basis_.size(); ++i)
    for (std::size_t j = 0; j < n.size(); ++j) n[j] += gains_[i] * basis_[i][j];
  return TransferFunction(n, den_);
}

PController::PController(double kp) : LinearController({Poly{1.0}}, Poly{1.0}, {kp}) {}

PiController::PiController(double rho, double varrho)
    : LinearController({Poly{1.0, -1.0}, Poly{1.0, 0.0}}, Poly{1.0, -1.0}, {rho, varrho}) {}

PidController::PidController(double kp, double ki, double kd)
    : LinearController({Poly{1.0, -1.0, 0.0}, Poly{1.0, 0.0, 0.0}, Poly{1.0, -2.0, 1.0}}, Poly{1.0, -1.0, 0.0},
                       {kp, ki, kd}) {}

Poly ResonantController::denominator(int num_poles, double f0_hz, double fs_hz) {
  if (num_poles < 2 || num_poles > 4)
    throw std::invalid_argument("num_poles must be 2, 3 or 4 (got " + std::to_string(num_poles) + ")");
  if (!(fs_hz > 0.0) || !std::isfinite(fs_hz)) throw std::invalid_argument("fs_hz must be > 0 (got " + num_str(fs_hz) + ")");
  if (!(f0_hz > 0.0) || !(f0_hz < fs_hz / 2.0))
    throw std::invalid_argument("f0_hz must be in (0, fs_hz/2) (got " + num_str(f0_hz) + ")");
  const double omega = 2.0 * std::numbers::pi * f0_hz / fs_hz;
  Poly d{1.0, -2.0 * std::cos(omega), 1.0};
  for (int i = 2; i < num_poles; ++i) d.push_back(0.0);
  return d;
}

namespace {
std::vector<Poly> monomial_basis(int n) {
  std::vector<Poly> b;
  for (int k = n; k >= 0; --k) {
    Poly p(static_cast<std::size_t>(k) + 1, 0.0);
    p[0] = 1.0;
    b.push_back(p);
  }
  return b;
}
std::vector<double> resonant_gains(int num_poles, std::vector<double> g) {
  if (g.empty()) g.assign(static_cast<std::size_t>(std::max(num_poles, 0)) + 1, 0.0);
  if (g.size() != static_cast<std::size_t>(num_poles) + 1)
    throw std::invalid_argument("gains must have num_poles + 1 = " + std::to_string(num_poles + 1) + " values (got " +
                                std::to_string(g.size()) + ")");
  return g;
}
}  // namespace

ResonantController::ResonantController(int num_poles, double f0_hz, double fs_hz, std::vector<double> gains)
    : LinearController(monomial_basis(num_poles), denominator(num_poles, f0_hz, fs_hz),
                       resonant_gains(num_poles, std::move(gains))) {}

FeedbackGain::FeedbackGain(double k) : k_(k) {
  if (!std::isfinite(k)) throw std::invalid_argument("k must be finite (got " + num_str(k) + ")");
}

bool FeedbackGain::set_gains(std::span<const double> gains, bool bumpless) noexcept {
  (void)bumpless;
  if (gains.size() != 1 || !std::isfinite(gains[0])) return false;
  k_ = gains[0];
  return true;
}

}  // namespace sintonia::control
