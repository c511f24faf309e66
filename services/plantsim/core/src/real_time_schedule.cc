#include "sintonia/plantsim/real_time_schedule.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sintonia/plantsim/check.h"

namespace sintonia::plantsim {

RealTimeSchedule::RealTimeSchedule(std::int64_t period_ns, std::int64_t start_ns,
                                   OverrunPolicy policy)
    : period_ns_(period_ns), start_ns_(start_ns), policy_(policy) {
  if (period_ns <= 0) {
    throw std::invalid_argument("period_ns must be > 0 (got " + std::to_string(period_ns) + ")");
  }
}

RealTimeSchedule RealTimeSchedule::from_ts_s(double ts_s, std::int64_t start_ns,
                                             OverrunPolicy policy) {
  detail::require_in_range("ts_s", ts_s, 1e-9, 9.2e9);
  return RealTimeSchedule(std::llround(ts_s * 1e9), start_ns, policy);
}

RealTimeSchedule::Outcome RealTimeSchedule::complete(std::int64_t now_ns) {
  Outcome out;
  ++counters_.completed_ticks;
  if (now_ns < next_release_ns()) ++counters_.clock_anomalies;
  const std::int64_t deadline = deadline_ns();
  if (now_ns > deadline) {
    out.missed = true;
    out.lateness_ns = now_ns - deadline;
    ++counters_.missed_deadlines;
    if (out.lateness_ns > counters_.max_lateness_ns) counters_.max_lateness_ns = out.lateness_ns;
  }
  if (out.missed && policy_ == OverrunPolicy::kSkip) {
    // first tick m with release(m) >= now: m = ceil((now − start)/period); m > tick_ + 1 here
    const auto first_at_or_after = [&](std::int64_t t) {
      const std::int64_t elapsed = t - start_ns_;
      return elapsed / period_ns_ + (elapsed % period_ns_ != 0 ? 1 : 0);
    };
    const std::int64_t m = first_at_or_after(now_ns);
    const std::int64_t counted = end_ns_ == INT64_MAX ? m : std::min(m, first_at_or_after(end_ns_));
    out.skipped = std::max<std::int64_t>(0, counted - (tick_ + 1));
    counters_.skipped_ticks += out.skipped;
    tick_ = m;
  } else {
    ++tick_;
  }
  out.next_tick = tick_;
  out.next_release_ns = next_release_ns();
  return out;
}

}  // namespace sintonia::plantsim
