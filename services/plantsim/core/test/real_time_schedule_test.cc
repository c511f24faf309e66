#include "sintonia/plantsim/real_time_schedule.h"

#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

TEST(RealTimeSchedule, OnTimeTicksFollowTheGrid) {
  RealTimeSchedule s(1'000'000, 5'000);  // 1 ms period from t = 5 µs
  for (int n = 0; n < 100; ++n) {
    EXPECT_EQ(s.tick(), n);
    EXPECT_EQ(s.next_release_ns(), 5'000 + n * 1'000'000);
    EXPECT_EQ(s.deadline_ns(), 5'000 + (n + 1) * 1'000'000);
    // work takes 0.3 ms; the deadline itself counts as on time
    const auto out = s.complete(n == 50 ? s.deadline_ns() : s.next_release_ns() + 300'000);
    EXPECT_FALSE(out.missed);
    EXPECT_EQ(out.next_tick, n + 1);
    EXPECT_EQ(out.next_release_ns, 5'000 + (n + 1) * 1'000'000);
  }
  EXPECT_EQ(s.counters().completed_ticks, 100);
  EXPECT_EQ(s.counters().missed_deadlines, 0);
  EXPECT_EQ(s.counters().skipped_ticks, 0);
}

TEST(RealTimeSchedule, SkipPolicyCountsTheMissAndRealignsToTheGrid) {
  RealTimeSchedule s(1000, 0, OverrunPolicy::kSkip);
  s.complete(500);  // tick 0 on time
  // tick 1 (release 1000, deadline 2000) completes at 4200: one miss, lateness 2200; ticks 2, 3
  // and 4 were due at 2000, 3000, 4000 and are dropped; the next is tick 5 at 5000
  const auto out = s.complete(4200);
  EXPECT_TRUE(out.missed);
  EXPECT_EQ(out.lateness_ns, 2200);
  EXPECT_EQ(out.skipped, 3);
  EXPECT_EQ(out.next_tick, 5);
  EXPECT_EQ(out.next_release_ns, 5000);
  // completing exactly on a grid point: that tick is released now, none skipped beyond it
  const auto out2 = s.complete(7000);  // tick 5, deadline 6000
  EXPECT_TRUE(out2.missed);
  EXPECT_EQ(out2.skipped, 1);  // tick 6
  EXPECT_EQ(out2.next_tick, 7);
  EXPECT_EQ(out2.next_release_ns, 7000);
  EXPECT_EQ(s.counters().missed_deadlines, 2);
  EXPECT_EQ(s.counters().skipped_ticks, 4);
  EXPECT_EQ(s.counters().max_lateness_ns, 2200);
}

TEST(RealTimeSchedule, ALateTickAtTheEndSkipsOnlyTheTicksOfTheRun) {
  RealTimeSchedule s(1000, 0, OverrunPolicy::kSkip);
  s.end_at(10'000);  // ticks 0..9
  for (int k = 0; k < 7; ++k) s.complete(k * 1000 + 100);
  // tick 7 completes at 54 500, far past the end: ticks 8 and 9 are skipped, not 8..54
  const auto out = s.complete(54'500);
  EXPECT_TRUE(out.missed);
  EXPECT_EQ(out.skipped, 2);
  EXPECT_GE(out.next_release_ns, 10'000);  // the node stops here
  EXPECT_EQ(s.counters().completed_ticks + s.counters().skipped_ticks, 10);
}

TEST(RealTimeSchedule, CatchUpPolicyRunsEveryTickAndCountsEachLateOne) {
  RealTimeSchedule s(1000, 0, OverrunPolicy::kCatchUp);
  auto out = s.complete(3500);  // tick 0, deadline 1000: late by 2500
  EXPECT_TRUE(out.missed);
  EXPECT_EQ(out.skipped, 0);
  EXPECT_EQ(out.next_tick, 1);
  EXPECT_EQ(out.next_release_ns, 1000);  // in the past: run at once
  out = s.complete(3600);                // tick 1, deadline 2000
  EXPECT_TRUE(out.missed);
  out = s.complete(3700);                // tick 2, deadline 3000
  EXPECT_TRUE(out.missed);
  out = s.complete(3800);                // tick 3, deadline 4000: caught up
  EXPECT_FALSE(out.missed);
  EXPECT_EQ(out.next_release_ns, 4000);
  EXPECT_EQ(s.counters().missed_deadlines, 3);
  EXPECT_EQ(s.counters().skipped_ticks, 0);
  EXPECT_EQ(s.counters().max_lateness_ns, 2500);
}

TEST(RealTimeSchedule, CompletionBeforeReleaseIsAClockAnomaly) {
  RealTimeSchedule s(1000, 10'000);
  const auto out = s.complete(9'000);
  EXPECT_FALSE(out.missed);
  EXPECT_EQ(s.counters().clock_anomalies, 1);
  EXPECT_EQ(out.next_tick, 1);
}

TEST(RealTimeSchedule, FromTsRoundsToNanoseconds) {
  EXPECT_EQ(RealTimeSchedule::from_ts_s(0.0041, 0).period_ns(), 4'100'000);
  EXPECT_EQ(RealTimeSchedule::from_ts_s(1.0 / 21600.0, 0).period_ns(), 46'296);
  EXPECT_THAT([] { RealTimeSchedule::from_ts_s(0.0, 0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("ts_s")));
  EXPECT_THAT([] { RealTimeSchedule::from_ts_s(std::nan(""), 0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("ts_s")));
  EXPECT_THAT([] { RealTimeSchedule(0, 0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("period_ns")));
}

}  // namespace
}  // namespace sintonia::plantsim
