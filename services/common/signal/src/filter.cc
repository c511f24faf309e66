#include "sintonia/signal/filter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sintonia::signal {

Filter::Filter(const TransferFunction& tf) {
  if (!tf.is_proper())
    throw std::invalid_argument("filter: transfer function must be proper (relative degree " +
                                std::to_string(tf.relative_degree()) + " < 0): " + tf.to_string());
  tf.z_inverse_coefficients(b_, a_);
  n_ = a_.size() - 1;
  s_.assign(n_, 0.0);
}

void Filter::reset() noexcept { std::fill(s_.begin(), s_.end(), 0.0); }

void Filter::set_state(std::span<const double> s) {
  if (s.size() != n_)
    throw std::invalid_argument("state must have length " + std::to_string(n_) + " (got " + std::to_string(s.size()) +
                                ")");
  std::copy(s.begin(), s.end(), s_.begin());
}

void Filter::set_steady_state(double x0) {
  double sb = 0.0, sa = 0.0;
  for (double c : b_) sb += c;
  for (double c : a_) sa += c;
  if (sa == 0.0) throw std::invalid_argument("set_steady_state: filter has a pole at z = 1 (no steady state)");
  const double y0 = sb / sa * x0;
  // With constant x0, y0: s_i = sum_{k>i} (b_k x0 - a_k y0).
  double acc = 0.0;
  for (std::size_t i = n_; i-- > 0;) {
    acc += b_[i + 1] * x0 - a_[i + 1] * y0;
    s_[i] = acc;
  }
}

std::vector<double> filter(const TransferFunction& tf, std::span<const double> x, std::span<const double> zi,
                           std::vector<double>* zf) {
  Filter f(tf);
  if (!zi.empty()) f.set_state(zi);
  std::vector<double> y(x.begin(), x.end());
  f.process(y);
  if (zf) zf->assign(f.state().begin(), f.state().end());
  return y;
}

}  // namespace sintonia::signal
