#include "sintonia/plantsim/latency_histogram.h"

#include <algorithm>
#include <bit>

namespace sintonia::plantsim {
namespace {

constexpr int kSubBits = LatencyHistogram::kSubBits;
constexpr int kSub = LatencyHistogram::kSub;

int bucket_of(std::uint64_t v) {
  if (v < static_cast<std::uint64_t>(kSub)) return static_cast<int>(v);
  const int shift = (63 - std::countl_zero(v)) - kSubBits;  // 2^(shift + kSubBits) <= v < twice that
  return kSub + shift * kSub + static_cast<int>((v >> shift) - kSub);
}

// The middle of a bucket's values [low, low + width); a bucket below kSub holds one value.
double middle_of(int index) {
  if (index < kSub) return index;
  const int shift = (index - kSub) / kSub;
  const double width = static_cast<double>(std::uint64_t{1} << shift);
  return (kSub + (index - kSub) % kSub) * width + 0.5 * width;
}

}  // namespace

void LatencyHistogram::add(std::int64_t ns) {
  ++counts_[static_cast<std::size_t>(bucket_of(static_cast<std::uint64_t>(std::max<std::int64_t>(ns, 0))))];
  ++count_;
}

double LatencyHistogram::value_at_rank(std::int64_t rank) const {
  if (count_ == 0) return 0.0;
  rank = std::clamp<std::int64_t>(rank, 0, count_ - 1);
  std::int64_t seen = 0;
  for (int i = 0; i < kBuckets; ++i) {
    seen += counts_[static_cast<std::size_t>(i)];
    if (seen > rank) return middle_of(i);
  }
  return 0.0;  // not reached: the counts sum to count_
}

}  // namespace sintonia::plantsim
