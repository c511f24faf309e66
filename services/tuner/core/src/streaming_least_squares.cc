#include "sintonia/vrft/streaming_least_squares.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "kernels.h"

namespace sintonia::vrft {

namespace {
std::size_t stride_for(std::size_t block_rows) { return (block_rows + 7) / 8 * 8 + 8; }
// The first 64-byte boundary in v (which has 8 doubles to spare): no vector load or store of a
// column then splits a cache line.
double* align64(std::vector<double>& v) {
  return v.data() + (8 - reinterpret_cast<std::uintptr_t>(v.data()) / sizeof(double) % 8) % 8;
}
}  // namespace

StreamingLeastSquares::StreamingLeastSquares(std::size_t num_params, std::size_t block_rows, Update update)
    : p_(check_params(num_params, block_rows)),
      block_rows_(block_rows),
      ld_(stride_for(block_rows)),
      store_((num_params + 1) * ld_ + 8, 0.0),
      buf_(align64(store_)),
      r_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_params + 1), static_cast<Eigen::Index>(num_params + 1))),
      work_(2 * (num_params + 1)),
      dst_(num_params + 1),
      method_(update),
      solved_store_((num_params + 1) * ld_ + 8),
      solved_(align64(solved_store_)),
      acc_((num_params + 1) * (num_params + 2) / 2 * static_cast<std::size_t>(kernels::ops().width), 0.0),
      rinv_(num_params + 1),
      gram_((num_params + 1) * (num_params + 1)) {
  for (std::size_t j = 0; j <= p_; ++j) dst_[j] = buf_ + j * ld_;
}

std::size_t StreamingLeastSquares::check_params(std::size_t num_params, std::size_t block_rows) {
  if (num_params == 0) throw std::invalid_argument("num_params must be >= 1 (got 0)");
  if (block_rows < 1) throw std::invalid_argument("block_rows must be >= 1 (got 0)");
  return num_params;
}

void StreamingLeastSquares::update(const double* const* src, std::size_t n) {
  const std::size_t c = p_ + 1;
  const kernels::Ops& k = kernels::ops();
  // The Gram update is tried once R holds enough rows for a block of these to fit the window
  // (trace(G) is about c n / rows for rows like the earlier ones); the kernel's trace decides.
  if (preconditioned_ && static_cast<double>(c * n) <= kWindowTrace * static_cast<double>(rows_ - n)) {
    const double budget = kWindowTrace - window_trace_;
    const double trace = k.gram_update(static_cast<int>(c), r_.data(), r_.outerStride(), rinv_.data(), src,
                                       static_cast<long>(n), solved_, static_cast<long>(ld_), acc_.data(), budget);
    if (trace <= budget) {
      gram_rows_ += n;
      window_trace_ += trace;
      window_rows_ += n;
      if (window_rows_ >= kWindowRows || window_trace_ >= kWindowTrace / 2) fold();
      return;
    }
    fold();
  }
  k.qr_update(static_cast<int>(c), r_.data(), r_.outerStride(), src, dst_.data(), static_cast<long>(n), work_.data());
  if (method_ == Update::kPreconditioned) precondition();
}

void StreamingLeastSquares::precondition() {
  preconditioned_ = true;
  for (std::size_t j = 0; j <= p_; ++j) {
    const double d = r_(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j));
    preconditioned_ = preconditioned_ && d != 0.0;
    rinv_[j] = 1.0 / d;
  }
}

void StreamingLeastSquares::fold() {
  if (window_rows_ == 0) return;
  const auto c = static_cast<Eigen::Index>(p_ + 1);
  const auto w = static_cast<std::size_t>(kernels::ops().width);
  // gram_ (column-major, upper triangle) <- I + G, then its Cholesky factor U in place.
  Eigen::Map<Eigen::MatrixXd> m(gram_.data(), c, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i <= j; ++i) {
      double* a = acc_.data() + static_cast<std::size_t>(j * (j + 1) / 2 + i) * w;
      double s = i == j ? 1.0 : 0.0;
      for (std::size_t l = 0; l < w; ++l) s += a[l];
      std::fill(a, a + w, 0.0);
      m(i, j) = s;
    }
  for (Eigen::Index j = 0; j < c; ++j) {  // U^T U = M, row j of U from rows 0..j-1
    for (Eigen::Index i = 0; i < j; ++i) {
      double s = m(i, j);
      for (Eigen::Index k = 0; k < i; ++k) s -= m(k, i) * m(k, j);
      m(i, j) = s / m(i, i);
    }
    double s = m(j, j);
    for (Eigen::Index k = 0; k < j; ++k) s -= m(k, j) * m(k, j);
    m(j, j) = std::sqrt(s);  // s >= 1 - trace(G) rounding: M = I + G, G positive semidefinite
  }
  for (Eigen::Index i = 0; i < c; ++i)  // R <- U R, row i from rows i..c-1 (not yet overwritten)
    for (Eigen::Index j = c - 1; j >= i; --j) {
      double s = 0.0;
      for (Eigen::Index k = i; k <= j; ++k) s += m(i, k) * r_(k, j);
      r_(i, j) = s;
    }
  window_trace_ = 0.0;
  window_rows_ = 0;
  precondition();
}

void StreamingLeastSquares::flush_rows() {
  if (filled_ == 0) return;
  update(dst_.data(), filled_);
  filled_ = 0;
}

void StreamingLeastSquares::flush() {
  flush_rows();
  fold();
}

void StreamingLeastSquares::commit(std::size_t n) {
  if (n > block_rows_ || filled_ != 0)
    throw std::invalid_argument("n must be <= block_rows with no pending rows (got " + std::to_string(n) + ")");
  rows_ += n;
  update(dst_.data(), n);
}

void StreamingLeastSquares::commit_columns(std::span<const double* const> cols, std::size_t n) {
  if (cols.size() != p_ + 1)
    throw std::invalid_argument("cols must hold p+1 = " + std::to_string(p_ + 1) + " columns (got " +
                                std::to_string(cols.size()) + ")");
  if (n > block_rows_ || filled_ != 0)
    throw std::invalid_argument("n must be <= block_rows with no pending rows (got " + std::to_string(n) + ")");
  rows_ += n;
  update(cols.data(), n);
}

const Eigen::MatrixXd& StreamingLeastSquares::r_augmented() {
  flush();
  return r_;
}

Eigen::VectorXd StreamingLeastSquares::singular_values() {
  flush();
  const auto p = static_cast<Eigen::Index>(p_);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(r_.topLeftCorner(p, p));
  return svd.singularValues();
}

Eigen::VectorXd StreamingLeastSquares::solve() {
  flush();
  const auto p = static_cast<Eigen::Index>(p_);
  return r_.topLeftCorner(p, p).triangularView<Eigen::Upper>().solve(r_.topRightCorner(p, 1));
}

Eigen::VectorXd StreamingLeastSquares::solve_min_norm(double rel_tol) {
  flush();
  const auto p = static_cast<Eigen::Index>(p_);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(r_.topLeftCorner(p, p), Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(rel_tol);
  return svd.solve(r_.topRightCorner(p, 1));
}

double StreamingLeastSquares::residual_sum_squares(const Eigen::VectorXd& x) {
  flush();
  Eigen::VectorXd v(static_cast<Eigen::Index>(p_ + 1));
  v.head(static_cast<Eigen::Index>(p_)) = x;
  v(static_cast<Eigen::Index>(p_)) = -1.0;
  return (r_ * v).squaredNorm();
}

}  // namespace sintonia::vrft
