// Latencies counted in fixed memory: a log-linear histogram of nanosecond values, so that a
// plant stepped for days keeps the same footprint as one stepped for a second.
#pragma once

#include <array>
#include <cstdint>

namespace sintonia::plantsim {

// Values below 128 ns have a bucket each. Above, each power of two [2^e, 2^(e+1)) is cut into 128
// equal buckets, so a bucket spans at most 1/128 of its values (0.78 %). A quantile is reported
// as the middle of its bucket: within 0.4 % of the exact order statistic, exact below 128 ns.
class LatencyHistogram {
 public:
  // Negative values (a clock read out of order) count as 0.
  void add(std::int64_t ns);
  std::int64_t count() const { return count_; }
  // The value of rank `rank` (0-based, ascending; clamped to count() − 1), as the middle of its
  // bucket; 0 when empty.
  double value_at_rank(std::int64_t rank) const;

  static constexpr int kSubBits = 7;
  static constexpr int kSub = 1 << kSubBits;
  static constexpr int kBuckets = kSub + (63 - kSubBits) * kSub;

 private:
  std::array<std::int64_t, kBuckets> counts_{};
  std::int64_t count_ = 0;
};

}  // namespace sintonia::plantsim
