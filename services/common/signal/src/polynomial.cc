#include "sintonia/signal/polynomial.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sintonia::signal {

Poly poly_trim(const Poly& p, double rel_tol) {
  double mx = 0.0;
  for (double c : p) mx = std::max(mx, std::abs(c));
  const double thr = rel_tol * mx;
  std::size_t i = 0;
  while (i + 1 < p.size() && std::abs(p[i]) <= thr) ++i;
  if (p.empty()) return Poly{0.0};
  return Poly(p.begin() + static_cast<std::ptrdiff_t>(i), p.end());
}

int poly_degree(const Poly& p) { return static_cast<int>(poly_trim(p).size()) - 1; }

bool poly_is_zero(const Poly& p) {
  return std::all_of(p.begin(), p.end(), [](double c) { return c == 0.0; });
}

Poly poly_mul(const Poly& a, const Poly& b) {
  if (a.empty() || b.empty()) return Poly{0.0};
  Poly r(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  return r;
}

Poly poly_add(const Poly& a, const Poly& b) {
  const std::size_t n = std::max(a.size(), b.size());
  Poly r(n, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) r[n - a.size() + i] += a[i];
  for (std::size_t i = 0; i < b.size(); ++i) r[n - b.size() + i] += b[i];
  return r;
}

Poly poly_sub(const Poly& a, const Poly& b) { return poly_add(a, poly_scale(b, -1.0)); }

Poly poly_scale(const Poly& a, double s) {
  Poly r(a);
  for (double& c : r) c *= s;
  return r;
}

Poly poly_pow(const Poly& p, int k) {
  if (k < 0) throw std::invalid_argument("poly_pow: exponent must be >= 0 (got " + std::to_string(k) + ")");
  Poly r{1.0};
  for (int i = 0; i < k; ++i) r = poly_mul(r, p);
  return r;
}

Poly poly_from_roots(const std::vector<std::complex<double>>& roots) {
  std::vector<std::complex<double>> c{1.0};
  for (const auto& z : roots) {
    std::vector<std::complex<double>> n(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      n[i] += c[i];
      n[i + 1] -= z * c[i];
    }
    c = std::move(n);
  }
  Poly r(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) r[i] = c[i].real();
  return r;
}

std::complex<double> poly_eval(const Poly& p, std::complex<double> x) {
  std::complex<double> acc = 0.0;
  for (double c : p) acc = acc * x + c;
  return acc;
}

Eigen::VectorXcd poly_roots(const Poly& p_in) {
  const Poly p = poly_trim(p_in);
  if (poly_is_zero(p)) throw std::invalid_argument("poly_roots: the zero polynomial has no finite root set");
  const int n = static_cast<int>(p.size()) - 1;
  if (n == 0) return Eigen::VectorXcd(0);
  // Companion matrix of the monic polynomial; its eigenvalues are the roots.
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) c(0, j) = -p[static_cast<std::size_t>(j) + 1] / p[0];
  for (int i = 1; i < n; ++i) c(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(c, false);
  return es.eigenvalues();
}

void poly_divide(const Poly& a_in, const Poly& b_in, Poly& quotient, Poly& remainder) {
  const Poly b = poly_trim(b_in);
  if (poly_is_zero(b)) throw std::invalid_argument("poly_divide: divisor is the zero polynomial");
  Poly a = poly_trim(a_in);
  const int na = static_cast<int>(a.size()) - 1;
  const int nb = static_cast<int>(b.size()) - 1;
  if (na < nb) {
    quotient = Poly{0.0};
    remainder = a;
    return;
  }
  quotient.assign(static_cast<std::size_t>(na - nb + 1), 0.0);
  for (int i = 0; i <= na - nb; ++i) {
    const double q = a[static_cast<std::size_t>(i)] / b[0];
    quotient[static_cast<std::size_t>(i)] = q;
    for (int j = 0; j <= nb; ++j) a[static_cast<std::size_t>(i + j)] -= q * b[static_cast<std::size_t>(j)];
  }
  if (nb == 0) {
    remainder = Poly{0.0};
  } else {
    remainder = Poly(a.end() - nb, a.end());
  }
}

}  // namespace sintonia::signal
