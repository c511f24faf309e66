#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/vrft/streaming_least_squares.h"
#include "sintonia/vrft/vrft.h"
#include "test_util.h"

namespace sintonia::vrft {
namespace {

using signal::Poly;
using signal::TransferFunction;
using testing::lti_experiment;
using testing::random_steps;

const TransferFunction kG({0.5}, {1.0, -0.9});
const TransferFunction kTd({0.4}, {1.0, -0.6});

TEST(StandardVrft, RecoversIdealPiExactlyFromNoiseFreeData) {
  // G = 0.5/(z-0.9), Td = 0.4/(z-0.6): C = 0.8(z-0.9)/(z-1) = 0.72 + 0.08 z/(z-1).
  const auto e = lti_experiment(kG, random_steps(2000, 7));
  const control::PiController pi;
  for (const auto& l : {Prefilter::td_one_minus_td(), Prefilter::unity(), Prefilter::td_squared_normalized(),
                        Prefilter::custom(TransferFunction({0.3}, {1.0, -0.7})), Prefilter::spectral(6)}) {
    const VrftResult r = design_standard({e}, kTd, pi.basis(), l);
    ASSERT_TRUE(r.ok()) << to_string(l.kind) << ": " << r.reason;
    ASSERT_EQ(r.rho.size(), 2);
    EXPECT_NEAR(r.rho(0), 0.72, 1e-9) << to_string(l.kind);
    EXPECT_NEAR(r.rho(1), 0.08, 1e-9) << to_string(l.kind);
    EXPECT_LT(r.diagnostics.j_vr, 1e-20) << to_string(l.kind);
    EXPECT_EQ(r.diagnostics.rank, 2u);
    EXPECT_TRUE(std::isfinite(r.diagnostics.condition_number));
  }
}

TEST(StandardVrft, DropsLastReldegRowsOfEachExperiment) {
  const auto e = lti_experiment(kG, random_steps(1000, 3));
  const control::PiController pi;
  // L = 1: the Td^-1 advance of r = 1 is not cancelled, so one row per experiment is dropped.
  const VrftResult r1 = design_standard({e, e}, kTd, pi.basis(), Prefilter::unity());
  EXPECT_EQ(r1.diagnostics.rows_dropped_per_experiment, 1u);
  EXPECT_EQ(r1.diagnostics.samples_used, 2u * 999u);
  // L = Td(1-Td) contains Td: L (1-Td)/Td = (1-Td)^2 is causal, no row is dropped.
  const VrftResult r2 = design_standard({e}, kTd, pi.basis(), Prefilter::td_one_minus_td());
  EXPECT_EQ(r2.diagnostics.rows_dropped_per_experiment, 0u);
  EXPECT_EQ(r2.diagnostics.samples_used, 1000u);
}

TEST(StandardVrft, MultiExperimentFiltersEachExperimentFromRest) {
  // Two experiments that each start at rest: exact recovery needs the filters reset at the boundary
  // (concatenating the raw signals would couple the second start to the first run's state).
  const control::PiController pi;
  const auto a = lti_experiment(kG, random_steps(700, 11));
  const auto b = lti_experiment(kG, random_steps(500, 12));
  const VrftResult r = design_standard({a, b}, kTd, pi.basis(), Prefilter::unity());
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_NEAR(r.rho(0), 0.72, 1e-9);
  EXPECT_NEAR(r.rho(1), 0.08, 1e-9);
  // The same samples glued into one experiment are not consistent with zero initial conditions at
  // the joint, and the exact fit is lost.
  Experiment glued = a;
  glued.u.insert(glued.u.end(), b.u.begin(), b.u.end());
  glued.y.insert(glued.y.end(), b.y.begin(), b.y.end());
  const VrftResult g = design_standard({glued}, kTd, pi.basis(), Prefilter::unity());
  EXPECT_GT(g.diagnostics.j_vr, 1e-8);
}

TEST(StandardVrft, RelativeDegreeTwoModelWithPidClass) {
  // G = 0.1 (z + 0.5)/((z - 0.9)(z - 0.7)); ideal C for Td = G C/(1 + G C) with C a PID.
  const TransferFunction g({0.1, 0.05}, signal::poly_mul({1.0, -0.9}, {1.0, -0.7}));
  const control::PidController c0(1.1, 0.2, 0.4);
  const TransferFunction td = TransferFunction::feedback(c0.transfer_function() * g).minreal(1e-9);
  const auto e = lti_experiment(g, random_steps(3000, 5));
  const VrftResult r = design_standard({e}, td, control::PidController().basis(), Prefilter::unity());
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_NEAR(r.rho(0), 1.1, 1e-8);
  EXPECT_NEAR(r.rho(1), 0.2, 1e-8);
  EXPECT_NEAR(r.rho(2), 0.4, 1e-8);
}

TEST(StreamingLeastSquares, MatchesDenseQrAcrossBlockBoundaries) {
  const std::size_t n = 1237, p = 4;
  Eigen::MatrixXd a(n, p);
  Eigen::VectorXd b(n);
  std::mt19937 gen(1);
  std::normal_distribution<double> d;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < p; ++j) a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = d(gen);
    b(static_cast<Eigen::Index>(i)) = d(gen);
  }
  StreamingLeastSquares ls(p, 100);
  std::vector<double> row(p);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < p; ++j) row[j] = a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    ls.add_row(row, b(static_cast<Eigen::Index>(i)));
  }
  const Eigen::VectorXd x = ls.solve();
  const Eigen::VectorXd xr = a.householderQr().solve(b);
  EXPECT_LT((x - xr).norm(), 1e-12);
  EXPECT_NEAR(ls.residual_sum_squares(x), (b - a * xr).squaredNorm(), 1e-9);
  EXPECT_EQ(ls.rows(), n);
}

TEST(StandardVrft, WarnsAboutControllerZeroWithNegativeRealPart) {
  // Ideal controller of G = 0.5/(z - 0.9) for a Td with a zero: C = Td/(G(1 - Td)) is a PID-class
  // controller whose zeros lie in the left half plane.
  const control::PidController c0(-0.1, 0.2, 0.03);
  const TransferFunction td = TransferFunction::feedback(c0.transfer_function() * kG).minreal(1e-9);
  const auto e = lti_experiment(kG, random_steps(2000, 9));
  const VrftResult r = design_standard({e}, td, control::PidController().basis(), Prefilter::unity());
  ASSERT_TRUE(r.ok()) << r.reason;
  bool warned = false;
  for (const auto& w : r.diagnostics.warnings) warned |= w.find("negative real part") != std::string::npos;
  const auto z = c0.transfer_function().zeros();
  bool has_negative = false;
  for (int i = 0; i < z.size(); ++i) has_negative |= z[i].real() < 0;
  ASSERT_TRUE(has_negative) << "test premise: the ideal PID has a zero with Re < 0";
  EXPECT_TRUE(warned);
  Options strict;
  strict.reject_bad_zeros = true;
  const VrftResult rj = design_standard({e}, td, control::PidController().basis(), Prefilter::unity(), strict);
  EXPECT_EQ(rj.status, Status::kRejected);
}

}  // namespace
}  // namespace sintonia::vrft

namespace sintonia::vrft {
namespace {

TEST(StandardVrft, SharedFilterFastPathEqualsPerColumnFilters) {
  // A basis with a common denominator takes the shared-IIR path; the same controller written with
  // different denominators per element takes the per-column path. Both must agree to rounding.
  const auto e = testing::lti_experiment(kG, testing::random_steps(3000, 17));
  const std::vector<TransferFunction> mixed{TransferFunction(), TransferFunction({1.0, 0.0}, {1.0, -1.0})};
  for (const auto& l : {Prefilter::td_one_minus_td(), Prefilter::unity()}) {
    const VrftResult fast = design_standard({e}, kTd, control::PiController().basis(), l);
    const VrftResult slow = design_standard({e}, kTd, mixed, l);
    ASSERT_TRUE(fast.ok() && slow.ok());
    EXPECT_NEAR(fast.rho(0), slow.rho(0), 1e-11);
    EXPECT_NEAR(fast.rho(1), slow.rho(1), 1e-11);
    EXPECT_EQ(fast.diagnostics.samples_used, slow.diagnostics.samples_used);
    EXPECT_NEAR(slow.rho(0), 0.72, 1e-9);
  }
}

// The velocity-form basis sum rho_i z^(p-i) / (z^(p-1) (z-1)) (first) has columns that are the
// shared signal delayed (handed to the QR as views) and a target filtered in lanes; written with
// element 0 reduced to z/(z-1) (second), the same class takes the per-column path.
std::pair<std::vector<TransferFunction>, std::vector<TransferFunction>> velocity_bases(int p) {
  std::vector<TransferFunction> fast;
  Poly den{1.0, -1.0};
  for (int i = 1; i < p; ++i) den.push_back(0.0);
  for (int i = 0; i < p; ++i) {
    Poly num(static_cast<std::size_t>(p - i) + 1, 0.0);
    num[0] = 1.0;
    fast.emplace_back(num, den);
  }
  std::vector<TransferFunction> slow = fast;
  slow[0] = TransferFunction({1.0, 0.0}, {1.0, -1.0});
  return {fast, slow};
}

TEST(StandardVrft, DelayedColumnViewsAndLaneFiltersEqualThePerColumnPath) {
  // Noisy data, two experiments with partial last blocks, and skipped initial rows.
  const auto [fast, slow] = velocity_bases(6);
  std::vector<Experiment> exps;
  for (auto [n, seed] : {std::pair<std::size_t, unsigned>{3000, 5}, {1537, 6}}) {
    Experiment e = lti_experiment(kG, random_steps(n, seed, 3));
    std::mt19937 gen(seed + 100);
    std::normal_distribution<double> noise(0.0, 0.01);
    for (double& v : e.y) v += noise(gen);
    exps.push_back(e);
  }
  Options opt;
  opt.skip_initial_rows = 5;
  const VrftResult b = design_standard(exps, kTd, slow, Prefilter::td_one_minus_td(), opt);
  ASSERT_TRUE(b.ok()) << b.reason;
  // 512 rows: lane filters and views; 100 and 7 (not whole tiles, odd): sequential filters, views
  // with a tail.
  for (std::size_t block : {512u, 100u, 7u}) {
    opt.block_rows = block;
    const VrftResult a = design_standard(exps, kTd, fast, Prefilter::td_one_minus_td(), opt);
    ASSERT_TRUE(a.ok()) << a.reason;
    EXPECT_EQ(a.diagnostics.samples_used, 3000u + 1537u - 2 * 5u);
    EXPECT_EQ(a.diagnostics.samples_used, b.diagnostics.samples_used);
    EXPECT_LT((a.rho - b.rho).norm(), 1e-9 * b.rho.norm()) << "block " << block;
    EXPECT_NEAR(a.diagnostics.j_vr, b.diagnostics.j_vr, 1e-9 * b.diagnostics.j_vr) << "block " << block;
    EXPECT_NEAR(a.diagnostics.condition_number, b.diagnostics.condition_number,
                1e-6 * b.diagnostics.condition_number);
  }
}

// y filtered by b/a (z^-1 coefficients, a[0] = 1, equal lengths) in long double: a reference.
std::vector<long double> filter_long_double(const std::vector<long double>& b, const std::vector<long double>& a,
                                            const std::vector<double>& x) {
  const std::size_t n = a.size() - 1;
  std::vector<long double> s(n, 0.0L), y(x.size());
  for (std::size_t t = 0; t < x.size(); ++t) {
    y[t] = b[0] * x[t] + s[0];
    for (std::size_t i = 0; i + 1 < n; ++i) s[i] = s[i + 1] + b[i + 1] * x[t] - a[i + 1] * y[t];
    s[n - 1] = b[n] * x[t] - a[n] * y[t];
  }
  return y;
}

TEST(StandardVrft, RepeatedSlowPolesKeepTheSharedPathAccurate) {
  // Td = k/((z-p1)(z-p2)), p1 = 0.99117, p2 = 0.9566, unit DC gain: L = Td(1-Td) and the shared
  // filter of y, w = (1-Td)^2 z/(z-1), have each pole twice. Lane filters lose about 1e-6 relative
  // on them (each chunk's response to its initial state cancels a DF2T state far larger than the
  // output), so the engine must filter them sequentially: blocks of 512 rows (lane-sized) must give
  // what blocks of 100 (never lanes) give, and both the long-double least-squares solution.
  const double p1 = 0.99117, p2 = 0.9566;
  const TransferFunction td({(1.0 - p1) * (1.0 - p2)}, signal::poly_from_roots({p1, p2}));
  const auto fast = velocity_bases(4).first;
  Experiment e = lti_experiment(kG, random_steps(8192, 9, 40));
  std::mt19937 gen(10);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (double& v : e.y) v += noise(gen);
  Options opt;
  opt.block_rows = 512;
  const VrftResult a = design_standard({e}, td, fast, Prefilter::td_one_minus_td(), opt);
  opt.block_rows = 100;
  const VrftResult b = design_standard({e}, td, fast, Prefilter::td_one_minus_td(), opt);
  ASSERT_TRUE(a.ok()) << a.reason;
  ASSERT_TRUE(b.ok()) << b.reason;
  EXPECT_LT((a.rho - b.rho).norm(), 1e-9 * b.rho.norm()) << a.rho.transpose() << " vs " << b.rho.transpose();
  // Reference: with q = z^-1, d = (1 - p1 q)(1 - p2 q) and r = p1 + p2 - 1 (so 1-Td = (1-q)(1-r q)/d),
  // w = (1-q)(1-r q)^2 / d^2, L = k q^2 (1-q)(1-r q) / d^2, columns w delayed by 0..3.
  using LD = long double;
  const LD r = static_cast<LD>(p1) + p2 - 1, k = (1.0L - p1) * (1.0L - p2);
  const LD d1 = -(static_cast<LD>(p1) + p2), d2 = static_cast<LD>(p1) * p2;
  const std::vector<LD> den{1, 2 * d1, d1 * d1 + 2 * d2, 2 * d1 * d2, d2 * d2};  // d^2
  const std::vector<LD> wn{1, -(1 + 2 * r), r * (2 + r), -r * r, 0};          // (1-q)(1-r q)^2
  const std::vector<LD> ln{0, 0, k, -k * (1 + r), k * r};                      // k q^2 (1-q)(1-r q)
  const auto w = filter_long_double(wn, den, e.y), ul = filter_long_double(ln, den, e.u);
  const auto n = static_cast<Eigen::Index>(e.u.size());
  Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic> phi(n, 4);
  Eigen::Matrix<LD, Eigen::Dynamic, 1> target(n);
  for (Eigen::Index t = 0; t < n; ++t) {
    for (Eigen::Index i = 0; i < 4; ++i) phi(t, i) = t >= i ? w[static_cast<std::size_t>(t - i)] : 0.0L;
    target(t) = ul[static_cast<std::size_t>(t)];
  }
  const Eigen::VectorXd ref = phi.householderQr().solve(target).cast<double>();
  // The condition number is about 1.4e4; the shared path is 7e-9 off, lanes were 6e-7 off.
  EXPECT_LT((a.rho - ref).norm(), 5e-8 * ref.norm()) << a.rho.transpose() << " vs " << ref.transpose();
}

}  // namespace
}  // namespace sintonia::vrft

namespace sintonia::vrft {
namespace {

TEST(StandardVrft, SpectralPrefilterUsesReferenceSpectrumWhenGiven) {
  auto e = testing::lti_experiment(kG, testing::random_steps(2000, 23));
  const auto l_flat = resolve_prefilter(Prefilter::spectral(4), kTd, {e});
  e.r = testing::random_steps(2000, 24, 40);  // a slower intended reference than the excitation
  const auto l_r = resolve_prefilter(Prefilter::spectral(4), kTd, {e});
  // Phi_r changes |L|: compare the gains at low frequency relative to high frequency.
  const double ratio_flat = std::abs(l_flat.freq_response(0.05)) / std::abs(l_flat.freq_response(1.0));
  const double ratio_r = std::abs(l_r.freq_response(0.05)) / std::abs(l_r.freq_response(1.0));
  EXPECT_GT(ratio_r, 2.0 * ratio_flat);
  const VrftResult r = design_standard({e}, kTd, control::PiController().basis(), Prefilter::spectral(4));
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_NEAR(r.rho(0), 0.72, 1e-9);
  EXPECT_NEAR(r.rho(1), 0.08, 1e-9);
}

}  // namespace
}  // namespace sintonia::vrft
