#include "sintonia/plantsim/ups_inverter.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sintonia/plantsim/check.h"
#include "sintonia/plantsim/zoh.h"

namespace sintonia::plantsim {

void UpsInverter::Params::validate() const {
  detail::require_positive("l_f_h", l_f_h);
  detail::require_positive("c_f_f", c_f_f);
  detail::require_non_negative("r_l_ohm", r_l_ohm);
  detail::require_positive("vcc_v", vcc_v);
  detail::require_positive("fs_hz", fs_hz);
  detail::require_non_negative("noise_v_out_v", noise_v_out_v);
  detail::require_non_negative("noise_i_l_a", noise_i_l_a);
  detail::require_finite("v0_v", v0_v);
  detail::require_finite("i0_a", i0_a);
}

std::pair<Eigen::Matrix2d, Eigen::Matrix2d> UpsInverter::discretize(const Params& p, double y_s) {
  Eigen::Matrix2d a;
  a << -p.r_l_ohm / p.l_f_h, -1.0 / p.l_f_h,  //
      1.0 / p.c_f_f, -y_s / p.c_f_f;
  Eigen::Matrix2d b;
  b << 1.0 / p.l_f_h, 0.0,  //
      0.0, -1.0 / p.c_f_f;
  const auto m = zoh_discretize<2, 2>(a, b, 1.0 / p.fs_hz);
  return {m.ad, m.bd};
}

UpsInverter::UpsInverter() : UpsInverter(Params{}) {}

UpsInverter::UpsInverter(const Params& p) : p_(p) {
  p_.validate();
  for (double y_s : p_.load.distinct_admittances()) {
    auto [ad, bd] = discretize(p_, y_s);
    models_.push_back(Model{y_s, ad, bd});
  }
  reset();
}

const std::vector<std::string>& UpsInverter::input_names() const {
  static const std::vector<std::string> kNames{"u_v", "i_dist_a"};
  return kNames;
}

const std::vector<std::string>& UpsInverter::output_names() const {
  static const std::vector<std::string> kNames{"v_out_v", "i_l_a"};
  return kNames;
}

double UpsInverter::resonance_hz() const {
  return 1.0 / (2.0 * std::numbers::pi * std::sqrt(p_.l_f_h * p_.c_f_f));
}

void UpsInverter::reset() {
  x_ << p_.i0_a, p_.v0_v;
  k_ = 0;
  clipped_ = 0;
  last_bridge_v_ = 0.0;
  noise_.reseed(p_.noise_seed);
  measure();
}

void UpsInverter::outputs(std::span<double> y) const {
  detail::check_size("UpsInverter::outputs y", y.size(), 2);
  y[0] = y_[0];
  y[1] = y_[1];
}

void UpsInverter::advance(std::span<const double> u) {
  detail::check_size("UpsInverter::advance u", u.size(), 2);
  const double half_bus = 0.5 * p_.vcc_v;
  const double u_sat = std::clamp(u[0], -half_bus, half_bus);
  if (u_sat != u[0]) ++clipped_;
  last_bridge_v_ = u_sat;
  const double y_s = p_.load.admittance_at(k_);
  // a handful of distinct loads: a linear search beats any map and never allocates
  const Model* m = &models_.front();
  for (const auto& candidate : models_) {
    if (candidate.admittance_s == y_s) {
      m = &candidate;
      break;
    }
  }
  const Eigen::Vector2d in(u_sat, u[1]);
  x_ = m->ad * x_ + m->bd * in;
  ++k_;
  measure();
}

void UpsInverter::measure() {
  const double n0 = noise_.next();
  const double n1 = noise_.next();
  y_[0] = x_(1) + p_.noise_v_out_v * n0;
  y_[1] = x_(0) + p_.noise_i_l_a * n1;
}

}  // namespace sintonia::plantsim
