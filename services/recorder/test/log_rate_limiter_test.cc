#include "sintonia/recorder/log_rate_limiter.h"

#include <gtest/gtest.h>

namespace sintonia::recorder {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1000 * kMs;
const std::string kFull = "recorder: quad/roll: recording of quad/roll stopped: write /r/1.mcap: No space left on device";

TEST(LogRateLimiter, ARepeatedMessageTakesOneLinePerPeriodWithItsCount) {
  LogRateLimiter limiter(5 * kS);
  std::vector<std::pair<std::int64_t, std::string>> logged;
  for (std::int64_t i = 0; i < 200; ++i) {  // every 100 ms for 20 s
    for (auto& l : limiter.admit(kFull, i * 100 * kMs)) logged.emplace_back(i * 100 * kMs, l);
  }
  for (auto& l : limiter.flush(20 * kS)) logged.emplace_back(20 * kS, l);
  const std::vector<std::pair<std::int64_t, std::string>> expected{
      {0, kFull},
      {5 * kS, kFull + " (repeated 50 times)"},
      {10 * kS, kFull + " (repeated 50 times)"},
      {15 * kS, kFull + " (repeated 50 times)"},
      {20 * kS, kFull + " (repeated 49 times)"},  // 15.1 s .. 19.9 s, reported by flush
  };
  EXPECT_EQ(logged, expected);  // 1 + 50 + 50 + 50 + 49 = 200: every occurrence counted once
}

TEST(LogRateLimiter, DistinctMessagesAreLimitedApart) {
  LogRateLimiter limiter(1 * kS);
  EXPECT_EQ(limiter.admit("a", 0), (std::vector<std::string>{"a"}));
  EXPECT_EQ(limiter.admit("b", 10 * kMs), (std::vector<std::string>{"b"}));
  EXPECT_TRUE(limiter.admit("a", 20 * kMs).empty());
  EXPECT_TRUE(limiter.admit("a", 30 * kMs).empty());
  EXPECT_EQ(limiter.admit("b", 1010 * kMs), (std::vector<std::string>{"b"}));  // nothing held back
  EXPECT_EQ(limiter.flush(1 * kS), (std::vector<std::string>{"a (repeated 2 times)"}));
}

TEST(LogRateLimiter, FlushForgetsAQuietMessageSoItsNextOccurrenceIsLoggedAtOnce) {
  LogRateLimiter limiter(1 * kS);
  limiter.admit("a", 0);
  EXPECT_TRUE(limiter.flush(2 * kS).empty());  // nothing held: forgotten
  EXPECT_EQ(limiter.admit("a", 2 * kS + 1), (std::vector<std::string>{"a"}));
  EXPECT_TRUE(limiter.admit("a", 2 * kS + 2).empty());
  EXPECT_TRUE(limiter.flush(2 * kS + 3).empty());  // still within the period
}

TEST(LogRateLimiter, PastMaxMessagesTheOldestIsReportedAndForgotten) {
  LogRateLimiter limiter(1 * kS, 2);
  limiter.admit("a", 0);
  limiter.admit("a", 1);
  limiter.admit("b", 2);
  EXPECT_EQ(limiter.admit("c", 3), (std::vector<std::string>{"a", "c"}));  // a's one held repeat, then c
  EXPECT_EQ(limiter.admit("a", 4), (std::vector<std::string>{"a"}));       // b forgotten, nothing held
  EXPECT_TRUE(limiter.admit("c", 5).empty());
}

TEST(LogRateLimiter, BadParametersAreRefusedNamingThem) {
  EXPECT_THROW(
      {
        try {
          LogRateLimiter l(0);
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "period_ns must be > 0 (got 0)");
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_THROW(LogRateLimiter(kS, 0), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::recorder
