// Issue 18: many jobs at once. A fleet of 50 rate loops in lockstep, the rate job on all of them at
// once, on each vendor: every job ends DONE with a lone job's gain. Prints the batch's wall time
// and each job's p50/p99 against a lone job measured in the same run (BENCHMARKS.md, "Many jobs").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sintonia/tuner/tune_args.h"
#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

using Clock = std::chrono::steady_clock;

wire::TuningRequest rate_job(const std::string& asset, const std::string& job_id) {
  std::vector<std::string> args = generic_job(job_id);
  args.erase(args.begin());  // "tune"
  wire::TuningRequest r = tuner::cli::parse_tune_args(with_flag(args, "--asset", asset), job_id).request;
  r.req.request_id = job_id;
  return r;
}

struct Outcome {
  wire::JobResult result;
  double seconds = 0;  // from the request to its result
};

// The rate job on every asset of a fleet of `n` at once: each job's result and time.
std::vector<Outcome> tune_all(const std::string& vendor, int n, double* wall_s) {
  System sys(vendor, vendor, vendor, rate_fleet(n));
  std::mutex mutex;
  std::map<std::string, Outcome> done;
  std::map<std::string, Clock::time_point> sent;
  st::Subscription<wire::JobResult> results(*sys.me, st::topics::job_results(), [&](const wire::JobResult& r) {
    std::lock_guard lock(mutex);
    const auto it = sent.find(r.job_id);
    if (it == sent.end() || done.count(r.job_id)) return;
    done[r.job_id] = {r, std::chrono::duration<double>(Clock::now() - it->second).count()};
  });
  st::Requester<wire::TuningRequest, wire::TuningReply> tuning(*sys.me, st::topics::kServiceTuning);
  EXPECT_TRUE(tuning.wait_for_service(30s));
  const auto start = Clock::now();
  for (int i = 1; i <= n; ++i) {
    const std::string job = "many-" + vendor + "-" + std::to_string(n) + "-" + std::to_string(i);
    {
      std::lock_guard lock(mutex);
      sent[job] = Clock::now();
    }
    const auto reply = tuning.call(rate_job("quad-t" + std::to_string(i), job), 30s);
    EXPECT_TRUE(reply && reply->rep.status == wire::ReplyStatus::STATUS_OK) << job << ": " << (reply ? reply->rep.reason : "no reply");
  }
  EXPECT_TRUE(st::wait_until([&] {
    std::lock_guard lock(mutex);
    return done.size() == static_cast<std::size_t>(n);
  }, 600s)) << done.size() << " of " << n << " jobs ended";
  *wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  sys.stop_all();
  std::vector<Outcome> out;
  for (auto& [job, o] : done) out.push_back(o);
  return out;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1];
}

void fifty_jobs_like_one(const std::string& vendor) {
  double lone_wall = 0, wall = 0;
  const auto lone = tune_all(vendor, 1, &lone_wall);
  ASSERT_EQ(lone.size(), 1u);
  ASSERT_EQ(lone[0].result.final_phase, wire::JobPhase::PHASE_DONE) << lone[0].result.reason;
  const double kp = lone[0].result.new_gains.values.at(0);
  constexpr int kJobs = 50;
  const auto many = tune_all(vendor, kJobs, &wall);
  std::vector<double> seconds;
  double worst = 0;
  int ok = 0;
  for (const auto& o : many) {
    seconds.push_back(o.seconds);
    if (o.result.final_phase != wire::JobPhase::PHASE_DONE) {
      ADD_FAILURE() << o.result.job_id << ": " << o.result.reason;
      continue;
    }
    ++ok;
    worst = std::max(worst, std::abs(o.result.new_gains.values.at(0) - kp) / kp);
  }
  EXPECT_EQ(ok, kJobs);
  std::printf("many jobs (%s): lone job %.2f s; %d jobs at once: %d DONE in %.2f s, per job p50 %.2f s, p99 %.2f s "
              "(%.2fx and %.2fx the lone job); worst relative gain difference %.3g\n",
              vendor.c_str(), lone[0].seconds, kJobs, ok, wall, percentile(seconds, 0.5), percentile(seconds, 0.99),
              percentile(seconds, 0.5) / lone[0].seconds, percentile(seconds, 0.99) / lone[0].seconds, worst);
  // As in the fleet cascades (fleet_cascade_test.cc): each experiment starts at whatever step its
  // command reaches the loop, so gains agree to the run-to-run band of one asset, not bit for bit.
  EXPECT_LT(worst, 1e-3);
}

TEST(ManyJobs, FastFiftyAtOnceTuneLikeOne) { fifty_jobs_like_one("fast"); }
TEST(ManyJobs, CycloneFiftyAtOnceTuneLikeOne) { fifty_jobs_like_one("cyclone"); }

}  // namespace
}  // namespace sintonia::testing::loops
