#include "sintonia/vrft/streaming_least_squares.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "kernels.h"

namespace sintonia::vrft {

namespace {
std::size_t stride_for(std::size_t block_rows) { return (block_rows + 7) / 8 * 8 + 8; }
}  // namespace

StreamingLeastSquares::StreamingLeastSquares(std::size_t num_params, std::size_t block_rows)
    : p_(check_params(num_params, block_rows)),
      block_rows_(block_rows),
      ld_(stride_for(block_rows)),
      store_((num_params + 1) * ld_ + 8, 0.0),
      buf_(store_.data() + (8 - reinterpret_cast<std::uintptr_t>(store_.data()) / sizeof(double) % 8) % 8),
      r_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_params + 1), static_cast<Eigen::Index>(num_params + 1))),
      work_(2 * (num_params + 1)),
      src_(num_params + 1),
      dst_(num_params + 1) {
  for (std::size_t j = 0; j <= p_; ++j) dst_[j] = buf_ + j * ld_;
}

std::size_t StreamingLeastSquares::check_params(std::size_t num_params, std::size_t block_rows) {
  if (num_params == 0) throw std::invalid_argument("num_params must be >= 1 (got 0)");
  if (block_rows < 1) throw std::invalid_argument("block_rows must be >= 1 (got 0)");
  return num_params;
}

void StreamingLeastSquares::update(const double* const* src, std::size_t n) {
  kernels::ops().qr_update(static_cast<int>(p_ + 1), r_.data(), r_.outerStride(), src, dst_.data(),
                           static_cast<long>(n), work_.data());
}

void StreamingLeastSquares::flush() {
  if (filled_ == 0) return;
  update(dst_.data(), filled_);
  filled_ = 0;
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
  std::copy(cols.begin(), cols.end(), src_.begin());
  update(src_.data(), n);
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
