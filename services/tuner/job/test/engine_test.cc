// The job engine on a simulated single loop (y(t+1) = a y(t) + b u(t - delay), P controller):
// rejections without state change, the three apply policies, abort and restore in every phase,
// timeouts, the data gate, verification refusals, rollback on a diverging guarded trial, and
// jobs on several loops in parallel.
#include <cmath>
#include <limits>
#include <memory>

#include <gtest/gtest.h>

#include "harness.h"
#include "sintonia/tuner/journal_replay.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/limits.h"

namespace sintonia::tuner {
namespace {

using testing::Harness;
using wire::JobPhase;
using wire::ReplyStatus;

constexpr double kTs = 0.1;

struct Plant {
  double a = 0.9, b = 0.5;
  int delay = 0;  // extra samples of input delay
};

LoopConfig p_loop(const std::string& id, double kp = 0.2) {
  LoopConfig l;
  l.descriptor.asset_id = "a";
  l.descriptor.loop_id = id;
  l.descriptor.controller_class = wire::ControllerClass::CTRL_P;
  l.descriptor.ts_s = kTs;
  l.descriptor.allowed_requesters = {"op"};
  l.spec.loop_id = id;
  l.spec.controller_class = controller::ControllerClass::CTRL_P;
  l.spec.ts_s = kTs;
  l.spec.gain_names = {"kp"};
  l.spec.bounds = {{0.0, 10.0}};
  l.spec.u_min = -100.0;
  l.spec.u_max = 100.0;
  const controller::GainBook book(l.spec, {kp});
  l.active = testing::wire_set("a", *book.active(), wire::ControllerClass::CTRL_P);
  return l;
}

// Closed-loop pulse-train trial of the loop with its active gains.
struct World {
  std::map<std::string, Plant> plants;
  Harness* h = nullptr;
  std::uint64_t gaps = 0;
  double missing_fraction = 0.0;  // of the samples, lost in one run from the middle (one more gap)
  std::vector<double> pulses_s = {1.0, 2.0, 4.0};  // the pulse train's pulse widths

  Dataset trial(const std::string& loop, const std::string& id, const wire::ExperimentDesign& d) {
    const Plant& p = plants.at(loop);
    const auto gains = h->book(loop).active()->values;
    const auto r = vrft::pulse_train(pulses_s, d.amplitude, kTs);
    Dataset ds;
    ds.experiment_id = id;
    ds.loop_id = loop;
    ds.reference = r;
    std::vector<double> uh(r.size() + 8, 0.0);
    double y = 0.0;
    for (std::size_t k = 0; k < r.size(); ++k) {
      const double u = gains[0] * (r[k] - y);
      ds.measurement.push_back(y);
      ds.control.push_back(u);
      uh[k] = u;
      const double ud = k >= static_cast<std::size_t>(p.delay) ? uh[k - static_cast<std::size_t>(p.delay)] : 0.0;
      y = p.a * y + p.b * ud;
    }
    ds.expected_samples = ds.received_samples = r.size() + gaps;
    ds.received_samples = r.size();
    ds.gap_count = gaps;
    if (missing_fraction > 0.0) {
      const auto lost = static_cast<std::ptrdiff_t>(std::llround(missing_fraction * static_cast<double>(r.size())));
      const auto from = static_cast<std::ptrdiff_t>(r.size() / 4);
      for (auto* v : {&ds.reference, &ds.measurement, &ds.control}) v->erase(v->begin() + from, v->begin() + from + lost);
      ds.received_samples -= static_cast<std::uint64_t>(lost);
      ++ds.gap_count;
    }
    return ds;
  }
};

wire::TuningRequest request(const std::string& job, const std::string& loop,
                            wire::ApplyPolicy policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL) {
  wire::TuningRequest r;
  r.req.request_id = "req-" + job;
  r.req.requester = "op";
  r.job_id = job;
  r.asset_id = "a";
  r.loop_ids = {loop};
  r.recipe = "generic";
  r.method = wire::TuningMethod::METHOD_STANDARD;
  r.controller_class = wire::ControllerClass::CTRL_P;
  r.reference_model.kind = wire::ReferenceModelKind::REF_EXPLICIT;
  r.reference_model.model = {{0.4}, {1.0, -0.5}};  // Td = 0.4/(z - 0.5): met exactly by kp = 0.8
  r.filter = wire::FilterKind::FILTER_TD_ONE_MINUS_TD;
  r.experiment.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN;
  r.experiment.amplitude = 1.0;
  r.policy = policy;
  r.experiment_timeout_s = 5.0;
  r.job_timeout_s = 60.0;
  return r;
}

struct Fixture {
  World world;
  std::unique_ptr<Harness> h;
  explicit Fixture(std::vector<std::string> loops = {"L1"}) {
    std::vector<LoopConfig> cfg;
    for (const auto& l : loops) {
      cfg.push_back(p_loop(l));
      world.plants[l] = Plant{};
    }
    h = std::make_unique<Harness>(std::move(cfg), [this](const std::string& loop, const std::string& id,
                                                         const std::string&, const wire::ExperimentDesign& d) {
      return world.trial(loop, id, d);
    });
    world.h = h.get();
  }
};

const wire::JobResult& result(Harness& h, const std::string& job) { return h.engine().results().at(job); }

// ------------------------------------------------------------------------------ rejections
struct RejectCase {
  const char* name;
  std::function<void(wire::TuningRequest&)> edit;
  ReplyStatus status;
  std::string reason;
};

TEST(JobEngineRequest, RejectsWithASpecificReasonAndNoStateChange) {
  const std::vector<RejectCase> cases{
      {"unknown loop", [](auto& r) { r.loop_ids = {"nope"}; }, ReplyStatus::STATUS_NOT_FOUND,
       "loop_ids[0]: unknown loop 'nope' of asset 'a'"},
      {"not allowed", [](auto& r) { r.req.requester = "mallory"; }, ReplyStatus::STATUS_UNAUTHORIZED,
       "requester 'mallory' is not allowed to change loop 'L1'"},
      {"NaN amplitude", [](auto& r) { r.experiment.amplitude = std::numeric_limits<double>::quiet_NaN(); },
       ReplyStatus::STATUS_INVALID, "experiment.amplitude must be finite (got nan)"},
      {"NaN load step", [](auto& r) { r.experiment.load_step_admittance_s = std::numeric_limits<double>::infinity(); },
       ReplyStatus::STATUS_INVALID, "experiment.load_step_admittance_s must be finite (got inf)"},
      {"NaN model", [](auto& r) { r.reference_model.model.den[1] = std::numeric_limits<double>::infinity(); },
       ReplyStatus::STATUS_INVALID, "reference_model.model.den[1] must be finite"},
      {"NaN param",
       [](auto& r) { r.reference_model.params.push_back({"p0", std::numeric_limits<double>::quiet_NaN()}); },
       ReplyStatus::STATUS_INVALID, "reference_model.params.p0 must be finite (got nan)"},
      {"NaN level", [](auto& r) { r.experiment.levels = {0.1, std::numeric_limits<double>::quiet_NaN()}; },
       ReplyStatus::STATUS_INVALID, "experiment.levels[1] must be finite"},
      {"NaN trial", [](auto& r) { r.trial.period_s = std::numeric_limits<double>::infinity(); },
       ReplyStatus::STATUS_INVALID, "trial.period_s must be finite (got inf)"},
      {"NaN trial level", [](auto& r) { r.trial.levels = {std::numeric_limits<double>::quiet_NaN()}; },
       ReplyStatus::STATUS_INVALID, "trial.levels[0] must be finite"},
      {"NaN trial settle", [](auto& r) { r.trial.settle_s = std::numeric_limits<double>::quiet_NaN(); },
       ReplyStatus::STATUS_INVALID, "trial.settle_s must be finite (got nan)"},
      {"open-loop trial",
       [](auto& r) {
         r.trial.excitation = wire::ExcitationKind::EXC_PRBS;
         r.trial.amplitude = 1.0;
       },
       ReplyStatus::STATUS_INVALID,
       "trial.excitation: the guarded trial runs closed loop (pulse_train, pulse_train_x5, sine or ref_steps; got "
       "EXC_PRBS)"},
      {"timeout", [](auto& r) { r.job_timeout_s = 0.0; }, ReplyStatus::STATUS_INVALID,
       "job_timeout_s must be > 0 (got 0)"},
      {"same-sample model", [](auto& r) { r.reference_model.model = {{0.5, 0.0}, {1.0, -0.5}}; },
       ReplyStatus::STATUS_INVALID,
       "reference_model: relative degree must be >= 1 (got 0): a sampled loop cannot respond in the same sample"},
      {"wrong class", [](auto& r) { r.controller_class = wire::ControllerClass::CTRL_PI; },
       ReplyStatus::STATUS_REJECTED, "controller_class: loop 'L1' hosts CTRL_P, the request asks for CTRL_PI"},
      {"unknown recipe", [](auto& r) { r.recipe = "magic"; }, ReplyStatus::STATUS_INVALID,
       "recipe must be one of generic, quadcopter_cascade, ups, lpv (got 'magic')"},
      {"second order too fast",
       [](auto& r) {
         r.reference_model.kind = wire::ReferenceModelKind::REF_SECOND_ORDER;
         r.reference_model.params = {{"settling_time_s", 0.2}};
       },
       ReplyStatus::STATUS_INVALID, "reference_model.params.settling_time_s must be >= 4 ts_s = 0.4 s (got 0.2)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Fixture f;
    auto req = request("j1", "L1");
    c.edit(req);
    const auto o = f.h->request(req);
    EXPECT_EQ(o.reply.rep.status, c.status);
    EXPECT_EQ(o.reply.rep.reason.substr(0, c.reason.size()), c.reason) << o.reply.rep.reason;
    EXPECT_TRUE(o.actions.empty());
    EXPECT_EQ(f.h->engine().active_jobs(), 0u);
    EXPECT_EQ(f.h->engine().job_of_loop("a", "L1"), "");
    EXPECT_FALSE(f.h->engine().phase("j1").has_value());
  }
  // An unstable explicit model is refused by the VRFT core's validation, naming the field.
  Fixture f;
  auto req = request("j1", "L1");
  req.reference_model.model = {{0.4}, {1.0, -1.5}};
  const auto o = f.h->request(req);
  EXPECT_EQ(o.reply.rep.status, ReplyStatus::STATUS_INVALID);
  EXPECT_NE(o.reply.rep.reason.find("reference_model"), std::string::npos) << o.reply.rep.reason;
  EXPECT_EQ(f.h->engine().active_jobs(), 0u);
}

TEST(JobEngineRequest, RejectsABusyLoopNamingTheJob) {
  Fixture f;
  f.h->auto_finish = false;
  ASSERT_EQ(f.h->request(request("j1", "L1")).reply.rep.status, ReplyStatus::STATUS_OK);
  const auto o = f.h->request(request("j2", "L1"));
  EXPECT_EQ(o.reply.rep.status, ReplyStatus::STATUS_BUSY);
  EXPECT_EQ(o.reply.rep.reason, "loop_ids[0]: loop 'L1' is busy with job 'j1'");
  EXPECT_TRUE(o.actions.empty());
  EXPECT_EQ(f.h->engine().active_jobs(), 1u);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_EXPERIMENT);
}

// ------------------------------------------------------------------------------ policies
TEST(JobEngineGuardedTrial, CommitsTheExactModelMatchingGainAndMeasuresJmr) {
  Fixture f;
  ASSERT_EQ(f.h->request(request("j1", "L1")).reply.rep.status, ReplyStatus::STATUS_OK);
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE) << result(*f.h, "j1").reason;
  const auto& r = result(*f.h, "j1");
  EXPECT_EQ(r.reason, "");
  ASSERT_EQ(r.new_gains.values.size(), 1u);
  EXPECT_NEAR(r.new_gains.values[0], 0.8, 1e-9);
  EXPECT_EQ(r.new_gains.version, 2u);
  EXPECT_NEAR(r.old_gains.values[0], 0.2, 0.0);
  EXPECT_EQ(f.h->book("L1").active()->version, 2u);
  EXPECT_NEAR(f.h->book("L1").active()->values[0], 0.8, 1e-9);
  // Before: kp = 0.2 gives T = 0.1/(z - 0.8), measurably off Td; after: T = Td to rounding.
  EXPECT_GT(r.jmr_before, 1e-3);
  EXPECT_LT(r.jmr_after, 1e-18);
  EXPECT_LT(r.jmr_predicted, 1e-18);
  EXPECT_EQ(r.report_path, "reports/j1");
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 0u);
  EXPECT_EQ(f.h->all<WriteReport>().size(), 1u);
  EXPECT_EQ(f.h->engine().job_of_loop("a", "L1"), "");
  // Status stream: progress never decreases and ends at 100 %.
  double last = -1.0;
  for (const auto& s : f.h->all<PublishStatus>()) {
    EXPECT_GE(s.status.progress_pct, last);
    last = s.status.progress_pct;
  }
  EXPECT_DOUBLE_EQ(last, 100.0);
  // The journal ends with a final record.
  const auto j = f.h->all<WriteJournal>();
  ASSERT_FALSE(j.empty());
  EXPECT_TRUE(j.back().record.final);
  EXPECT_EQ(j.back().record.phase, JobPhase::PHASE_DONE);
}

TEST(JobEngineLogOnly, NeverTouchesTheGains) {
  Fixture f;
  f.h->request(request("j1", "L1", wire::ApplyPolicy::APPLY_LOG_ONLY));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  EXPECT_TRUE(f.h->gain_changes().empty());
  EXPECT_EQ(f.h->book("L1").active()->version, 1u);
  const auto rep = f.h->all<WriteReport>().at(0).report;
  ASSERT_EQ(rep.steps.size(), 1u);
  EXPECT_NEAR(rep.steps[0].new_gains.values[0], 0.8, 1e-9);
  EXPECT_EQ(rep.steps[0].outcome, "logged (APPLY_LOG_ONLY)");
}

TEST(JobEngineOnApproval, WaitsThenCommitsOnApprove) {
  Fixture f;
  f.h->request(request("j1", "L1", wire::ApplyPolicy::APPLY_ON_APPROVAL));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_AWAITING_APPROVAL);
  EXPECT_TRUE(f.h->gain_changes().empty());
  f.h->now = 100.0;  // the job timeout (60 s) still applies while waiting
  EXPECT_TRUE(f.h->engine().on_time(30.0).empty());
  const auto o = f.h->control("j1", wire::JobAction::JOB_APPROVE);
  EXPECT_EQ(o.reply.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  EXPECT_EQ(f.h->book("L1").active()->version, 2u);
  EXPECT_NEAR(f.h->book("L1").active()->values[0], 0.8, 1e-9);
}

TEST(JobEngineOnApproval, RejectEndsWithoutCommitAndApproveOutsideTheWaitIsRefused) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1", wire::ApplyPolicy::APPLY_ON_APPROVAL));
  const auto early = f.h->control("j1", wire::JobAction::JOB_APPROVE);
  EXPECT_EQ(early.reply.rep.status, ReplyStatus::STATUS_REJECTED);
  EXPECT_EQ(early.reply.rep.reason, "job is in PHASE_EXPERIMENT, not PHASE_AWAITING_APPROVAL");
  f.h->finish_experiment(f.h->running.begin()->first);
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_AWAITING_APPROVAL);
  const auto o = f.h->control("j1", wire::JobAction::JOB_REJECT);
  EXPECT_EQ(o.reply.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(o.reply.phase, JobPhase::PHASE_ABORTED);
  EXPECT_EQ(result(*f.h, "j1").reason, "candidate rejected by 'op'");
  EXPECT_TRUE(f.h->gain_changes().empty());
  EXPECT_EQ(f.h->book("L1").active()->version, 1u);
  EXPECT_EQ(f.h->control("j1", wire::JobAction::JOB_ABORT).reply.rep.status, ReplyStatus::STATUS_NOT_FOUND);
}

// ------------------------------------------------------------------------------ abort / restore
TEST(JobEngineAbort, DuringTheExperimentStopsItAndTouchesNoGains) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  const auto o = f.h->control("j1", wire::JobAction::JOB_ABORT);
  EXPECT_EQ(o.reply.phase, JobPhase::PHASE_ABORTED);
  EXPECT_TRUE(f.h->running.empty());
  EXPECT_EQ(f.h->all<StopExperiment>().size(), 1u);
  EXPECT_EQ(f.h->all<StopExperiment>()[0].experiment_id, "j1-s0-1");
  EXPECT_TRUE(f.h->gain_changes().empty());
  EXPECT_EQ(result(*f.h, "j1").reason, "aborted by 'op' in PHASE_EXPERIMENT");
  EXPECT_EQ(f.h->engine().job_of_loop("a", "L1"), "");
}

TEST(JobEngineAbort, DuringTheGuardedTrialRollsBackToThePreJobVersion) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");  // -> data, solve, verify, stage, commit, guarded trial starts
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  EXPECT_EQ(f.h->book("L1").active()->version, 2u);
  f.h->auto_gain = false;  // hold the rollback reply to see the job wait for it
  const auto o = f.h->control("j1", wire::JobAction::JOB_ABORT);
  EXPECT_EQ(o.reply.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);  // restoring
  EXPECT_EQ(f.h->stops, 1u);
  const auto cmds = f.h->gain_changes();
  ASSERT_EQ(cmds.back().action, wire::GainAction::GAIN_ROLLBACK);
  EXPECT_EQ(cmds.back().target_version, 1u);
  EXPECT_EQ(cmds.back().expected_version, 2u);
  // The gain service applies it: version 3 holds version 1's values.
  ASSERT_TRUE(f.h->book("L1").rollback(1, 2).ok());
  f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_ROLLBACK), f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ABORTED);
  EXPECT_EQ(f.h->book("L1").active()->values[0], 0.2);
  EXPECT_EQ(f.h->engine().loop("a", "L1")->active.version, 3u);
  EXPECT_EQ(f.h->engine().loop("a", "L1")->active.values[0], 0.2);
}

TEST(JobEngineAbort, WithACommitInFlightWaitsForItThenRollsBack) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->auto_gain = false;
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(f.h->gain_changes().back().action, wire::GainAction::GAIN_STAGE);
  ASSERT_TRUE(f.h->book("L1").stage({"L1", 1, {0.8}}).ok());
  f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_STAGE), f.h->now));
  ASSERT_EQ(f.h->gain_changes().back().action, wire::GainAction::GAIN_COMMIT);
  f.h->control("j1", wire::JobAction::JOB_ABORT);
  EXPECT_EQ(f.h->gain_changes().back().action, wire::GainAction::GAIN_COMMIT);  // nothing sent yet
  ASSERT_TRUE(f.h->book("L1").commit(f.h->book("L1").staged_identity()).ok());
  f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_COMMIT), f.h->now));
  const auto rb = f.h->gain_changes().back();
  EXPECT_EQ(rb.action, wire::GainAction::GAIN_ROLLBACK);
  EXPECT_EQ(rb.expected_version, 2u);
  EXPECT_EQ(rb.target_version, 1u);
  ASSERT_TRUE(f.h->book("L1").rollback(1, 2).ok());
  f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_ROLLBACK), f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ABORTED);
}

// Abort in every phase a single-loop job can be in: afterwards no experiment runs, nothing is
// staged, the loop has its pre-job values, and the loop is free.
TEST(JobEngineAbort, InEveryPhaseLeavesTheLoopAsBeforeTheJob) {
  struct Case {
    const char* name;
    wire::ApplyPolicy policy;
    std::function<void(Harness&)> drive;  // brings the job to the phase
    JobPhase expect;
  };
  const std::vector<Case> cases{
      {"experiment, ack pending", wire::ApplyPolicy::APPLY_GUARDED_TRIAL,
       [](Harness& h) { h.auto_ack = h.auto_finish = false; }, JobPhase::PHASE_EXPERIMENT},
      {"experiment running", wire::ApplyPolicy::APPLY_GUARDED_TRIAL, [](Harness& h) { h.auto_finish = false; },
       JobPhase::PHASE_EXPERIMENT},
      {"data pending", wire::ApplyPolicy::APPLY_GUARDED_TRIAL, [](Harness& h) { h.auto_data = false; },
       JobPhase::PHASE_DATA},
      {"awaiting approval", wire::ApplyPolicy::APPLY_ON_APPROVAL, [](Harness&) {},
       JobPhase::PHASE_AWAITING_APPROVAL},
      {"stage pending", wire::ApplyPolicy::APPLY_GUARDED_TRIAL, [](Harness& h) { h.auto_gain = false; },
       JobPhase::PHASE_COMMITTING},
      {"guarded trial", wire::ApplyPolicy::APPLY_GUARDED_TRIAL,
       [](Harness& h) { h.auto_finish = false; },
       JobPhase::PHASE_GUARDED_TRIAL},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Fixture f;
    c.drive(*f.h);
    f.h->request(request("j1", "L1", c.policy));
    if (c.expect == JobPhase::PHASE_GUARDED_TRIAL) f.h->finish_experiment("j1-s0-1");
    ASSERT_EQ(*f.h->engine().phase("j1"), c.expect);
    if (c.expect == JobPhase::PHASE_COMMITTING) {
      // The stage reached the gain service; its reply is still in flight when the abort comes.
      ASSERT_TRUE(f.h->book("L1").stage({"L1", 1, {0.8}}).ok());
    }
    f.h->auto_gain = true;
    const auto o = f.h->control("j1", wire::JobAction::JOB_ABORT);
    EXPECT_EQ(o.reply.rep.status, ReplyStatus::STATUS_OK);
    if (c.expect == JobPhase::PHASE_COMMITTING) {
      // The late stage reply is ignored; the discard was sent right away.
      f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_STAGE), f.h->now));
    }
    EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ABORTED);
    EXPECT_EQ(result(*f.h, "j1").reason, std::string("aborted by 'op' in ") + phase_name(c.expect));
    EXPECT_TRUE(f.h->running.empty());  // every started experiment was stopped
    EXPECT_FALSE(f.h->book("L1").staged().has_value());
    EXPECT_EQ(f.h->book("L1").active()->values, std::vector<double>{0.2});
    EXPECT_EQ(f.h->engine().job_of_loop("a", "L1"), "");
    EXPECT_TRUE(f.h->all<WriteJournal>().back().record.final);
  }
}

TEST(JobEngineGuardedTrial, RollsBackWhenThePlantChangedAndTheTrialDiverges) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  f.world.plants["L1"].b = 4.0;  // kp = 0.8 now puts the pole at 0.9 - 3.2 = -2.3
  f.h->finish_experiment("j1-s0-guard-2");
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ROLLED_BACK);
  const auto& r = result(*f.h, "j1");
  EXPECT_EQ(r.reason.rfind("guarded trial: divergence:", 0), 0u) << r.reason;
  EXPECT_EQ(f.h->book("L1").active()->version, 3u);
  EXPECT_EQ(f.h->book("L1").active()->values[0], 0.2);
  EXPECT_EQ(f.h->book("L1").active()->rollback_of, 1u);
}

TEST(JobEngineGuardedTrial, LiveSamplesTripTheMonitorAndStopTheTrial) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  const std::vector<double> r(50, 1.0), y(50, -5.0), u(50, 0.0);
  f.h->feed(f.h->engine().on_trial_samples("j1-s0-guard-2", -1, r, y, u, f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ROLLED_BACK);
  EXPECT_EQ(f.h->all<StopExperiment>().back().experiment_id, "j1-s0-guard-2");
  EXPECT_EQ(result(*f.h, "j1").reason.find("(sample 0)") != std::string::npos, true) << result(*f.h, "j1").reason;
  EXPECT_EQ(f.h->book("L1").active()->values[0], 0.2);
}

// ------------------------------------------------------------------------------ commit protocol
// The gain service's state as the controller would publish it (GainState), from the test's book.
wire::GainState gain_state(Harness& h, const std::string& loop, std::uint64_t incarnation = 7) {
  wire::GainState g;
  g.asset_id = "a";
  g.loop_id = loop;
  g.active = testing::wire_set("a", *h.book(loop).active(), wire::ControllerClass::CTRL_P);
  g.incarnation = incarnation;
  return g;
}

TEST(JobEngineCommit, TakesTheLeaseOfEveryLoopFirstAndGivesItBackAtTheEnd) {
  Fixture f;
  f.h->request(request("j1", "L1"));
  const auto cmds = f.h->all<wire::GainRequest>();
  ASSERT_GE(cmds.size(), 2u);
  EXPECT_EQ(cmds.front().action, wire::GainAction::GAIN_LEASE);
  EXPECT_EQ(cmds.front().job_id, "j1");
  EXPECT_DOUBLE_EQ(cmds.front().lease_s, 60.0 + 60.0);  // job_timeout_s and a minute
  EXPECT_EQ(cmds.back().action, wire::GainAction::GAIN_RELEASE);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  for (const auto& c : cmds) {
    EXPECT_EQ(c.job_id, "j1");
    EXPECT_EQ(c.req.request_id.rfind("j1-g", 0), 0u) << c.req.request_id;
  }
}

TEST(JobEngineCommit, ARefusedLeaseFailsTheJobNamingTheHolderBeforeAnyExperiment) {
  Fixture f;
  f.h->auto_gain = f.h->answer_leases = false;
  f.h->request(request("j1", "L1"));
  GainReplyEvent busy = f.h->reply("L1", wire::GainAction::GAIN_LEASE);
  busy.status = ReplyStatus::STATUS_BUSY;
  busy.reason = "loop 'L1' is held by job 'other' (its lease runs 30 s more)";
  f.h->feed(f.h->engine().on_gain_reply(busy, f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  EXPECT_EQ(result(*f.h, "j1").reason, "lease of loop 'L1': " + busy.reason);
  EXPECT_TRUE(f.h->all<StartExperiment>().empty());
}

TEST(JobEngineCommit, TheCommitNamesTheSetTheJobStaged) {
  Fixture f;
  f.h->request(request("j1", "L1"));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  wire::GainRequest commit;
  for (const auto& c : f.h->gain_changes())
    if (c.action == wire::GainAction::GAIN_COMMIT) commit = c;
  const auto& live = *f.h->book("L1").active();
  EXPECT_EQ(commit.gains.version, 2u);
  EXPECT_EQ(commit.gains.hash, controller::gain_set_hash("L1", controller::ControllerClass::CTRL_P, 2, live.values));
  EXPECT_EQ(live.hash, commit.gains.hash);
  // The result shows what is live.
  EXPECT_EQ(result(*f.h, "j1").new_gains.version, 2u);
  EXPECT_EQ(result(*f.h, "j1").new_gains.hash, live.hash);
}

TEST(JobEngineCommit, ARestageByAnotherClientBetweenStageAndCommitIsNeverCommitted) {
  Fixture f;
  f.h->auto_gain = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(f.h->gain_changes().back().action, wire::GainAction::GAIN_STAGE);
  const wire::GainRequest stage = f.h->gain_changes().back();
  ASSERT_TRUE(f.h->book("L1").stage({"L1", 1, stage.gains.values}).ok());
  const GainReplyEvent staged = f.h->reply("L1", wire::GainAction::GAIN_STAGE);
  ASSERT_TRUE(f.h->book("L1").stage({"L1", 1, {0.07}}).ok());  // a rogue client, without a lease
  f.h->feed(f.h->engine().on_gain_reply(staged, f.h->now));
  const wire::GainRequest commit = f.h->gain_changes().back();
  ASSERT_EQ(commit.action, wire::GainAction::GAIN_COMMIT);
  const controller::GainStatus s = f.h->book("L1").commit(controller::StagedIdentity{commit.gains.version, commit.gains.hash});
  EXPECT_EQ(s.code, controller::GainError::kStagedMismatch);
  f.h->auto_gain = true;
  f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_COMMIT, s), f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  EXPECT_NE(result(*f.h, "j1").reason.find("refused the commit"), std::string::npos) << result(*f.h, "j1").reason;
  EXPECT_EQ(f.h->book("L1").active()->values, std::vector<double>{0.2});
  EXPECT_EQ(f.h->book("L1").active()->version, 1u);
  EXPECT_FALSE(f.h->book("L1").staged().has_value());  // the job discarded what was staged
}

// The commit reached the controller, its reply did not: the loop is rolled back, never left on a
// set that had no trial. And when it did not reach it, the rollback finds the pre-job version.
TEST(JobEngineCommit, ACommitWithoutAReplyIsRolledBackWhetherOrNotItWasCarriedOut) {
  for (const bool carried_out : {true, false}) {
    SCOPED_TRACE(carried_out ? "carried out" : "lost on the way");
    Fixture f;
    f.h->auto_gain = false;
    f.h->request(request("j1", "L1"));
    f.h->finish_experiment("j1-s0-1");
    const wire::GainRequest stage = f.h->gain_changes().back();
    ASSERT_TRUE(f.h->book("L1").stage({"L1", 1, stage.gains.values}).ok());
    f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_STAGE), f.h->now));
    const wire::GainRequest commit = f.h->gain_changes().back();
    ASSERT_EQ(commit.action, wire::GainAction::GAIN_COMMIT);
    if (carried_out) {
      ASSERT_TRUE(f.h->book("L1").commit(f.h->book("L1").staged_identity()).ok());
    }
    GainReplyEvent lost;
    lost.asset_id = "a";
    lost.loop_id = "L1";
    lost.action = wire::GainAction::GAIN_COMMIT;
    lost.request_id = commit.req.request_id;
    f.h->feed(f.h->engine().on_gain_reply(lost, f.h->now));
    const wire::GainRequest rb = f.h->gain_changes().back();
    ASSERT_EQ(rb.action, wire::GainAction::GAIN_ROLLBACK);
    EXPECT_EQ(rb.expected_version, 2u);  // the version the commit would have made
    EXPECT_EQ(rb.target_version, 1u);
    EXPECT_TRUE(f.h->all<StartExperiment>().size() == 1u);  // no trial on an unconfirmed commit
    const controller::GainStatus s = f.h->book("L1").rollback(rb.target_version, rb.expected_version);
    EXPECT_EQ(s.ok(), carried_out);
    f.h->auto_gain = true;
    f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_ROLLBACK, s), f.h->now));
    EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
    const std::string why = result(*f.h, "j1").reason;
    EXPECT_NE(why.find("was not confirmed"), std::string::npos) << why;
    EXPECT_EQ(why.find("rollback of loop"), std::string::npos) << why;  // the rollback did its job
    EXPECT_EQ(f.h->book("L1").active()->values, std::vector<double>{0.2});
  }
}

TEST(JobEngineCommit, AnUnansweredRollbackIsResentWithTheSameRequestId) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");  // committed; the guarded trial runs
  f.h->auto_gain = false;
  f.h->control("j1", wire::JobAction::JOB_ABORT);
  const wire::GainRequest rb = f.h->gain_changes().back();
  ASSERT_EQ(rb.action, wire::GainAction::GAIN_ROLLBACK);
  GainReplyEvent lost;
  lost.asset_id = "a";
  lost.loop_id = "L1";
  lost.action = wire::GainAction::GAIN_ROLLBACK;
  f.h->feed(f.h->engine().on_gain_reply(lost, f.h->now));
  const wire::GainRequest again = f.h->gain_changes().back();
  EXPECT_EQ(again.action, wire::GainAction::GAIN_ROLLBACK);
  EXPECT_EQ(again.req.request_id, rb.req.request_id);
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 2u);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);  // still restoring
  ASSERT_TRUE(f.h->book("L1").rollback(1, 2).ok());
  f.h->feed(f.h->engine().on_gain_reply(f.h->reply("L1", wire::GainAction::GAIN_ROLLBACK), f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ABORTED);
}

TEST(JobEngineCommit, AControllerRestartDuringAnExperimentFailsTheJobAtOnce) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->feed(f.h->engine().on_gain_state(gain_state(*f.h, "L1", 7), f.h->now));
  f.h->request(request("j1", "L1"));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_EXPERIMENT);
  f.h->feed(f.h->engine().on_gain_state(gain_state(*f.h, "L1", 7), f.h->now));  // the same process
  f.h->feed(f.h->engine().on_gain_state(gain_state(*f.h, "L1", 6), f.h->now));  // a late one of an older
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_EXPERIMENT);
  f.h->feed(f.h->engine().on_gain_state(gain_state(*f.h, "L1", 8), f.h->now));  // a new one
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  EXPECT_EQ(result(*f.h, "j1").reason, "the controller of 'L1' restarted during experiment j1-s0-1");
  // An experiment started by a new process (the restart came first) is not a restart during it.
  Fixture g;
  g.h->auto_finish = false;
  g.h->feed(g.h->engine().on_gain_state(gain_state(*g.h, "L1", 6), g.h->now));
  g.h->incarnation = 8;
  g.h->request(request("j2", "L1"));
  g.h->feed(g.h->engine().on_gain_state(gain_state(*g.h, "L1", 8), g.h->now));
  EXPECT_EQ(*g.h->engine().phase("j2"), JobPhase::PHASE_EXPERIMENT);
}

TEST(JobEngineCommit, AnOutsideRollbackDuringTheTrialAbortsTheJobAndIsNotUndone) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  ASSERT_TRUE(f.h->book("L1").rollback(1, 2).ok());  // an operator's `sintonia rollback`
  f.h->feed(f.h->engine().on_gain_state(gain_state(*f.h, "L1"), f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ABORTED);
  EXPECT_NE(result(*f.h, "j1").reason.find("changed outside the job: version 3"), std::string::npos)
      << result(*f.h, "j1").reason;
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 0u);
  EXPECT_EQ(f.h->book("L1").active()->version, 3u);
}

TEST(JobEngineCommit, AJournalThatCannotBeWrittenFailsTheJobAndRestoresTheGains) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(f.h->book("L1").active()->version, 2u);
  f.h->feed(f.h->engine().on_journal_failure("j1", "No space left on device", f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  EXPECT_EQ(result(*f.h, "j1").reason, "journal: No space left on device");
  EXPECT_EQ(f.h->book("L1").active()->values, std::vector<double>{0.2});
  EXPECT_TRUE(f.h->engine().on_journal_failure("j1", "again", f.h->now).empty());  // ended once
}

// After a restart the journal's jobs have ended (the recovery failed the unfinished ones). A
// resend of the request that started one (its reply lost with the old tuner, so the requester
// still waits) gets STATUS_OK again and starts nothing; another request with its id is refused;
// the journal goes on after the highest seq.
TEST(JobEngineRestore, AResentRequestOfAJournaledJobIsAnsweredAndStartsNothing) {
  Fixture before;
  before.h->request(request("j1", "L1"));
  ASSERT_EQ(*before.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  std::vector<JournalRecord> journal;
  for (const auto& w : before.h->all<WriteJournal>()) journal.push_back(w.record);
  ASSERT_FALSE(journal.empty());
  EXPECT_EQ(journal.back().request_id, "req-j1");

  Fixture after;
  after.h->engine().restore(journal);
  const std::uint64_t book_version = after.h->book("L1").active()->version;
  const auto resend = after.h->request(request("j1", "L1"));
  EXPECT_EQ(resend.reply.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(resend.reply.rep.reason, "accepted before the tuner restarted; the job ended PHASE_DONE");
  EXPECT_TRUE(resend.actions.empty());
  EXPECT_EQ(after.h->engine().active_jobs(), 0u);
  EXPECT_EQ(*after.h->engine().phase("j1"), JobPhase::PHASE_DONE);

  wire::TuningRequest other = request("j1", "L1");
  other.req.request_id = "req-someone-else";
  const auto refused = after.h->request(other);
  EXPECT_EQ(refused.reply.rep.status, ReplyStatus::STATUS_INVALID);
  EXPECT_EQ(refused.reply.rep.reason, "job_id 'j1' was already used");
  EXPECT_EQ(after.h->book("L1").active()->version, book_version);  // nothing ran

  after.h->request(request("j2", "L1"));
  const auto records = after.h->all<WriteJournal>();
  ASSERT_FALSE(records.empty());
  EXPECT_EQ(records.front().record.seq, journal.back().seq + 1);
}

// The stream of a guarded trial is judged live only from the trial's first sample on: a stream
// that starts later (its first batch lost or late) is not judged at sample 0 of the wrong place.
TEST(JobEngineCommit, ATrialStreamWithoutItsFirstBatchIsJudgedOnTheDataset) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->ack_start_step = 1000;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  const std::vector<double> r(50, 1.0), y(50, -5.0), u(50, 0.0);
  f.h->feed(f.h->engine().on_trial_samples("j1-s0-guard-2", 1050, r, y, u, f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);  // not judged on it
  f.h->finish_experiment("j1-s0-guard-2");  // the dataset holds the real trial
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE) << result(*f.h, "j1").reason;
  // From the first sample on, the same samples trip the guard.
  Fixture g;
  g.h->auto_finish = false;
  g.h->ack_start_step = 1000;
  g.h->request(request("j2", "L1"));
  g.h->finish_experiment("j2-s0-1");
  g.h->feed(g.h->engine().on_trial_samples("j2-s0-guard-2", 1000, r, y, u, g.h->now));
  EXPECT_EQ(*g.h->engine().phase("j2"), JobPhase::PHASE_ROLLED_BACK);
}

TEST(JobEngineCommit, ADatasetPastTheLiveCapFailsTheJobBeforeAnySolve) {
  Fixture f;
  f.h->auto_data = false;
  f.h->request(request("j1", "L1"));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DATA);
  Dataset big;
  big.experiment_id = "j1-s0-1";
  big.loop_id = "L1";
  const std::size_t n = vrft::kMaxLiveDatasetSamples + 1;
  big.reference.assign(n, 0.0);
  big.measurement.assign(n, 0.0);
  big.control.assign(n, 0.0);
  big.expected_samples = big.received_samples = n;
  f.h->feed(f.h->engine().on_dataset(big, f.h->now));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  EXPECT_NE(result(*f.h, "j1").reason.find("1000001 samples, at most 1000000"), std::string::npos)
      << result(*f.h, "j1").reason;
}

// The guarded trial's dataset goes through the experiment's data gate: a trial with recorder gaps
// is not judged (it passed once with 36 % of its samples missing) but rolled back.
TEST(JobEngineCommit, AGuardedTrialWithGapsInItsDatasetIsRolledBack) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  ASSERT_EQ(f.h->book("L1").active()->version, 2u);
  f.world.gaps = 36;
  f.h->finish_experiment("j1-s0-guard-2");
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ROLLED_BACK);
  EXPECT_NE(result(*f.h, "j1").reason.find("guarded trial data quality: gap_count"), std::string::npos)
      << result(*f.h, "j1").reason;
  EXPECT_EQ(f.h->book("L1").active()->values, std::vector<double>{0.2});
}

// The same with the brief's figure: one run of 36 % of the trial's samples lost. The job ends
// rolled back (the final phase of a job whose commit was undone), naming the gap, after asking the
// gain service to roll the loop back to its pre-job version.
TEST(JobEngineCommit, AGuardedTrialMissing36PercentOfItsSamplesIsRolledBackNamingTheGap) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  ASSERT_EQ(f.h->book("L1").active()->version, 2u);
  // A trial twice as long as the experiment: with 36 % lost it still has more samples than the
  // gate's minimum (200), so the gap is what it is refused for.
  f.world.pulses_s = {2.0, 4.0, 8.0};
  f.world.missing_fraction = 0.36;
  f.h->finish_experiment("j1-s0-guard-2");
  const std::size_t n = vrft::pulse_train(f.world.pulses_s, 1.0, kTs).size();
  ASSERT_EQ(n, 560u);
  const std::size_t lost = static_cast<std::size_t>(std::llround(0.36 * static_cast<double>(n)));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_ROLLED_BACK);
  EXPECT_EQ(result(*f.h, "j1").reason,
            "guarded trial data quality: gap_count: the recorder reported 1 gap(s) (" + std::to_string(n - lost) + " of " +
                std::to_string(n) + " samples received); gaps are not allowed");
  const auto changes = f.h->gain_changes();
  ASSERT_FALSE(changes.empty());
  EXPECT_EQ(changes.back().action, wire::GainAction::GAIN_ROLLBACK);
  EXPECT_EQ(changes.back().expected_version, 2u);
  EXPECT_EQ(changes.back().target_version, 1u);
  EXPECT_EQ(f.h->book("L1").active()->values, std::vector<double>{0.2});
}

// ------------------------------------------------------------------------------ failures
TEST(JobEngineTimeouts, ExperimentAndJobTimeoutsFailWithTheReason) {
  {
    Fixture f;
    f.h->auto_ack = false;
    f.h->auto_finish = false;
    f.h->request(request("j1", "L1"));
    f.h->feed(f.h->engine().on_time(5.0));
    EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_EXPERIMENT);
    f.h->feed(f.h->engine().on_time(5.5));
    EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
    EXPECT_EQ(result(*f.h, "j1").reason, "experiment_timeout_s (5 s) exceeded in PHASE_EXPERIMENT (experiment j1-s0-1)");
    EXPECT_EQ(f.h->stops, 1u);
  }
  {
    Fixture f;
    f.h->request(request("j1", "L1", wire::ApplyPolicy::APPLY_ON_APPROVAL));
    f.h->feed(f.h->engine().on_time(61.0));
    EXPECT_EQ(result(*f.h, "j1").reason, "job_timeout_s (60 s) exceeded in PHASE_AWAITING_APPROVAL");
  }
}

TEST(JobEngineDataGate, RejectsADatasetWithGaps) {
  Fixture f;
  f.world.gaps = 3;
  f.h->request(request("j1", "L1"));
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  EXPECT_EQ(result(*f.h, "j1").reason.rfind("data quality: gap_count: the recorder reported 3 gap(s)", 0), 0u)
      << result(*f.h, "j1").reason;
  EXPECT_TRUE(f.h->gain_changes().empty());
}

TEST(JobEngineDataset, ARecorderRefusalFailsTheJobWithTheRecordersReason) {
  Fixture f;
  f.h->auto_data = false;
  f.h->request(request("j1", "L1"));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DATA);
  // Another experiment's failure, or another loop's, is not this job's.
  f.h->feed(f.h->engine().on_dataset_error("j9-s0-1", "L1", "recorder: nope", f.h->now));
  f.h->feed(f.h->engine().on_dataset_error("j1-s0-1", "L2", "recorder: nope", f.h->now));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DATA);
  f.h->feed(f.h->engine().on_dataset_error("j1-s0-1", "L1", "recorder: no markers of experiment j1-s0-1", f.h->now));
  const auto& r = result(*f.h, "j1");
  EXPECT_EQ(r.final_phase, JobPhase::PHASE_FAILED);
  EXPECT_EQ(r.reason, "dataset of L1 (experiment j1-s0-1): recorder: no markers of experiment j1-s0-1");
  EXPECT_TRUE(f.h->gain_changes().empty());
  EXPECT_EQ(f.h->book("L1").active()->version, 1u);
  EXPECT_EQ(f.h->engine().job_of_loop("a", "L1"), "");
  const auto rep = f.h->all<WriteReport>().at(0).report;
  ASSERT_EQ(rep.steps.size(), 1u);
  EXPECT_EQ(rep.steps[0].outcome, "refused: dataset");
  EXPECT_EQ(rep.reason, r.reason);
  // A late dataset for the ended job changes nothing.
  EXPECT_TRUE(f.h->engine().on_dataset(f.world.trial("L1", "j1-s0-1", {}), f.h->now).empty());
}

TEST(JobEngineDataset, NoDatasetOfTheGuardedTrialRollsTheCommitBack) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->finish_experiment("j1-s0-1");  // -> data, solve, verify, stage, commit, guarded trial starts
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_GUARDED_TRIAL);
  ASSERT_EQ(f.h->book("L1").active()->version, 2u);
  f.h->auto_data = false;
  f.h->finish_experiment("j1-s0-guard-2");
  f.h->feed(f.h->engine().on_dataset_error("j1-s0-guard-2", "L1", "no DatasetReply from the recorder", f.h->now));
  const auto& r = result(*f.h, "j1");
  EXPECT_EQ(r.final_phase, JobPhase::PHASE_ROLLED_BACK);
  EXPECT_EQ(r.reason, "guarded trial dataset of L1 (experiment j1-s0-guard-2): no DatasetReply from the recorder");
  // Version 3 is the rollback to version 1's gain.
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 1u);
  EXPECT_EQ(f.h->book("L1").active()->version, 3u);
  EXPECT_EQ(f.h->book("L1").active()->values[0], 0.2);
  EXPECT_EQ(f.h->all<WriteReport>().at(0).report.steps.back().outcome,
            "rolled back: guarded trial dataset unavailable");
}

TEST(JobEngineExperiment, AControllerAbortFailsTheJob) {
  Fixture f;
  f.h->auto_finish = false;
  f.h->request(request("j1", "L1"));
  f.h->feed(f.h->engine().on_experiment_event("j1-s0-1", wire::ExperimentPhase::EXPERIMENT_ABORTED,
                                              "output_limit exceeded", 1.0));
  EXPECT_EQ(result(*f.h, "j1").reason, "experiment j1-s0-1 aborted by the controller: output_limit exceeded");
  EXPECT_EQ(f.h->stops, 0u);  // the controller already stopped it
}

TEST(JobEngineVerification, RefusesACandidatePredictedWorseThanTheCurrentGains) {
  // The plant has two extra samples of delay; Td = 0.9/(z - 0.1) asks for a one-sample response
  // no P gain can give. VRFT returns kp = 0.138, which the ARX model of the same data predicts to
  // track Td worse than the gain in service (0.2): refused, gains untouched.
  Fixture f;
  f.world.plants["L1"] = Plant{0.9, 0.5, 2};
  auto req = request("j1", "L1");
  req.reference_model.model = {{0.9}, {1.0, -0.1}};
  f.h->request(req);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_FAILED);
  const auto rep = f.h->all<WriteReport>().at(0).report;
  ASSERT_EQ(rep.steps.size(), 1u);
  const auto& st = rep.steps[0];
  EXPECT_NEAR(st.new_gains.values[0], 0.138143, 1e-6);
  EXPECT_EQ(st.arx_order, 3u);  // one pole plus the two samples of delay
  EXPECT_GT(st.jmr_predicted, st.jmr_predicted_current);
  EXPECT_EQ(result(*f.h, "j1").reason.rfind("verification: predicted J_MR 0.2595", 0), 0u) << result(*f.h, "j1").reason;
  EXPECT_NE(result(*f.h, "j1").reason.find("is worse than the current gains' 0.2088"), std::string::npos);
  EXPECT_TRUE(f.h->gain_changes().empty());
  EXPECT_FALSE(st.verified);
  EXPECT_EQ(st.outcome, "refused: verification");
}

// Restart at every point of a real job's journal: for each record n, the gain service as the
// shell left it when it wrote record n (all earlier actions carried out), the replay of records
// 1..n, and its recovery carried out on that gain service: the loop ends on its pre-job values
// with nothing staged, whatever record the tuner wrote last.
TEST(JobEngineJournal, ReplayAtEveryRecordOfAGuardedJobRestoresTheLoop) {
  Fixture f;
  std::vector<JournalRecord> records;
  std::vector<controller::GainBook> books;  // the gain service when each record was written
  f.h->on_journal = [&](const JournalRecord& r) {
    records.push_back(r);
    books.push_back(f.h->book("L1"));
  };
  f.h->request(request("j1", "L1"));
  ASSERT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  ASSERT_GE(records.size(), 10u);
  std::size_t rollbacks = 0, in_flight = 0;
  for (std::size_t n = 1; n <= records.size(); ++n) {
    const JournalRecord& last = records[n - 1];
    SCOPED_TRACE("restart after record " + std::to_string(n) + " (" + phase_name(last.phase) + ")");
    if (n > 1) {
      EXPECT_EQ(last.seq, records[n - 2].seq + 1);
    }
    const auto rec = replay_journal({records.begin(), records.begin() + static_cast<std::ptrdiff_t>(n)}, 1000);
    if (last.final) {
      EXPECT_TRUE(rec.empty());
      EXPECT_NEAR(books[n - 1].active()->values[0], 0.8, 1e-9);  // the job finished: its commit stays
      continue;
    }
    ASSERT_EQ(rec.size(), 1u);
    EXPECT_EQ(rec[0].reason, "tuner restarted during " + phase_name(last.phase));
    controller::GainBook book = books[n - 1];
    for (const auto& a : rec[0].actions) {
      const auto* g = std::get_if<wire::GainRequest>(&a);
      if (g == nullptr) continue;
      if (g->action == wire::GainAction::GAIN_DISCARD) book.discard_staged();
      if (g->action == wire::GainAction::GAIN_ROLLBACK) {
        ++rollbacks;
        EXPECT_EQ(g->target_version, 1u);
        // A confirmed commit gives the expected version; with a command in flight the shell takes
        // it from the loop's GainState (the in-flight commit may or may not have happened).
        const std::uint64_t expected =
            last.loops[0].committed_version != 0 ? g->expected_version : book.active()->version;
        in_flight += last.loops[0].committed_version == 0;
        const auto st = book.rollback(g->target_version, expected);
        EXPECT_TRUE(st.ok()) << st.message;
      }
    }
    EXPECT_EQ(book.active()->values, std::vector<double>{0.2});
    EXPECT_FALSE(book.staged().has_value());
  }
  EXPECT_GT(rollbacks, 0u);
  EXPECT_GT(in_flight, 0u);
}

TEST(JobEngineParallel, JobsOnDifferentLoopsRunSideBySide) {
  Fixture f({"L1", "L2"});
  f.h->auto_finish = false;
  EXPECT_EQ(f.h->request(request("j1", "L1")).reply.rep.status, ReplyStatus::STATUS_OK);
  EXPECT_EQ(f.h->request(request("j2", "L2", wire::ApplyPolicy::APPLY_LOG_ONLY)).reply.rep.status,
            ReplyStatus::STATUS_OK);
  EXPECT_EQ(f.h->engine().active_jobs(), 2u);
  f.h->finish_experiment("j2-s0-1");
  EXPECT_EQ(*f.h->engine().phase("j2"), JobPhase::PHASE_DONE);
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_EXPERIMENT);
  f.h->finish_experiment("j1-s0-1");
  f.h->finish_experiment("j1-s0-guard-2");
  EXPECT_EQ(*f.h->engine().phase("j1"), JobPhase::PHASE_DONE);
  EXPECT_EQ(f.h->book("L1").active()->version, 2u);
  EXPECT_EQ(f.h->book("L2").active()->version, 1u);
}

}  // namespace
}  // namespace sintonia::tuner
