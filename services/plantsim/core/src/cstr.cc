#include "sintonia/plantsim/cstr.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sintonia/plantsim/check.h"
#include "sintonia/plantsim/rk4.h"

namespace sintonia::plantsim {

void Cstr::Params::validate() const {
  detail::require_positive("ts_s", ts_s);
  detail::require_in_range("substeps", substeps, 1, 100000);
  detail::require_finite("x1_0", x1_0);
  detail::require_finite("x2_0", x2_0);
  detail::require_non_negative("noise_y", noise_y);
  detail::require_non_negative("u_min", u_min);
  detail::require_less("u_min", u_min, "u_max", u_max);
}

Cstr::Cstr() : Cstr(Params{}) {}

Cstr::Cstr(const Params& p) : p_(p) {
  p_.validate();
  reset();
}

Eigen::Vector2d Cstr::equilibrium(double u) {
  detail::require_positive("u", u);
  // positive root of 2x₁² + u·x₁ − u = 0
  const double x1 = (-u + std::sqrt(u * u + 8.0 * u)) / 4.0;
  return Eigen::Vector2d(x1, x1 * x1 / u);
}

double Cstr::equilibrium_input(double y) {
  // At equilibrium 2x₁² = (1 − x₁)u and x₁² = u·y, so 2y = 1 − x₁.
  if (!(y > 0.0 && y < 0.5)) throw std::invalid_argument("y must be in (0, 0.5) (got " + std::to_string(y) + ")");
  const double x1 = 1.0 - 2.0 * y;
  return x1 * x1 / y;
}

const std::vector<std::string>& Cstr::input_names() const {
  static const std::vector<std::string> kNames{"u"};
  return kNames;
}

const std::vector<std::string>& Cstr::output_names() const {
  static const std::vector<std::string> kNames{"y"};
  return kNames;
}

void Cstr::reset() {
  x_ << p_.x1_0, p_.x2_0;
  k_ = 0;
  clipped_ = 0;
  noise_.reseed(p_.noise_seed);
  y_out_ = x_(1) + p_.noise_y * noise_.next();
}

void Cstr::outputs(std::span<double> y) const {
  detail::check_size("Cstr::outputs y", y.size(), 1);
  y[0] = y_out_;
}

void Cstr::advance(std::span<const double> u) {
  detail::check_size("Cstr::advance u", u.size(), 1);
  const double us = std::clamp(u[0], p_.u_min, p_.u_max);
  if (us != u[0]) ++clipped_;
  auto f = [us](double, const Eigen::Vector2d& x) {
    return Eigen::Vector2d(-2.0 * x(0) * x(0) + (1.0 - x(0)) * us, x(0) * x(0) - x(1) * us);
  };
  const double h = p_.ts_s / static_cast<double>(p_.substeps);
  x_ = rk4_integrate<2>(f, static_cast<double>(k_) * p_.ts_s, x_, h, p_.substeps);
  ++k_;
  y_out_ = x_(1) + p_.noise_y * noise_.next();
}

}  // namespace sintonia::plantsim
