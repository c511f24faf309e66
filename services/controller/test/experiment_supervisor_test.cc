#include "sintonia/controller/experiment_supervisor.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

AbortLimits limits(double lo, double hi, double sat_s, double dur_s) { return AbortLimits{lo, hi, sat_s, dur_s}; }

TEST(ExperimentSupervisor, FinishesOnTheLastSample) {
  ExperimentSupervisor s(limits(-1, 1, 0.1, 10.0), 0.01, 5);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(s.observe(k, 0.0, false).verdict, Verdict::kContinue) << k;
  const Decision d = s.observe(4, 0.0, false);
  EXPECT_EQ(d.verdict, Verdict::kFinished);
  EXPECT_EQ(d.reason, AbortReason::kNone);
  EXPECT_EQ(d.step, 4);
}

TEST(ExperimentSupervisor, EnvelopeTripsAtTheFirstSampleOutside) {
  ExperimentSupervisor s(limits(-1, 1, 0.1, 10.0), 0.01, 100);
  for (int k = 0; k < 37; ++k) ASSERT_EQ(s.observe(k, 1.0, false).verdict, Verdict::kContinue) << k;  // on the edge
  const Decision d = s.observe(37, 1.0000001, false);
  EXPECT_EQ(d.verdict, Verdict::kAborted);
  EXPECT_EQ(d.reason, AbortReason::kOutputEnvelope);
  EXPECT_EQ(d.step, 37);
  EXPECT_DOUBLE_EQ(d.value, 1.0000001);
  EXPECT_THAT(s.describe(), HasSubstr("outside envelope [-1, 1] at step 37"));
  // Sticky: later samples do not change the decision.
  EXPECT_EQ(s.observe(38, 0.0, false).step, 37);
}

TEST(ExperimentSupervisor, SaturationTripsWhenTheContinuousRunExceedsTheLimit) {
  // 0.03 s at 0.01 s = 3 samples allowed; saturated from k = 5 on → trips at k = 8 (4th sample).
  ExperimentSupervisor s(limits(-1, 1, 0.03, 10.0), 0.01, 100);
  EXPECT_EQ(s.saturation_limit_samples(), 3);
  for (int k = 0; k < 8; ++k) ASSERT_EQ(s.observe(k, 0.0, k >= 5).verdict, Verdict::kContinue) << k;
  const Decision d = s.observe(8, 0.0, true);
  EXPECT_EQ(d.reason, AbortReason::kSaturationTime);
  EXPECT_EQ(d.step, 8);
  EXPECT_NEAR(d.value, 0.04, 1e-15);
  EXPECT_THAT(s.describe(), HasSubstr("saturation"));
}

TEST(ExperimentSupervisor, SaturationRunResetsWhenLeavingSaturation) {
  ExperimentSupervisor s(limits(-1, 1, 0.03, 10.0), 0.01, 100);
  // Runs of 3 saturated samples separated by one free sample never trip.
  for (int k = 0; k < 40; ++k) ASSERT_EQ(s.observe(k, 0.0, k % 4 != 3).verdict, Verdict::kContinue) << k;
}

TEST(ExperimentSupervisor, ZeroSaturationTimeTripsOnFirstSaturatedSample) {
  ExperimentSupervisor s(limits(-1, 1, 0.0, 10.0), 0.01, 100);
  EXPECT_EQ(s.observe(0, 0.0, false).verdict, Verdict::kContinue);
  EXPECT_EQ(s.observe(1, 0.0, true).reason, AbortReason::kSaturationTime);
}

TEST(ExperimentSupervisor, DurationCapAbortsALongerSignal) {
  ExperimentSupervisor s(limits(-1, 1, 0.1, 0.5), 0.01, 100);
  for (int k = 0; k < 49; ++k) ASSERT_EQ(s.observe(k, 0.0, false).verdict, Verdict::kContinue) << k;
  const Decision d = s.observe(49, 0.0, false);
  EXPECT_EQ(d.reason, AbortReason::kDuration);
  EXPECT_EQ(d.step, 49);
}

TEST(ExperimentSupervisor, NonFiniteMeasurementAborts) {
  ExperimentSupervisor s(limits(-1, 1, 0.1, 10.0), 0.01, 100);
  EXPECT_EQ(s.observe(0, NAN, false).reason, AbortReason::kMeasurementInvalid);
}

TEST(ExperimentSupervisor, OperatorAbortIsReported) {
  ExperimentSupervisor s(limits(-1, 1, 0.1, 10.0), 0.01, 100);
  s.observe(0, 0.0, false);
  const Decision d = s.abort(1);
  EXPECT_EQ(d.reason, AbortReason::kOperator);
  EXPECT_THAT(s.describe(), HasSubstr("operator at step 1"));
}

TEST(ExperimentSupervisor, RejectsBadLimitsByName) {
  EXPECT_THROW(ExperimentSupervisor(limits(1, -1, 0.1, 1.0), 0.01, 10), std::invalid_argument);
  try {
    ExperimentSupervisor(limits(-1, 1, -0.1, 1.0), 0.01, 10);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("max_saturation_s must be finite and >= 0 (got -0.1)"));
  }
  try {
    ExperimentSupervisor(limits(-1, 1, 0.1, 1.0), 0.0, 10);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("ts_s"));
  }
}

}  // namespace
}  // namespace sintonia::controller
