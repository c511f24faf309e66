// The SIMD kernels (src/kernels.h) of every instruction set this CPU runs, against plain references:
// Eigen's dense Householder QR, a long-double forward substitution, the sequential DF2T filter,
// std::isfinite.
#include "kernels.h"

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/signal/filter.h"
#include "sintonia/vrft/streaming_least_squares.h"

namespace sintonia::vrft::kernels {
namespace {

class Kernels : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    ops_ = ops_for(GetParam());
    if (ops_ == nullptr) GTEST_SKIP() << "this CPU does not run the " << GetParam() << " kernels";
  }
  const Ops* ops_ = nullptr;
};

std::vector<double> gaussian(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  std::vector<double> v(n);
  for (double& x : v) x = d(gen);
  return v;
}

TEST(KernelSelection, TheGenericSetAlwaysExistsAndTheChosenOneRunsHere) {
  ASSERT_NE(ops_for("generic"), nullptr);
  EXPECT_EQ(ops_for("generic")->lanes, 2);
  EXPECT_EQ(ops_for("sse9"), nullptr);
  EXPECT_EQ(ops_for(ops().isa), &ops());
}

TEST_P(Kernels, QrUpdateGivesTheRFactorOfTheStackedBlocks) {
  // Two blocks into R, then R^T R must be the Gram matrix of all rows and R must agree with Eigen's
  // R up to the sign of each row; widths 1..16 cover every unrolled width and the general one.
  for (int c = 1; c <= 16; ++c)
    for (long m : {1L, 7L, 8L, 17L, 64L, 513L}) {
      const std::vector<double> a = gaussian(static_cast<std::size_t>(2 * m * c), 100u + static_cast<unsigned>(c));
      Eigen::MatrixXd r = Eigen::MatrixXd::Zero(c, c);
      std::vector<double> out(static_cast<std::size_t>(m * c)), work(static_cast<std::size_t>(2 * c));
      std::vector<const double*> src(static_cast<std::size_t>(c));
      std::vector<double*> dst(static_cast<std::size_t>(c));
      for (int blk = 0; blk < 2; ++blk) {
        for (int j = 0; j < c; ++j) {
          src[static_cast<std::size_t>(j)] = a.data() + (blk * c + j) * m;
          dst[static_cast<std::size_t>(j)] = out.data() + j * m;
        }
        ops_->qr_update(c, r.data(), c, src.data(), dst.data(), m, work.data());
      }
      Eigen::MatrixXd full(2 * m, c);
      for (int blk = 0; blk < 2; ++blk)
        for (int j = 0; j < c; ++j)
          for (long i = 0; i < m; ++i) full(blk * m + i, j) = a[static_cast<std::size_t>((blk * c + j) * m + i)];
      const std::string at = "c " + std::to_string(c) + ", m " + std::to_string(m);
      const Eigen::MatrixXd gram = full.transpose() * full;
      EXPECT_LT((r.transpose() * r - gram).norm(), 1e-12 * gram.norm()) << at;
      EXPECT_EQ(r.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0) << at;
      if (2 * m >= c) {
        Eigen::MatrixXd ref = full.householderQr().matrixQR().topRows(c).triangularView<Eigen::Upper>();
        for (int i = 0; i < c; ++i)
          if (ref(i, i) * r(i, i) < 0.0) ref.row(i) *= -1.0;
        EXPECT_LT((r - ref).norm(), 1e-12 * ref.norm()) << at;
      }
    }
}

TEST_P(Kernels, QrUpdateInPlaceEqualsFromViewsAndAZeroColumnLeavesItsRowZero) {
  const int c = 5;
  const long m = 100;
  std::vector<double> a = gaussian(static_cast<std::size_t>(m * c), 7);
  for (long i = 0; i < m; ++i) a[static_cast<std::size_t>(2 * m + i)] = 0.0;  // column 2 is zero
  std::vector<double> inplace = a, out(a.size()), work(2 * c);
  std::vector<const double*> src(c), src_in(c);
  std::vector<double*> dst(c), dst_in(c);
  for (int j = 0; j < c; ++j) {
    src[static_cast<std::size_t>(j)] = a.data() + j * m;
    dst[static_cast<std::size_t>(j)] = out.data() + j * m;
    src_in[static_cast<std::size_t>(j)] = dst_in[static_cast<std::size_t>(j)] = inplace.data() + j * m;
  }
  Eigen::MatrixXd r1 = Eigen::MatrixXd::Zero(c, c), r2 = r1;
  ops_->qr_update(c, r1.data(), c, src.data(), dst.data(), m, work.data());
  ops_->qr_update(c, r2.data(), c, src_in.data(), dst_in.data(), m, work.data());
  EXPECT_EQ((r1 - r2).norm(), 0.0);
  EXPECT_EQ(r1.row(2).norm(), 0.0);
  EXPECT_GT(std::abs(r1(3, 3)), 1.0);
}

TEST_P(Kernels, GramUpdateSumsTheGramMatrixOfBTimesRInverse) {
  // Widths 1..16 (every unrolled width and the general one) and blocks with and without a partial
  // vector, against a long-double forward substitution and sum; over budget, acc is untouched.
  using LMat = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  for (int c = 1; c <= 16; ++c)
    for (long m : {1L, 7L, 8L, 17L, 64L, 513L}) {
      const std::string at = "c " + std::to_string(c) + ", m " + std::to_string(m);
      const std::vector<double> b = gaussian(static_cast<std::size_t>(m * c), 200u + static_cast<unsigned>(c));
      const std::vector<double> g = gaussian(static_cast<std::size_t>(c * c), 300u + static_cast<unsigned>(c));
      Eigen::MatrixXd r = Eigen::MatrixXd::Zero(c, c);
      std::vector<double> rinv(static_cast<std::size_t>(c));
      for (int j = 0; j < c; ++j) {
        for (int i = 0; i < j; ++i) r(i, j) = g[static_cast<std::size_t>(i * c + j)];
        r(j, j) = (j % 2 == 0 ? 3.0 : -2.0) + 0.1 * g[static_cast<std::size_t>(j * c + j)];
        rinv[static_cast<std::size_t>(j)] = 1.0 / r(j, j);
      }
      LMat a(m, c);  // a R = b, row by row
      for (long i = 0; i < m; ++i)
        for (int j = 0; j < c; ++j) {
          long double s = b[static_cast<std::size_t>(j * m + i)];
          for (int k = 0; k < j; ++k) s -= a(i, k) * r(k, j);
          a(i, j) = s / r(j, j);
        }
      const LMat want = a.transpose() * a;
      std::vector<const double*> src(static_cast<std::size_t>(c));
      for (int j = 0; j < c; ++j) src[static_cast<std::size_t>(j)] = b.data() + j * m;
      const long lda = m + 3;
      std::vector<double> out(static_cast<std::size_t>(c * lda));
      const auto w = static_cast<std::size_t>(ops_->width);
      const std::size_t pairs = static_cast<std::size_t>(c * (c + 1) / 2);
      std::vector<double> acc(pairs * w, 0.5);  // sums add to what is there
      const double trace = static_cast<double>(want.trace());
      const std::vector<double> before = acc;
      EXPECT_NEAR(ops_->gram_update(c, r.data(), c, rinv.data(), src.data(), m, out.data(), lda, acc.data(),
                                    0.5 * trace),
                  trace, 1e-13 * trace) << at;
      EXPECT_EQ(acc, before) << at;
      EXPECT_NEAR(ops_->gram_update(c, r.data(), c, rinv.data(), src.data(), m, out.data(), lda, acc.data(), trace * 2),
                  trace, 1e-13 * trace) << at;
      for (int j = 0; j < c; ++j) {
        for (int i = 0; i <= j; ++i) {
          double sum = 0.0;
          for (std::size_t l = 0; l < w; ++l) sum += acc[static_cast<std::size_t>(j * (j + 1) / 2 + i) * w + l];
          EXPECT_NEAR(sum - 0.5 * static_cast<double>(w), static_cast<double>(want(i, j)), 1e-13 * trace)
              << at << ", entry " << i << "," << j;
        }
        for (long i = 0; i < m; ++i)  // the scratch holds A scaled by R's diagonal
          EXPECT_NEAR(out[static_cast<std::size_t>(j * lda + i)] / r(j, j), static_cast<double>(a(i, j)), 1e-14 * trace)
              << at << ", a(" << i << "," << j << ")";
      }
      // A zero pivot (rinv infinite) makes the trace NaN or infinite: never within a budget.
      rinv[0] = std::numeric_limits<double>::infinity();
      const std::vector<double> kept = acc;
      const double bad = ops_->gram_update(c, r.data(), c, rinv.data(), src.data(), m, out.data(), lda, acc.data(),
                                           std::numeric_limits<double>::max());
      EXPECT_FALSE(bad <= std::numeric_limits<double>::max()) << at;
      EXPECT_EQ(acc, kept) << at;
    }
}

TEST_P(Kernels, FilterPairEqualsTheSequentialFilterBlockAfterBlock) {
  // Orders 1..4 with real, complex and near-unit poles, four blocks in a row (state carried), in
  // place, against Filter::process on the whole signal.
  const std::vector<signal::TransferFunction> tfs{
      signal::TransferFunction({0.4}, {1.0, -0.6}),
      signal::TransferFunction({1.0, -1.0, 0.0}, {1.0, -1.2, 0.36}),
      signal::TransferFunction({0.01, 0.0, 0.0, 0.02}, {1.0, -2.1, 1.8, -0.648}),  // 0.9, 0.6 +- 0.6j
      signal::TransferFunction({1.0, 0.3, -0.2, 0.1, 0.05}, {1.0, -0.999, 0.0, 0.0, 0.0}),
      signal::TransferFunction({1.0, 0.0, 0.5}, {1.0, -1.6, 0.8}),
  };
  const long lanes = ops_->lanes, block = 16 * lanes * lanes;
  const std::vector<double> x1 = gaussian(static_cast<std::size_t>(4 * block), 21);
  const std::vector<double> x2 = gaussian(static_cast<std::size_t>(4 * block), 22);
  for (const auto& tf1 : tfs)
    for (const auto& tf2 : tfs) {
      std::vector<double> b1, a1, b2, a2;
      tf1.z_inverse_coefficients(b1, a1);
      tf2.z_inverse_coefficients(b2, a2);
      const int n1 = static_cast<int>(a1.size()) - 1, n2 = static_cast<int>(a2.size()) - 1;
      const long lane_len = block / lanes;
      std::vector<double> g1(static_cast<std::size_t>(lane_len * n1)), g2(static_cast<std::size_t>(lane_len * n2));
      LaneFilter f, h;
      prepare(f, b1.data(), a1.data(), n1, lane_len, g1.data());
      prepare(h, b2.data(), a2.data(), n2, lane_len, g2.data());
      std::vector<double> y1 = x1, y2 = x2, scratch(static_cast<std::size_t>(2 * block));
      for (long s = 0; s < 4 * block; s += block)
        ASSERT_TRUE(ops_->filter_pair(f, y1.data() + s, y1.data() + s, h, y2.data() + s, y2.data() + s,
                                      scratch.data()));
      const std::vector<double> r1 = signal::filter(tf1, x1), r2 = signal::filter(tf2, x2);
      double e1 = 0.0, e2 = 0.0, s1 = 0.0, s2 = 0.0;
      for (std::size_t k = 0; k < r1.size(); ++k) {
        e1 = std::max(e1, std::abs(y1[k] - r1[k]));
        e2 = std::max(e2, std::abs(y2[k] - r2[k]));
        s1 = std::max(s1, std::abs(r1[k]));
        s2 = std::max(s2, std::abs(r2[k]));
      }
      EXPECT_LT(e1, 1e-12 * s1) << tf1.to_string();
      EXPECT_LT(e2, 1e-12 * s2) << tf2.to_string();
      // The carried state is the sequential filter's final state.
      signal::Filter seq(tf1);
      std::vector<double> tmp = x1;
      seq.process(tmp);
      for (int i = 0; i < n1; ++i) EXPECT_NEAR(f.s[i], seq.state()[static_cast<std::size_t>(i)], 1e-12 * s1);
    }
}

TEST_P(Kernels, FilterPairAndAllFiniteReportEveryNanOrInf) {
  const long lanes = ops_->lanes, block = 4 * lanes * lanes, lane_len = block / lanes;
  const std::vector<double> b{0.0, 0.4}, a{1.0, -0.6};
  std::vector<double> g(static_cast<std::size_t>(lane_len)), scratch(static_cast<std::size_t>(2 * block));
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  for (double v : bad)
    for (long at : {0L, 1L, block / 2 + 3, block - 1}) {
      for (int which = 0; which < 2; ++which) {
        std::vector<double> x1(static_cast<std::size_t>(block), 1.0), x2 = x1, y1(x1.size()), y2(x1.size());
        (which == 0 ? x1 : x2)[static_cast<std::size_t>(at)] = v;
        LaneFilter f, h;
        prepare(f, b.data(), a.data(), 1, lane_len, g.data());
        prepare(h, b.data(), a.data(), 1, lane_len, g.data());
        EXPECT_FALSE(ops_->filter_pair(f, x1.data(), y1.data(), h, x2.data(), y2.data(), scratch.data()))
            << v << " at " << at;
      }
      for (long n : {at + 1, at + 37, 2 * block}) {
        std::vector<double> x(static_cast<std::size_t>(n), -0.0);
        x[static_cast<std::size_t>(at)] = v;
        EXPECT_FALSE(ops_->all_finite(x.data(), n)) << v << " at " << at << " of " << n;
      }
    }
  std::vector<double> fine = gaussian(1001, 3);
  fine[5] = std::numeric_limits<double>::max();
  fine[6] = -0.0;
  fine[7] = std::numeric_limits<double>::denorm_min();
  EXPECT_TRUE(ops_->all_finite(fine.data(), static_cast<long>(fine.size())));
}

INSTANTIATE_TEST_SUITE_P(EveryInstructionSet, Kernels, ::testing::Values("generic", "avx2", "avx512"),
                         [](const auto& p) { return p.param; });

}  // namespace
}  // namespace sintonia::vrft::kernels
