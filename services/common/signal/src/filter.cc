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

namespace {

// The state of an order-N DF2T filter held in locals, so that the compiler keeps it in registers
// (a member vector may alias the data being filtered, which forces a store and reload per sample
// into the recursion's critical path).
template <std::size_t N>
struct Df2t {
  double b[N + 1], a[N + 1], s[N];
  Df2t(const std::vector<double>& bv, const std::vector<double>& av, const std::vector<double>& sv) {
    for (std::size_t i = 0; i <= N; ++i) {
      b[i] = bv[i];
      a[i] = av[i];
    }
    for (std::size_t i = 0; i < N; ++i) s[i] = sv[i];
  }
  double step(double x) {
    const double y = b[0] * x + s[0];
    for (std::size_t i = 0; i + 1 < N; ++i) s[i] = b[i + 1] * x - a[i + 1] * y + s[i + 1];
    s[N - 1] = b[N] * x - a[N] * y;
    return y;
  }
  void store(std::vector<double>& sv) const {
    for (std::size_t i = 0; i < N; ++i) sv[i] = s[i];
  }
};

template <std::size_t N>
void run(const std::vector<double>& b, const std::vector<double>& a, std::vector<double>& s, std::span<double> x) {
  Df2t<N> f(b, a, s);
  for (double& v : x) v = f.step(v);
  f.store(s);
}

template <std::size_t N, std::size_t M>
void run2(const std::vector<double>& b1, const std::vector<double>& a1, std::vector<double>& s1,
          std::span<double> x1, const std::vector<double>& b2, const std::vector<double>& a2,
          std::vector<double>& s2, std::span<double> x2) {
  Df2t<N> f(b1, a1, s1);
  Df2t<M> g(b2, a2, s2);
  double* p = x1.data();
  double* q = x2.data();
  for (std::size_t k = 0; k < x1.size(); ++k) {
    p[k] = f.step(p[k]);
    q[k] = g.step(q[k]);
  }
  f.store(s1);
  g.store(s2);
}

template <std::size_t N>
bool run2_first(const std::vector<double>& b1, const std::vector<double>& a1, std::vector<double>& s1,
                std::span<double> x1, std::size_t m, const std::vector<double>& b2, const std::vector<double>& a2,
                std::vector<double>& s2, std::span<double> x2) {
  switch (m) {
    case 1: run2<N, 1>(b1, a1, s1, x1, b2, a2, s2, x2); return true;
    case 2: run2<N, 2>(b1, a1, s1, x1, b2, a2, s2, x2); return true;
    case 3: run2<N, 3>(b1, a1, s1, x1, b2, a2, s2, x2); return true;
    case 4: run2<N, 4>(b1, a1, s1, x1, b2, a2, s2, x2); return true;
    default: return false;
  }
}

}  // namespace

void Filter::process(std::span<double> x) noexcept {
  switch (n_) {
    case 1: run<1>(b_, a_, s_, x); return;
    case 2: run<2>(b_, a_, s_, x); return;
    case 3: run<3>(b_, a_, s_, x); return;
    case 4: run<4>(b_, a_, s_, x); return;
    default:
      for (double& v : x) v = step(v);
  }
}

void Filter::process_with(std::span<double> x1, Filter& other, std::span<double> x2) noexcept {
  if (x1.size() == x2.size() && &other != this) {
    bool done = false;
    switch (n_) {
      case 1: done = run2_first<1>(b_, a_, s_, x1, other.n_, other.b_, other.a_, other.s_, x2); break;
      case 2: done = run2_first<2>(b_, a_, s_, x1, other.n_, other.b_, other.a_, other.s_, x2); break;
      case 3: done = run2_first<3>(b_, a_, s_, x1, other.n_, other.b_, other.a_, other.s_, x2); break;
      case 4: done = run2_first<4>(b_, a_, s_, x1, other.n_, other.b_, other.a_, other.s_, x2); break;
      default: break;
    }
    if (done) return;
  }
  process(x1);
  other.process(x2);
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
