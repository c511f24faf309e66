#include "sintonia/plantsim/lpv_plant.h"

#include <cmath>

#include "sintonia/plantsim/check.h"
#include "sintonia/plantsim/rk4.h"

namespace sintonia::plantsim {

void LpvPlant::Params::validate() const {
  detail::require_positive("ts_s", ts_s);
  detail::require_in_range("substeps", substeps, 1, 100000);
  detail::require_finite("p0", p0);
  detail::require_finite("y0", y0);
  detail::require_finite("ydot0", ydot0);
  detail::require_non_negative("noise_y", noise_y);
  if (p_profile && p_profile->ts_s() != ts_s) {
    detail::require_in_range("p_profile.ts_s", p_profile->ts_s(), ts_s, ts_s);
  }
}

LpvPlant::LpvPlant() : LpvPlant(Params{}) {}

LpvPlant::LpvPlant(const Params& p) : p_(p) {
  p_.validate();
  reset();
}

const std::vector<std::string>& LpvPlant::input_names() const {
  static const std::vector<std::string> kNames{"u", "p"};
  return kNames;
}

const std::vector<std::string>& LpvPlant::output_names() const {
  static const std::vector<std::string> kNames{"y", "p"};
  return kNames;
}

void LpvPlant::reset() {
  x_ << p_.y0, p_.ydot0;
  k_ = 0;
  p_out_ = p_.p_profile ? p_.p_profile->at_sample(0) : p_.p0;
  noise_.reseed(p_.noise_seed);
  y_out_ = x_(0) + p_.noise_y * noise_.next();
}

void LpvPlant::outputs(std::span<double> y) const {
  detail::check_size("LpvPlant::outputs y", y.size(), 2);
  y[0] = y_out_;
  y[1] = p_out_;
}

void LpvPlant::advance(std::span<const double> u) {
  detail::check_size("LpvPlant::advance u", u.size(), 2);
  const double u_held = u[0];
  const double h = p_.ts_s / static_cast<double>(p_.substeps);
  const double t0 = static_cast<double>(k_) * p_.ts_s;
  if (p_.p_profile) {
    const SinusoidProfile& prof = *p_.p_profile;
    auto f = [&](double t, const Eigen::Vector2d& x) {
      return Eigen::Vector2d(x(1), u_held - prof.at_time(t) * x(1) - x(0));
    };
    x_ = rk4_integrate<2>(f, t0, x_, h, p_.substeps);
    ++k_;
    p_out_ = prof.at_sample(k_);
  } else {
    const double p_held = u[1];
    auto f = [&](double, const Eigen::Vector2d& x) {
      return Eigen::Vector2d(x(1), u_held - p_held * x(1) - x(0));
    };
    x_ = rk4_integrate<2>(f, t0, x_, h, p_.substeps);
    ++k_;
    p_out_ = p_held;
  }
  y_out_ = x_(0) + p_.noise_y * noise_.next();
}

}  // namespace sintonia::plantsim
