#pragma once
// Causal filtering by a proper transfer function, direct form II transposed.
//
// With H(z) = (b0 + b1 z^-1 + ... + bn z^-n)/(1 + a1 z^-1 + ... + an z^-n) (see
// TransferFunction::z_inverse_coefficients), one step is
//   y(k)     = b0 x(k) + s0(k)
//   s_i(k+1) = b_{i+1} x(k) - a_{i+1} y(k) + s_{i+1}(k),  i = 0..n-1,  s_n = 0.
// The state vector s (length n = order) is the explicit initial condition: s = 0 means the filter
// starts at rest (all past inputs and outputs zero).
#include <span>
#include <vector>

#include "sintonia/signal/transfer_function.h"

namespace sintonia::signal {

class Filter {
 public:
  /// Throws std::invalid_argument if tf is improper (relative degree < 0).
  explicit Filter(const TransferFunction& tf);

  /// One sample. No allocation, no exceptions.
  double step(double x) noexcept {
    const double y = b_[0] * x + (n_ > 0 ? s_[0] : 0.0);
    for (std::size_t i = 0; i + 1 < n_; ++i) s_[i] = b_[i + 1] * x - a_[i + 1] * y + s_[i + 1];
    if (n_ > 0) s_[n_ - 1] = b_[n_] * x - a_[n_] * y;
    return y;
  }
  /// Filters a block in place (x[k] <- y[k]). Same arithmetic, in the same order, as step() per
  /// sample (bitwise identical results); orders up to 4 keep the state in registers.
  void process(std::span<double> x) noexcept;
  /// Filters two independent blocks of equal length in one pass (x1 by this filter, x2 by other),
  /// bitwise identical to process(x1); other.process(x2). The two recursions are latency bound and
  /// independent, so running them interleaved roughly halves their time. Precondition
  /// x1.size() == x2.size() (otherwise the two are processed one after the other).
  void process_with(std::span<double> x1, Filter& other, std::span<double> x2) noexcept;

  std::size_t order() const { return n_; }
  /// State to zero (at rest).
  void reset() noexcept;
  /// Explicit initial state (length order()). Throws std::invalid_argument naming "state" otherwise.
  void set_state(std::span<const double> s);
  std::span<const double> state() const { return s_; }
  /// State of the steady state reached with the constant input x0 (y = H(1) x0).
  /// Throws std::invalid_argument if H has a pole at z = 1.
  void set_steady_state(double x0);

 private:
  std::size_t n_ = 0;
  std::vector<double> b_, a_, s_;
};

/// y = H x with the initial DF2T state zi (empty: at rest). If zf is given it receives the final state.
/// Throws std::invalid_argument if tf is improper or zi has the wrong length.
std::vector<double> filter(const TransferFunction& tf, std::span<const double> x,
                           std::span<const double> zi = {}, std::vector<double>* zf = nullptr);

}  // namespace sintonia::signal
