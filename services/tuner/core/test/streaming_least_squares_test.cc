// The streaming QR against dense references (Eigen's Householder QR of the whole [A | b], in double
// or long double): across block sizes, and with the preconditioned Gram update on long and
// ill-conditioned data, on data whose scale jumps, and on a rank-deficient R.
#include "sintonia/vrft/streaming_least_squares.h"

#include <cstdio>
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

// Columns: one signal delayed by 0..p-1, white noise through a double pole at `pole` (the
// regressor of a velocity-form VRFT basis; nearly collinear columns as the pole nears 1).
Eigen::MatrixXd delayed_columns(Eigen::Index rows, Eigen::Index p, double pole, unsigned seed) {
  const Eigen::VectorXd e = random_matrix(rows + p, 1, seed).col(0);
  Eigen::VectorXd w(rows + p);
  double s1 = 0.0, s2 = 0.0;
  for (Eigen::Index k = 0; k < rows + p; ++k) {
    s1 = pole * s1 + e(k);
    s2 = pole * s2 + s1;
    w(k) = s2;
  }
  Eigen::MatrixXd a(rows, p);
  for (Eigen::Index j = 0; j < p; ++j) a.col(j) = w.segment(p - j, rows);
  return a;
}

// Feeds [a | b] in blocks of 512 rows.
StreamingLeastSquares stream(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, StreamingLeastSquares::Update u) {
  const Eigen::Index p = a.cols();
  StreamingLeastSquares ls(static_cast<std::size_t>(p), 512, u);
  for (Eigen::Index start = 0; start < a.rows(); start += 512) {
    const Eigen::Index len = std::min<Eigen::Index>(512, a.rows() - start);
    auto buf = ls.buffer();
    buf.topLeftCorner(len, p) = a.middleRows(start, len);
    buf.col(p).head(len) = b.segment(start, len);
    ls.commit(static_cast<std::size_t>(len));
  }
  return ls;
}

Eigen::VectorXd long_double_solution(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  using LMat = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const LMat al = a.cast<long double>();
  const LMat bl = b.cast<long double>();
  return LMat(al.householderQr().solve(bl)).col(0).cast<double>();
}

double relative_error(const Eigen::VectorXd& x, const Eigen::VectorXd& ref) { return (x - ref).norm() / ref.norm(); }

TEST(StreamingLeastSquares, PreconditionedGramUpdateTakesTheRowsAndMatchesHouseholder) {
  const Eigen::Index n = 40000, p = 6;
  const Eigen::MatrixXd a = random_matrix(n, p, 21);
  const Eigen::VectorXd b = a * Eigen::VectorXd::LinSpaced(p, 1.0, 2.0) + random_matrix(n, 1, 22).col(0);
  auto gram = stream(a, b, StreamingLeastSquares::Update::kPreconditioned);
  auto house = stream(a, b, StreamingLeastSquares::Update::kHouseholder);
  EXPECT_EQ(house.gram_rows(), 0u);
  // Householder until R holds p+1 blocks of rows (a block's trace(G) is then about 1), Gram after.
  EXPECT_EQ(gram.gram_rows(), static_cast<std::size_t>(n - (p + 1) * 512));
  const Eigen::VectorXd x = gram.solve(), xh = house.solve(), ref = long_double_solution(a, b);
  EXPECT_LT(relative_error(x, ref), 1e-14);
  EXPECT_LT(relative_error(xh, ref), 1e-14);
  EXPECT_NEAR(gram.residual_sum_squares(x), (b - a * ref).squaredNorm(), 1e-12 * (b - a * ref).squaredNorm());
  EXPECT_NEAR(gram.singular_values()(p - 1), house.singular_values()(p - 1), 1e-12 * house.singular_values()(p - 1));
}

TEST(StreamingLeastSquares, PreconditionedGramUpdateIsAsAccurateAsHouseholderOnIllConditionedData) {
  // Delayed columns of a slow signal (condition number ~4e5) and a small residual: an error of
  // kappa eps is what any backward-stable QR gives; the normal equations give kappa^2 eps.
  const Eigen::Index n = 40000, p = 6;
  const Eigen::MatrixXd a = delayed_columns(n, p, 0.9995, 31);
  const Eigen::VectorXd x_true = Eigen::VectorXd::LinSpaced(p, -1.0, 1.0);
  const Eigen::VectorXd b = a * x_true + 1e-6 * random_matrix(n, 1, 32).col(0);
  auto gram = stream(a, b, StreamingLeastSquares::Update::kPreconditioned);
  auto house = stream(a, b, StreamingLeastSquares::Update::kHouseholder);
  const Eigen::VectorXd sv = house.singular_values();
  const double kappa = sv(0) / sv(p - 1);
  const Eigen::VectorXd ref = long_double_solution(a, b);
  const double e_gram = relative_error(gram.solve(), ref), e_house = relative_error(house.solve(), ref);
  const double e_normal = relative_error((a.transpose() * a).ldlt().solve(a.transpose() * b), ref);
  std::printf("kappa %.3g: relative error, Gram %.3g, Householder %.3g, normal equations %.3g\n", kappa, e_gram,
              e_house, e_normal);
  EXPECT_GT(kappa, 1e5);
  EXPECT_LT(e_gram, 10 * kappa * 1.1e-16);
  EXPECT_LT(e_house, 10 * kappa * 1.1e-16);
  EXPECT_GT(e_normal, 100 * e_gram);  // the data do tell a kappa^2 method from a QR
  EXPECT_GT(gram.gram_rows(), static_cast<std::size_t>(n / 2));
}

TEST(StreamingLeastSquares, ABlockFarLargerThanTheRowsBeforeItTakesHouseholder) {
  // Rows 20480.. are 1e4 times larger: the first of their blocks would make trace(G) ~1e8, so they
  // take Householder until the large rows so far outweigh one block (p+1 of them, as at the start).
  const Eigen::Index n = 40960, p = 4;
  Eigen::MatrixXd a = random_matrix(n, p, 41);
  a.bottomRows(n / 2) *= 1e4;
  const Eigen::VectorXd b = a * Eigen::VectorXd::LinSpaced(p, 1.0, 2.0) + random_matrix(n, 1, 42).col(0);
  auto ls = stream(a, b, StreamingLeastSquares::Update::kPreconditioned);
  EXPECT_EQ(ls.gram_rows(), static_cast<std::size_t>(n - 2 * (p + 1) * 512));
  EXPECT_LT(relative_error(ls.solve(), long_double_solution(a, b)), 1e-14);
}

TEST(StreamingLeastSquares, AZeroColumnKeepsEveryBlockOnHouseholder) {
  // R(1,1) = 0 cannot precondition: no block takes the Gram update and the rank shows as before.
  const Eigen::Index n = 20000, p = 3;
  Eigen::MatrixXd a = random_matrix(n, p, 51);
  a.col(1).setZero();
  const Eigen::VectorXd b = a * Eigen::Vector3d(0.5, 0.0, -2.0);
  auto ls = stream(a, b, StreamingLeastSquares::Update::kPreconditioned);
  EXPECT_EQ(ls.gram_rows(), 0u);
  EXPECT_EQ(ls.singular_values()(2), 0.0);
}

}  // namespace
}  // namespace sintonia::vrft
