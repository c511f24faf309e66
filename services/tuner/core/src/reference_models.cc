#include "sintonia/vrft/reference_models.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sintonia::vrft {
using signal::Poly;
namespace {
std::string s(double v) { return std::to_string(v); }
void require_open_unit(const char* f, double v) {
  if (!(v > 0.0 && v < 1.0)) throw std::invalid_argument(std::string(f) + " must be in (0, 1) (got " + s(v) + ")");
}
void require_positive(const char* f, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(std::string(f) + " must be > 0 (got " + s(v) + ")");
}
}  // namespace

double annex_a_overshoot_percent(double k, double p) {
  require_open_unit("p", p);
  require_open_unit("k", k);
  const double lp = std::log(p);
  const double n = -(lp * (k - p) + k * (1.0 - p)) / (k * (1.0 - p) * lp);
  if (!(n > 0.0)) return 0.0;
  const double pn = std::pow(p, n);
  return 100.0 * ((k - p) / (1.0 - k) * pn + k * (1.0 - p) / (1.0 - k) * n * pn);
}

double annex_a_k_for_overshoot(double p, double overshoot_percent) {
  require_open_unit("p", p);
  if (!(overshoot_percent > 0.0 && overshoot_percent < 100.0))
    throw std::invalid_argument("overshoot_percent must be in (0, 100) (got " + s(overshoot_percent) + ")");
  // The overshoot bound grows monotonically with k (the zero moves towards z = 1).
  double lo = 1e-12, hi = 1.0 - 1e-12;
  if (annex_a_overshoot_percent(hi, p) < overshoot_percent)
    throw std::invalid_argument("overshoot_percent " + s(overshoot_percent) + " is not reachable for p = " + s(p));
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (annex_a_overshoot_percent(mid, p) < overshoot_percent) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

QuadcopterModels quadcopter_reference_models(double t_m_s, double ts_s, double overshoot_percent) {
  require_positive("t_m_s", t_m_s);
  require_positive("ts_s", ts_s);
  QuadcopterModels m{};
  m.p_m = std::exp(-ts_s / t_m_s);
  m.a1 = (1.0 + m.p_m) / 2.0;
  m.a2 = (5.0 + m.p_m) / 6.0;
  m.z_p3 = std::pow(m.a2, 0.2);
  m.k3 = annex_a_k_for_overshoot(m.z_p3, overshoot_percent);
  m.z_z3 = m.z_p3 + m.k3 * (1.0 - m.z_p3);
  m.t3_gain = (1.0 - m.z_p3) * (1.0 - m.z_p3) / (1.0 - m.z_z3);
  auto shape = [](double a) {
    return TransferFunction({(1.0 - a) * (1.0 - a)}, {1.0, -2.0 * a, a * a});
  };
  m.t1d_shape = shape(m.a1);
  m.t2d_shape = shape(m.a2);
  m.t3d = TransferFunction({m.t3_gain, -m.t3_gain * m.z_z3}, {1.0, -2.0 * m.z_p3, m.z_p3 * m.z_p3});
  return m;
}

UpsReferenceModel ups_reference_model(double p0, double f0_hz, double fs_hz) {
  require_open_unit("p0", p0);
  require_positive("fs_hz", fs_hz);
  if (!(f0_hz > 0.0 && f0_hz < fs_hz / 2.0))
    throw std::invalid_argument("f0_hz must be in (0, fs_hz/2) (got " + s(f0_hz) + ")");
  const double th = 2.0 * std::numbers::pi * f0_hz / fs_hz;
  // Eq. 29-35: each pole contributes theta_p of phase; the zero at the origin theta_z = Omega; the
  // double zero z0 supplies the rest so that the total phase is zero, and k makes the gain one.
  const double x = std::sqrt(p0 * p0 + 1.0 - 2.0 * p0 * std::cos(th));
  const double theta_p = std::numbers::pi - std::acos((1.0 - p0 * p0 - x * x) / (-2.0 * p0 * x));
  const double theta_z = th;
  const double theta_z0 = (4.0 * theta_p - theta_z) / 2.0;
  // Corrected eq. 33 (law of sines in the triangle 0, z0, e^{j Omega}).
  const double z0 = std::sin(theta_z0 - theta_z) / std::sin(std::numbers::pi - theta_z0);
  const double y = std::sqrt(z0 * z0 + 1.0 - 2.0 * z0 * std::cos(theta_z));
  const double k = std::pow(x, 4) / (y * y);
  Poly num = signal::poly_scale(signal::poly_mul(Poly{1.0, 0.0}, signal::poly_mul(Poly{1.0, -z0}, Poly{1.0, -z0})), k);
  Poly den = signal::poly_pow(Poly{1.0, -p0}, 4);
  return {z0, k, TransferFunction(num, den)};
}

TransferFunction ups_current_model(const TransferFunction& td, double c_f_f, double fs_hz, double y0_s) {
  require_positive("c_f_f", c_f_f);
  require_positive("fs_hz", fs_hz);
  if (!(y0_s >= 0.0) || !std::isfinite(y0_s)) throw std::invalid_argument("y0_s must be >= 0 (got " + s(y0_s) + ")");
  const double a = c_f_f * fs_hz;
  // a (z - 1)/z + Y0 = ((a + Y0) z - a)/z
  return TransferFunction({a + y0_s, -a}, {1.0, 0.0}) * td;
}

TransferFunction ups_current_model_as_printed(const TransferFunction& td, double c_f_f, double y0_s) {
  require_positive("c_f_f", c_f_f);
  if (!(y0_s >= 0.0) || !std::isfinite(y0_s)) throw std::invalid_argument("y0_s must be >= 0 (got " + s(y0_s) + ")");
  return TransferFunction({c_f_f + y0_s, -c_f_f}, {1.0, 0.0}) * td;
}

TransferFunction second_order_model(double settling_time_s, double overshoot, double ts_s,
                                    std::optional<double> zero_z, int delay_samples) {
  require_positive("settling_time_s", settling_time_s);
  require_positive("ts_s", ts_s);
  if (!(overshoot >= 0.0 && overshoot < 1.0))
    throw std::invalid_argument("overshoot must be in [0, 1) as a fraction (got " + s(overshoot) + ")");
  if (delay_samples < 0) throw std::invalid_argument("delay_samples must be >= 0 (got " + std::to_string(delay_samples) + ")");
  double zeta = 1.0;
  if (overshoot > 0.0) {
    const double l = std::log(overshoot);
    zeta = -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
  }
  const double wn = 4.0 / (zeta * settling_time_s);
  Poly den;
  if (zeta < 1.0) {
    const std::complex<double> sp(-zeta * wn, wn * std::sqrt(1.0 - zeta * zeta));
    const std::complex<double> zp = std::exp(sp * ts_s);
    den = {1.0, -2.0 * zp.real(), std::norm(zp)};
  } else {
    const double zp = std::exp(-wn * ts_s);
    den = {1.0, -2.0 * zp, zp * zp};
  }
  Poly num{1.0};
  if (zero_z) {
    if (*zero_z == 1.0 || !std::isfinite(*zero_z))
      throw std::invalid_argument("zero_z must be finite and != 1 (got " + s(*zero_z) + ")");
    num = {1.0, -*zero_z};
  }
  for (int i = 0; i < delay_samples; ++i) den = signal::poly_mul(den, Poly{1.0, 0.0});
  TransferFunction t(num, den);
  return (1.0 / t.dc_gain()) * t;
}

}  // namespace sintonia::vrft
