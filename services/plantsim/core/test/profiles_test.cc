#include "sintonia/plantsim/profiles.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

TEST(SinusoidProfile, LpvIdentificationProfileSpansPointFourToOnePointSix) {
  const auto p = SinusoidProfile::lpv_identification();
  EXPECT_EQ(p.period_s(), 90.0);
  EXPECT_DOUBLE_EQ(p.at_sample(0), 1.0);
  EXPECT_DOUBLE_EQ(p.at_time(22.5), 1.6);
  EXPECT_NEAR(p.at_sample(225), 1.0, 1e-14);  // t = 45 s
  EXPECT_DOUBLE_EQ(p.at_time(67.5), 0.4);
  double lo = 10, hi = -10;
  for (int k = 0; k < 1350; ++k) {
    lo = std::min(lo, p.at_sample(k));
    hi = std::max(hi, p.at_sample(k));
  }
  EXPECT_GE(lo, 0.4);
  EXPECT_LE(hi, 1.6);
  EXPECT_NEAR(lo, 0.4, 1e-3);
  EXPECT_NEAR(hi, 1.6, 1e-3);
}

TEST(SinusoidProfile, LpvTestProfileHasPeriodEightySeconds) {
  const auto p = SinusoidProfile::lpv_test();
  EXPECT_DOUBLE_EQ(p.at_sample(100), 1.6);  // t = 20 s, a quarter period
  EXPECT_NEAR(p.at_sample(400), p.at_sample(0), 1e-14);
}

TEST(SinusoidProfile, BadArgumentsThrowNamingTheField) {
  EXPECT_THAT([] { SinusoidProfile(1.0, 0.0, 1.0, 0.1); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("lo")));
  EXPECT_THAT([] { SinusoidProfile(0.0, 1.0, 0.0, 0.1); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("period_s")));
  EXPECT_THAT([] { SinusoidProfile(0.0, 1.0, 1.0, -0.1); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("ts_s")));
}

TEST(LoadStepSchedule, AdmittanceChangesAtTheGivenSamples) {
  const auto s = LoadStepSchedule::step_and_back(0.0, 0.2, 648, 1296);
  EXPECT_EQ(s.admittance_at(0), 0.0);
  EXPECT_EQ(s.admittance_at(647), 0.0);
  EXPECT_EQ(s.admittance_at(648), 0.2);
  EXPECT_EQ(s.admittance_at(1295), 0.2);
  EXPECT_EQ(s.admittance_at(1296), 0.0);
  EXPECT_EQ(s.admittance_at(1000000), 0.0);
  EXPECT_EQ(s.distinct_admittances(), (std::vector<double>{0.0, 0.2}));
  EXPECT_EQ(LoadStepSchedule::sample_of_time(0.030, 21600.0), 648);
}

TEST(LoadStepSchedule, ConstantLoadHasOneAdmittance) {
  const LoadStepSchedule s(0.2);
  EXPECT_EQ(s.admittance_at(12345), 0.2);
  EXPECT_EQ(s.distinct_admittances().size(), 1u);
}

TEST(OneMinusCosineGust, PeaksAtMidDuration) {
  const OneMinusCosineGust g(2.0, 1.0, 4.0);
  EXPECT_EQ(g.at_time(0.5), 0.0);
  EXPECT_DOUBLE_EQ(g.at_time(3.0), 2.0);
  EXPECT_NEAR(g.at_time(2.0), 1.0, 1e-15);
  EXPECT_EQ(g.at_time(5.5), 0.0);
}

}  // namespace
}  // namespace sintonia::plantsim
