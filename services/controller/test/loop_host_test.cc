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

HostedLoopConfig config() {
  HostedLoopConfig c;
  c.spec.loop_id = "quad.roll.velocity";
  c.spec.structure = Structure::kPi;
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

GainCommand stage(std::uint64_t expected, std::vector<double> v) {
  GainCommand g;
  g.requester = "tuner";
  g.loop_id = "quad.roll.velocity";
  g.gains_loop_id = "quad.roll.velocity";
  g.action = GainAction::kStage;
  g.values = std::move(v);
  g.expected_version = expected;
  return g;
}
GainCommand action(GainAction a, std::uint64_t expected, std::uint64_t target = 0) {
  GainCommand g = stage(expected, {});
  g.action = a;
  g.target_version = target;
  return g;
}
// A commit naming the set that `staged` (a stage's reply) staged.
GainCommand commit(const CommandReply& staged, std::uint64_t expected) {
  GainCommand g = action(GainAction::kCommit, expected);
  g.staged = staged.staged;
  return g;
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
  const CommandReply staged = host.handle_gain(stage(1, {0.2361, 0.001273}));
  ASSERT_EQ(staged.code, ReplyCode::kOk);
  EXPECT_EQ(host.state().staged_version, 2u);
  const CommandReply r = host.handle_gain(commit(staged, 1));
  ASSERT_EQ(r.code, ReplyCode::kOk) << r.reason;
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
    const CommandReply staged = host.handle_gain(stage(1, {0.2, 0.001}));
    ASSERT_EQ(staged.code, ReplyCode::kOk);
    ASSERT_EQ(host.handle_gain(commit(staged, 1)).code, ReplyCode::kOk);
    ASSERT_EQ(host.handle_gain(stage(2, {0.3, 0.002})).code, ReplyCode::kOk);  // never committed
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
  GainCommand other_loop = stage(1, {0.2, 0.001});
  other_loop.gains_loop_id = "quad.roll.angle";
  GainCommand stranger = stage(1, {0.2, 0.001});
  stranger.requester = "mallory";
  GainCommand misrouted = stage(1, {0.2, 0.001});
  misrouted.loop_id = "quad.roll.angle";
  struct Case {
    GainCommand cmd;
    ReplyCode code;
    const char* text;
  };
  const std::vector<Case> cases = {
      {stage(1, {NAN, 0.001}), ReplyCode::kInvalid, "values[0] (rho) must be finite"},
      {stage(1, {0.2}), ReplyCode::kInvalid, "values must hold 2 gains"},
      {stage(1, {2.0, 0.001}), ReplyCode::kRejected, "values[0] (rho) must be in [0, 1] (got 2)"},
      {stage(0, {0.2, 0.001}), ReplyCode::kRejected, "expected_version must be the active version 1"},
      {other_loop, ReplyCode::kRejected, "loop_id must be 'quad.roll.velocity' (got 'quad.roll.angle')"},
      {stranger, ReplyCode::kUnauthorized, "requester 'mallory' may not change"},
      {misrouted, ReplyCode::kNotFound, "loop_id must be 'quad.roll.velocity'"},
      {action(GainAction::kCommit, 1), ReplyCode::kRejected, "commit needs a staged set"},
      {action(GainAction::kRollback, 1, 9), ReplyCode::kNotFound, "target_version must be a committed version"},
  };
  for (const Case& c : cases) {
    const CommandReply r = host.handle_gain(c.cmd);
    EXPECT_EQ(r.code, c.code) << c.text << ": " << r.reason;
    EXPECT_THAT(r.reason, HasSubstr(c.text));
    EXPECT_EQ(r.active_version, 1u);
    EXPECT_EQ(host.state().staged_version, 0u);
  }
  EXPECT_EQ(store.load("quad.roll.velocity")->sets.size(), before);
  EXPECT_FALSE(host.step(0.0, 0.0).applied_commit);
}

TEST_F(LoopHostTest, FailedSaveRejectsTheCommitAndNothingReachesTheLoop) {
  auto store = std::make_unique<GainStore>(dir_);
  LoopHost host(config(), store.get());
  const CommandReply staged = host.handle_gain(stage(1, {0.2, 0.001}));
  ASSERT_EQ(staged.code, ReplyCode::kOk);
  std::filesystem::remove_all(dir_);  // the store can no longer write
  const CommandReply r = host.handle_gain(commit(staged, 1));
  EXPECT_EQ(r.code, ReplyCode::kError);
  EXPECT_THAT(r.reason, HasSubstr("gain store file"));
  EXPECT_EQ(r.active_version, 1u);
  EXPECT_EQ(host.state().staged_version, 2u);  // still staged: the operator may retry
  EXPECT_FALSE(host.step(0.0, 0.0).applied_commit);
}

TEST_F(LoopHostTest, RollbackCommitsEarlierValues) {
  LoopHost host(config(), nullptr);
  const CommandReply staged = host.handle_gain(stage(1, {0.2, 0.001}));
  ASSERT_EQ(staged.code, ReplyCode::kOk);
  ASSERT_EQ(host.handle_gain(commit(staged, 1)).code, ReplyCode::kOk);
  const CommandReply r = host.handle_gain(action(GainAction::kRollback, 2, 1));
  ASSERT_EQ(r.code, ReplyCode::kOk) << r.reason;
  EXPECT_EQ(r.active_version, 3u);
  EXPECT_EQ(host.step(0.0, 0.0).version, 3u);
  EXPECT_EQ(host.state().committed->values, (std::vector<double>{0.1809, 0.0}));
}

TEST_F(LoopHostTest, ExperimentCommandRunsAndAbortsOnTheLoopThread) {
  LoopHost host(config(), nullptr);
  ExperimentCommandCore e;
  e.requester = "operator";
  e.loop_id = "quad.roll.velocity";
  e.experiment_id = "sq1";
  e.design.excitation = ExcitationKind::kSquare;
  e.design.amplitude = 0.3;
  e.design.period_s = 0.04;
  e.design.duration_s = 1.0;
  e.design.output_limit = 1.0;
  ExperimentCommandCore too_big = e;
  too_big.design.amplitude = 0.8;  // experiment_bounds.max_amplitude = 0.5
  EXPECT_EQ(host.handle_experiment(too_big).code, ReplyCode::kInvalid);
  ASSERT_EQ(host.handle_experiment(e).code, ReplyCode::kOk);
  EXPECT_EQ(host.handle_experiment(e).code, ReplyCode::kBusy);
  EXPECT_DOUBLE_EQ(host.step(0.0, 0.0).control, 0.3);
  EXPECT_DOUBLE_EQ(host.step(0.0, 0.0).control, 0.3);
  const LoopStep tripped = host.step(0.0, 1.5);
  EXPECT_EQ(tripped.experiment, ExperimentState::kAborted);
  std::string why;
  EXPECT_EQ(host.experiment_report(&why).decision.reason, AbortReason::kOutputEnvelope);
  EXPECT_EQ(why, "output 1.5 outside envelope [-1, 1] at step 2");
  ASSERT_EQ(host.handle_experiment(e).code, ReplyCode::kOk);  // free again
  host.step(0.0, 0.0);
  ExperimentCommandCore stop = e;
  stop.start = false;
  ASSERT_EQ(host.handle_experiment(stop).code, ReplyCode::kOk);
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
      const CommandReply staged = host.handle_gain(stage(v, {x, x / 100.0}));
      if (staged.code != ReplyCode::kOk) break;
      if (host.handle_gain(commit(staged, v)).code != ReplyCode::kOk) break;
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
GainCommand as_job(GainCommand g, const std::string& job, std::int64_t now_ns, double lease_s = 10.0) {
  g.lease = {job, lease_s, now_ns};
  return g;
}

TEST_F(LoopHostTest, ACommitNamesItsStagedSetSoARestageByAnotherClientIsNotCommitted) {
  LoopHost host(config(), nullptr);
  const CommandReply mine = host.handle_gain(stage(1, {0.2, 0.001}));
  ASSERT_EQ(mine.code, ReplyCode::kOk);
  EXPECT_EQ(mine.staged.version, 2u);
  EXPECT_EQ(mine.staged.hash, gain_set_hash("quad.roll.velocity", Structure::kPi, 2, {0.2, 0.001}));
  GainCommand rogue = stage(1, {0.07, 0.0});
  rogue.requester = "operator";
  ASSERT_EQ(host.handle_gain(rogue).code, ReplyCode::kOk);  // no lease: a stage replaces the staged set
  const CommandReply r = host.handle_gain(commit(mine, 1));
  EXPECT_EQ(r.code, ReplyCode::kRejected);
  EXPECT_THAT(r.reason, HasSubstr("staged again since"));
  EXPECT_EQ(r.active_version, 1u);
  EXPECT_EQ(host.state().committed->values, (std::vector<double>{0.1809, 0.0}));
  // A commit that names nothing while something is staged is refused as malformed.
  const CommandReply unnamed = host.handle_gain(action(GainAction::kCommit, 1));
  EXPECT_EQ(unnamed.code, ReplyCode::kInvalid);
  EXPECT_THAT(unnamed.reason, HasSubstr("must name the staged set"));
  EXPECT_EQ(host.state().committed->version, 1u);
}

TEST_F(LoopHostTest, ALeaseKeepsEveryoneElseOffTheLoopUntilReleasedOrExpired) {
  LoopHost host(config(), nullptr);
  constexpr std::int64_t s = 1'000'000'000;
  ASSERT_EQ(host.handle_gain(as_job(action(GainAction::kLease, 1), "job-a", 0)).code, ReplyCode::kOk);
  EXPECT_EQ(host.lease_holder(0), "job-a");
  // Anyone else: stage, commit, discard, another job's lease and an experiment start are busy.
  for (const GainCommand& c : {stage(1, {0.07, 0.0}), action(GainAction::kDiscard, 1), action(GainAction::kCommit, 1),
                               as_job(action(GainAction::kLease, 1), "job-b", s),
                               as_job(stage(1, {0.07, 0.0}), "job-b", s)}) {
    const CommandReply r = host.handle_gain(c);
    EXPECT_EQ(r.code, ReplyCode::kBusy) << r.reason;
    EXPECT_THAT(r.reason, HasSubstr("held by job 'job-a'"));
  }
  ExperimentCommandCore e;
  e.requester = "tuner";
  e.loop_id = "quad.roll.velocity";
  e.experiment_id = "x";
  e.design.excitation = ExcitationKind::kSquare;
  e.design.amplitude = 0.1;
  e.design.duration_s = 1.0;
  e.design.period_s = 0.5;
  e.lease.now_ns = s;
  EXPECT_EQ(host.handle_experiment(e).code, ReplyCode::kBusy);
  EXPECT_EQ(host.state().staged_version, 0u);
  // The holder works and renews its lease.
  const CommandReply staged = host.handle_gain(as_job(stage(1, {0.2, 0.001}), "job-a", 2 * s));
  ASSERT_EQ(staged.code, ReplyCode::kOk) << staged.reason;
  ASSERT_EQ(host.handle_gain(as_job(commit(staged, 1), "job-a", 3 * s)).code, ReplyCode::kOk);
  EXPECT_EQ(host.lease_holder(12 * s), "job-a");  // renewed at 3 s for 10 s
  EXPECT_EQ(host.lease_holder(13 * s), "");       // expired
  // Released: free for anyone at once.
  ASSERT_EQ(host.handle_gain(as_job(action(GainAction::kRelease, 2), "job-a", 4 * s)).code, ReplyCode::kOk);
  EXPECT_EQ(host.lease_holder(4 * s), "");
  EXPECT_EQ(host.handle_gain(as_job(action(GainAction::kLease, 2), "job-b", 4 * s)).code, ReplyCode::kOk);
  // A lease needs a bounded duration.
  const CommandReply bad = host.handle_gain(as_job(action(GainAction::kLease, 2), "job-b", 4 * s, 1e9));
  EXPECT_EQ(bad.code, ReplyCode::kInvalid);
  EXPECT_THAT(bad.reason, HasSubstr("lease_s"));
}

TEST_F(LoopHostTest, AnOperatorRollbackWinsOverALeaseAndTheJobIsRefusedAfterwards) {
  LoopHost host(config(), nullptr);
  const CommandReply staged = host.handle_gain(as_job(stage(1, {0.2, 0.001}), "job-a", 0));
  ASSERT_EQ(host.handle_gain(as_job(commit(staged, 1), "job-a", 0)).code, ReplyCode::kOk);
  GainCommand rb = action(GainAction::kRollback, 2, 1);
  rb.requester = "operator";
  const CommandReply r = host.handle_gain(rb);
  ASSERT_EQ(r.code, ReplyCode::kOk) << r.reason;
  EXPECT_EQ(r.active_version, 3u);
  EXPECT_EQ(r.lease_job_id, "");
  const CommandReply late = host.handle_gain(as_job(stage(3, {0.3, 0.001}), "job-a", 0));
  EXPECT_EQ(late.code, ReplyCode::kRejected);
  EXPECT_THAT(late.reason, HasSubstr("broken by an operator's rollback"));
  EXPECT_EQ(host.state().staged_version, 0u);
}

TEST_F(LoopHostTest, AnsweredCommitsAreAnsweredTheSameWayAfterARestart) {
  GainStore store(dir_);
  CommandReply first;
  GainCommand c;
  {
    LoopHost host(config(), &store);
    const CommandReply staged = host.handle_gain(stage(1, {0.2, 0.001}));
    c = commit(staged, 1);
    c.request_id = "tuner-1f-7";
    first = host.handle_gain(c);
    ASSERT_EQ(first.code, ReplyCode::kOk);
    EXPECT_EQ(store.load("quad.roll.velocity")->answered,
              (std::vector<AnsweredRequest>{{"tuner-1f-7", 2}}));  // in the same write as version 2
  }  // the reply is lost with the process
  LoopHost again(config(), &store);
  const CommandReply resent = again.handle_gain(c);  // nothing staged any more, yet the same answer
  EXPECT_EQ(resent.code, ReplyCode::kOk) << resent.reason;
  EXPECT_EQ(resent.active_version, 2u);
  EXPECT_EQ(resent.active_hash, first.active_hash);
  EXPECT_EQ(again.state().history, (std::vector<std::uint64_t>{1, 2}));  // not carried out twice
  // A rollback resent after its reply was lost is not carried out twice either.
  GainCommand rb = action(GainAction::kRollback, 2, 1);
  rb.request_id = "op-rb-1";
  ASSERT_EQ(again.handle_gain(rb).code, ReplyCode::kOk);
  ASSERT_EQ(again.handle_gain(rb).active_version, 3u);
  EXPECT_EQ(again.state().history, (std::vector<std::uint64_t>{1, 2, 3}));
  // An id that cannot be recorded is refused before anything happens.
  rb.request_id = "has space";
  EXPECT_EQ(again.handle_gain(rb).code, ReplyCode::kInvalid);
  EXPECT_EQ(again.state().committed->version, 3u);
}

TEST(ControllerHost, RoutesByLoopId) {
  ControllerHost hosts(nullptr);
  hosts.add_loop(config());
  HostedLoopConfig angle = config();
  angle.spec.loop_id = "quad.roll.angle";
  angle.spec.structure = Structure::kP;
  angle.spec.gain_names = {"kp"};
  angle.spec.bounds = {{0.0, 10.0}};
  angle.initial_values = {2.0};
  hosts.add_loop(angle);
  EXPECT_THROW(hosts.add_loop(config()), std::invalid_argument);
  EXPECT_EQ(hosts.loop_ids(), (std::vector<std::string>{"quad.roll.angle", "quad.roll.velocity"}));
  GainCommand g = stage(1, {5.0});
  g.loop_id = g.gains_loop_id = "quad.roll.angle";
  EXPECT_EQ(hosts.handle_gain(g).code, ReplyCode::kOk);
  g.loop_id = g.gains_loop_id = "quad.pitch.angle";
  const CommandReply r = hosts.handle_gain(g);
  EXPECT_EQ(r.code, ReplyCode::kNotFound);
  EXPECT_THAT(r.reason, HasSubstr("'quad.pitch.angle' is not hosted"));
  EXPECT_EQ(hosts.find("quad.roll.velocity")->state().staged_version, 0u);  // untouched
}

}  // namespace
}  // namespace sintonia::controller
