#pragma once
// Real polynomials, coefficients stored HIGHEST POWER FIRST: {a0, a1, ..., an} is
// a0 x^n + a1 x^(n-1) + ... + an. Used with x = z (positive powers) by TransferFunction.
#include <complex>
#include <vector>

#include <Eigen/Dense>

namespace sintonia::signal {

using Poly = std::vector<double>;

/// Removes leading zero coefficients (|c| <= tol * max|c|); the zero polynomial becomes {0}.
Poly poly_trim(const Poly& p, double rel_tol = 0.0);
/// Degree after poly_trim(p) (0 for a constant, 0 for the zero polynomial).
int poly_degree(const Poly& p);
/// True when every coefficient is exactly 0.
bool poly_is_zero(const Poly& p);
/// Product a*b.
Poly poly_mul(const Poly& a, const Poly& b);
/// Sum a+b (aligned at the constant term).
Poly poly_add(const Poly& a, const Poly& b);
/// a - b.
Poly poly_sub(const Poly& a, const Poly& b);
/// s*a.
Poly poly_scale(const Poly& a, double s);
/// p^k, k >= 0.
Poly poly_pow(const Poly& p, int k);
/// Polynomial with the given roots, leading coefficient 1; complex roots must come in conjugate pairs
/// (the imaginary part of the product is dropped).
Poly poly_from_roots(const std::vector<std::complex<double>>& roots);
/// Value at x (Horner).
std::complex<double> poly_eval(const Poly& p, std::complex<double> x);
/// Roots from the eigenvalues of the companion matrix. Empty for a constant polynomial.
/// Throws std::invalid_argument if p is the zero polynomial.
Eigen::VectorXcd poly_roots(const Poly& p);
/// Long division: a = q*b + r with deg r < deg b. Throws std::invalid_argument if b is zero.
void poly_divide(const Poly& a, const Poly& b, Poly& quotient, Poly& remainder);

}  // namespace sintonia::signal
