#include "sintonia/plantsim/quad_roll_axis.h"

#include <algorithm>
#include <cmath>

#include "sintonia/plantsim/check.h"
#include "sintonia/plantsim/zoh.h"
#include "sintonia/signal/transfer_function.h"

namespace sintonia::plantsim {
namespace {

// A fixed odd constant keeps the turbulence stream independent of the sensor-noise stream while
// both derive from the one user seed.
constexpr std::uint64_t kTurbulenceStream = 0xA5A5'5A5A'0F0F'F0F0ULL;

}  // namespace

void QuadRollAxis::Params::validate() const {
  detail::require_positive("ts_s", ts_s);
  detail::require_positive("t_m_s", t_m_s);
  detail::require_positive("b_rad_s2", b_rad_s2);
  detail::require_non_negative("k_drag_per_m", k_drag_per_m);
  detail::require_positive("g_m_s2", g_m_s2);
  detail::require_less("u_min", u_min, "u_max", u_max);
  detail::require_non_negative("noise_rate_rad_s", noise_rate_rad_s);
  detail::require_non_negative("noise_angle_rad", noise_angle_rad);
  detail::require_non_negative("noise_velocity_m_s", noise_velocity_m_s);
  detail::require_finite("wind_const_m_s", wind_const_m_s);
  // the gust validates its own three fields
  (void)OneMinusCosineGust(gust_amplitude_m_s, gust_start_s, gust_duration_s);
  detail::require_non_negative("turbulence_std_m_s", turbulence_std_m_s);
  detail::require_positive("turbulence_tau_s", turbulence_tau_s);
  detail::require_non_negative("filter_cutoff_hz", filter_cutoff_hz);
  if (filter_cutoff_hz > 0.0 && !(filter_cutoff_hz < 0.5 / ts_s)) {
    detail::require_in_range("filter_cutoff_hz", filter_cutoff_hz, 0.0,
                             std::nextafter(0.5 / ts_s, 0.0));
  }
  detail::require_finite("rate0_rad_s", rate0_rad_s);
  detail::require_finite("angle0_rad", angle0_rad);
  detail::require_finite("velocity0_m_s", velocity0_m_s);
}

QuadRollAxis::QuadRollAxis() : QuadRollAxis(Params{}) {}

QuadRollAxis::QuadRollAxis(const Params& p) : p_(p) {
  p_.validate();
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a(0, 0) = -1.0 / p_.t_m_s;
  a(1, 0) = p_.b_rad_s2;
  a(2, 1) = 1.0;
  a(3, 2) = p_.g_m_s2;
  a(3, 3) = -p_.k_drag_per_m;
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(0, 0) = 1.0 / p_.t_m_s;
  b(3, 1) = p_.k_drag_per_m;
  const auto m = zoh_discretize<4, 2>(a, b, p_.ts_s);
  ad_ = m.ad;
  bd_ = m.bd;
  gust_ = OneMinusCosineGust(p_.gust_amplitude_m_s, p_.gust_start_s, p_.gust_duration_s);
  turbulence_a_ = std::exp(-p_.ts_s / p_.turbulence_tau_s);
  turbulence_b_ = p_.turbulence_std_m_s * std::sqrt(1.0 - turbulence_a_ * turbulence_a_);
  if (p_.filter_cutoff_hz > 0.0) {
    const signal::TransferFunction tf =
        signal::butterworth2_lowpass(p_.filter_cutoff_hz, 1.0 / p_.ts_s);
    filters_.assign(3, signal::Filter(tf));
  }
  reset();
}

const std::vector<std::string>& QuadRollAxis::input_names() const {
  static const std::vector<std::string> kNames{"u"};
  return kNames;
}

const std::vector<std::string>& QuadRollAxis::output_names() const {
  static const std::vector<std::string> kNames{"rate_rad_s", "angle_rad", "velocity_m_s"};
  return kNames;
}

void QuadRollAxis::reset() {
  x_ << 0.0, p_.rate0_rad_s, p_.angle0_rad, p_.velocity0_m_s;
  k_ = 0;
  clipped_ = 0;
  sensor_noise_.reseed(p_.noise_seed);
  turbulence_noise_.reseed(p_.noise_seed ^ kTurbulenceStream);
  // start the turbulence in its stationary distribution, so its statistics do not drift
  turbulence_m_s_ =
      p_.turbulence_std_m_s > 0.0 ? p_.turbulence_std_m_s * turbulence_noise_.next() : 0.0;
  if (!filters_.empty()) {
    for (int i = 0; i < 3; ++i) filters_[static_cast<std::size_t>(i)].set_steady_state(x_(i + 1));
  }
  measure();
}

double QuadRollAxis::wind_m_s() const {
  return p_.wind_const_m_s + gust_.at_time(static_cast<double>(k_) * p_.ts_s) + turbulence_m_s_;
}

void QuadRollAxis::outputs(std::span<double> y) const {
  detail::check_size("QuadRollAxis::outputs y", y.size(), 3);
  std::copy(std::begin(y_), std::end(y_), y.begin());
}

void QuadRollAxis::advance(std::span<const double> u) {
  detail::check_size("QuadRollAxis::advance u", u.size(), 1);
  const double u_sat = std::clamp(u[0], p_.u_min, p_.u_max);
  if (u_sat != u[0]) ++clipped_;
  const Eigen::Vector2d in(u_sat, wind_m_s());
  x_ = ad_ * x_ + bd_ * in;
  ++k_;
  if (p_.turbulence_std_m_s > 0.0) {
    turbulence_m_s_ = turbulence_a_ * turbulence_m_s_ + turbulence_b_ * turbulence_noise_.next();
  }
  measure();
}

void QuadRollAxis::measure() {
  // draw all three every sample, so that enabling one channel's noise does not shift the others
  const double n0 = sensor_noise_.next();
  const double n1 = sensor_noise_.next();
  const double n2 = sensor_noise_.next();
  y_[0] = x_(1) + p_.noise_rate_rad_s * n0;
  y_[1] = x_(2) + p_.noise_angle_rad * n1;
  y_[2] = x_(3) + p_.noise_velocity_m_s * n2;
  for (std::size_t i = 0; i < filters_.size(); ++i) y_[i] = filters_[i].step(y_[i]);
}

}  // namespace sintonia::plantsim
