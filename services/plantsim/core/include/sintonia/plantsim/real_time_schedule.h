// Pure deadline bookkeeping for a plant run in real time at its own sampling period. The node
// reads the clock and sleeps; this class only computes from the times it is given.
#pragma once

#include <cstdint>

namespace sintonia::plantsim {

// What to do with the ticks whose release time has already passed after an overrun.
enum class OverrunPolicy {
  // Re-align to the grid: the next tick is the first one whose release time is >= now. The ticks
  // in between never run (counted in skipped_ticks); the plant's simulated time then lags the
  // wall clock by skipped_ticks·period.
  kSkip,
  // Run every tick: the next tick is released at once (its release time is in the past), so the
  // plant catches up with the wall clock over the following ticks. Every late tick is a miss.
  kCatchUp,
};

struct RealTimeCounters {
  std::int64_t completed_ticks = 0;    // ticks whose completion was reported
  std::int64_t missed_deadlines = 0;   // completions after the tick's deadline
  std::int64_t skipped_ticks = 0;      // ticks dropped by OverrunPolicy::kSkip
  std::int64_t max_lateness_ns = 0;    // worst completion time − deadline over the misses
  std::int64_t clock_anomalies = 0;    // completions reported with a time before the release
};

// Tick n of the schedule is released at r(n) = start_ns + n·period_ns and must complete by its
// deadline d(n) = r(n + 1) (one period). The node, for each tick:
//   sleep until next_release_ns(); do the tick's work; complete(now_ns).
// All times are integers in ns from one monotonic clock chosen by the node.
class RealTimeSchedule {
 public:
  struct Outcome {
    bool missed = false;             // the tick just completed missed its deadline
    std::int64_t lateness_ns = 0;    // now − deadline when missed, else 0
    std::int64_t skipped = 0;        // ticks dropped now (kSkip only)
    std::int64_t next_tick = 0;      // index of the tick to run next
    std::int64_t next_release_ns = 0;  // when to run it (may be <= now: run at once)
  };

  // Throws std::invalid_argument naming "period_ns" unless period_ns > 0.
  RealTimeSchedule(std::int64_t period_ns, std::int64_t start_ns,
                   OverrunPolicy policy = OverrunPolicy::kSkip);
  // period_ns = round(ts_s·1e9). Throws std::invalid_argument naming "ts_s" unless
  // 1e-9 <= ts_s <= 9.2e9 (finite, at least 1 ns, representable).
  static RealTimeSchedule from_ts_s(double ts_s, std::int64_t start_ns,
                                    OverrunPolicy policy = OverrunPolicy::kSkip);

  // Reports that the current tick finished at now_ns and moves to the next tick. Never throws,
  // no allocation. now_ns before the current release is counted as a clock anomaly and treated as
  // on time.
  Outcome complete(std::int64_t now_ns);
  // The run ends before the first release at or after end_ns: a late completion near the end
  // counts as skipped only the ticks released before it (default: no end).
  void end_at(std::int64_t end_ns) { end_ns_ = end_ns; }

  std::int64_t period_ns() const { return period_ns_; }
  std::int64_t tick() const { return tick_; }                   // the tick to run now/next
  std::int64_t release_ns(std::int64_t n) const { return start_ns_ + n * period_ns_; }
  std::int64_t next_release_ns() const { return release_ns(tick_); }
  std::int64_t deadline_ns() const { return release_ns(tick_ + 1); }
  const RealTimeCounters& counters() const { return counters_; }
  OverrunPolicy policy() const { return policy_; }

 private:
  std::int64_t period_ns_;
  std::int64_t start_ns_;
  OverrunPolicy policy_;
  std::int64_t tick_ = 0;
  std::int64_t end_ns_ = INT64_MAX;
  RealTimeCounters counters_;
};

}  // namespace sintonia::plantsim
