#include "sintonia/controller/loop_host.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;
using wire::GainAction;
using wire::ReplyStatus;

HostedLoopConfig config() {
  HostedLoopConfig c;
  c.spec.loop_id = "quad.roll.velocity";
  c.spec.controller_class = ControllerClass::CTRL_PI;
  c.spec.ts_s = 0.01;
  c.spec.gain_names = {"rho", "varrho"};
  c.spec.bounds = {{0.0, 1.0}, {0.0, 0.1}};
  c.spec.u_min = -1.0;
  c.spec.u_max = 1.0;
  c.initial_values = {0.1809, 0.0};
  c.experiment_bounds = {0.5, 10.0};
  c.allowed_requesters = {"tuner", "operator"};
  return c;
}

// A gain request and the monotonic time it is served at (for leases).
struct Sent {
  wire::GainRequest req;
  std::int64_t now_ns = 0;
};
wire::GainReply serve(LoopHost& host, const Sent& s) { return host.handle_gain(s.req, s.now_ns); }

Sent stage(std::uint64_t expected, std::vector<double> v) {
  Sent s;
  wire::GainRequest& g = s.req;
  g.req.requester = "tuner";
  g.asset_id = g.gains.asset_id = "quad";
  g.loop_id = g.gains.loop_id = "roll.velocity";
  g.action = wire::GainAction::GAIN_STAGE;
  g.gains.values = std::move(v);
  g.expected_version = expected;
  return s;
}
Sent action(wire::GainAction a, std::uint64_t expected, std::uint64_t target = 0) {
  Sent s = stage(expected, {});
  s.req.action = a;
  s.req.target_version = target;
  return s;
}
// A commit naming the set that `staged` (a stage's reply) staged.
Sent commit(const wire::GainReply& staged, std::uint64_t expected) {
  Sent s = action(wire::GainAction::GAIN_COMMIT, expected);
  s.req.gains.version = staged.staged_version;
  s.req.gains.hash = staged.staged_hash;
  return s;
}

class LoopHostTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sintonia_loop_host_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(LoopHostTest, CommitIsPersistedThenAppliedAtTheNextStep) {
  GainStore store(dir_);
  LoopHost host(config(), &store);
  EXPECT_EQ(store.load("quad.roll.velocity")->active_version, 1u);  // version 1 persisted at start
  host.step(0.0, 0.0);
  const wire::GainReply staged = serve(host, stage(1, {0.2361, 0.001273}));
  ASSERT_EQ(staged.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(host.state().staged_version, 2u);
  const wire::GainReply r = serve(host, commit(staged, 1));
  ASSERT_EQ(r.rep.status, ReplyStatus::STATUS_OK) << r.rep.reason;
  EXPECT_EQ(r.active_version, 2u);
  EXPECT_EQ(store.load("quad.roll.velocity")->active_version, 2u);  // on disk before it runs
  EXPECT_EQ(host.state().live_version, 1u);
  const LoopStep s = host.step(0.0, 0.0);
  EXPECT_TRUE(s.applied_commit);
  EXPECT_EQ(s.version, 2u);
  const GainStateSnapshot st = host.state();
  EXPECT_EQ(st.live_version, 2u);
  EXPECT_EQ(st.live_since_step, 1);
  EXPECT_EQ(st.history, (std::vector<std::uint64_t>{1, 2}));
  EXPECT_EQ(st.staged_version, 0u);
}

TEST_F(LoopHostTest, RestartRunsTheLastCommitAndForgetsTheStagedSet) {
  GainStore store(dir_);
  {
    LoopHost host(config(), &store);
    const wire::GainReply staged = serve(host, stage(1, {0.2, 0.001}));
    ASSERT_EQ(staged.rep.status, ReplyStatus::STATUS_OK);
    ASSERT_EQ(serve(host, commit(staged, 1)).rep.status, ReplyStatus::STATUS_OK);
    ASSERT_EQ(serve(host, stage(2, {0.3, 0.002})).rep.status, ReplyStatus::STATUS_OK);  // never committed
  }
  LoopHost again(config(), &store);
  EXPECT_EQ(again.state().committed->version, 2u);
  EXPECT_EQ(again.state().staged_version, 0u);
  EXPECT_EQ(again.step(0.0, 0.0).version, 2u);
}

TEST_F(LoopHostTest, BadCommandsGetTheirCodeAndChangeNothing) {
  GainStore store(dir_);
  LoopHost host(config(), &store);
  const auto before = store.load("quad.roll.velocity")->sets.size();
  Sent other_loop = stage(1, {0.2, 0.001});
  other_loop.req.gains.loop_id = "roll.angle";
  Sent stranger = stage(1, {0.2, 0.001});
  stranger.req.req.requester = "mallory";
  Sent misrouted = stage(1, {0.2, 0.001});
  misrouted.req.loop_id = "roll.angle";
  struct Case {
    Sent cmd;
    ReplyStatus code;
    const char* text;
  };
  const std::vector<Case> cases = {
      {stage(1, {NAN, 0.001}), ReplyStatus::STATUS_INVALID, "values[0] (rho) must be finite"},
      {stage(1, {0.2}), ReplyStatus::STATUS_INVALID, "values must hold 2 gains"},
      {stage(1, {2.0, 0.001}), ReplyStatus::STATUS_REJECTED, "values[0] (rho) must be in [0, 1] (got 2)"},
      {stage(0, {0.2, 0.001}), ReplyStatus::STATUS_REJECTED, "expected_version must be the active version 1"},
      {other_loop, ReplyStatus::STATUS_REJECTED, "loop_id must be 'quad.roll.velocity' (got 'quad.roll.angle')"},
      {stranger, ReplyStatus::STATUS_UNAUTHORIZED, "requester 'mallory' may not change"},
      {misrouted, ReplyStatus::STATUS_NOT_FOUND, "loop_id must be 'quad.roll.velocity'"},
      {action(GainAction::GAIN_COMMIT, 1), ReplyStatus::STATUS_REJECTED, "commit needs a staged set"},
      {action(GainAction::GAIN_ROLLBACK, 1, 9), ReplyStatus::STATUS_NOT_FOUND, "target_version must be a committed version"},
  };
  for (const Case& c : cases) {
    const wire::GainReply r = serve(host, c.cmd);
    EXPECT_EQ(r.rep.status, c.code) << c.text << ": " << r.rep.reason;
    EXPECT_THAT(r.rep.reason, HasSubstr(c.text));
    EXPECT_EQ(r.active_version, 1u);
    EXPECT_EQ(host.state().staged_version, 0u);
  }
  EXPECT_EQ(store.load("quad.roll.velocity")->sets.size(), before);
  EXPECT_FALSE(host.step(0.0, 0.0).applied_commit);
}

TEST_F(LoopHostTest, FailedSaveRejectsTheCommitAndNothingReachesTheLoop) {
  auto store = std::make_unique<GainStore>(dir_);
  LoopHost host(config(), store.get());
  const wire::GainReply staged = serve(host, stage(1, {0.2, 0.001}));
  ASSERT_EQ(staged.rep.status, ReplyStatus::STATUS_OK);
  std::filesystem::remove_all(dir_);  // the store can no longer write
  const wire::GainReply r = serve(host, commit(staged, 1));
  EXPECT_EQ(r.rep.status, ReplyStatus::STATUS_ERROR);
  EXPECT_THAT(r.rep.reason, HasSubstr("gain store file"));
  EXPECT_EQ(r.active_version, 1u);
  EXPECT_EQ(host.state().staged_version, 2u);  // still staged: the operator may retry
  EXPECT_FALSE(host.step(0.0, 0.0).applied_commit);
}

TEST_F(LoopHostTest, RollbackCommitsEarlierValues) {
  LoopHost host(config(), nullptr);
  const wire::GainReply staged = serve(host, stage(1, {0.2, 0.001}));
  ASSERT_EQ(staged.rep.status, ReplyStatus::STATUS_OK);
  ASSERT_EQ(serve(host, commit(staged, 1)).rep.status, ReplyStatus::STATUS_OK);
  const wire::GainReply r = serve(host, action(GainAction::GAIN_ROLLBACK, 2, 1));
  ASSERT_EQ(r.rep.status, ReplyStatus::STATUS_OK) << r.rep.reason;
  EXPECT_EQ(r.active_version, 3u);
  EXPECT_EQ(host.step(0.0, 0.0).version, 3u);
  EXPECT_EQ(host.state().committed->values, (std::vector<double>{0.1809, 0.0}));
}

TEST_F(LoopHostTest, ExperimentCommandRunsAndAbortsOnTheLoopThread) {
  LoopHost host(config(), nullptr);
  wire::ExperimentCommand e;
  e.req.requester = "operator";
  e.asset_id = "quad";
  e.loop_id = "roll.velocity";
  e.experiment_id = "sq1";
  e.action = wire::ExperimentAction::EXPERIMENT_START;
  e.design.excitation = wire::ExcitationKind::EXC_SQUARE;
  e.design.amplitude = 0.3;
  e.design.period_s = 0.04;
  e.design.duration_s = 1.0;
  e.design.output_limit = 1.0;
  wire::ExperimentCommand too_big = e;
  too_big.design.amplitude = 0.8;  // experiment_bounds.max_amplitude = 0.5
  EXPECT_EQ(host.handle_experiment(too_big, 0).rep.status, ReplyStatus::STATUS_INVALID);
  ASSERT_EQ(host.handle_experiment(e, 0).rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(host.handle_experiment(e, 0).rep.status, ReplyStatus::STATUS_BUSY);
  EXPECT_DOUBLE_EQ(host.step(0.0, 0.0).control, 0.3);
  EXPECT_DOUBLE_EQ(host.step(0.0, 0.0).control, 0.3);
  const LoopStep tripped = host.step(0.0, 1.5);
  EXPECT_EQ(tripped.experiment, ExperimentState::kAborted);
  std::string why;
  EXPECT_EQ(host.experiment_report(&why).decision.reason, AbortReason::kOutputEnvelope);
  EXPECT_EQ(why, "output 1.5 outside envelope [-1, 1] at step 2");
  ASSERT_EQ(host.handle_experiment(e, 0).rep.status, ReplyStatus::STATUS_OK);  // free again
  host.step(0.0, 0.0);
  wire::ExperimentCommand stop = e;
  stop.action = wire::ExperimentAction::EXPERIMENT_STOP;
  ASSERT_EQ(host.handle_experiment(stop, 0).rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(host.step(0.0, 0.0).experiment, ExperimentState::kAborted);
  EXPECT_EQ(host.experiment_report(nullptr).decision.reason, AbortReason::kOperator);
}

TEST_F(LoopHostTest, ConcurrentCommandsWhileTheLoopRuns) {
  // A command thread commits 500 versions while this thread steps the loop; the loop ends on
  // the last one and the versions it ran never decrease.
  LoopHost host(config(), nullptr);
  std::atomic<bool> done{false};
  std::thread commander([&] {
    for (std::uint64_t v = 1; v <= 500; ++v) {
      const double x = static_cast<double>(v) / 1000.0;
      const wire::GainReply staged = serve(host, stage(v, {x, x / 100.0}));
      if (staged.rep.status != ReplyStatus::STATUS_OK) break;
      if (serve(host, commit(staged, v)).rep.status != ReplyStatus::STATUS_OK) break;
    }
    done = true;
  });
  std::uint64_t last = 0;
  bool monotone = true;
  while (!done || host.state().live_version != host.state().committed->version) {
    const LoopStep s = host.step(0.1, 0.0);
    monotone = monotone && s.version >= last;
    last = s.version;
  }
  commander.join();
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last, 501u);
}

// ------------------------------------------------------------------------------ commit protocol
Sent as_job(Sent g, const std::string& job, std::int64_t now_ns, double lease_s = 10.0) {
  g.req.job_id = job;
  g.req.lease_s = lease_s;
  g.now_ns = now_ns;
  return g;
}

TEST_F(LoopHostTest, ACommitNamesItsStagedSetSoARestageByAnotherClientIsNotCommitted) {
  LoopHost host(config(), nullptr);
  const wire::GainReply mine = serve(host, stage(1, {0.2, 0.001}));
  ASSERT_EQ(mine.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(mine.staged_version, 2u);
  EXPECT_EQ(mine.staged_hash, gain_set_hash("quad.roll.velocity", ControllerClass::CTRL_PI, 2, {0.2, 0.001}));
  Sent rogue = stage(1, {0.07, 0.0});
  rogue.req.req.requester = "operator";
  ASSERT_EQ(serve(host, rogue).rep.status, ReplyStatus::STATUS_OK);  // no lease: a stage replaces the staged set
  const wire::GainReply r = serve(host, commit(mine, 1));
  EXPECT_EQ(r.rep.status, ReplyStatus::STATUS_REJECTED);
  EXPECT_THAT(r.rep.reason, HasSubstr("staged again since"));
  EXPECT_EQ(r.active_version, 1u);
  EXPECT_EQ(host.state().committed->values, (std::vector<double>{0.1809, 0.0}));
  // A commit that names nothing while something is staged is refused as malformed.
  const wire::GainReply unnamed = serve(host, action(GainAction::GAIN_COMMIT, 1));
  EXPECT_EQ(unnamed.rep.status, ReplyStatus::STATUS_INVALID);
  EXPECT_THAT(unnamed.rep.reason, HasSubstr("must name the staged set"));
  EXPECT_EQ(host.state().committed->version, 1u);
}

TEST_F(LoopHostTest, ALeaseKeepsEveryoneElseOffTheLoopUntilReleasedOrExpired) {
  LoopHost host(config(), nullptr);
  constexpr std::int64_t s = 1'000'000'000;
  ASSERT_EQ(serve(host, as_job(action(GainAction::GAIN_LEASE, 1), "job-a", 0)).rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(host.lease_holder(0), "job-a");
  // Anyone else: stage, commit, discard, another job's lease and an experiment start are busy.
  for (const Sent& c : {stage(1, {0.07, 0.0}), action(GainAction::GAIN_DISCARD, 1), action(GainAction::GAIN_COMMIT, 1),
                               as_job(action(GainAction::GAIN_LEASE, 1), "job-b", s),
                               as_job(stage(1, {0.07, 0.0}), "job-b", s)}) {
    const wire::GainReply r = serve(host, c);
    EXPECT_EQ(r.rep.status, ReplyStatus::STATUS_BUSY) << r.rep.reason;
    EXPECT_THAT(r.rep.reason, HasSubstr("held by job 'job-a'"));
  }
  wire::ExperimentCommand e;
  e.req.requester = "tuner";
  e.asset_id = "quad";
  e.loop_id = "roll.velocity";
  e.experiment_id = "x";
  e.action = wire::ExperimentAction::EXPERIMENT_START;
  e.design.excitation = wire::ExcitationKind::EXC_SQUARE;
  e.design.amplitude = 0.1;
  e.design.duration_s = 1.0;
  e.design.period_s = 0.5;
  EXPECT_EQ(host.handle_experiment(e, s).rep.status, ReplyStatus::STATUS_BUSY);
  EXPECT_EQ(host.state().staged_version, 0u);
  // The holder works and renews its lease.
  const wire::GainReply staged = serve(host, as_job(stage(1, {0.2, 0.001}), "job-a", 2 * s));
  ASSERT_EQ(staged.rep.status, ReplyStatus::STATUS_OK) << staged.rep.reason;
  ASSERT_EQ(serve(host, as_job(commit(staged, 1), "job-a", 3 * s)).rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(host.lease_holder(12 * s), "job-a");  // renewed at 3 s for 10 s
  EXPECT_EQ(host.lease_holder(13 * s), "");       // expired
  // Released: free for anyone at once.
  ASSERT_EQ(serve(host, as_job(action(GainAction::GAIN_RELEASE, 2), "job-a", 4 * s)).rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(host.lease_holder(4 * s), "");
  EXPECT_EQ(serve(host, as_job(action(GainAction::GAIN_LEASE, 2), "job-b", 4 * s)).rep.status, ReplyStatus::STATUS_OK);
  // A lease needs a bounded duration.
  const wire::GainReply bad = serve(host, as_job(action(GainAction::GAIN_LEASE, 2), "job-b", 4 * s, 1e9));
  EXPECT_EQ(bad.rep.status, ReplyStatus::STATUS_INVALID);
  EXPECT_THAT(bad.rep.reason, HasSubstr("lease_s"));
}

TEST_F(LoopHostTest, AnOperatorRollbackWinsOverALeaseAndTheJobIsRefusedAfterwards) {
  LoopHost host(config(), nullptr);
  const wire::GainReply staged = serve(host, as_job(stage(1, {0.2, 0.001}), "job-a", 0));
  ASSERT_EQ(serve(host, as_job(commit(staged, 1), "job-a", 0)).rep.status, ReplyStatus::STATUS_OK);
  Sent rb = action(GainAction::GAIN_ROLLBACK, 2, 1);
  rb.req.req.requester = "operator";
  const wire::GainReply r = serve(host, rb);
  ASSERT_EQ(r.rep.status, ReplyStatus::STATUS_OK) << r.rep.reason;
  EXPECT_EQ(r.active_version, 3u);
  EXPECT_EQ(r.lease_job_id, "");
  const wire::GainReply late = serve(host, as_job(stage(3, {0.3, 0.001}), "job-a", 0));
  EXPECT_EQ(late.rep.status, ReplyStatus::STATUS_REJECTED);
  EXPECT_THAT(late.rep.reason, HasSubstr("broken by an operator's rollback"));
  EXPECT_EQ(host.state().staged_version, 0u);
}

TEST_F(LoopHostTest, AnsweredCommitsAreAnsweredTheSameWayAfterARestart) {
  GainStore store(dir_);
  wire::GainReply first;
  Sent c;
  {
    LoopHost host(config(), &store);
    const wire::GainReply staged = serve(host, stage(1, {0.2, 0.001}));
    c = commit(staged, 1);
    c.req.req.request_id = "tuner-1f-7";
    first = serve(host, c);
    ASSERT_EQ(first.rep.status, ReplyStatus::STATUS_OK);
    EXPECT_EQ(store.load("quad.roll.velocity")->answered,
              (std::vector<AnsweredRequest>{{"tuner-1f-7", 2}}));  // in the same write as version 2
  }  // the reply is lost with the process
  LoopHost again(config(), &store);
  const wire::GainReply resent = serve(again, c);  // nothing staged any more, yet the same answer
  EXPECT_EQ(resent.rep.status, ReplyStatus::STATUS_OK) << resent.rep.reason;
  EXPECT_EQ(resent.active_version, 2u);
  EXPECT_EQ(resent.active_hash, first.active_hash);
  EXPECT_EQ(again.state().history, (std::vector<std::uint64_t>{1, 2}));  // not carried out twice
  // A rollback resent after its reply was lost is not carried out twice either.
  Sent rb = action(GainAction::GAIN_ROLLBACK, 2, 1);
  rb.req.req.request_id = "op-rb-1";
  ASSERT_EQ(serve(again, rb).rep.status, ReplyStatus::STATUS_OK);
  ASSERT_EQ(serve(again, rb).active_version, 3u);
  EXPECT_EQ(again.state().history, (std::vector<std::uint64_t>{1, 2, 3}));
  // An id that cannot be recorded is refused before anything happens.
  rb.req.req.request_id = "has space";
  EXPECT_EQ(serve(again, rb).rep.status, ReplyStatus::STATUS_INVALID);
  EXPECT_EQ(again.state().committed->version, 3u);
}

}  // namespace
}  // namespace sintonia::controller
