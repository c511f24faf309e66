#include "sintonia/recorder/gap_tracker.h"

#include <gtest/gtest.h>

namespace sintonia::recorder {
namespace {

struct Fixture {
  GapTracker t;
  std::vector<SeqAnomaly> a;
  std::vector<SeqRange> acc;
  // Stamps follow seq (1 ms per sample) unless given: a resend carries its original stamps.
  void feed(std::uint64_t first, std::uint64_t n) { t.observe(first, n, static_cast<std::int64_t>(first) * 1'000'000, a, acc); }
  void feed_at(std::uint64_t first, std::uint64_t n, std::int64_t stamp_ns) { t.observe(first, n, stamp_ns, a, acc); }
};

TEST(GapTracker, ContiguousBatchesHaveNoAnomalies) {
  Fixture f;
  for (std::uint64_t b = 0; b < 10; ++b) {
    f.feed(100 + 10 * b, 10);
    EXPECT_TRUE(f.a.empty());
    ASSERT_EQ(f.acc.size(), 1U);
    EXPECT_EQ(f.acc[0], (SeqRange{100 + 10 * b, 10}));
  }
  EXPECT_EQ(f.t.expected(), 100U);
  EXPECT_EQ(f.t.received(), 100U);
  EXPECT_EQ(f.t.missing(), 0U);
}

TEST(GapTracker, ASkippedBatchIsAGapWithItsExactRange) {
  Fixture f;
  f.feed(0, 10);
  f.feed(20, 10);
  ASSERT_EQ(f.a.size(), 1U);
  EXPECT_EQ(f.a[0], (SeqAnomaly{GapKind::kGap, {10, 10}, 10}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{20, 10}}));
  EXPECT_EQ(f.t.expected(), 30U);
  EXPECT_EQ(f.t.received(), 20U);
  EXPECT_EQ(f.t.missing(), 10U);
  EXPECT_EQ(f.t.gap_events(), 1U);
  EXPECT_EQ(f.t.open_gaps(), (std::vector<SeqRange>{{10, 10}}));
}

TEST(GapTracker, ALateBatchFillsItsGapAndIsRecorded) {
  Fixture f;
  f.feed(0, 10);
  f.feed(20, 10);
  f.feed(12, 5);  // fills 12..16 of the gap 10..19
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kLate, {12, 5}, 30}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{12, 5}}));
  EXPECT_EQ(f.t.missing(), 5U);
  EXPECT_EQ(f.t.late(), 5U);
  EXPECT_EQ(f.t.open_gaps(), (std::vector<SeqRange>{{10, 2}, {17, 3}}));
}

TEST(GapTracker, ARepeatedBatchIsADuplicateAndIsNotRecorded) {
  Fixture f;
  f.feed(0, 10);
  f.feed(5, 10);  // 5..9 seen, 10..14 new
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kDuplicate, {5, 5}, 10}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{10, 5}}));
  EXPECT_EQ(f.t.duplicates(), 5U);
  EXPECT_EQ(f.t.received(), 15U);
  EXPECT_EQ(f.t.missing(), 0U);
}

TEST(GapTracker, ABatchSpanningAGapAndSeenSamplesSplitsExactly) {
  Fixture f;
  f.feed(0, 10);
  f.feed(15, 5);   // gap 10..14
  f.feed(8, 14);   // 8,9 dup; 10..14 late; 15..19 dup; 20,21 new
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kDuplicate, {8, 2}, 20},
                                          {GapKind::kLate, {10, 5}, 20},
                                          {GapKind::kDuplicate, {15, 5}, 20}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{10, 5}, {20, 2}}));
  EXPECT_EQ(f.t.missing(), 0U);
  EXPECT_EQ(f.t.received(), 22U);
  EXPECT_EQ(f.t.expected(), 22U);
}

TEST(GapTracker, ABatchOlderThanTheFirstExtendsTheStreamBackwards) {
  Fixture f;
  f.feed(100, 10);
  f.feed(90, 5);  // 90..94 late, 95..99 now a gap
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kLate, {90, 5}, 110}, {GapKind::kGap, {95, 5}, 110}}));
  EXPECT_EQ(f.t.first_seq(), 90U);
  EXPECT_EQ(f.t.expected(), 20U);
  EXPECT_EQ(f.t.missing(), 5U);
  f.feed(95, 5);
  EXPECT_EQ(f.t.missing(), 0U);
}

TEST(GapTracker, ASeqResetWithNewerStampsIsAPublisherRestartAndIsRecorded) {
  Fixture f;
  f.feed(0, 10);
  f.feed(10, 10);
  f.feed(30, 10);  // gap 20..29 in the first run
  f.feed_at(0, 10, 1'000'000'000);  // seq back to 0, time moved on: restart
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kRestart, {0, 10}, 40}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{0, 10}}));
  EXPECT_EQ(f.t.restarts(), 1U);
  f.feed_at(10, 10, 1'010'000'000);
  EXPECT_TRUE(f.a.empty());
  EXPECT_EQ(f.t.expected(), 60U);  // 40 of the first run + 20 of the second
  EXPECT_EQ(f.t.received(), 50U);
  EXPECT_EQ(f.t.missing(), 10U);   // the first run's gap stays missing
  // A resend of the first run's batch (old stamps) after the restart is a duplicate, not a restart.
  f.feed_at(0, 10, 1'000'000'000);
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kDuplicate, {0, 10}, 20}}));
}

TEST(GapTracker, AResumedStreamCountsTheHoleSinceTheEarlierProcessAsAGap) {
  // The earlier process's file ends at seq 999 (stamped 999 ms); the restarted recorder's first
  // batch starts at seq 1655.
  Fixture f;
  f.t.resume(1000, 999'000'000);
  EXPECT_TRUE(f.t.started());
  f.feed(1655, 10);
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kGap, {1000, 655}, 1000}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{1655, 10}}));
  EXPECT_EQ(f.t.missing(), 655U);
  EXPECT_EQ(f.t.expected(), 665U);
  EXPECT_EQ(f.t.received(), 10U);
  EXPECT_EQ(f.t.gap_events(), 1U);
  EXPECT_EQ(f.t.open_gaps(), (std::vector<SeqRange>{{1000, 655}}));
}

TEST(GapTracker, AResumedStreamTakesResentSeqsBelowTheResumePointAsDuplicates) {
  Fixture f;
  f.t.resume(1000, 999'000'000);
  f.feed(990, 20);  // a resend of 990..999 (in the earlier file) and 1000..1009 new
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kDuplicate, {990, 10}, 1000}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{1000, 10}}));
  EXPECT_EQ(f.t.duplicates(), 10U);
  EXPECT_EQ(f.t.missing(), 0U);
  EXPECT_EQ(f.t.expected(), 10U);
}

TEST(GapTracker, AResumedStreamStillSeesAPublisherRestart) {
  Fixture f;
  f.t.resume(1000, 999'000'000);
  f.feed_at(0, 10, 5'000'000'000);  // seq back to 0, stamps after the earlier file's newest
  EXPECT_EQ(f.a, (std::vector<SeqAnomaly>{{GapKind::kRestart, {0, 10}, 1000}}));
  EXPECT_EQ(f.acc, (std::vector<SeqRange>{{0, 10}}));
  EXPECT_EQ(f.t.restarts(), 1U);
  EXPECT_EQ(f.t.missing(), 0U);
}

TEST(GapTracker, ResumeOnAStartedStreamIsRefused) {
  Fixture f;
  f.feed(0, 10);
  EXPECT_THROW(f.t.resume(1000, 0), std::logic_error);
}

}  // namespace
}  // namespace sintonia::recorder
