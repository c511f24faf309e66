#include "sintonia/vrft/streaming_least_squares.h"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace sintonia::vrft {

StreamingLeastSquares::StreamingLeastSquares(std::size_t num_params, std::size_t block_rows)
    : p_(check_params(num_params, block_rows)),
      block_rows_(block_rows),
      stack_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_params + 1 + block_rows),
                                   static_cast<Eigen::Index>(num_params + 1))),
      r_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(num_params + 1), static_cast<Eigen::Index>(num_params + 1))),
      dots_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(num_params + 1))) {}

std::size_t StreamingLeastSquares::check_params(std::size_t num_params, std::size_t block_rows) {
  if (num_params == 0) throw std::invalid_argument("num_params must be >= 1 (got 0)");
  if (block_rows < 1) throw std::invalid_argument("block_rows must be >= 1 (got 0)");
  return num_params;
}

namespace {

// b <- b - c x, then returns z . b (z may be b itself: then ||b||^2). One pass over the rows instead
// of an axpy and a dot product. Two-lane GNU vectors (SSE2 on x86-64, NEON on aarch64) with two
// accumulators; memcpy loads/stores because columns need not be 16-byte aligned.
using V2 = double __attribute__((vector_size(16)));
double axpy_dot(double* b, const double* x, double c, const double* z, Eigen::Index m) noexcept {
  const V2 cv = {c, c};
  V2 acc0 = {0.0, 0.0}, acc1 = {0.0, 0.0};
  Eigen::Index i = 0;
  for (; i + 4 <= m; i += 4) {
    V2 b0, b1, x0, x1, z0, z1;
    std::memcpy(&b0, b + i, 16);
    std::memcpy(&b1, b + i + 2, 16);
    std::memcpy(&x0, x + i, 16);
    std::memcpy(&x1, x + i + 2, 16);
    b0 -= cv * x0;
    b1 -= cv * x1;
    std::memcpy(b + i, &b0, 16);
    std::memcpy(b + i + 2, &b1, 16);
    std::memcpy(&z0, z + i, 16);  // after the store: z may be b
    std::memcpy(&z1, z + i + 2, 16);
    acc0 += z0 * b0;
    acc1 += z1 * b1;
  }
  double acc = (acc0[0] + acc1[0]) + (acc0[1] + acc1[1]);
  for (; i < m; ++i) {
    b[i] -= c * x[i];
    acc += z[i] * b[i];
  }
  return acc;
}

}  // namespace

void StreamingLeastSquares::flush() {
  if (filled_ == 0) return;
  const auto c = static_cast<Eigen::Index>(p_ + 1);
  const auto m = static_cast<Eigen::Index>(filled_);
  // Only the m filled rows take part (zero rows would not change R), so no padding is needed.
  const Eigen::Index ld = stack_.outerStride();
  double* const base = stack_.data() + c;  // row c: first buffered row, column 0
  auto col = [base, ld, m](Eigen::Index j) { return Eigen::Map<Eigen::VectorXd>(base + j * ld, m); };
  // dots_(j) = x_k . b_j for j >= k, where x_k is the current column k of the block (dots_(k) =
  // ||x_k||^2). The next step's dots are taken right after each column update, while it is hot.
  {
    const auto x0 = col(0);
    for (Eigen::Index j = 0; j < c; ++j) dots_(j) = x0.dot(col(j));
  }
  for (Eigen::Index k = 0; k < c; ++k) {
    const double sigma = dots_(k);
    const auto xk = col(k);
    if (!(sigma > 0.0)) {
      // Column k of the block is already zero: the reflector is the identity.
      if (k + 1 < c) {
        const auto xn = col(k + 1);
        for (Eigen::Index j = k + 1; j < c; ++j) dots_(j) = xn.dot(col(j));
      }
      continue;
    }
    // Householder reflector H = I - tau v v^T on [R(k, :); B] with v = [1; x_k / (a - beta)] mapping
    // (a, x_k) to (beta, 0); beta has the sign opposite to a, so a - beta never cancels.
    const double a = r_(k, k);
    const double beta = -std::copysign(std::sqrt(a * a + sigma), a);
    const double inv = 1.0 / (a - beta);
    const double tau = (beta - a) / beta;
    r_(k, k) = beta;
    for (Eigen::Index j = k + 1; j < c; ++j) {
      const double w = r_(k, j) + inv * dots_(j);  // v^T [R(k, j); b_j]
      r_(k, j) -= tau * w;
      double* const bj = base + j * ld;
      dots_(j) = axpy_dot(bj, xk.data(), tau * w * inv, j == k + 1 ? bj : base + (k + 1) * ld, m);
    }
  }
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
