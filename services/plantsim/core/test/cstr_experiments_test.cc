#include "sintonia/plantsim/cstr_experiments.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/plantsim/cstr.h"

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

TEST(Cstr, EquilibriumInputInvertsTheEquilibrium) {
  EXPECT_DOUBLE_EQ(Cstr::equilibrium_input(0.25), 1.0);
  EXPECT_NEAR(Cstr::equilibrium_input(0.1), 6.4, 1e-12);
  EXPECT_NEAR(Cstr::equilibrium_input(0.4), 0.1, 1e-12);
  for (double y : {0.01, 0.1, 0.17, 0.25, 0.33, 0.4, 0.49})
    EXPECT_NEAR(Cstr::equilibrium(Cstr::equilibrium_input(y))(1), y, 1e-12) << "y = " << y;
  for (double y : {0.0, 0.5, -0.1, std::nan("")})
    EXPECT_THAT([y] { Cstr::equilibrium_input(y); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("y must be in (0, 0.5)")));
}

TEST(CstrExperiments, TestReferenceJumpsByPointZeroSixBetweenPointOneAndPointFour) {
  const auto r = cstr_test_reference();
  ASSERT_EQ(r.size(), 1100u);
  EXPECT_DOUBLE_EQ(r.front(), 0.10);
  EXPECT_DOUBLE_EQ(r[500], 0.40);
  EXPECT_DOUBLE_EQ(r.back(), 0.10);
  for (std::size_t k = 1; k < r.size(); ++k) {
    if (k % 100 == 0) EXPECT_NEAR(std::abs(r[k] - r[k - 1]), 0.06, 1e-12) << "k = " << k;
    else EXPECT_EQ(r[k], r[k - 1]) << "k = " << k;
  }
  EXPECT_EQ(cstr_test_reference(60).size(), 660u);
  EXPECT_THAT([] { cstr_test_reference(0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("samples_per_level")));
}

TEST(CstrExperiments, IdentificationInputZigzagsThroughTheRangeEverySixSeconds) {
  const auto u = cstr_identification_input();
  ASSERT_EQ(u.size(), 3600u);
  std::vector<double> levels;  // the equilibrium output of each 6 s hold
  for (std::size_t k = 0; k < u.size(); ++k) {
    if (k % 60 == 0) levels.push_back(Cstr::equilibrium(u[k])(1));
    else EXPECT_EQ(u[k], u[k - 1]) << "k = " << k;
  }
  ASSERT_EQ(levels.size(), 60u);
  const std::vector<double> first{0.1, 0.125, 0.1, 0.125, 0.15, 0.125, 0.15};
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_NEAR(levels[i], first[i], 1e-12) << "hold " << i;
  // 12 grid steps up at 3 holds each: 0.4 at hold 34, then down the same way.
  EXPECT_NEAR(levels[34], 0.4, 1e-12);
  EXPECT_NEAR(levels[35], 0.375, 1e-12);
  EXPECT_NEAR(*std::min_element(levels.begin(), levels.end()), 0.1, 1e-12);
  EXPECT_NEAR(*std::max_element(levels.begin(), levels.end()), 0.4, 1e-12);
  for (std::size_t i = 1; i < levels.size(); ++i) EXPECT_NEAR(std::abs(levels[i] - levels[i - 1]), 0.025, 1e-12);
  EXPECT_THAT([] { cstr_identification_input(0.0); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("step")));
  EXPECT_THAT([] { cstr_identification_input(0.31); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("step")));
  EXPECT_THAT([] { cstr_identification_input(0.025, 0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("hold_samples")));
  EXPECT_THAT([] { cstr_identification_input(0.025, 60, 0); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("n must")));
}

}  // namespace
}  // namespace sintonia::plantsim
