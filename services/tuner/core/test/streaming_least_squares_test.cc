// The structured block QR update against a dense reference (Eigen's column-pivoting-free
// HouseholderQR of the whole [A | b]) on small problems, across block sizes.
#include "sintonia/vrft/streaming_least_squares.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace sintonia::vrft {
namespace {

Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = d(gen);
  return m;
}

TEST(StreamingLeastSquares, MatchesDenseQrForAnyBlockSize) {
  const Eigen::Index n = 203, p = 5;
  const Eigen::MatrixXd a = random_matrix(n, p, 7);
  const Eigen::VectorXd b = random_matrix(n, 1, 8).col(0);
  const Eigen::VectorXd x_ref = a.householderQr().solve(b);
  const double rss_ref = (b - a * x_ref).squaredNorm();
  // |R^T R| = [A b]^T [A b] whatever the signs of R's rows.
  Eigen::MatrixXd ab(n, p + 1);
  ab << a, b;
  const Eigen::MatrixXd gram = ab.transpose() * ab;
  for (std::size_t block : {1u, 3u, 64u, 512u}) {
    StreamingLeastSquares ls(static_cast<std::size_t>(p), block);
    std::vector<double> row(static_cast<std::size_t>(p));
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < p; ++j) row[static_cast<std::size_t>(j)] = a(i, j);
      ls.add_row(row, b(i));
    }
    EXPECT_EQ(ls.rows(), static_cast<std::size_t>(n));
    const Eigen::VectorXd x = ls.solve();
    EXPECT_LT((x - x_ref).norm(), 1e-12 * x_ref.norm()) << "block " << block;
    EXPECT_NEAR(ls.residual_sum_squares(x), rss_ref, 1e-11 * rss_ref) << "block " << block;
    const Eigen::MatrixXd& r = ls.r_augmented();
    EXPECT_LT((r.transpose() * r - gram).norm(), 1e-12 * gram.norm()) << "block " << block;
    EXPECT_EQ(r.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
  }
}

TEST(StreamingLeastSquares, BlockInterfaceAndZeroColumn) {
  // Column 1 is identically zero: the reflector for it is the identity; the rank shows in the
  // singular values, and the minimum-norm solution sets x_1 = 0.
  const Eigen::Index n = 50, p = 3;
  Eigen::MatrixXd a = random_matrix(n, p, 11);
  a.col(1).setZero();
  const Eigen::VectorXd x_true = Eigen::Vector3d(0.5, 0.0, -2.0);
  const Eigen::VectorXd b = a * x_true;
  StreamingLeastSquares ls(static_cast<std::size_t>(p), 16);
  for (Eigen::Index start = 0; start < n; start += 16) {
    const Eigen::Index len = std::min<Eigen::Index>(16, n - start);
    auto buf = ls.buffer();
    buf.topLeftCorner(len, p) = a.middleRows(start, len);
    buf.col(p).head(len) = b.segment(start, len);
    ls.commit(static_cast<std::size_t>(len));
  }
  const Eigen::VectorXd sv = ls.singular_values();
  EXPECT_EQ(sv(2), 0.0);
  EXPECT_GT(sv(1), 1.0);
  const Eigen::VectorXd x = ls.solve_min_norm(1e-10);
  EXPECT_LT((x - x_true).norm(), 1e-12);
  EXPECT_LT(ls.residual_sum_squares(x), 1e-24);
}

}  // namespace
}  // namespace sintonia::vrft
