// The commit protocol under attack and faults, the four daemons as processes (tuner_system.h):
//   - a rogue client that keeps staging its own gains while guarded jobs run never gets them live:
//     a job commits exactly the set it staged (named by version and hash) or is refused;
//   - kill -9 of the controller right after a commit, and a restart: no loop is left on gains that
//     did not pass their guarded trial, and no acknowledged commit is lost;
//   - bursts of requests: every one is answered (OVERLOADED counts), gains unchanged;
//   - the tuner's journal on a full disk: the job fails with the reason, the loop on its old gains.
// SINTONIA_SOAK=1 runs the long versions (label soak: tests/run.sh -L soak).
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include "sintonia/text/text.h"
#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

int trials(int short_run, int soak_run) {
  const char* soak = std::getenv("SINTONIA_SOAK");
  return soak && std::string(soak) == "1" ? soak_run : short_run;
}

// The final phase, version and hash of the new gains in `sintonia tune --json`'s result line.
struct TuneResult {
  std::string phase, reason;
  std::uint64_t version = 0;         // of new_gains
  std::string hash;
  double kp = std::nan("");
  std::uint64_t active_version = 0;  // the loop's version when the job ended
};
TuneResult parse_result(const std::string& out) {
  TuneResult r;
  const Json doc = document(out);
  if (doc.is_discarded()) return r;
  r.phase = doc.value("final_phase", "");
  r.reason = doc.value("reason", "");
  const Json g = doc.value("new_gains", Json::object());
  const Json kp = g.value("values", Json::object()).value("kp", Json());
  if (g.contains("version") && g.contains("hash") && kp.is_number()) {
    r.version = g["version"].get<std::uint64_t>();
    r.hash = g["hash"].get<std::string>();
    r.kp = kp.get<double>();
  }
  const Json active = doc.value("figures", Json::object()).value("rate.active_version", Json());
  if (active.is_number()) r.active_version = static_cast<std::uint64_t>(active.get<double>());
  return r;
}

// The live GainState of quad-t/rate once it has `version` or later (the controller publishes it
// after each command; the watch may lag a little).
wire::GainState live_state(System& sys, std::uint64_t at_least = 1) {
  std::optional<wire::GainState> s;
  st::wait_until([&] {
    s = sys.states->get("quad-t/rate");
    return s && s->active.version >= at_least;
  }, 10s);
  EXPECT_TRUE(s.has_value());
  return s.value_or(wire::GainState{});
}

// Puts quad-t/rate back on kp = 0.0897 (so that every trial has a job to do), as a careful
// operator would next to a client that keeps staging: under a lease of its own (no one else may
// stage in between), stage, commit naming the staged set, release.
void reset_gains(System& sys, GainClient& gains) {
  static int n = 0;
  const std::string job = "reset-" + std::to_string(++n);
  const auto as_job = [&](wire::GainRequest r) {
    r.job_id = job;
    r.lease_s = 30;
    return r;
  };
  for (int attempt = 0; attempt < 50; ++attempt) {
    const std::uint64_t v = live_state(sys).active.version;
    wire::GainRequest lease = commit_request("quad-t", "rate", v);
    lease.action = wire::GainAction::GAIN_LEASE;
    const auto leased = gains.call(as_job(lease), 5s);
    if (!leased || leased->rep.status != wire::ReplyStatus::STATUS_OK) continue;  // a job's lease runs out
    const auto staged = gains.call(as_job(stage_request("quad-t", "rate", {0.0897}, v)), 5s);
    ASSERT_TRUE(staged && staged->rep.status == wire::ReplyStatus::STATUS_OK) << (staged ? staged->rep.reason : "");
    const auto c = gains.call(as_job(commit_request("quad-t", "rate", v, *staged)), 5s);
    ASSERT_TRUE(c && c->rep.status == wire::ReplyStatus::STATUS_OK) << (c ? c->rep.reason : "no reply");
    wire::GainRequest release = commit_request("quad-t", "rate", c->active_version);
    release.action = wire::GainAction::GAIN_RELEASE;
    gains.call(as_job(release), 5s);
    // Running on the loop, so that it cannot land on the next job's first experiment.
    st::wait_until([&] {
      const auto now = sys.states->get("quad-t/rate");
      return now && now->active.version == c->active_version && now->active_since_step >= 0;
    }, 10s);
    return;
  }
  ADD_FAILURE() << "could not put the gains back";
}

// ------------------------------------------------------------------------------ rogue stager
// A second client keeps staging kp = 0.07 (the probe) while guarded jobs run: the loop
// never runs 0.07, each job that ends DONE has exactly its report's version and hash live, and
// every other ending leaves the pre-job gains.
void rogue_stager_never_hijacks(const std::string& loop_vendor, const std::string& tuner_vendor,
                                const std::string& cli_vendor, int n) {
  System sys(loop_vendor, tuner_vendor, cli_vendor);
  auto rogue_transport = sys.fleet.participant(cli_vendor);
  GainClient rogue(*rogue_transport, st::topics::kServiceGains, 50ms);
  ASSERT_TRUE(rogue.wait_for_service(30s));
  std::atomic<bool> stop{false};
  std::atomic<int> staged{0}, busy{0};
  std::thread attacker([&] {
    while (!stop) {
      const auto s = sys.states->get("quad-t/rate");
      auto req = stage_request("quad-t", "rate", {0.07}, s ? s->active.version : 1);
      req.req.requester = "rogue";
      const auto rep = rogue.call(req, 2s);
      if (rep && rep->rep.status == wire::ReplyStatus::STATUS_OK) ++staged;
      if (rep && rep->rep.status == wire::ReplyStatus::STATUS_BUSY) {
        ++busy;
        EXPECT_NE(rep->rep.reason.find("is held by job '"), std::string::npos) << rep->rep.reason;
      }
    }
  });
  GainClient operator_gains(*sys.me, st::topics::kServiceGains);
  int done = 0;
  for (int i = 0; i < n; ++i) {
    SCOPED_TRACE("trial " + std::to_string(i));
    if (i > 0) reset_gains(sys, operator_gains);
    const wire::GainState before = live_state(sys);
    const auto run = sys.sintonia(generic_job("race-" + std::to_string(i)));
    const TuneResult r = parse_result(run.out);
    std::printf("  trial %d: %s %s\n", i, r.phase.c_str(), r.reason.c_str());
    const wire::GainState after = live_state(sys, r.active_version);
    ASSERT_FALSE(after.active.values.empty());
    EXPECT_NE(after.active.values[0], 0.07) << "hijacked: " << run.out;
    if (r.phase == "PHASE_DONE") {
      ++done;
      EXPECT_EQ(run.code, 0) << run.out << run.err;
      EXPECT_EQ(after.active.version, r.version) << run.out;
      EXPECT_EQ(text::hex(after.active.hash), r.hash) << run.out;
      EXPECT_EQ(after.active.values[0], r.kp) << run.out;
    } else {
      EXPECT_EQ(after.active.values, before.active.values) << run.out << run.err;
    }
  }
  stop = true;
  attacker.join();
  std::printf("rogue stager (%s/%s/%s): %d of %d jobs DONE; rogue stages accepted %d (between jobs), refused busy %d\n",
              loop_vendor.c_str(), tuner_vendor.c_str(), cli_vendor.c_str(), done, n, staged.load(), busy.load());
  EXPECT_GT(done, 0);
  EXPECT_GT(busy.load(), 0) << "the rogue never met a lease: the test did not race";
  sys.stop_all();
}

TEST(CommitProtocol, FastRogueStagerNeverHijacksAGuardedJob) { rogue_stager_never_hijacks("fast", "fast", "fast", trials(5, 50)); }
TEST(CommitProtocol, CycloneRogueStagerNeverHijacksAGuardedJob) {
  rogue_stager_never_hijacks("cyclone", "cyclone", "cyclone", trials(3, 50));
}
TEST(CommitProtocolInterop, MixedRogueStagerNeverHijacksAGuardedJob) {
  rogue_stager_never_hijacks("cyclone", "fast", "fast", trials(3, 50));
}

// ------------------------------------------------------------------------------ lost reply
// Every sample the loop published, checked against the gain set its batch names: the rate loop is
// a P controller clamped to [-1, 1], so u = clamp(kp_v (r - y)) sample for sample, whatever the
// restarts; a sample computed with another set than its version's would be a torn set.
class TornSetCheck {
 public:
  explicit TornSetCheck(st::Transport& t)
      : states_(t, st::topics::gain_state(), [this](const wire::GainState& g) {
          std::lock_guard lock(mutex_);
          if (!g.active.values.empty()) kp_[g.active.version] = g.active.values[0];
        }),
        samples_(t, st::topics::loop_samples(), [this](const wire::SampleBatch& b) {
          std::lock_guard lock(mutex_);
          for (std::size_t i = 0; i < b.reference.size(); ++i)
            pending_.push_back({b.gain_version, b.reference[i], b.measurement[i], b.control[i]});
        }) {}
  // Checks what arrived so far (the sets of every version seen by now); returns the torn samples.
  std::size_t check(std::size_t* checked, std::size_t* unknown) {
    std::lock_guard lock(mutex_);
    std::size_t torn = 0;
    std::vector<Sample> later;
    for (const Sample& s : pending_) {
      const auto kp = kp_.find(s.version);
      if (kp == kp_.end()) {
        later.push_back(s);
        continue;
      }
      const double u = std::clamp(kp->second * (s.r - s.y), -1.0, 1.0);
      if (std::abs(u - s.u) > 1e-12 * std::max(1.0, std::abs(u))) ++torn;
      ++*checked;
    }
    *unknown = later.size();
    pending_ = std::move(later);
    return torn;
  }

 private:
  struct Sample {
    std::uint64_t version;
    double r, y, u;
  };
  std::mutex mutex_;
  std::map<std::uint64_t, double> kp_;
  std::vector<Sample> pending_;
  st::Subscription<wire::GainState> states_;
  st::Subscription<wire::SampleBatch> samples_;
};

// kill -9 of the controller 0-20 ms after the tuner's commit reached the wire, then a restart on
// the same gain store: the resent commit is answered from the store's request record, or the
// job rolls the loop back. Never a loop on untrialled gains, never a lost acknowledged commit.
// vendors: controller+plantsim, recorder+tuner+test participant.
void kill_after_commit(const std::string& vendor, const std::string& tuner_vendor, int n) {
  TempDir store;
  SystemOptions o;
  o.controller_args = {"--state-dir", store.path()};
  o.plantsim_args = {"--steps", "100000000", "--republish-ms", "20"};
  System sys(vendor, tuner_vendor, tuner_vendor, o);
  std::mutex mutex;
  std::condition_variable seen;
  int commits = 0;
  st::Subscription<wire::GainRequest> spy(*sys.me, st::request_topic<wire::GainRequest>(st::topics::kServiceGains),
                                          [&](const wire::GainRequest& r) {
                                            if (r.action != wire::GainAction::GAIN_COMMIT) return;
                                            std::lock_guard lock(mutex);
                                            ++commits;
                                            seen.notify_all();
                                          });
  std::mt19937 rng(20261222);
  GainClient operator_gains(*sys.me, st::topics::kServiceGains);
  TornSetCheck torn(*sys.me);
  std::size_t checked = 0, unknown = 0, torn_samples = 0;
  int done = 0, rolled_back = 0;
  for (int i = 0; i < n; ++i) {
    SCOPED_TRACE("trial " + std::to_string(i));
    if (i > 0) reset_gains(sys, operator_gains);
    const wire::GainState before = live_state(sys);
    int commits_before;
    {
      std::lock_guard lock(mutex);
      commits_before = commits;
    }
    auto job = sys.start_cli(generic_job("lost-" + std::to_string(i)));
    bool committing = false;
    for (int waited = 0; waited < 600 && !committing && !job->wait(0ms).has_value(); ++waited) {
      std::unique_lock lock(mutex);
      committing = seen.wait_for(lock, 100ms, [&] { return commits > commits_before; });
    }
    if (!committing) {  // the job ended before its commit: nothing to kill it at
      ASSERT_TRUE(job->wait(1s).has_value()) << "no commit within 60 s: " << job->out() << job->err();
      const TuneResult r = parse_result(job->out());
      std::printf("  trial %d: ended before its commit: %s %s\n", i, r.phase.c_str(), r.reason.c_str());
      EXPECT_EQ(live_state(sys, r.active_version).active.values, before.active.values) << job->out();
      continue;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 20000)(rng)));
    sys.controller->kill_hard();
    sys.controller = sys.fleet.controller(vendor, o.controller_args);
    ASSERT_TRUE(wait_for_output(*sys.controller, "READY", 30s)) << sys.controller->err();
    const auto code = job->wait(240s);
    ASSERT_TRUE(code.has_value()) << "the job did not end: " << job->out();
    const TuneResult r = parse_result(job->out());
    std::printf("  trial %d: %s %s\n", i, r.phase.c_str(), r.reason.c_str());
    const wire::GainState after = live_state(sys, r.active_version);
    if (r.phase == "PHASE_DONE") {
      ++done;
      // Its trial passed on the live set, and the commit survived the kill.
      EXPECT_EQ(after.active.version, r.version) << job->out();
      EXPECT_EQ(text::hex(after.active.hash), r.hash) << job->out();
    } else {
      ++rolled_back;
      EXPECT_EQ(after.active.values, before.active.values) << "left on untrialled gains: " << job->out() << job->err();
    }
    torn_samples += torn.check(&checked, &unknown);
  }
  std::this_thread::sleep_for(500ms);  // the last batches and states
  torn_samples += torn.check(&checked, &unknown);
  std::printf("kill -9 after commit (%s/%s): %d trials, %d DONE, %d ended on the pre-job gains; %zu samples "
              "recomputed from their version's gains, %zu torn, %zu of a version never seen\n",
              vendor.c_str(), tuner_vendor.c_str(), n, done, rolled_back, checked, torn_samples, unknown);
  EXPECT_EQ(torn_samples, 0u);
  EXPECT_GT(checked, 1000u);
  sys.stop_all();
}

TEST(CommitProtocol, FastKillNineAfterCommitNeverLeavesUntrialledGains) { kill_after_commit("fast", "fast", trials(10, 100)); }
TEST(CommitProtocol, CycloneKillNineAfterCommitNeverLeavesUntrialledGains) {
  kill_after_commit("cyclone", "cyclone", trials(5, 100));
}
TEST(CommitProtocolInterop, MixedKillNineAfterCommitNeverLeavesUntrialledGains) {
  kill_after_commit("cyclone", "fast", trials(5, 100));
}

// ------------------------------------------------------------------------------ restarts
// kill -9 and a restart of the plant, then of the controller, while the job's experiment runs
// (real time, so that it runs for seconds): each job fails within seconds, naming the restart,
// not at its experiment timeout (120 s), and the loop keeps its gains.
void restart_during_experiment(const std::string& which) {
  SystemOptions o;
  o.plantsim_args = {"--clock", "realtime", "--duration-s", "600"};
  System sys("fast", "fast", "fast", o);
  StatusWatch status(*sys.me);
  const wire::GainState before = live_state(sys);
  auto job = sys.start_cli(generic_job("restart-" + which));
  ASSERT_TRUE(status.reaches("restart-" + which, wire::JobPhase::PHASE_EXPERIMENT, 60s)) << job->out() << job->err();
  std::this_thread::sleep_for(1s);  // the experiment runs
  const auto killed = std::chrono::steady_clock::now();
  if (which == "plant") {
    sys.plantsim->kill_hard();
    sys.plantsim = sys.fleet.plantsim("fast", o.plantsim_args);
  } else {
    sys.controller->kill_hard();
    sys.controller = sys.fleet.controller("fast");
  }
  ASSERT_TRUE(job->wait(60s).has_value()) << job->out();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  const TuneResult r = parse_result(job->out());
  std::printf("%s restarted during the experiment: job %s %.1f s after the kill: %s\n", which.c_str(), r.phase.c_str(), s,
              r.reason.c_str());
  EXPECT_EQ(r.phase, "PHASE_FAILED") << job->out();
  EXPECT_NE(r.reason.find(which == "plant" ? "the plant restarted" : "restarted during experiment"), std::string::npos)
      << r.reason;
  EXPECT_LT(s, 10.0);
  EXPECT_EQ(live_state(sys).active.values, before.active.values);
  sys.stop_all();
}

TEST(CommitProtocol, APlantRestartDuringAnExperimentFailsTheJobWithinSeconds) { restart_during_experiment("plant"); }
TEST(CommitProtocol, AControllerRestartDuringAnExperimentFailsTheJobWithinSeconds) {
  restart_during_experiment("controller");
}

// ------------------------------------------------------------------------------ SIGTERM
// Every daemon stops within 5 s of SIGTERM, with exit 0, while a job's experiment runs in real
// time on the demo cascade and a burst of requests is still being answered.
TEST(CommitProtocol, SigtermStopsEveryDaemonWithinFiveSecondsUnderLoad) {
  SystemOptions o = demo_fleet(2);
  o.plantsim_args = {"--clock", "realtime", "--duration-s", "600"};
  System sys("fast", "fast", "fast", o);
  StatusWatch status(*sys.me);
  auto job = sys.start_cli(cascade_job("quad-1", "sigterm"));
  ASSERT_TRUE(status.reaches("sigterm", wire::JobPhase::PHASE_EXPERIMENT, 60s)) << job->out() << job->err();
  st::Writer<wire::GainRequest> flood(*sys.me, st::request_topic<wire::GainRequest>(st::topics::kServiceGains));
  for (int i = 0; i < 1000; ++i) {
    auto r = commit_request("quad-2", "rate", 1000);
    r.req.request_id = "flood-" + std::to_string(i);
    flood.write(r);
  }
  for (auto* d : {&sys.tuner, &sys.recorder, &sys.controller, &sys.plantsim}) {
    const auto start = std::chrono::steady_clock::now();
    const int code = (*d)->stop(5s);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("SIGTERM: exit %d after %.2f s\n", code, s);
    EXPECT_EQ(code, 0) << (*d)->err();
    EXPECT_LT(s, 5.0);
  }
}

// ------------------------------------------------------------------------------ bursts
// `count` requests written at once; every request id gets a reply (OVERLOADED included). Returns
// the replies per second and the p99 latency (ms) of the first reply, and the statuses seen.
template <class Req, class Rep>
struct Burst {
  double per_s = 0.0, p99_ms = 0.0;
  std::map<wire::ReplyStatus, int> statuses;
  int answered = 0;
};
template <class Req, class Rep>
Burst<Req, Rep> burst(st::Transport& t, const std::string& service, int count,
                      const std::function<Req(int)>& make) {
  using clock = std::chrono::steady_clock;
  std::mutex mutex;
  std::map<std::string, clock::time_point> sent;
  std::map<std::string, double> latency_ms;
  std::map<std::string, wire::ReplyStatus> status;
  st::Subscription<Rep> replies(t, st::reply_topic<Rep>(service), [&](const Rep& r) {
    std::lock_guard lock(mutex);
    const auto it = sent.find(r.rep.request_id);
    if (it == sent.end() || latency_ms.count(r.rep.request_id)) return;
    latency_ms[r.rep.request_id] = std::chrono::duration<double, std::milli>(clock::now() - it->second).count();
    status[r.rep.request_id] = r.rep.status;
  });
  st::Writer<Req> writer(t, st::request_topic<Req>(service));
  EXPECT_TRUE(writer.wait_for_readers(1, 30s));
  EXPECT_TRUE(replies.wait_for_writers(1, 30s));
  std::vector<Req> reqs;
  for (int i = 0; i < count; ++i) reqs.push_back(make(i));
  const auto start = clock::now();
  for (const auto& r : reqs) {
    {
      std::lock_guard lock(mutex);
      sent[r.req.request_id] = clock::now();
    }
    EXPECT_TRUE(writer.write(r));
  }
  st::wait_until([&] {
    std::lock_guard lock(mutex);
    return static_cast<int>(latency_ms.size()) == count;
  }, 60s);
  Burst<Req, Rep> b;
  std::lock_guard lock(mutex);
  b.answered = static_cast<int>(latency_ms.size());
  std::vector<double> l;
  double last = 0.0;
  for (const auto& [id, ms] : latency_ms) {
    l.push_back(ms);
    last = std::max(last, std::chrono::duration<double, std::milli>(sent[id] - start).count() + ms);
  }
  std::sort(l.begin(), l.end());
  if (!l.empty()) b.p99_ms = l[static_cast<std::size_t>(0.99 * static_cast<double>(l.size() - 1))];
  b.per_s = last > 0.0 ? 1000.0 * b.answered / last : 0.0;
  for (const auto& [id, s] : status) ++b.statuses[s];
  return b;
}

// Resident set of a process, in MiB.
double rss_mib(pid_t pid) {
  const long b = resident_bytes(pid);
  return b < 0 ? std::nan("") : static_cast<double>(b) / (1024.0 * 1024.0);
}

std::string statuses(const std::map<wire::ReplyStatus, int>& m) {
  std::string s;
  for (const auto& [k, v] : m)
    s += std::string(wire::EnumInfo<wire::ReplyStatus>::kNames[static_cast<std::size_t>(k)]) + "=" + std::to_string(v) + " ";
  return s;
}

// vendors: the daemons, the test participant.
void bursts_are_answered(const std::string& vendor, const std::string& cli_vendor) {
  System sys(vendor, vendor, cli_vendor);
  const wire::GainState before = live_state(sys);
  const std::string tag = std::to_string(getpid());
  std::map<std::string, double> rss_before;
  const std::map<std::string, ChildProcess*> daemons{{"controller", sys.controller.get()}, {"tuner", sys.tuner.get()},
                                                     {"recorder", sys.recorder.get()}};
  for (const auto& [name, p] : daemons) rss_before[name] = rss_mib(p->pid());
  const auto gains = burst<wire::GainRequest, wire::GainReply>(*sys.me, st::topics::kServiceGains, 1000, [&](int i) {
    // A commit of a set nobody staged, on a stale version: refused, changes nothing.
    auto r = commit_request("quad-t", "rate", 1000 + static_cast<std::uint64_t>(i));
    r.req.request_id = "burst-g-" + tag + "-" + std::to_string(i);
    return r;
  });
  const auto tuning = burst<wire::TuningRequest, wire::TuningReply>(*sys.me, st::topics::kServiceTuning, 1000, [&](int i) {
    wire::TuningRequest r;
    r.req.request_id = "burst-t-" + tag + "-" + std::to_string(i);
    r.req.requester = "burst";
    r.job_id = "burst-" + std::to_string(i);
    r.asset_id = "quad-t";
    r.loop_ids = {"no-such-loop"};
    r.experiment_timeout_s = r.job_timeout_s = 10;
    return r;
  });
  const auto datasets = burst<wire::DatasetRequest, wire::DatasetReply>(*sys.me, st::topics::kServiceDatasets, 200, [&](int i) {
    wire::DatasetRequest r;
    r.req.request_id = "burst-d-" + tag + "-" + std::to_string(i);
    r.req.requester = "burst";
    r.asset_id = "quad-t";
    r.loop_id = "rate";
    r.experiment_id = "no-such-experiment-" + std::to_string(i);
    return r;
  });
  std::printf("burst (%s): 1000 GainRequest: %d answered, %.0f replies/s, p99 %.1f ms [%s]\n", vendor.c_str(),
              gains.answered, gains.per_s, gains.p99_ms, statuses(gains.statuses).c_str());
  std::printf("burst (%s): 1000 TuningRequest: %d answered, %.0f replies/s, p99 %.1f ms [%s]\n", vendor.c_str(),
              tuning.answered, tuning.per_s, tuning.p99_ms, statuses(tuning.statuses).c_str());
  std::printf("burst (%s): 200 DatasetRequest: %d answered, %.0f replies/s, p99 %.1f ms [%s]\n", vendor.c_str(),
              datasets.answered, datasets.per_s, datasets.p99_ms, statuses(datasets.statuses).c_str());
  EXPECT_EQ(gains.answered, 1000);
  EXPECT_EQ(tuning.answered, 1000);
  EXPECT_EQ(datasets.answered, 200);
  // Bounded memory: the admission queues and reply caches are bounded, so a burst leaves the
  // daemons within a few MiB of where they were (the caches keep 4096 replies each).
  for (const auto& [name, p] : daemons) {
    const double after = rss_mib(p->pid());
    std::printf("burst (%s): %s RSS %.1f -> %.1f MiB\n", vendor.c_str(), name.c_str(), rss_before[name], after);
    EXPECT_LT(after - rss_before[name], 64.0) << name;
  }
  EXPECT_EQ(gains.statuses.count(wire::ReplyStatus::STATUS_OK), 0u);
  EXPECT_EQ(tuning.statuses.count(wire::ReplyStatus::STATUS_OK), 0u);
  // The gains are as before, and every daemon still answers.
  const wire::GainState after = live_state(sys);
  EXPECT_EQ(after.active.version, before.active.version);
  EXPECT_EQ(after.active.values, before.active.values);
  const auto run = sys.sintonia(generic_job("after-burst"));
  EXPECT_EQ(parse_result(run.out).phase, "PHASE_DONE") << run.out << run.err;
  sys.stop_all();
}

TEST(CommitProtocol, FastBurstsOfRequestsAreAllAnswered) { bursts_are_answered("fast", "fast"); }
TEST(CommitProtocol, CycloneBurstsOfRequestsAreAllAnswered) { bursts_are_answered("cyclone", "cyclone"); }
TEST(CommitProtocolInterop, MixedBurstsOfRequestsAreAllAnswered) { bursts_are_answered("fast", "cyclone"); }

// ------------------------------------------------------------------------------ poison
// A TuningRequest with an explicit Td of 5003 coefficients (the probe: it once held the
// tuner's worker in an unbounded computation) is refused at once, naming the field, while the
// demo cascade runs on another asset.
TEST(CommitProtocol, APoisonedRequestIsRefusedAtOnceWhileAJobRunsOnAnotherLoop) {
  System sys("fast", "fast", "fast", demo_fleet(2));
  auto job = sys.start_cli(cascade_job("quad-1", "busy-job"));
  StatusWatch status(*sys.me);
  ASSERT_TRUE(status.reaches("busy-job", wire::JobPhase::PHASE_EXPERIMENT, 60s)) << job->out() << job->err();
  st::Requester<wire::TuningRequest, wire::TuningReply> tuning(*sys.me, st::topics::kServiceTuning);
  ASSERT_TRUE(tuning.wait_for_service(30s));
  wire::TuningRequest r;
  r.req.request_id = next_request_id();
  r.req.requester = "poison";
  r.job_id = "poison";
  r.asset_id = "quad-2";
  r.loop_ids = {"rate"};
  r.recipe = "generic";
  r.method = wire::TuningMethod::METHOD_STANDARD;
  r.controller_class = wire::ControllerClass::CTRL_P;
  r.reference_model.kind = wire::ReferenceModelKind::REF_EXPLICIT;
  r.reference_model.model.num = {0.2};
  r.reference_model.model.den.assign(5003, 0.0);
  r.reference_model.model.den.front() = 1.0;
  r.experiment.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN;
  r.experiment.amplitude = 0.1;
  r.policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
  r.experiment_timeout_s = r.job_timeout_s = 60;
  const auto start = std::chrono::steady_clock::now();
  const auto reply = tuning.call(r, 10s);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(reply.has_value());
  std::printf("5003-coefficient Td refused in %.1f ms: %s\n", ms, reply->rep.reason.c_str());
  EXPECT_EQ(reply->rep.status, wire::ReplyStatus::STATUS_INVALID);
  EXPECT_NE(reply->rep.reason.find("reference_model.model.den"), std::string::npos) << reply->rep.reason;
  EXPECT_LT(ms, 100.0);
  ASSERT_TRUE(job->wait(600s).has_value());
  EXPECT_EQ(at(document(job->out()), "final_phase"), "PHASE_DONE") << job->out();
  sys.stop_all();
}

// ------------------------------------------------------------------------------ full disk
// The tuner's state directory on a 256 KiB tmpfs, filled once the demo cascade's first guarded
// trial runs (the rate level is committed): the cascade's later records cannot be written (they
// exceed the last page's slack), the job fails naming the journal, and every loop is back on its
// pre-job gains.
TEST(CommitProtocol, JournalOnAFullDiskFailsTheJobAndRestoresTheGains) {
  TempDir mnt;
  const std::string state = mnt.path() + "/state";
  std::filesystem::create_directories(state);
  if (::mount("tmpfs", state.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "needs CAP_SYS_ADMIN to mount a tmpfs (" << std::strerror(errno) << ")";
  struct Unmount {
    std::string path;
    ~Unmount() { ::umount2(path.c_str(), MNT_DETACH); }
  } unmount{state};
  SystemOptions o = demo_fleet(1);
  o.tuner_state_dir = state;
  System sys("fast", "fast", "fast", o);
  StatusWatch status(*sys.me);
  std::map<std::string, std::vector<double>> before;
  for (const auto& k : o.loops) before[k] = sys.states->get(k)->active.values;
  auto job = sys.start_cli(cascade_job("quad-1", "full-disk"));
  ASSERT_TRUE(status.reaches("full-disk", wire::JobPhase::PHASE_GUARDED_TRIAL, 120s)) << job->out() << job->err();
  {
    std::ofstream fill(state + "/fill", std::ios::binary);
    const std::string block(4096, 'x');
    while (fill.write(block.data(), static_cast<std::streamsize>(block.size()))) fill.flush();
  }
  ASSERT_TRUE(job->wait(600s).has_value());
  const TuneResult r = parse_result(job->out());
  EXPECT_EQ(r.phase, "PHASE_FAILED") << job->out();
  EXPECT_NE(r.reason.find("journal"), std::string::npos) << job->out();
  EXPECT_NE(sys.tuner->err().find("No space left on device"), std::string::npos) << sys.tuner->err();
  std::this_thread::sleep_for(1s);  // the last GainStates
  for (const auto& k : o.loops) EXPECT_EQ(sys.states->get(k)->active.values, before[k]) << k;
  std::filesystem::remove(state + "/fill");
  sys.stop_all();
}

}  // namespace
}  // namespace sintonia::testing::loops
