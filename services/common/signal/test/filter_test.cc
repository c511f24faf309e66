#include "sintonia/signal/filter.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace sintonia::signal {
namespace {

TEST(Filter, FirstOrderImpulseResponseIsDelayedGeometric) {
  const TransferFunction h({0.5}, {1.0, -0.9});  // y(k+1) = 0.9 y(k) + 0.5 x(k)
  std::vector<double> x(6, 0.0);
  x[0] = 1.0;
  const auto y = filter(h, x);
  EXPECT_DOUBLE_EQ(y[0], 0.0);
  for (int k = 1; k < 6; ++k) EXPECT_NEAR(y[static_cast<std::size_t>(k)], 0.5 * std::pow(0.9, k - 1), 1e-15);
}

TEST(Filter, InitialStateContinuesAcrossBlocks) {
  const TransferFunction h({0.2, 0.1}, {1.0, -1.2, 0.5});
  std::vector<double> x(50);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = std::sin(0.3 * static_cast<double>(k));
  const auto whole = filter(h, x);
  std::vector<double> zf;
  const auto first = filter(h, std::span<const double>(x).first(20), {}, &zf);
  const auto second = filter(h, std::span<const double>(x).subspan(20), zf);
  for (std::size_t k = 0; k < 20; ++k) EXPECT_DOUBLE_EQ(first[k], whole[k]);
  for (std::size_t k = 20; k < 50; ++k) EXPECT_NEAR(second[k - 20], whole[k], 1e-14);
}

TEST(Filter, SteadyStateInitialConditionGivesConstantOutput) {
  const TransferFunction h({0.3, 0.1}, {1.0, -0.5, 0.06});
  Filter f(h);
  f.set_steady_state(2.0);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(f.step(2.0), 2.0 * h.dc_gain(), 1e-13);
}

TEST(Filter, RejectsImproperTransferFunctionAndBadState) {
  EXPECT_THROW(Filter(TransferFunction({1.0, 0.0, 0.0}, {1.0, -0.5})), std::invalid_argument);
  Filter f(TransferFunction({1.0}, {1.0, -0.5}));
  const std::vector<double> s(3, 0.0);
  EXPECT_THROW(f.set_state(s), std::invalid_argument);
}

// process() and process_with() use order-specialised loops: they must be bitwise identical to step().
TEST(Filter, BlockProcessingIsBitwiseIdenticalToStep) {
  const std::vector<TransferFunction> hs{
      TransferFunction::gain(0.7),
      TransferFunction({0.5}, {1.0, -0.9}),
      TransferFunction({0.2, 0.1}, {1.0, -1.2, 0.5}),
      TransferFunction({0.1, 0.2, 0.3, 0.05}, {1.0, -0.5, 0.2, -0.1}),
      TransferFunction({1.0, 0.0, 0.0, 0.0, 0.1}, {1.0, -0.3, 0.2, 0.0, 0.01}),
      TransferFunction({0.3, 0.0, 0.1, 0.0, 0.0, 0.2}, {1.0, -0.2, 0.1, 0.0, 0.0, 0.05})};
  std::vector<double> x(97);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = std::sin(0.3 * static_cast<double>(k)) + 0.01 * static_cast<double>(k);
  for (std::size_t i = 0; i < hs.size(); ++i) {
    Filter ref(hs[i]), blk(hs[i]);
    std::vector<double> expected(x.size()), got(x);
    for (std::size_t k = 0; k < x.size(); ++k) expected[k] = ref.step(x[k]);
    blk.process(std::span<double>(got).first(40));  // two blocks: the state carries over
    blk.process(std::span<double>(got).subspan(40));
    for (std::size_t k = 0; k < x.size(); ++k) ASSERT_EQ(got[k], expected[k]) << "order " << hs[i].den().size() - 1 << ", k = " << k;
    for (std::size_t j = 0; j < hs.size(); ++j) {
      Filter f1(hs[i]), f2(hs[j]), r2(hs[j]);
      std::vector<double> a(x), b(x), eb(x.size());
      for (std::size_t k = 0; k < x.size(); ++k) eb[k] = r2.step(x[k]);
      f1.process_with(std::span<double>(a).first(50), f2, std::span<double>(b).first(50));
      f1.process_with(std::span<double>(a).subspan(50), f2, std::span<double>(b).subspan(50));
      for (std::size_t k = 0; k < x.size(); ++k) {
        ASSERT_EQ(a[k], expected[k]) << "pair " << i << "," << j << " k = " << k;
        ASSERT_EQ(b[k], eb[k]) << "pair " << i << "," << j << " k = " << k;
      }
    }
  }
}

}  // namespace
}  // namespace sintonia::signal
