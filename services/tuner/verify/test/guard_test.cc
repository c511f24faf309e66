// Guarded-trial monitor (divergence, saturation, non-finite) and the UPS RMS envelopes.
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/tuner/guard.h"

namespace sintonia::tuner {
namespace {

GuardOptions opts() {
  GuardOptions o;
  o.ts_s = 0.01;
  o.divergence_ratio = 4.0;
  o.u_min = -1.0;
  o.u_max = 1.0;
  o.max_saturation_s = 0.05;
  return o;
}

TEST(GuardedTrialMonitor, ContinuesWhenTrackingMatchesThePreJobTrial) {
  GuardedTrialMonitor m(opts(), std::vector<double>(100, 0.1));
  for (int k = 0; k < 100; ++k) EXPECT_EQ(m.step(1.0, 0.9, 0.5).decision, GuardDecision::kContinue);
  EXPECT_NEAR(m.cumulative_error_sq(), 1.0, 1e-12);
  EXPECT_NEAR(m.cumulative_baseline_sq(), 1.0, 1e-12);
}

TEST(GuardedTrialMonitor, RollsBackOnDivergenceAtTheExactSample) {
  // e = 0.1 for 50 samples, then 1.0: sum e^2 = 0.5 + (k - 49) exceeds 4 * 0.01 (k + 1) first at k = 51.
  GuardedTrialMonitor m(opts(), std::vector<double>(200, 0.1));
  GuardVerdict v;
  std::size_t k = 0;
  for (; k < 200; ++k) {
    v = m.step(1.0, k < 50 ? 0.9 : 0.0, 0.5);
    if (v.decision == GuardDecision::kRollback) break;
  }
  EXPECT_EQ(v.decision, GuardDecision::kRollback);
  EXPECT_EQ(v.sample, 51u);
  EXPECT_EQ(k, 51u);
  EXPECT_EQ(v.reason.rfind("divergence:", 0), 0u) << v.reason;
  EXPECT_EQ(m.step(1.0, 1.0, 0.0).decision, GuardDecision::kRollback);  // latched
}

TEST(GuardedTrialMonitor, RollsBackAfterMaxSaturationTime) {
  // u at the limit from sample 10: 6 samples x 0.01 s > 0.05 s first at sample 15.
  GuardedTrialMonitor m(opts(), std::vector<double>(100, 0.5));
  GuardVerdict v;
  for (std::size_t k = 0; k < 100 && v.decision == GuardDecision::kContinue; ++k)
    v = m.step(1.0, 0.9, k >= 10 ? 1.0 : 0.2);
  EXPECT_EQ(v.sample, 15u);
  EXPECT_EQ(v.reason, "saturation: u at its limit longer than max_saturation_s");
}

TEST(GuardedTrialMonitor, RollsBackOnNonFiniteAndOutputLimit) {
  GuardedTrialMonitor m(opts(), std::vector<double>(10, 0.1));
  EXPECT_EQ(m.step(1.0, std::numeric_limits<double>::quiet_NaN(), 0.0).reason, "divergence: non-finite signal");
  auto o = opts();
  o.output_limit = 2.0;
  GuardedTrialMonitor m2(o, std::vector<double>(10, 10.0));
  EXPECT_EQ(m2.step(0.0, 2.5, 0.0).reason, "output limit: |y| > output_limit");
}

TEST(GuardedTrialMonitor, RejectsBadOptionsNamingTheField) {
  auto o = opts();
  o.ts_s = -1.0;
  try {
    GuardedTrialMonitor m(o, std::vector<double>{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("ts_s must be > 0", 0), 0u);
  }
}

TEST(GuardedTrialMonitor, PredictedBaselineFollowsTheModel) {
  // T = 0.5/(z - 0.5) on a unit step: e_pred = 1, 0.5, 0.25, ... (sum of squares 4/3); a trial
  // that tracks like T never trips, one whose output stays at 0 trips when k + 1 > 4 * 4/3 (k = 5).
  const signal::TransferFunction t({0.5}, {1.0, -0.5});
  GuardedTrialMonitor good(opts(), t);
  double y = 0.0;
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(good.step(1.0, y, 0.0).decision, GuardDecision::kContinue) << k;
    y = 0.5 * y + 0.5;
  }
  EXPECT_NEAR(good.cumulative_baseline_sq(), 4.0 / 3.0, 1e-12);
  GuardedTrialMonitor bad(opts(), t);
  GuardVerdict v;
  for (int k = 0; k < 100 && v.decision == GuardDecision::kContinue; ++k) v = bad.step(1.0, 0.0, 0.0);
  EXPECT_EQ(v.sample, 5u);
}

TEST(GuardedTrialMonitor, PredictedBaselineCanStartAtRestAtTheFirstMeasurement) {
  // A loop resting at y = 0.1 (an operating point) with a unit step on top: r = 1.1, y(0) = 0.1.
  // From rest at 0 the predicted error would start at 1.1, 0.55, ... (sum 1.1^2 * 4/3); from rest
  // at y(0) it is the step's own 1, 0.5, 0.25, ... (sum 4/3).
  const signal::TransferFunction t({0.5}, {1.0, -0.5});
  GuardOptions o = opts();
  o.rest_at_first_measurement = true;
  GuardedTrialMonitor at_rest(o, t);
  GuardedTrialMonitor from_zero(opts(), t);
  double y = 0.1;
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(at_rest.step(1.1, y, 0.0).decision, GuardDecision::kContinue) << k;
    from_zero.step(1.1, y, 0.0);
    y = 0.5 * y + 0.5 * 1.1;
  }
  EXPECT_NEAR(at_rest.cumulative_baseline_sq(), 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(from_zero.cumulative_baseline_sq(), 1.21 * 4.0 / 3.0, 1e-12);
}

TEST(SlidingRms, SineOverOneCycleIsAmplitudeOverSqrt2) {
  const std::size_t n = 360;  // 60 Hz at 21.6 kHz
  std::vector<double> v(3 * n);
  for (std::size_t k = 0; k < v.size(); ++k)
    v[k] = 179.6 * std::sin(2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n));
  const auto r = sliding_rms(v, n);
  for (std::size_t k = n; k < v.size(); ++k) ASSERT_NEAR(r[k], 179.6 / std::sqrt(2.0), 1e-9) << k;
}

// RMS trace at 1 kHz: nominal before the step at 30 ms, `dip` until t_recover, then `after`.
std::vector<double> trace(double dip, double t_recover_s, double after, double t_end_s = 3.0) {
  std::vector<double> r;
  for (int k = 0; k * 1e-3 < t_end_s; ++k) {
    const double t = k * 1e-3;
    r.push_back(127.0 * (t < 0.03 ? 1.0 : (t < t_recover_s ? dip : after)));
  }
  return r;
}

TEST(VoltageEnvelope, AcceptsTheThesisSizedDeviation) {
  const auto res = check_voltage_envelope(trace(0.993, 0.05, 1.0), 1e-3, 127.0, 0.03);
  EXPECT_TRUE(res.ok) << res.reason;
  EXPECT_NEAR(res.worst_deviation_pct, 0.7, 1e-9);
  EXPECT_NEAR(res.value_pct_after_2s, 100.0, 1e-12);
}

TEST(VoltageEnvelope, ReportsEachBandsWorstValue) {
  // 95 % until 0.2 s (inside the first 100 ms and 70 ms beyond), then 104 % to the end.
  const auto res = check_voltage_envelope(trace(0.95, 0.2, 1.04), 1e-3, 127.0, 0.03);
  EXPECT_TRUE(res.ok) << res.reason;
  EXPECT_NEAR(res.worst_deviation_first_100ms_pct, 5.0, 1e-9);
  EXPECT_NEAR(res.worst_deviation_after_100ms_pct, 5.0, 1e-9);
  EXPECT_NEAR(res.min_pct_after_2s, 104.0, 1e-9);
  EXPECT_NEAR(res.max_pct_after_2s, 104.0, 1e-9);
  // Only the second band after the recovery: 2 % deviation.
  const auto late = check_voltage_envelope(trace(0.95, 0.12, 0.98), 1e-3, 127.0, 0.03);
  EXPECT_NEAR(late.worst_deviation_first_100ms_pct, 5.0, 1e-9);
  EXPECT_NEAR(late.worst_deviation_after_100ms_pct, 2.0, 1e-9);
}

TEST(VoltageEnvelope, Ieee944IsNotJudgedOnATraceShorterThanTwoSecondsAfterTheStep) {
  const auto res = check_voltage_envelope(trace(0.993, 0.05, 1.0, 1.5), 1e-3, 127.0, 0.03);
  EXPECT_TRUE(res.ok) << res.reason;
  EXPECT_TRUE(std::isnan(res.min_pct_after_2s));
  EXPECT_TRUE(std::isnan(res.max_pct_after_2s));
}

TEST(VoltageEnvelope, IecThirtyPercentAtOnce) {
  const auto res = check_voltage_envelope(trace(0.65, 0.05, 1.0), 1e-3, 127.0, 0.03);
  EXPECT_FALSE(res.ok);
  EXPECT_EQ(res.reason.rfind("IEC 62040-3: RMS 65.00 % of nominal at t = 0.0300 s (step + 0.0000 s), band +/-30 %", 0),
            0u)
      << res.reason;
}

TEST(VoltageEnvelope, IecTenPercentAfter100ms) {
  // 85 % is inside +/-30 % but still outside +/-10 % at step + 100 ms (t = 0.130 s).
  const auto res = check_voltage_envelope(trace(0.85, 0.15, 1.0), 1e-3, 127.0, 0.03);
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.reason.find("at t = 0.1300 s (step + 0.1000 s), band +/-10 % after 100 ms"), std::string::npos)
      << res.reason;
}

TEST(VoltageEnvelope, Ieee944HighSideAfter2s) {
  // 107 % is inside IEC's +/-10 % but above IEEE 944's 106 % from step + 2 s (t = 2.030 s).
  const auto res = check_voltage_envelope(trace(0.95, 0.2, 1.07), 1e-3, 127.0, 0.03);
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.reason.find("IEEE 944: RMS 107.00 % of nominal at t = 2.0300 s"), std::string::npos) << res.reason;
}

}  // namespace
}  // namespace sintonia::tuner
