#include "sintonia/log/log.h"

#include <gtest/gtest.h>

namespace sintonia::log {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

TEST(RateLimiter, AdmitsTheBurstThenCountsUntilTheWindowEnds) {
  RateLimiter r(3, 10 * kS);
  for (int i = 0; i < 3; ++i) {
    const auto v = r.admit("disk full", i * kS);
    EXPECT_TRUE(v.emit) << i;
    EXPECT_EQ(v.dropped_before, 0u);
  }
  for (int i = 3; i < 10; ++i) EXPECT_FALSE(r.admit("disk full", i * kS).emit) << i;  // 7 dropped
  const auto next = r.admit("disk full", 10 * kS);  // the window opened at 0 ends at 10 s
  EXPECT_TRUE(next.emit);
  EXPECT_EQ(next.dropped_before, 7u);
  EXPECT_EQ(r.admit("disk full", 11 * kS).dropped_before, 0u);  // the count went with that line
}

TEST(RateLimiter, CountsEachTextOnItsOwn) {
  RateLimiter r(1, 10 * kS);
  EXPECT_TRUE(r.admit("a", 0).emit);
  EXPECT_FALSE(r.admit("a", 1).emit);
  EXPECT_TRUE(r.admit("b", 2).emit);
  EXPECT_FALSE(r.admit("b", 3).emit);
  EXPECT_FALSE(r.admit("a", 10 * kS - 1).emit);
  const auto a = r.admit("a", 10 * kS);
  EXPECT_TRUE(a.emit);
  EXPECT_EQ(a.dropped_before, 2u);
}

TEST(RateLimiter, ForgetsEndedWindowsWhenFull) {
  RateLimiter r(1, 10 * kS, 2);
  EXPECT_TRUE(r.admit("a", 0).emit);
  EXPECT_FALSE(r.admit("a", 1).emit);
  EXPECT_TRUE(r.admit("b", 5 * kS).emit);
  EXPECT_TRUE(r.admit("c", 10 * kS).emit);  // full: "a" (ended) is forgotten, "b" kept
  EXPECT_FALSE(r.admit("b", 11 * kS).emit);
  const auto a = r.admit("a", 12 * kS);  // forgotten: its dropped count went with it
  EXPECT_TRUE(a.emit);
  EXPECT_EQ(a.dropped_before, 0u);
}

TEST(FormatLine, PrefixesThePriorityOnlyForTheJournal) {
  EXPECT_EQ(format_line(Level::kError, "tuner: x", 0, true), "<3>tuner: x\n");
  EXPECT_EQ(format_line(Level::kWarning, "w", 0, true), "<4>w\n");
  EXPECT_EQ(format_line(Level::kInfo, "i", 0, true), "<6>i\n");
  EXPECT_EQ(format_line(Level::kDebug, "d", 0, true), "<7>d\n");
  EXPECT_EQ(format_line(Level::kError, "tuner: x", 0, false), "tuner: x\n");
  EXPECT_EQ(format_line(Level::kError, "x", 4, false), "x (4 identical lines dropped before this one)\n");
}

TEST(NamesStream, MatchesDeviceAndInodeExactly) {
  EXPECT_TRUE(names_stream("8:12345", 8, 12345));
  EXPECT_FALSE(names_stream("8:12345", 8, 12346));
  EXPECT_FALSE(names_stream("9:12345", 8, 12345));
  EXPECT_FALSE(names_stream("8:12345x", 8, 12345));
  EXPECT_FALSE(names_stream("", 8, 12345));
  EXPECT_FALSE(names_stream(nullptr, 8, 12345));
}

}  // namespace
}  // namespace sintonia::log
