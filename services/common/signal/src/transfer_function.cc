#include "sintonia/signal/transfer_function.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace sintonia::signal {
namespace {

void check_finite(const Poly& p, const char* field) {
  for (double c : p)
    if (!std::isfinite(c))
      throw std::invalid_argument(std::string("transfer function ") + field + " coefficients must be finite (got " +
                                  std::to_string(c) + ")");
}

// Divides by (z - r) (real r) or by z^2 - 2 Re(r) z + |r|^2, dropping the (tiny) remainder.
Poly deflate(const Poly& p, std::complex<double> r) {
  Poly q, rem;
  if (std::abs(r.imag()) > 0.0) {
    poly_divide(p, Poly{1.0, -2.0 * r.real(), std::norm(r)}, q, rem);
  } else {
    poly_divide(p, Poly{1.0, -r.real()}, q, rem);
  }
  return q;
}

}  // namespace

TransferFunction::TransferFunction() : num_{1.0}, den_{1.0} {}

TransferFunction::TransferFunction(Poly num, Poly den) {
  check_finite(num, "num");
  check_finite(den, "den");
  if (den.empty() || poly_is_zero(den))
    throw std::invalid_argument("transfer function den must not be the zero polynomial");
  if (num.empty()) num = Poly{0.0};
  num_ = poly_trim(num);
  den_ = poly_trim(den);
  if (poly_is_zero(num_)) {
    num_ = Poly{0.0};
    den_ = Poly{1.0};
  }
}

TransferFunction TransferFunction::gain(double k) { return TransferFunction(Poly{k}, Poly{1.0}); }

TransferFunction TransferFunction::shift(int k) {
  Poly p(static_cast<std::size_t>(std::abs(k)) + 1, 0.0);
  p[0] = 1.0;
  return k >= 0 ? TransferFunction(p, Poly{1.0}) : TransferFunction(Poly{1.0}, p);
}

TransferFunction TransferFunction::from_z_inverse(const std::vector<double>& b, const std::vector<double>& a) {
  if (a.empty() || a[0] == 0.0) throw std::invalid_argument("from_z_inverse: a[0] must be nonzero");
  if (b.empty()) return gain(0.0);
  // Multiply both by z^n, n = max(len)-1: coefficient lists padded at the end become positive powers.
  const std::size_t n = std::max(a.size(), b.size());
  Poly num(b), den(a);
  num.resize(n, 0.0);
  den.resize(n, 0.0);
  return TransferFunction(num, den);
}

TransferFunction TransferFunction::from_zpk(const std::vector<std::complex<double>>& zeros,
                                            const std::vector<std::complex<double>>& poles, double k) {
  return TransferFunction(poly_scale(poly_from_roots(zeros), k), poly_from_roots(poles));
}

void TransferFunction::z_inverse_coefficients(std::vector<double>& b, std::vector<double>& a) const {
  if (!is_proper()) throw std::invalid_argument("z_inverse_coefficients: transfer function is improper");
  const std::size_t n = den_.size();
  a = den_;
  b.assign(n, 0.0);
  const std::size_t off = n - num_.size();
  for (std::size_t i = 0; i < num_.size(); ++i) b[off + i] = num_[i];
  const double a0 = a[0];
  for (double& c : a) c /= a0;
  for (double& c : b) c /= a0;
}

int TransferFunction::relative_degree() const {
  if (is_zero()) return 0;
  return den_degree() - num_degree();
}

Eigen::VectorXcd TransferFunction::poles() const { return poly_roots(den_); }
Eigen::VectorXcd TransferFunction::zeros() const {
  if (is_zero()) return Eigen::VectorXcd(0);
  return poly_roots(num_);
}

bool TransferFunction::is_stable(double margin) const {
  const Eigen::VectorXcd p = poles();
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (std::abs(p[i]) >= 1.0 - margin) return false;
  return true;
}

std::complex<double> TransferFunction::evaluate(std::complex<double> z) const {
  return poly_eval(num_, z) / poly_eval(den_, z);
}

std::complex<double> TransferFunction::freq_response(double omega_rad_per_sample) const {
  return evaluate(std::polar(1.0, omega_rad_per_sample));
}

std::complex<double> TransferFunction::freq_response_hz(double f_hz, double fs_hz) const {
  return freq_response(2.0 * std::numbers::pi * f_hz / fs_hz);
}

double TransferFunction::dc_gain() const {
  double n = 0.0, d = 0.0;
  for (double c : num_) n += c;
  for (double c : den_) d += c;
  return n / d;
}

TransferFunction operator*(const TransferFunction& a, const TransferFunction& b) {
  return TransferFunction(poly_mul(a.num_, b.num_), poly_mul(a.den_, b.den_));
}

TransferFunction operator+(const TransferFunction& a, const TransferFunction& b) {
  if (a.den_ == b.den_) return TransferFunction(poly_add(a.num_, b.num_), a.den_);
  return TransferFunction(poly_add(poly_mul(a.num_, b.den_), poly_mul(b.num_, a.den_)), poly_mul(a.den_, b.den_));
}

TransferFunction operator-(const TransferFunction& a, const TransferFunction& b) { return a + (-1.0) * b; }

TransferFunction operator*(double k, const TransferFunction& a) {
  return TransferFunction(poly_scale(a.num_, k), a.den_);
}

TransferFunction TransferFunction::inverse() const {
  if (is_zero()) throw std::invalid_argument("inverse: the zero transfer function has no inverse");
  return TransferFunction(den_, num_);
}

TransferFunction TransferFunction::feedback(const TransferFunction& g, const TransferFunction& h) {
  // G/(1+GH) = Ng Dh / (Dg Dh + Ng Nh)
  return TransferFunction(poly_mul(g.num_, h.den_), poly_add(poly_mul(g.den_, h.den_), poly_mul(g.num_, h.num_)));
}

TransferFunction TransferFunction::normalized() const {
  const double d0 = den_[0];
  return TransferFunction(poly_scale(num_, 1.0 / d0), poly_scale(den_, 1.0 / d0));
}

TransferFunction TransferFunction::minreal(double tol) const {
  if (is_zero()) return *this;
  Poly n = num_, d = den_;
  // Common powers of z are cancelled exactly (trailing zeros).
  while (n.size() > 1 && d.size() > 1 && n.back() == 0.0 && d.back() == 0.0) {
    n.pop_back();
    d.pop_back();
  }
  bool changed = true;
  while (changed && n.size() > 1 && d.size() > 1) {
    changed = false;
    const Eigen::VectorXcd zn = poly_roots(n);
    const Eigen::VectorXcd zd = poly_roots(d);
    for (Eigen::Index i = 0; i < zn.size() && !changed; ++i) {
      if (zn[i].imag() < 0.0) continue;
      for (Eigen::Index j = 0; j < zd.size(); ++j) {
        if (std::abs(zn[i] - zd[j]) <= tol * std::max(1.0, std::abs(zd[j]))) {
          const bool cplx = std::abs(zn[i].imag()) > tol && std::abs(zd[j].imag()) > tol;
          std::complex<double> rn = zn[i], rd = zd[j];
          if (!cplx) {
            rn = rn.real();
            rd = rd.real();
          }
          n = deflate(n, rn);
          d = deflate(d, rd);
          changed = true;
          break;
        }
      }
    }
  }
  return TransferFunction(n, d);
}

std::string TransferFunction::to_string() const {
  auto poly_str = [](const Poly& p) {
    std::ostringstream os;
    os.precision(10);
    const int deg = static_cast<int>(p.size()) - 1;
    bool first = true;
    for (int i = 0; i <= deg; ++i) {
      const double c = p[static_cast<std::size_t>(i)];
      if (c == 0.0 && !(deg == 0)) continue;
      const int pw = deg - i;
      if (!first) os << (c < 0 ? " - " : " + ");
      else if (c < 0) os << "-";
      const double ac = std::abs(c);
      if (pw == 0 || ac != 1.0) os << ac;
      if (pw > 0) os << (pw == 0 || ac != 1.0 ? "*" : "") << "z";
      if (pw > 1) os << "^" << pw;
      first = false;
    }
    if (first) os << "0";
    return os.str();
  };
  return "(" + poly_str(num_) + ")/(" + poly_str(den_) + ")";
}

TransferFunction butterworth2_lowpass(double cutoff_hz, double fs_hz) {
  if (!(fs_hz > 0.0) || !std::isfinite(fs_hz))
    throw std::invalid_argument("fs_hz must be > 0 (got " + std::to_string(fs_hz) + ")");
  if (!(cutoff_hz > 0.0) || !(cutoff_hz < fs_hz / 2.0))
    throw std::invalid_argument("cutoff_hz must be in (0, fs_hz/2) = (0, " + std::to_string(fs_hz / 2.0) + ") (got " +
                                std::to_string(cutoff_hz) + ")");
  // Analog prototype wc^2/(s^2 + sqrt2 wc s + wc^2), s = K (z-1)/(z+1), K = 2 fs, wc pre-warped.
  const double k = std::tan(std::numbers::pi * cutoff_hz / fs_hz);  // wc/K
  const double k2 = k * k;
  const double s2 = std::sqrt(2.0);
  const double a0 = 1.0 + s2 * k + k2;
  Poly num{k2 / a0, 2.0 * k2 / a0, k2 / a0};
  Poly den{1.0, 2.0 * (k2 - 1.0) / a0, (1.0 - s2 * k + k2) / a0};
  return TransferFunction(num, den);
}

}  // namespace sintonia::signal
