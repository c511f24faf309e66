#include "sintonia/plantsim/latency_histogram.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sintonia::plantsim {
namespace {

TEST(LatencyHistogram, IsExactBelow128NsAndEmptyIsZero) {
  LatencyHistogram h;
  EXPECT_EQ(h.value_at_rank(0), 0.0);
  for (std::int64_t v = 127; v >= 0; --v) h.add(v);
  h.add(-5);  // a clock read out of order counts as 0
  EXPECT_EQ(h.count(), 129);
  EXPECT_EQ(h.value_at_rank(0), 0.0);
  EXPECT_EQ(h.value_at_rank(1), 0.0);
  EXPECT_EQ(h.value_at_rank(64), 63.0);
  EXPECT_EQ(h.value_at_rank(128), 127.0);
  EXPECT_EQ(h.value_at_rank(1000), 127.0);  // clamped to the last rank
}

TEST(LatencyHistogram, ReportsTheMiddleOfTheBucket) {
  LatencyHistogram h;
  // 1,000,000 ns: 2^19 <= v < 2^20, buckets 2^12 = 4096 ns wide; v lies in [999424, 1003520).
  h.add(1'000'000);
  EXPECT_EQ(h.value_at_rank(0), 1'001'472.0);
  // [128, 256) is cut into 128 buckets 1 ns wide: 129 is [129, 130).
  LatencyHistogram g;
  g.add(129);
  EXPECT_EQ(g.value_at_rank(0), 129.5);
  // [256, 512): 2 ns wide; 257 is in [256, 258).
  LatencyHistogram k;
  k.add(257);
  EXPECT_EQ(k.value_at_rank(0), 257.0);
  // The largest value has the last bucket.
  LatencyHistogram m;
  m.add(INT64_MAX);
  EXPECT_GT(m.value_at_rank(0), 9.2e18);
}

// Order statistics of a spread of latencies agree with the exact ones to the bucket's half width
// (0.4 %), at the ranks the plant report uses.
TEST(LatencyHistogram, OrderStatisticsWithinHalfABucketOfTheExactOnes) {
  std::vector<std::int64_t> v;
  std::uint64_t x = 88172645463325252ULL;
  for (int i = 0; i < 100'000; ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    v.push_back(static_cast<std::int64_t>(20'000 + x % 2'000'000));  // 20 µs .. 2 ms
  }
  LatencyHistogram h;
  for (auto s : v) h.add(s);
  std::sort(v.begin(), v.end());
  const std::int64_t n = static_cast<std::int64_t>(v.size());
  for (std::int64_t rank : {std::int64_t{0}, n / 2, std::min(n - 1, n * 99 / 100), n - 1}) {
    const double exact = static_cast<double>(v[static_cast<std::size_t>(rank)]);
    EXPECT_LE(std::abs(h.value_at_rank(rank) - exact), exact / 256.0) << rank;
  }
}

}  // namespace
}  // namespace sintonia::plantsim
