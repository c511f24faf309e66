#include "sintonia/vrft/streaming_least_squares.h"

#include <stdexcept>
#include <string>

namespace sintonia::vrft {

StreamingLeastSquares::StreamingLeastSquares(std::size_t num_params, std::size_t block_rows)
    : p_(num_params), block_rows_(block_rows) {
  if (p_ == 0) throw std::invalid_argument("num_params must be >= 1 (got 0)");
  if (block_rows_ < 1) throw std::invalid_argument("block_rows must be >= 1 (got 0)");
  const auto c = static_cast<Eigen::Index>(p_ + 1);
  buffer_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(block_rows_), c);
  stack_ = Eigen::MatrixXd::Zero(c + static_cast<Eigen::Index>(block_rows_), c);
  r_ = Eigen::MatrixXd::Zero(c, c);
  qr_ = Eigen::HouseholderQR<Eigen::MatrixXd>(stack_.rows(), stack_.cols());
}

void StreamingLeastSquares::flush() {
  if (filled_ == 0) return;
  const auto c = static_cast<Eigen::Index>(p_ + 1);
  const auto f = static_cast<Eigen::Index>(filled_);
  // Zero rows leave R unchanged, so a partial block is padded with zeros and the sizes stay fixed
  // (HouseholderQR then reuses its storage: no allocation per block).
  stack_.topRows(c) = r_;
  stack_.middleRows(c, f) = buffer_.topRows(f);
  if (f < static_cast<Eigen::Index>(block_rows_))
    stack_.bottomRows(static_cast<Eigen::Index>(block_rows_) - f).setZero();
  qr_.compute(stack_);
  r_ = qr_.matrixQR().topRows(c).triangularView<Eigen::Upper>();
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
