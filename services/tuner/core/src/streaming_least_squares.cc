#include "sintonia/vrft/streaming_least_squares.h"

#include <stdexcept>
#include <string>

namespace sintonia::vrft {

StreamingLeastSquares::StreamingLeastSquares(std::size_t num_params, std::size_t block_rows)
    : p_(check_params(num_params, block_rows)),
      block_rows_(block_rows),
      stack_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_params + 1 + block_rows),
                                   static_cast<Eigen::Index>(num_params + 1))),
      r_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_params + 1), static_cast<Eigen::Index>(num_params + 1))),
      qr_(stack_) {}

std::size_t StreamingLeastSquares::check_params(std::size_t num_params, std::size_t block_rows) {
  if (num_params == 0) throw std::invalid_argument("num_params must be >= 1 (got 0)");
  if (block_rows < 1) throw std::invalid_argument("block_rows must be >= 1 (got 0)");
  return num_params;
}

void StreamingLeastSquares::flush() {
  if (filled_ == 0) return;
  const auto c = static_cast<Eigen::Index>(p_ + 1);
  const auto f = static_cast<Eigen::Index>(filled_);
  // Zero rows leave R unchanged, so a partial block is padded with zeros and the sizes stay fixed
  // (HouseholderQR then reuses its storage: no allocation per block).
  stack_.topRows(c) = r_;
  if (f < static_cast<Eigen::Index>(block_rows_))
    stack_.bottomRows(static_cast<Eigen::Index>(block_rows_) - f).setZero();
  qr_.compute(stack_);  // in place: stack_ now holds R above the Householder vectors
  r_ = stack_.topRows(c).triangularView<Eigen::Upper>();
  filled_ = 0;
}

void StreamingLeastSquares::commit(std::size_t n) {
  if (n > block_rows_ || filled_ != 0)
    throw std::invalid_argument("n must be <= block_rows with no pending rows (got " + std::to_string(n) + ")");
  filled_ = n;
  rows_ += n;
  flush();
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
