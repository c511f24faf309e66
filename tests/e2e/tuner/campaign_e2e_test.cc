// Issue 18's campaign: `sintonia campaign` over 10 rate loops in lockstep (rate_fleet), two of which
// cannot run the recipe's experiment (their loop allows an amplitude of 0.5, the recipe asks 1), so
// their jobs fail deterministically. Canary, waves of 3, failure budget 1, the failing wave rolled
// back: quad-t3 fails within the budget (wave 1), quad-t6 spends it (wave 2). Then the same
// command resumes from its journal, with the budget raised to 2 (the two are known bad): it skips
// the assets DONE in the journal and finishes the rest. And a tuner restart during the canary.
#include <gtest/gtest.h>

#include <algorithm>

#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

using Clock = std::chrono::steady_clock;

const std::vector<std::string> kFailing{"quad-t3", "quad-t6"};

std::string asset(int i) { return "quad-t" + std::to_string(i); }

// rate_fleet(10) with the failing assets' experiments limited below the recipe's amplitude.
SystemOptions campaign_fleet() {
  SystemOptions o = rate_fleet(10);
  for (const auto& a : kFailing) {
    const auto section = o.conf.find("[loop " + a + " rate]");
    const std::string limit = "experiment_max_amplitude = 2";
    const auto at = o.conf.find(limit, section);
    EXPECT_NE(at, std::string::npos);
    o.conf.replace(at, limit.size(), "experiment_max_amplitude = 0.5");
  }
  return o;
}

// generic_job()'s recipe without what the campaign sets per asset (--asset, --job-id) or itself (--json).
std::vector<std::string> campaign_command(const std::string& dir, const std::string& budget) {
  std::vector<std::string> args{"campaign", "--id", "camp", "--canary", asset(1), "--wave-size", "3",
                                "--failure-budget", budget, "--rollback-failing-wave", "--journal",
                                dir + "/campaign.journal", "--report", dir + "/campaign", "--json", "--assets"};
  std::string list;
  for (int i = 1; i <= 10; ++i) list += (i == 1 ? "" : ",") + asset(i);
  args.push_back(list);
  const std::vector<std::string> job = generic_job("unused");
  for (std::size_t i = 1; i < job.size(); ++i) {
    if (job[i] == "--asset" || job[i] == "--job-id") {
      ++i;
      continue;
    }
    if (job[i] != "--json") args.push_back(job[i]);
  }
  return args;
}

// When the test participant first saw each job's status, and its result.
class JobTimes {
 public:
  explicit JobTimes(st::Transport& t)
      : status_(t, st::topics::job_status(),
                [this](const wire::JobStatus& s) {
                  std::lock_guard lock(mutex_);
                  first_status_.emplace(s.job_id, Clock::now());
                }),
        results_(t, st::topics::job_results(), [this](const wire::JobResult& r) {
          std::lock_guard lock(mutex_);
          result_.emplace(r.job_id, Clock::now());
        }) {}
  std::optional<Clock::time_point> first_status(const std::string& job) { return find(first_status_, job); }
  std::optional<Clock::time_point> result(const std::string& job) { return find(result_, job); }

 private:
  std::optional<Clock::time_point> find(const std::map<std::string, Clock::time_point>& m, const std::string& job) {
    std::lock_guard lock(mutex_);
    const auto it = m.find(job);
    if (it == m.end()) return std::nullopt;
    return it->second;
  }
  std::mutex mutex_;
  std::map<std::string, Clock::time_point> first_status_, result_;
  st::Subscription<wire::JobStatus> status_;
  st::Subscription<wire::JobResult> results_;
};

const Json& asset_entry(const Json& report, const std::string& a) {
  for (const Json& e : report.at("assets"))
    if (e.at("asset") == a) return e;
  static const Json none;
  ADD_FAILURE() << "no " << a << " in the report";
  return none;
}

// Every job of wave w + 1 started after every job of wave w ended (the canary is wave 0).
void expect_waves_in_order(JobTimes& times, const Json& report) {
  std::map<int, std::vector<std::string>> jobs;
  for (const Json& e : report.at("assets"))
    if (!e.at("from_journal").get<bool>() && e.at("wave").get<int>() >= 0)
      jobs[e.at("wave").get<int>()].push_back(e.at("job_id").get<std::string>());
  for (auto it = jobs.begin(); std::next(it) != jobs.end(); ++it) {
    for (const auto& ended : it->second) {
      const auto end = times.result(ended);
      ASSERT_TRUE(end) << ended;
      for (const auto& next : std::next(it)->second) {
        const auto start = times.first_status(next);
        ASSERT_TRUE(start) << next;
        EXPECT_GT(*start, *end) << next << " (wave " << std::next(it)->first << ") started before " << ended
                                << " (wave " << it->first << ") ended";
      }
    }
  }
}

struct Live {
  std::uint64_t version = 0;
  double kp = 0;
};

Live live(System& sys, const std::string& a) {
  const auto g = sys.states->get(a + "/rate");
  EXPECT_TRUE(g) << a;
  return g ? Live{g->active.version, g->active.values.at(0)} : Live{};
}

TEST(Campaign, FastStopsWhenTheBudgetIsSpentRollsTheWaveBackAndResumesFromItsJournal) {
  const auto t0 = Clock::now();
  System sys("fast", "fast", "fast", campaign_fleet());
  JobTimes times(*sys.me);
  const double kp0 = live(sys, asset(1)).kp;  // every asset starts on kRateConf's gain, version 1
  for (int i = 1; i <= 10; ++i) {
    EXPECT_EQ(live(sys, asset(i)).version, 1u);
    EXPECT_EQ(live(sys, asset(i)).kp, kp0);
  }
  const std::string dir = sys.dir.path();

  // The first run: canary quad-t1; wave 1 t2 t3 t4 (t3 fails: 1, within the budget); wave 2 t5 t6
  // t7 (t6 fails: 2 > 1) -> t5 and t7 rolled back; wave 3 (t8 t9 t10) never starts.
  const auto t1 = Clock::now();
  auto first = sys.sintonia(campaign_command(dir, "1"));
  std::printf("campaign (canary, 2 waves of 3, rollback of 2 loops): %.2f s\n",
              std::chrono::duration<double>(Clock::now() - t1).count());
  EXPECT_EQ(first.code, 1) << first.out << first.err;
  const Json report = document(slurp(dir + "/campaign/report.json"));
  ASSERT_FALSE(report.is_discarded()) << first.out << first.err;
  EXPECT_EQ(document(first.out), report);  // --json prints the report
  EXPECT_EQ(report.at("failures"), 2);
  EXPECT_EQ(report.at("stopped"), "failure budget spent in wave 2: 2 failed (quad-t3, quad-t6), budget 1");
  const std::map<std::string, std::pair<int, std::string>> expected{
      {asset(1), {0, "DONE"}},        {asset(2), {1, "DONE"}},   {asset(3), {1, "FAILED"}},
      {asset(4), {1, "DONE"}},        {asset(5), {2, "ROLLED_BACK"}}, {asset(6), {2, "FAILED"}},
      {asset(7), {2, "ROLLED_BACK"}}, {asset(8), {-1, "NOT_STARTED"}}, {asset(9), {-1, "NOT_STARTED"}},
      {asset(10), {-1, "NOT_STARTED"}}};
  for (const auto& [a, want] : expected) {
    const Json& e = asset_entry(report, a);
    EXPECT_EQ(e.at("wave"), want.first) << a;
    EXPECT_EQ(e.at("outcome"), want.second) << a;
  }
  for (const auto& a : kFailing) {
    const Json& e = asset_entry(report, a);
    EXPECT_EQ(e.at("final_phase"), "PHASE_FAILED") << a;
    EXPECT_NE(e.at("reason").get<std::string>().find("max_amplitude = 0.5"), std::string::npos) << e.dump();
  }
  const std::string md = slurp(dir + "/campaign/report.md");
  EXPECT_NE(md.find("| quad-t6 | 2 | FAILED | PHASE_FAILED |"), std::string::npos) << md;
  expect_waves_in_order(times, report);

  // The gains: waves 0 and 1 keep what they committed; wave 2's are back on their pre-campaign
  // values (a rollback is a new version with the old values); the failed and unstarted are untouched.
  EXPECT_TRUE(st::wait_until([&] { return live(sys, asset(5)).version == 3 && live(sys, asset(7)).version == 3; }, 10s));
  for (const int i : {1, 2, 4}) {
    EXPECT_EQ(live(sys, asset(i)).version, 2u) << asset(i);
    EXPECT_EQ(live(sys, asset(i)).kp, asset_entry(report, asset(i)).at("new_gains").at("values").at("kp").get<double>());
    EXPECT_NE(live(sys, asset(i)).kp, kp0) << asset(i);
  }
  for (const int i : {5, 7}) {
    EXPECT_EQ(live(sys, asset(i)).version, 3u) << asset(i);
    EXPECT_EQ(live(sys, asset(i)).kp, kp0) << asset(i);
    EXPECT_EQ(sys.states->get(asset(i) + "/rate")->history, (std::vector<std::uint64_t>{1, 2, 3})) << asset(i);
    EXPECT_NE(asset_entry(report, asset(i)).at("rollback").get<std::string>().find("rate v2 -> values of v1"),
              std::string::npos);
  }
  for (const int i : {3, 6, 8, 9, 10}) {
    EXPECT_EQ(live(sys, asset(i)).version, 1u) << asset(i);
    EXPECT_EQ(live(sys, asset(i)).kp, kp0) << asset(i);
  }
  for (const int i : {8, 9, 10}) EXPECT_FALSE(times.first_status("camp-" + asset(i) + "-1")) << asset(i);
  // 7 finished jobs and 2 rollbacks.
  const std::string journal = slurp(dir + "/campaign.journal");
  EXPECT_EQ(std::count(journal.begin(), journal.end(), '\n'), 9);

  // The same command again, budget 2: t1 t2 t4 are DONE in the journal and skipped (no canary: it
  // passed); the rest run in waves t3 t5 t6, t7 t8 t9, t10.
  const auto t2 = Clock::now();
  auto again = sys.sintonia(campaign_command(dir, "2"));
  std::printf("resumed campaign (3 skipped, waves of 3, 3 and 1): %.2f s\n",
              std::chrono::duration<double>(Clock::now() - t2).count());
  EXPECT_EQ(again.code, 1) << again.out << again.err;  // two failures, within the budget
  const Json resumed = document(slurp(dir + "/campaign/report.json"));
  ASSERT_FALSE(resumed.is_discarded()) << again.err;
  EXPECT_EQ(resumed.at("stopped"), "");
  EXPECT_EQ(resumed.at("failures"), 2);
  for (const int i : {1, 2, 4}) {
    const Json& e = asset_entry(resumed, asset(i));
    EXPECT_TRUE(e.at("from_journal").get<bool>()) << asset(i);
    EXPECT_EQ(e.at("outcome"), "DONE");
    EXPECT_EQ(e.at("job_id"), "camp-" + asset(i) + "-1");
    EXPECT_FALSE(times.first_status("camp-" + asset(i) + "-2")) << asset(i) << " ran again";
    EXPECT_EQ(live(sys, asset(i)).version, 2u);
  }
  const std::map<std::string, std::pair<int, std::string>> rerun{
      {asset(3), {0, "FAILED"}}, {asset(5), {0, "DONE"}}, {asset(6), {0, "FAILED"}}, {asset(7), {1, "DONE"}},
      {asset(8), {1, "DONE"}},   {asset(9), {1, "DONE"}}, {asset(10), {2, "DONE"}}};
  for (const auto& [a, want] : rerun) {
    const Json& e = asset_entry(resumed, a);
    EXPECT_FALSE(e.at("from_journal").get<bool>()) << a;
    EXPECT_EQ(e.at("wave"), want.first) << a;
    EXPECT_EQ(e.at("outcome"), want.second) << a;
  }
  EXPECT_EQ(asset_entry(resumed, asset(5)).at("job_id"), "camp-quad-t5-2");
  EXPECT_EQ(asset_entry(resumed, asset(8)).at("job_id"), "camp-quad-t8-1");
  expect_waves_in_order(times, resumed);
  EXPECT_TRUE(st::wait_until([&] { return live(sys, asset(10)).version == 2; }, 10s));
  for (const int i : {5, 7}) EXPECT_EQ(live(sys, asset(i)).version, 4u) << asset(i);
  for (const int i : {8, 9, 10}) EXPECT_EQ(live(sys, asset(i)).version, 2u) << asset(i);
  sys.stop_all();
  std::printf("campaign test: %.1f s\n", std::chrono::duration<double>(Clock::now() - t0).count());
}

// The plant in real time, so that the canary's experiment (a pulse train of about 7 s) is still on
// the loop when the tuner is killed: the restarted tuner fails the job from its journal, and the
// campaign counts it as a failure and ends cleanly, the other assets not started. On Cyclone, as
// tuner_e2e_test's kill -9 test: on Fast DDS the controller then did not stop within 3 s of SIGTERM
// in 2 of 3 runs (stop_all), a daemon shutdown matter outside the campaign.
TEST(Campaign, CycloneATunerRestartFailsTheWavesJobsAndTheCampaignEnds) {
  SystemOptions o = rate_fleet(3);
  o.plantsim_args = {"--clock", "realtime"};
  System sys("cyclone", "cyclone", "cyclone", o);
  StatusWatch status(*sys.me);
  const std::string dir = sys.dir.path();
  auto campaign = sys.start_cli({"campaign", "--id", "camp", "--assets", asset(1) + "," + asset(2) + "," + asset(3),
                                 "--journal", dir + "/campaign.journal", "--report", dir + "/campaign", "--json",
                                 "--loop", "rate", "--class", "p", "--method", "flexible", "--reference",
                                 "quadcopter_rate", "--param", "t_m_s=0.05", "--amplitude", "1", "--policy", "log"});
  ASSERT_TRUE(status.reaches("camp-quad-t1-1", wire::JobPhase::PHASE_EXPERIMENT, 60s)) << campaign->err();
  sys.tuner->kill_hard();
  std::vector<std::string> tun{TUNER_BIN, "--config", sys.fleet.config_path, "--state-dir", dir + "/state",
                               "--report-dir", dir + "/reports"};
  for (auto& a : sys.fleet.transport_args("cyclone")) tun.push_back(a);
  sys.tuner = std::make_unique<ChildProcess>(tun);
  ASSERT_TRUE(wait_for_output(*sys.tuner, "recovered=1", 30s)) << sys.tuner->out() << sys.tuner->err();
  EXPECT_EQ(campaign->wait(60s).value_or(-1), 1) << campaign->out() << campaign->err();
  const Json report = document(campaign->out());
  ASSERT_FALSE(report.is_discarded()) << campaign->out() << campaign->err();
  const Json& canary = asset_entry(report, asset(1));
  EXPECT_EQ(canary.at("outcome"), "FAILED");
  EXPECT_NE(canary.at("reason").get<std::string>().find("tuner restarted during PHASE_"), std::string::npos)
      << canary.dump();
  EXPECT_EQ(report.at("stopped"), "failure budget spent in wave 0 (the canary): 1 failed (quad-t1), budget 0");
  for (const int i : {2, 3}) EXPECT_EQ(asset_entry(report, asset(i)).at("outcome"), "NOT_STARTED");
  const std::string journal = slurp(dir + "/campaign.journal");
  EXPECT_EQ(std::count(journal.begin(), journal.end(), '\n'), 1);
  for (const int i : {1, 2, 3}) EXPECT_EQ(live(sys, asset(i)).version, 1u) << asset(i);  // log only, then failed
  sys.stop_all();
}

}  // namespace
}  // namespace sintonia::testing::loops
