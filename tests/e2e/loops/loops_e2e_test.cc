// Whole-system scenarios of the two daemons over DDS (Cyclone unless named): gain atomicity under
// 10,000 concurrent commits, kill -9 durability, experiment aborts, rejected bad input, bad
// configuration.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <regex>

#include "harness.h"

namespace sintonia::testing::loops {
namespace {

// One quadcopter whose rate loop is u(k) = ρ1·e(k) + ρ2·e(k−1) (linear_tf, basis {z, 1}/z): a
// set mixing two versions' ρ1 and ρ2 gives a control no single version explains.
constexpr const char* kAtomicityConf = R"(
[plant quad-a]
kind = quadcopter
ts_s = 0.0041

[asset quad-a]
levels = rate
reference = square
reference_amplitude = 1
reference_period_s = 0.2
batch = 100

[loop quad-a rate]
structure = linear_tf
ts_s = 0.0041
linear_tf_den = 1 0
linear_tf_basis = 1 0 ; 0 1
gains = rho1 rho2
initial = 0.03 0.005
min = 0 -0.02
max = 0.1 0.02
u_min = -1000000
u_max = 1000000
measure = 0
experiment_max_amplitude = 5
)";

// Version v ≥ 2 of the atomicity run: every commit changes both gains.
std::vector<double> gains_of(std::uint64_t v) {
  if (v == 1) return {0.03, 0.005};
  return {0.02 + 0.00001 * static_cast<double>(v % 2003), -0.01 + 0.00001 * static_cast<double>((v * 7) % 1999)};
}

struct Loop {
  TempDir dir;
  Fleet fleet;
  std::unique_ptr<st::Transport> me;
  std::unique_ptr<SampleRecorder> recorder;
  std::unique_ptr<GainStateWatch> states;
  std::unique_ptr<GainClient> gains;
  std::unique_ptr<ChildProcess> controller, plantsim;

  explicit Loop(const std::string& conf, const std::string& vendor = "cyclone") {
    fleet.config_path = dir.write("fleet.conf", conf);
    me = fleet.participant(vendor);
    recorder = std::make_unique<SampleRecorder>(*me);
    gains = std::make_unique<GainClient>(*me, st::topics::kServiceGains);
  }
  void start_controller(std::vector<std::string> extra = {}, const std::string& vendor = "cyclone") {
    controller = fleet.controller(vendor, std::move(extra));
    ASSERT_TRUE(wait_for_output(*controller, "READY", 30s)) << controller->err();
    ASSERT_TRUE(gains->wait_for_service(30s));
  }
  void start_plant(std::vector<std::string> extra = {}, const std::string& vendor = "cyclone") {
    plantsim = fleet.plantsim(vendor, std::move(extra));
    ASSERT_TRUE(wait_for_output(*plantsim, "READY", 30s)) << plantsim->err();
  }
  wire::GainReply call(const wire::GainRequest& r) {
    auto rep = gains->call(r, 10s);
    EXPECT_TRUE(rep.has_value()) << "no reply to " << r.req.request_id;
    return rep.value_or(wire::GainReply{});
  }
};

TEST(GainAtomicity, TenThousandCommitsDuringARunningLoopNeverMixVersions) {
  Loop loop(kAtomicityConf);
  loop.start_controller();  // no --state-dir: commits live in memory (durability is tested below)
  loop.start_plant({"--steps", "100000000"});
  ASSERT_TRUE(st::wait_until([&] { return loop.recorder->samples("quad-a/rate") > 1000; }, 30s));
  constexpr std::uint64_t kCommits = 10000;
  std::map<std::uint64_t, std::int64_t> effective;  // version -> its first step
  std::uint64_t active = 1;
  for (std::uint64_t i = 0; i < kCommits; ++i) {
    const auto staged = loop.call(stage_request("quad-a", "rate", gains_of(active + 1), active));
    ASSERT_EQ(staged.rep.status, wire::ReplyStatus::STATUS_OK) << staged.rep.reason;
    const auto committed = loop.call(commit_request("quad-a", "rate", active, staged));
    ASSERT_EQ(committed.rep.status, wire::ReplyStatus::STATUS_OK) << committed.rep.reason;
    ASSERT_EQ(committed.active_version, active + 1);
    if (committed.effective_step < 0) {
      loop.plantsim->stop();
      FAIL() << "the loop did not apply version " << active + 1 << " (" << committed.rep.reason << ")\n"
             << loop.plantsim->out() << loop.plantsim->err();
    }
    active = committed.active_version;
    effective[active] = committed.effective_step;
  }
  const std::int64_t last_effective = effective[active];
  ASSERT_TRUE(st::wait_until([&] { return loop.recorder->samples("quad-a/rate") > static_cast<std::size_t>(last_effective) + 500; }, 30s));
  loop.plantsim->stop();
  // A late joiner sees the live version (GainState is reliable and transient-local).
  auto me2 = loop.fleet.participant("cyclone");
  GainStateWatch late(*me2);
  ASSERT_TRUE(st::wait_until([&] { return late.get("quad-a/rate").has_value(); }, 10s));
  const auto state = late.get("quad-a/rate");
  EXPECT_EQ(loop.controller->stop(), 0) << loop.controller->err();
  st::wait_until([&] { return loop.recorder->traces()["quad-a/rate"].complete(); }, 5s);
  const LevelTrace t = loop.recorder->traces()["quad-a/rate"];
  std::size_t missing = 0;
  for (bool p : t.present) missing += p ? 0 : 1;
  ASSERT_EQ(missing, 0u) << "samples lost of " << t.size() << "; controller: " << loop.controller->out();
  ASSERT_GT(t.size(), static_cast<std::size_t>(last_effective));

  std::map<std::uint64_t, std::int64_t> first_seen;
  std::size_t checked = 0, discriminating = 0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    ASSERT_GE(t.version[k], t.version[k - 1]) << "versions went backwards at step " << t.step[k];
    ASSERT_EQ(t.step[k], static_cast<std::int64_t>(k));
    if (!first_seen.count(t.version[k])) first_seen[t.version[k]] = t.step[k];
    const auto g = gains_of(t.version[k]);
    const double e = t.reference[k] - t.measurement[k];
    const double e1 = t.reference[k - 1] - t.measurement[k - 1];
    const double want = g[0] * e + g[1] * e1;
    ASSERT_NEAR(t.control[k], want, 1e-12 * (1.0 + std::abs(want)))
        << "step " << t.step[k] << " ran with gains that are not those of version " << t.version[k];
    ++checked;
    if (std::abs(e1) > 1e-3) ++discriminating;
  }
  // Every committed version ran, from exactly the step its commit reply named.
  for (const auto& [v, step] : effective) {
    ASSERT_TRUE(first_seen.count(v)) << "version " << v << " never ran";
    ASSERT_EQ(first_seen[v], step) << "version " << v;
  }
  EXPECT_EQ(first_seen.size(), kCommits + 1);
  EXPECT_GT(discriminating, checked / 2);  // the check sees a mix on most steps (e(k−1) ≠ 0)
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->active.version, kCommits + 1);
  EXPECT_EQ(state->active.values, gains_of(kCommits + 1));
  EXPECT_EQ(state->active_since_step, last_effective);
  // The state sample carries the last 64 committed versions, not all 10,001.
  ASSERT_EQ(state->history.size(), 64u);
  EXPECT_EQ(state->history.front(), kCommits + 1 - 63);
  EXPECT_EQ(state->history.back(), kCommits + 1);
}

TEST(GainDurability, KillNineRestartsWithTheLastCommitAndForgetsTheStagedSet) {
  Loop loop(kAtomicityConf);
  const std::string state_dir = loop.dir.path() + "/state";
  loop.start_controller({"--state-dir", state_dir});
  loop.start_plant({"--steps", "100000000", "--republish-ms", "20"});
  ASSERT_TRUE(st::wait_until([&] { return loop.recorder->samples("quad-a/rate") > 500; }, 30s));
  const auto s2 = loop.call(stage_request("quad-a", "rate", {0.04, 0.001}, 1));
  ASSERT_EQ(s2.rep.status, wire::ReplyStatus::STATUS_OK);
  const auto c2 = loop.call(commit_request("quad-a", "rate", 1, s2));
  ASSERT_EQ(c2.rep.status, wire::ReplyStatus::STATUS_OK) << c2.rep.reason;
  ASSERT_EQ(c2.active_version, 2u);
  const auto staged = loop.call(stage_request("quad-a", "rate", {0.05, 0.002}, 2));
  ASSERT_EQ(staged.rep.status, wire::ReplyStatus::STATUS_OK);
  ASSERT_EQ(staged.staged_version, 3u);
  loop.controller->kill_hard();  // kill -9 during the run
  const std::size_t before = loop.recorder->samples("quad-a/rate");

  // A fresh observer so that the GainState seen is the restarted controller's.
  auto me2 = loop.fleet.participant("cyclone");
  SampleRecorder after(*me2);
  loop.start_controller({"--state-dir", state_dir});
  ASSERT_TRUE(st::wait_until([&] { return after.samples("quad-a/rate") > 300; }, 30s)) << loop.plantsim->out();
  GainStateWatch watch(*me2);
  ASSERT_TRUE(st::wait_until([&] { return watch.get("quad-a/rate").has_value(); }, 10s));
  const wire::GainState g = *watch.get("quad-a/rate");
  EXPECT_EQ(g.active.version, 2u);
  EXPECT_EQ(g.active.values, (std::vector<double>{0.04, 0.001}));
  EXPECT_EQ(g.staged_version, 0u) << "the uncommitted staged set survived the restart";
  EXPECT_EQ(g.history, (std::vector<std::uint64_t>{1, 2}));
  // The restarted loop runs version 2 from its first step.
  const LevelTrace t = after.traces()["quad-a/rate"];
  ASSERT_GT(t.size(), 0u);
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t.present[k]) {
      ASSERT_EQ(t.version[k], 2u) << "seq " << k;
    }
  }
  // The staged set is gone: committing it is refused, and nothing changes.
  const auto stale = loop.call(commit_request("quad-a", "rate", 2));
  EXPECT_EQ(stale.rep.status, wire::ReplyStatus::STATUS_REJECTED);
  EXPECT_NE(stale.rep.reason.find("stag"), std::string::npos) << stale.rep.reason;
  EXPECT_EQ(stale.active_version, 2u);
  EXPECT_GT(before, 500u);
  loop.plantsim->stop();
  EXPECT_EQ(loop.controller->stop(), 0);
}

TEST(Experiments, AbortLimitTripsRestoresTheLoopAndReportsTheReason) {
  // The rate loop is a P loop here: after the abort, u = kp·(r − y) again.
  std::string conf = kAtomicityConf;
  conf.replace(conf.find("structure = linear_tf"), std::string("structure = linear_tf").size(), "structure = p");
  for (const char* line : {"linear_tf_den = 1 0\n", "linear_tf_basis = 1 0 ; 0 1\n"}) conf.erase(conf.find(line), std::string(line).size());
  conf.replace(conf.find("gains = rho1 rho2"), std::string("gains = rho1 rho2").size(), "gains = kp");
  conf.replace(conf.find("initial = 0.03 0.005"), std::string("initial = 0.03 0.005").size(), "initial = 0.05");
  conf.replace(conf.find("min = 0 -0.02"), std::string("min = 0 -0.02").size(), "min = 0");
  conf.replace(conf.find("max = 0.1 0.02"), std::string("max = 0.1 0.02").size(), "max = 0.1");
  conf.replace(conf.find("reference = square"), std::string("reference = square").size(), "reference = constant");
  Loop loop(conf);
  std::vector<wire::ExperimentEvent> events;
  std::mutex mu;
  st::Subscription<wire::ExperimentEvent> ev(*loop.me, st::topics::experiment_events(), [&](const wire::ExperimentEvent& e) {
    std::lock_guard lock(mu);
    events.push_back(e);
  });
  ExperimentClient experiments(*loop.me, st::topics::kServiceExperiments);
  loop.start_controller();
  ASSERT_TRUE(experiments.wait_for_service(30s));
  loop.start_plant({"--steps", "100000000"});
  ASSERT_TRUE(st::wait_until([&] { return loop.recorder->samples("quad-a/rate") > 500; }, 30s));
  // Open-loop steps of ±2 on the motor command: the roll rate leaves the ±3 rad/s envelope.
  wire::ExperimentCommand cmd;
  cmd.req.request_id = next_request_id();
  cmd.req.requester = "loops-test";
  cmd.asset_id = "quad-a";
  cmd.loop_id = "rate";
  cmd.experiment_id = "exp-abort";
  cmd.action = wire::ExperimentAction::EXPERIMENT_START;
  cmd.design.excitation = wire::ExcitationKind::EXC_STEPS;
  cmd.design.amplitude = 2.0;
  cmd.design.period_s = 1.0;
  cmd.design.duration_s = 10.0;
  cmd.design.output_limit = 3.0;
  const auto ack = experiments.call(cmd, 10s);
  ASSERT_TRUE(ack.has_value());
  ASSERT_EQ(ack->rep.status, wire::ReplyStatus::STATUS_OK) << ack->rep.reason;
  ASSERT_GE(ack->start_step, 0);
  ASSERT_TRUE(st::wait_until([&] {
    std::lock_guard lock(mu);
    return events.size() >= 2;
  }, 30s));
  const std::int64_t start = ack->start_step;
  wire::ExperimentEvent started, ended;
  {
    std::lock_guard lock(mu);
    started = events[0];
    ended = events[1];
  }
  EXPECT_EQ(started.phase, wire::ExperimentPhase::EXPERIMENT_STARTED);
  EXPECT_EQ(started.experiment_id, "exp-abort");
  EXPECT_EQ(started.step, start);
  ASSERT_EQ(ended.phase, wire::ExperimentPhase::EXPERIMENT_ABORTED);
  EXPECT_EQ(ended.experiment_id, "exp-abort");
  EXPECT_NE(ended.reason.find("outside envelope [-3, 3]"), std::string::npos) << ended.reason;
  EXPECT_GT(ended.step, start);
  EXPECT_LT(ended.step - start, static_cast<std::int64_t>(10.0 / 0.0041));  // it tripped before the end
  ASSERT_TRUE(st::wait_until([&] { return loop.recorder->samples("quad-a/rate") > static_cast<std::size_t>(ended.step) + 300; }, 30s));
  loop.plantsim->stop();
  EXPECT_EQ(loop.controller->stop(), 0);
  st::wait_until([&] { return loop.recorder->traces()["quad-a/rate"].complete(); }, 5s);
  const LevelTrace t = loop.recorder->traces()["quad-a/rate"];
  ASSERT_TRUE(t.complete());
  for (std::size_t k = 0; k < t.size(); ++k) {
    const std::int64_t s = t.step[k];
    EXPECT_EQ(t.version[k], 1u);
    if (s >= start && s < ended.step) {
      ASSERT_EQ(t.experiment[k], "exp-abort") << s;
      ASSERT_TRUE(std::abs(std::abs(t.control[k]) - 2.0) < 1e-12) << "open-loop step value at " << s;
    } else {
      ASSERT_EQ(t.experiment[k], "") << s;
      ASSERT_EQ(t.reference[k], 0.0) << s;  // the configured reference again
      ASSERT_NEAR(t.control[k], 0.05 * (t.reference[k] - t.measurement[k]), 1e-12 * (1.0 + std::abs(t.control[k]))) << "controller restored at " << s;
    }
  }
  // The measurement that tripped the abort is beyond the envelope.
  EXPECT_GT(std::abs(t.measurement[static_cast<std::size_t>(ended.step)]), 3.0);
}

TEST(BadGainInput, IsRejectedWithAReasonAndChangesNothing) {
  Loop loop(kAtomicityConf);
  loop.states = std::make_unique<GainStateWatch>(*loop.me);
  loop.start_controller();
  ASSERT_TRUE(st::wait_until([&] { return loop.states->get("quad-a/rate").has_value(); }, 10s));
  const wire::GainState before = *loop.states->get("quad-a/rate");
  const std::size_t published = loop.states->count();
  struct Case {
    const char* what;
    wire::GainRequest request;
    wire::ReplyStatus status;
    const char* reason_part;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Case> cases;
  cases.push_back({"NaN gain", stage_request("quad-a", "rate", {nan, 0.0}, 1), wire::ReplyStatus::STATUS_INVALID, "finite"});
  cases.push_back({"out of bounds", stage_request("quad-a", "rate", {0.5, 0.0}, 1), wire::ReplyStatus::STATUS_REJECTED, "rho1"});
  auto other_loop = stage_request("quad-a", "rate", {0.03, 0.0}, 1);
  other_loop.gains.loop_id = "angle";
  cases.push_back({"gains of another loop", other_loop, wire::ReplyStatus::STATUS_REJECTED, "loop"});
  cases.push_back({"unknown loop", stage_request("quad-a", "yaw", {0.03, 0.0}, 1), wire::ReplyStatus::STATUS_NOT_FOUND, "quad-a/yaw"});
  cases.push_back({"stale version", stage_request("quad-a", "rate", {0.03, 0.0}, 7), wire::ReplyStatus::STATUS_REJECTED, "version"});
  cases.push_back({"stale commit", commit_request("quad-a", "rate", 0), wire::ReplyStatus::STATUS_REJECTED, "expected_version"});
  cases.push_back({"wrong length", stage_request("quad-a", "rate", {0.03}, 1), wire::ReplyStatus::STATUS_INVALID, "2"});
  auto bad_names = stage_request("quad-a", "rate", {0.03, 0.0}, 1);
  bad_names.gains.names = {"kp", "ki"};
  cases.push_back({"wrong names", bad_names, wire::ReplyStatus::STATUS_INVALID, "rho1 rho2"});
  for (const auto& c : cases) {
    const auto rep = loop.call(c.request);
    EXPECT_EQ(rep.rep.status, c.status) << c.what << ": " << rep.rep.reason;
    EXPECT_NE(rep.rep.reason.find(c.reason_part), std::string::npos) << c.what << ": " << rep.rep.reason;
    EXPECT_EQ(rep.active_version, c.status == wire::ReplyStatus::STATUS_NOT_FOUND ? 0u : 1u) << c.what;
    EXPECT_EQ(rep.staged_version, 0u) << c.what;
    // A commit right after is refused: nothing was staged by the bad request.
    const auto commit = loop.call(commit_request("quad-a", "rate", 1));
    EXPECT_EQ(commit.rep.status, wire::ReplyStatus::STATUS_REJECTED) << c.what;
  }
  // No GainState was published, and a late joiner sees the same live state.
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(loop.states->count(), published);
  auto me2 = loop.fleet.participant("cyclone");
  GainStateWatch late(*me2);
  ASSERT_TRUE(st::wait_until([&] { return late.get("quad-a/rate").has_value(); }, 10s));
  const wire::GainState after = *late.get("quad-a/rate");
  EXPECT_EQ(after.active, before.active);
  EXPECT_EQ(after.staged_version, 0u);
  EXPECT_EQ(after.history, before.history);
  EXPECT_EQ(loop.controller->stop(), 0);
}

TEST(BadConfiguration, EachDaemonExitsTwoWithOneLineNamingTheFileAndKey) {
  TempDir dir;
  std::string bad_gain = kAtomicityConf;
  bad_gain.replace(bad_gain.find("initial = 0.03 0.005"), std::string("initial = 0.03 0.005").size(), "initial = 0.03 x");
  std::string bad_kind = kAtomicityConf;
  bad_kind.replace(bad_kind.find("kind = quadcopter"), std::string("kind = quadcopter").size(), "kind = helicopter");
  std::string bad_key = kAtomicityConf;
  bad_key.replace(bad_key.find("batch = 100"), std::string("batch = 100").size(), "bacth = 100");
  const std::string p1 = dir.write("bad_gain.conf", bad_gain);
  const std::string p2 = dir.write("bad_kind.conf", bad_kind);
  const std::string p3 = dir.write("bad_key.conf", bad_key);
  struct Case {
    std::string bin, conf, want;
  };
  const std::vector<Case> cases = {
      {controller_bin(), p1, p1 + ":19: [loop quad-a rate] initial: must be finite numbers"},
      {plantsim_bin(), p2, p2 + ":3: [plant quad-a] kind: kind must be one of"},
      {controller_bin(), p3, p3 + ":11: [asset quad-a] bacth: unknown key"},
      {controller_bin(), dir.path() + "/missing.conf", dir.path() + "/missing.conf: cannot read"},
      {plantsim_bin(), p2 + "x", p2 + "x: cannot read"},
  };
  for (const auto& c : cases) {
    ChildProcess p({c.bin, "--config", c.conf, "--vendor", "cyclone", "--domain", "1", "--insecure"});
    const auto rc = p.wait(10s);
    ASSERT_TRUE(rc.has_value()) << c.bin << " hung on " << c.conf;
    EXPECT_EQ(*rc, 2) << p.err();
    EXPECT_NE(p.err().find(c.want), std::string::npos) << p.err();
    const std::string err = p.err();
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  }
  ChildProcess flag({plantsim_bin(), "--config", p1, "--clock", "sometimes"});
  ASSERT_EQ(flag.wait(10s).value_or(-1), 2);
  EXPECT_NE(flag.err().find("--clock must be lockstep or realtime"), std::string::npos) << flag.err();
}

}  // namespace
}  // namespace sintonia::testing::loops

namespace sintonia::testing::loops {
namespace {

// plantsim kept every step's latency for its report (8 bytes a step, up to 160 MB a plant); its
// latencies are now a fixed histogram. After a warm-up, a long lockstep run does not grow it:
// under 2 bytes a step over 100,000 steps (the old code: 8).
TEST(Memory, PlantsimStaysFlatOverALongLockstepRun) {
  Loop loop(kAtomicityConf);
  std::atomic<double> steps{0};
  st::Subscription<wire::Heartbeat> beats(*loop.me, st::topics::heartbeats(), [&](const wire::Heartbeat& h) {
    if (h.service_kind != "plantsim") return;
    for (const auto& c : h.counters)
      if (c.name == "quad-a.steps") steps = c.value;
  });
  loop.start_controller();
  loop.start_plant({"--steps", "100000000"});
  ASSERT_TRUE(st::wait_until([&] { return steps.load() >= 20'000; }, 60s)) << loop.plantsim->err();
  const double steps0 = steps.load();
  const long rss0 = resident_bytes(loop.plantsim->pid());
  ASSERT_TRUE(st::wait_until([&] { return steps.load() >= steps0 + 100'000; }, 120s)) << loop.plantsim->err();
  const double steps1 = steps.load();
  const long rss1 = resident_bytes(loop.plantsim->pid());
  const double per_step = static_cast<double>(rss1 - rss0) / (steps1 - steps0);
  std::printf("plantsim RSS %ld -> %ld bytes over %.0f steps: %.3f bytes a step\n", rss0, rss1, steps1 - steps0, per_step);
  EXPECT_LT(per_step, 2.0);
  EXPECT_EQ(loop.plantsim->stop(), 0) << loop.plantsim->err();
}

TEST(RealTime, OneKilohertzLoopTicksAtItsPeriodAndCountsMissedDeadlines) {
  std::string conf = kAtomicityConf;
  for (std::size_t at = conf.find("ts_s = 0.0041"); at != std::string::npos; at = conf.find("ts_s = 0.0041")) {
    conf.replace(at, std::string("ts_s = 0.0041").size(), "ts_s = 0.001");
  }
  Loop loop(conf);
  loop.start_controller({"--clock", "realtime"});
  loop.start_plant({"--clock", "realtime", "--duration-s", "2"});
  const auto rc = loop.plantsim->wait(30s);
  ASSERT_TRUE(rc.has_value());
  ASSERT_EQ(*rc, 0) << loop.plantsim->err();
  const std::string out = loop.plantsim->out();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(ticks=(\d+) missed=(\d+) miss_rate=\S+ skipped=(\d+))"))) << out;
  const long ticks = std::stol(m[1]), missed = std::stol(m[2]), skipped = std::stol(m[3]);
  // 2 s at 1 ms: every release is either run or skipped (skip policy), ±1 at the ends.
  EXPECT_NEAR(static_cast<double>(ticks + skipped), 2000.0, 2.0) << out;
  EXPECT_LE(missed, ticks) << out;
  EXPECT_GT(ticks, 1000) << out;  // a loaded 2-core machine still runs most ticks
  // The controller answered the plant's samples (steps are in its samples stream).
  EXPECT_GT(loop.recorder->samples("quad-a/rate"), static_cast<std::size_t>(ticks / 2));
  EXPECT_EQ(loop.controller->stop(), 0);
}

}  // namespace
}  // namespace sintonia::testing::loops
