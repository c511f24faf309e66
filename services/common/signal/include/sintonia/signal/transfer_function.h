#pragma once
// Discrete-time SISO transfer functions.
//
// CONVENTION (used by every API in Sintonia): H(z) = N(z)/D(z) in POSITIVE powers of z, with the
// coefficients stored HIGHEST POWER FIRST.  Example: 0.5/(z - 0.9) is num {0.5}, den {1, -0.9};
// z/(z - 1) is num {1, 0}, den {1, -1}.  A filter given in z^-1 (b0 + b1 z^-1 + ...)/(a0 + a1 z^-1 + ...)
// is built with TransferFunction::from_z_inverse(b, a).
//
// The relative degree r = deg D - deg N is the pure delay of H in samples; r < 0 means H is improper
// (non-causal, an advance of -r samples).
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/signal/polynomial.h"

namespace sintonia::signal {

class TransferFunction {
 public:
  /// The static gain 1.
  TransferFunction();
  /// N(z)/D(z), coefficients highest power first. Leading zeros are trimmed.
  /// Throws std::invalid_argument naming "den" if D is the zero polynomial, or "num"/"den" if a
  /// coefficient is NaN or Inf.
  TransferFunction(Poly num, Poly den);
  /// A static gain k.
  static TransferFunction gain(double k);
  /// z^k (k > 0: advance, k < 0: delay of -k samples).
  static TransferFunction shift(int k);
  /// From coefficients in ascending powers of z^-1: (b0 + b1 z^-1 + ... + bm z^-m)/(a0 + ... + an z^-n).
  /// Throws std::invalid_argument naming "a" if a0 == 0 or a is empty.
  static TransferFunction from_z_inverse(const std::vector<double>& b, const std::vector<double>& a);
  /// k * prod(z - zeros) / prod(z - poles); complex values must come in conjugate pairs.
  static TransferFunction from_zpk(const std::vector<std::complex<double>>& zeros,
                                   const std::vector<std::complex<double>>& poles, double k);

  const Poly& num() const { return num_; }
  const Poly& den() const { return den_; }
  /// Numerator/denominator in ascending powers of z^-1, both of length order()+1 (for a proper H),
  /// normalised so that a0 == 1. Throws std::invalid_argument if H is improper.
  void z_inverse_coefficients(std::vector<double>& b, std::vector<double>& a) const;

  int num_degree() const { return static_cast<int>(num_.size()) - 1; }
  int den_degree() const { return static_cast<int>(den_.size()) - 1; }
  /// deg D - deg N (the delay in samples). The zero transfer function returns 0.
  int relative_degree() const;
  bool is_proper() const { return relative_degree() >= 0; }
  bool is_strictly_proper() const { return relative_degree() > 0; }
  bool is_zero() const { return poly_is_zero(num_); }

  /// Roots of D(z) / N(z) (companion-matrix eigenvalues).
  Eigen::VectorXcd poles() const;
  Eigen::VectorXcd zeros() const;
  /// All poles strictly inside the unit circle (|p| < 1 - margin).
  bool is_stable(double margin = 0.0) const;
  /// H evaluated at a complex z.
  std::complex<double> evaluate(std::complex<double> z) const;
  /// H(e^{j omega}), omega in rad/sample.
  std::complex<double> freq_response(double omega_rad_per_sample) const;
  /// H(e^{j 2 pi f / fs}).
  std::complex<double> freq_response_hz(double f_hz, double fs_hz) const;
  /// H(1). Returns +-Inf (or NaN for 0/0) if H has a pole at z = 1.
  double dc_gain() const;

  /// Series connection a*b, parallel a+b, difference a-b, scaling.
  friend TransferFunction operator*(const TransferFunction& a, const TransferFunction& b);
  friend TransferFunction operator+(const TransferFunction& a, const TransferFunction& b);
  friend TransferFunction operator-(const TransferFunction& a, const TransferFunction& b);
  friend TransferFunction operator*(double k, const TransferFunction& a);
  /// 1/H. Throws std::invalid_argument if H is zero.
  TransferFunction inverse() const;
  /// Negative feedback: G/(1 + G H) (H = 1 by default).
  static TransferFunction feedback(const TransferFunction& g, const TransferFunction& h = TransferFunction());
  /// Same H with a monic denominator.
  TransferFunction normalized() const;
  /// Cancels pole/zero pairs closer than tol (and common powers of z exactly). Used to keep filters
  /// such as L (1-Td)/Td of minimal order, so that a Td in L cancels the Td^-1.
  TransferFunction minreal(double tol = 1e-9) const;

  /// Human-readable "(0.5)/(z - 0.9)"-style text.
  std::string to_string() const;

 private:
  Poly num_;
  Poly den_;
};

/// Second-order Butterworth low-pass by the bilinear transform with pre-warping:
/// unit DC gain, -3 dB at cutoff_hz. Throws std::invalid_argument naming "cutoff_hz" unless
/// 0 < cutoff_hz < fs_hz/2, or "fs_hz" unless fs_hz > 0.
TransferFunction butterworth2_lowpass(double cutoff_hz, double fs_hz);

}  // namespace sintonia::signal
