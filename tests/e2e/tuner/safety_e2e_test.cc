// The tuner's safety cases end to end over DDS (issue 6), the four daemons as processes
// (tuner_system.h): a dangerous job is refused and the loop keeps its gains; an abort in the middle
// of the experiment stops it and leaves the pre-job gains; a dataset the recorder refuses fails the
// job with the recorder's reason; bad requests are rejected with the engine's reason and change
// nothing. On Fast DDS and on Cyclone DDS.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>

#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

// The roll-axis cascade (velocity PI -> angle P -> rate P) with the thesis's tuned inner loops
// (docs/methods.md §2: C1 = 0.0897, C2 = 5.10) and the P-only velocity loop C3i = 0.1809 the thesis tunes
// from. The PI bounds admit a negative integral gain, so that the candidate checks pass it and
// the independent verification has to catch it.
constexpr const char* kCascadeConf = R"(
[plant quad-s]
kind = quadcopter
ts_s = 0.0041
u_min = -1
u_max = 1

[asset quad-s]
levels = velocity angle rate
reference = constant
batch = 100

[loop quad-s velocity]
structure = pi
ts_s = 0.0041
gains = rho varrho
initial = 0.1809 0
min = -1 -1
max = 1 1
u_min = -0.5
u_max = 0.5
measure = 2
experiment_max_amplitude = 1.0
experiment_max_duration_s = 120

[loop quad-s angle]
structure = p
ts_s = 0.0041
gains = kp
initial = 5.10
min = 0
max = 20
u_min = -10
u_max = 10
measure = 1
experiment_max_amplitude = 0.3
experiment_max_duration_s = 120

[loop quad-s rate]
structure = p
ts_s = 0.0041
gains = kp
initial = 0.0897
min = 0
max = 1
u_min = -1
u_max = 1
measure = 0
experiment_max_amplitude = 2.0
experiment_max_duration_s = 120
)";

// `sintonia gains --asset A --loop L --json` from the controller: {version, values}.
struct LiveGains {
  std::uint64_t version = 0;
  std::vector<double> values;
};
LiveGains live_gains(System& sys, const std::string& asset, const std::string& loop) {
  const auto g = sys.sintonia({"gains", "--asset", asset, "--loop", loop, "--json"}, 30s);
  EXPECT_EQ(g.code, 0) << g.out << g.err;
  LiveGains out;
  const Json doc = document(g.out);
  if (const Json v = at(doc, "version"); v.is_number()) out.version = v.get<std::uint64_t>();
  else ADD_FAILURE() << "no version in " << g.out;
  if (const Json v = at(doc, "values"); v.is_array()) out.values = v.get<std::vector<double>>();
  else ADD_FAILURE() << "no values in " << g.out;
  return out;
}

// ------------------------------------------------------------------------------ dangerous job
// The velocity PI by VRFT with L = Td(1-Td) (the thesis's warning): on the roll axis it gives a
// negative integral gain (engine test: C3 = 0.3436 - 5.45e-5 z/(z-1); over DDS, with the loop's
// own recorded data, 0.3502 - 3.14e-5 z/(z-1)). The ARX verification of the same data predicts
// an unstable closed loop (pole at 1.00008) and refuses it; nothing is staged.
// Vendors: controller+plantsim, recorder+tuner, CLI.
void dangerous_velocity_job_is_refused(const std::string& loop_vendor, const std::string& tuner_vendor,
                                       const std::string& cli_vendor) {
  SystemOptions o;
  o.conf = kCascadeConf;
  o.loops = {"quad-s/velocity", "quad-s/angle", "quad-s/rate"};
  System sys(loop_vendor, tuner_vendor, cli_vendor, o);
  const LiveGains before = live_gains(sys, "quad-s", "velocity");
  ASSERT_EQ(before.version, 1u);
  ASSERT_EQ(before.values, (std::vector<double>{0.1809, 0.0}));

  const auto run = sys.sintonia({"tune", "--asset", "quad-s", "--loop", "velocity", "--class", "pi", "--method", "standard",
                                 "--reference", "quadcopter_velocity", "--param", "t_m_s=0.0136", "--param", "overshoot=5",
                                 "--excitation", "pulse_train_x5", "--amplitude", "0.5", "--output-limit", "5",
                                 "--filter", "td_one_minus_td", "--policy", "guarded", "--experiment-timeout-s", "200",
                                 "--job-timeout-s", "300", "--job-id", "job-danger", "--json"},
                                330s);
  EXPECT_EQ(run.code, 1) << run.out << run.err << "\ntuner:\n" << sys.tuner->err();
  EXPECT_NE(run.err.find("job job-danger PHASE_FAILED: verification: predicted closed loop unstable"),
            std::string::npos)
      << run.err;
  EXPECT_EQ(at(document(run.out), "final_phase"), "PHASE_FAILED") << run.out;
  // The refused candidate, as the result names it: the negative integral gain.
  const Json candidate = at(document(run.out), "new_gains");
  const double rho = number_at(candidate, "rho"), varrho = number_at(candidate, "varrho");
  std::printf("refused candidate C3 = %.6g + %.6g z/(z-1)\n", rho, varrho);
  EXPECT_LT(varrho, 0.0) << run.out;

  // The report says why: the step's outcome, the verification's verdict and the pole.
  const std::string json = slurp(sys.dir.path() + "/reports/job-danger/report.json");
  EXPECT_EQ(at(document(json), "final_phase"), "PHASE_FAILED") << json;
  EXPECT_EQ(at(document(json), "reason").get<std::string>().rfind("verification: predicted closed loop unstable", 0), 0u) << json;
  EXPECT_EQ(at(document(json), "outcome"), "refused: verification") << json;
  EXPECT_EQ(at(document(json), "verified"), false) << json;
  EXPECT_EQ(at(document(json), "verification").get<std::string>().rfind("predicted closed loop unstable", 0), 0u) << json;
  std::printf("report.json verification: %s\n", at(document(json), "verification").dump().c_str());

  // Every loop is on the gains it had: same versions, same values, nothing staged.
  const LiveGains after = live_gains(sys, "quad-s", "velocity");
  EXPECT_EQ(after.version, before.version);
  EXPECT_EQ(after.values, before.values);
  EXPECT_EQ(sys.states->get("quad-s/velocity")->staged_version, 0u);
  EXPECT_EQ(live_gains(sys, "quad-s", "angle").values, std::vector<double>{5.10});
  EXPECT_EQ(live_gains(sys, "quad-s", "rate").values, std::vector<double>{0.0897});
  EXPECT_EQ(sys.states->get("quad-s/angle")->active.version, 1u);
  EXPECT_EQ(sys.states->get("quad-s/rate")->active.version, 1u);
  sys.stop_all();
}

TEST(TunerSafety, FastDangerousVelocityJobIsRefusedByVerification) {
  dangerous_velocity_job_is_refused("fast", "fast", "fast");
}
TEST(TunerSafety, CycloneDangerousVelocityJobIsRefusedByVerification) {
  dangerous_velocity_job_is_refused("cyclone", "cyclone", "cyclone");
}
TEST(TunerSafetyInterop, MixedVendorsDangerousVelocityJobIsRefusedByVerification) {
  dangerous_velocity_job_is_refused("cyclone", "fast", "cyclone");
}

// ------------------------------------------------------------------------------ guarded trial
// A reference model far faster than the plant (T_m 0.005 s against the roll axis's 0.0136 s): VRFT
// gives kp = 0.196 from the sluggish 0.03, which the verification accepts (stable, better J_MR
// predicted), but on the guarded trial the rate overshoots the pulses by 5.6 % (the old gains
// reached 0.99999 of them). With a 3 % output envelope the guarded trial trips and the commit is
// rolled back: the loop ends on its old gains and the report says why.
void guarded_trial_rolls_back_an_overshooting_commit(const std::string& loop_vendor, const std::string& tuner_vendor,
                                                     const std::string& cli_vendor) {
  SystemOptions o;
  o.conf = kRateConf;
  o.conf.replace(o.conf.find("initial = 0.0897"), 16, "initial = 0.03");
  System sys(loop_vendor, tuner_vendor, cli_vendor, o);
  const LiveGains before = live_gains(sys, "quad-t", "rate");
  ASSERT_EQ(before.values, std::vector<double>{0.03});
  auto job = with_flag(generic_job("job-g"), "--output-limit", "1.03");
  for (auto& a : job)
    if (a == "t_m_s=0.05") a = "t_m_s=0.005";
  const auto run = sys.sintonia(job, 120s);
  EXPECT_EQ(run.code, 1) << run.out << run.err << "\ntuner:\n" << sys.tuner->err();
  EXPECT_EQ(at(document(run.out), "final_phase"), "PHASE_ROLLED_BACK") << run.out;
  const std::string json = slurp(sys.dir.path() + "/reports/job-g/report.json");
  const Json step = step_json(document(json), "rate");
  const Json outcome = at(step, "outcome");
  ASSERT_TRUE(outcome.is_string()) << json;
  std::printf("outcome: %s\n", outcome.get<std::string>().c_str());
  EXPECT_EQ(outcome.get<std::string>().rfind("rolled back", 0), 0u) << outcome;
  EXPECT_NE(json::dump(step).find("outside envelope"), std::string::npos) << step;
  const LiveGains after = live_gains(sys, "quad-t", "rate");
  std::printf("gains: v%llu kp %g before, v%llu kp %g after\n", static_cast<unsigned long long>(before.version),
              before.values.at(0), static_cast<unsigned long long>(after.version), after.values.at(0));
  EXPECT_EQ(after.values, before.values);
  EXPECT_EQ(after.version, before.version + 2);  // v2 committed, then v3 = v1's values restored
  sys.stop_all();
}

TEST(TunerSafety, FastGuardedTrialRollsBackAnOvershootingCommit) {
  guarded_trial_rolls_back_an_overshooting_commit("fast", "fast", "fast");
}
TEST(TunerSafetyInterop, MixedVendorsGuardedTrialRollsBackAnOvershootingCommit) {
  guarded_trial_rolls_back_an_overshooting_commit("cyclone", "fast", "cyclone");
}

// ------------------------------------------------------------------------------ abort
// The plant runs in real time, so that the pulse train (about 7 s) is still running when the
// abort arrives; the abort stops it and the loop is back on r = 0 with the pre-job gains.
void abort_mid_experiment(const std::string& loop_vendor, const std::string& tuner_vendor,
                          const std::string& cli_vendor) {
  SystemOptions o;
  o.plantsim_args = {"--clock", "realtime"};
  System sys(loop_vendor, tuner_vendor, cli_vendor, o);
  StatusWatch status(*sys.me);
  ExperimentEvents events(*sys.me);
  SampleRecorder samples(*sys.me);
  const wire::GainState before = *sys.states->get("quad-t/rate");
  const std::string exp_id = "job-ab-s0-1";  // the engine's id of step 0's first experiment
  // Samples from before the job, for the reference the loop holds outside experiments.
  ASSERT_TRUE(st::wait_until([&] { return samples.samples("quad-t/rate") > 0; }, 30s));

  auto tune = sys.start_cli(generic_job("job-ab"));
  ASSERT_TRUE(status.reaches("job-ab", wire::JobPhase::PHASE_EXPERIMENT, 60s))
      << tune->err() << "\ntuner:\n" << sys.tuner->err() << "\nexit: " << sys.tuner->wait(0ms).value_or(-1);
  ASSERT_TRUE(events.wait_for(exp_id, wire::ExperimentPhase::EXPERIMENT_STARTED, 30s).has_value());
  // Excitation is on the loop: samples tagged with the experiment and a non-zero reference.
  ASSERT_TRUE(st::wait_until([&] {
    const auto t = samples.traces()["quad-t/rate"];
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t.present[i] && t.experiment[i] == exp_id && t.reference[i] != 0.0) return true;
    return false;
  }, 30s));

  const auto abort = sys.sintonia({"abort", "job-ab", "--identity", "erin"}, 30s);
  EXPECT_EQ(abort.code, 0) << abort.out << abort.err;
  EXPECT_EQ(tune->wait(60s).value_or(-1), 1) << tune->out() << tune->err();
  EXPECT_NE(tune->err().find("job job-ab PHASE_ABORTED: aborted by 'erin' in PHASE_EXPERIMENT"), std::string::npos)
      << tune->err();
  // The controller stopped the experiment before its end and says so.
  const auto stopped = events.wait_for(exp_id, wire::ExperimentPhase::EXPERIMENT_ABORTED, 30s);
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(stopped->reason.rfind("aborted by the operator", 0), 0u) << stopped->reason;
  EXPECT_FALSE(events.wait_for(exp_id, wire::ExperimentPhase::EXPERIMENT_FINISHED, 0ms).has_value());
  std::printf("experiment %s aborted at step %lld: %s\n", exp_id.c_str(), static_cast<long long>(stopped->step),
              stopped->reason.c_str());

  // After the stop: about a second more of the loop, none of it excited, the reference back at
  // its value before the experiment (the constant r = 0), on the pre-job gain version.
  const std::size_t at_stop = samples.traces()["quad-t/rate"].size();
  ASSERT_TRUE(st::wait_until([&] { return samples.traces()["quad-t/rate"].size() > at_stop + 200; }, 10s));
  const auto t = samples.traces()["quad-t/rate"];
  // The first sample this participant saw came before the job.
  std::size_t first = 0;
  while (first < t.size() && !t.present[first]) ++first;
  ASSERT_LT(first, t.size());
  ASSERT_EQ(t.experiment[first], "");
  const double r0 = t.reference[first];
  EXPECT_EQ(r0, 0.0);
  std::size_t after = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!t.present[i] || t.step[i] <= stopped->step) continue;
    ++after;
    EXPECT_EQ(t.experiment[i], "") << "sample " << i;
    EXPECT_EQ(t.reference[i], r0) << "sample " << i;
    EXPECT_EQ(t.version[i], before.active.version) << "sample " << i;
  }
  EXPECT_GT(after, 200u);

  // The gains are the pre-job ones; the report records the abort and its reason.
  const LiveGains g = live_gains(sys, "quad-t", "rate");
  EXPECT_EQ(g.version, before.active.version);
  EXPECT_EQ(g.values, before.active.values);
  const std::string json = slurp(sys.dir.path() + "/reports/job-ab/report.json");
  EXPECT_EQ(at(document(json), "final_phase"), "PHASE_ABORTED") << json;
  EXPECT_EQ(at(document(json), "reason"), "aborted by 'erin' in PHASE_EXPERIMENT") << json;
  sys.stop_all();
}

TEST(TunerSafety, FastAbortMidExperimentStopsItAndKeepsThePreJobGains) { abort_mid_experiment("fast", "fast", "fast"); }
TEST(TunerSafety, CycloneAbortMidExperimentStopsItAndKeepsThePreJobGains) {
  abort_mid_experiment("cyclone", "cyclone", "cyclone");
}
// Two Cyclone readers of the Fast tuner's job status (the CLI's and this process's): with Cyclone's
// data multicast on, this run aborted the tuner inside Fast DDS (see deploy/cyclonedds_loopback.xml).
TEST(TunerSafetyInterop, MixedVendorsAbortMidExperimentStopsItAndKeepsThePreJobGains) {
  abort_mid_experiment("cyclone", "fast", "cyclone");
}

// ------------------------------------------------------------------------------ no dataset
// The recorder loses the loop's recording while the experiment runs (its files unlinked, as a
// clean-up script might): it refuses the dataset, and the job fails with the recorder's reason
// (not the data gate's "samples: 0 < 200"), the loop on its pre-job gains.
void recorder_refusal_fails_the_job(const std::string& vendor) {
  SystemOptions o;
  o.plantsim_args = {"--clock", "realtime"};
  System sys(vendor, vendor, vendor, o);
  StatusWatch status(*sys.me);
  ExperimentEvents events(*sys.me);
  const wire::GainState before = *sys.states->get("quad-t/rate");
  auto tune = sys.start_cli(generic_job("job-nd"));
  ASSERT_TRUE(events.wait_for("job-nd-s0-1", wire::ExperimentPhase::EXPERIMENT_STARTED, 60s).has_value())
      << tune->err();
  const std::string rec = sys.dir.path() + "/rec/quad-t/rate";
  std::size_t removed = 0;
  for (const auto& e : std::filesystem::directory_iterator(rec)) removed += std::filesystem::remove(e.path());
  ASSERT_GT(removed, 0u) << rec;
  EXPECT_EQ(tune->wait(120s).value_or(-1), 1) << tune->out() << tune->err();
  EXPECT_NE(tune->err().find("job job-nd PHASE_FAILED: dataset of rate (experiment job-nd-s0-1): recorder: "),
            std::string::npos)
      << tune->err() << "\ntuner:\n" << sys.tuner->err();
  EXPECT_EQ(tune->err().find("samples: 0 < 200"), std::string::npos) << tune->err();
  std::smatch line;
  const std::string err = tune->err();
  if (std::regex_search(err, line, std::regex("job job-nd PHASE_FAILED: [^\n]*"))) std::printf("%s\n", line.str().c_str());
  const std::string json = slurp(sys.dir.path() + "/reports/job-nd/report.json");
  EXPECT_EQ(at(document(json), "final_phase"), "PHASE_FAILED") << json;
  EXPECT_EQ(at(document(json), "reason").get<std::string>().rfind("dataset of rate (experiment job-nd-s0-1): recorder: ", 0), 0u)
      << json;
  EXPECT_EQ(at(document(json), "outcome"), "refused: dataset") << json;
  const LiveGains g = live_gains(sys, "quad-t", "rate");
  EXPECT_EQ(g.version, before.active.version);
  EXPECT_EQ(g.values, before.active.values);
  sys.stop_all();
}

TEST(TunerSafety, FastARecorderRefusalFailsTheJobWithTheRecordersReason) { recorder_refusal_fails_the_job("fast"); }
TEST(TunerSafety, CycloneARecorderRefusalFailsTheJobWithTheRecordersReason) {
  recorder_refusal_fails_the_job("cyclone");
}

// ------------------------------------------------------------------------------ bad requests
using TuningClient = st::Requester<wire::TuningRequest, wire::TuningReply>;

// A raw TuningRequest from the test participant: what a client other than `sintonia tune` could
// send (the CLI refuses non-finite numbers before sending).
wire::TuningReply send_raw(TuningClient& tuning, wire::TuningRequest r) {
  EXPECT_TRUE(tuning.wait_for_service(30s));
  r.req.request_id = next_request_id();
  r.req.requester = "safety-test";
  const auto reply = tuning.call(r, 30s);
  EXPECT_TRUE(reply.has_value());
  return reply.value_or(wire::TuningReply{});
}

void bad_requests_change_nothing(const std::string& vendor) {
  System sys(vendor, vendor, vendor);
  StatusWatch status(*sys.me);
  // Made long before its first call: wait_for_service sees only this side's matches, and a reply
  // reader that the tuner's reply writer has not matched yet misses its reply (seen on Fast DDS
  // with a Requester made just before the call).
  TuningClient tuning(*sys.me, st::topics::kServiceTuning);
  const wire::GainState before = *sys.states->get("quad-t/rate");

  // Busy: a job waiting for approval holds the loop; a second job on it is refused, naming it.
  auto hold = sys.start_cli(with_policy(generic_job("job-hold"), "approve"));
  ASSERT_TRUE(status.reaches("job-hold", wire::JobPhase::PHASE_AWAITING_APPROVAL, 120s))
      << hold->err() << "\ntuner:\n" << sys.tuner->err();
  const auto busy = sys.sintonia(generic_job("job-busy"), 60s);
  EXPECT_EQ(busy.code, 1) << busy.out << busy.err;
  EXPECT_NE(busy.err.find("rejected (STATUS_BUSY): loop_ids[0]: loop 'rate' is busy with job 'job-hold'"),
            std::string::npos)
      << busy.err;
  EXPECT_EQ(at(document(busy.out), "rejected"), "STATUS_BUSY") << busy.out;
  const auto reject = sys.sintonia({"reject", "job-hold"}, 30s);
  EXPECT_EQ(reject.code, 0) << reject.out << reject.err;
  EXPECT_EQ(hold->wait(60s).value_or(-1), 1) << hold->out() << hold->err();

  struct Case {
    const char* name;
    std::vector<std::string> args;
    std::string error;  // on stderr
  };
  const std::vector<Case> cases{
      {"infeasible: settling faster than 4 samples",
       with_flag(with_flag(generic_job("job-fast-model"), "--reference", "second_order"), "--param",
                 "settling_time_s=0.01"),
       "rejected (STATUS_INVALID): reference_model.params.settling_time_s must be >= 4 ts_s = 0.0164 s (got 0.01)"},
      {"infeasible: unstable explicit model",
       [] {
         auto a = with_flag(generic_job("job-unstable-model"), "--reference", "explicit");
         for (const char* x : {"--num", "0.4", "--den", "1,-1.5"}) a.push_back(x);
         return a;
       }(),
       "rejected (STATUS_INVALID): reference_model must be stable: pole at |z| = 1.5 is not inside the unit circle"},
      {"wrong class", with_flag(generic_job("job-pi"), "--class", "pi"),
       "rejected (STATUS_REJECTED): controller_class: loop 'rate' hosts CTRL_P, the request asks for CTRL_PI"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const auto r = sys.sintonia(c.args, 60s);
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.err.find(c.error), std::string::npos) << r.err;
    std::printf("%s: %s", c.name, r.err.c_str());
  }
  // NaN: the CLI refuses it with exit 2 before sending; a raw request carrying one is refused by
  // the tuner, naming the field.
  const auto nan_cli = sys.sintonia(with_flag(generic_job("job-nan"), "--param", "t_m_s=nan"), 30s);
  EXPECT_EQ(nan_cli.code, 2) << nan_cli.out << nan_cli.err;
  EXPECT_NE(nan_cli.err.find("--param t_m_s must be a finite number (got \"nan\")"), std::string::npos) << nan_cli.err;
  wire::TuningRequest raw;
  raw.job_id = "job-nan-raw";
  raw.asset_id = "quad-t";
  raw.loop_ids = {"rate"};
  raw.recipe = "generic";
  raw.method = wire::TuningMethod::METHOD_FLEXIBLE;
  raw.controller_class = wire::ControllerClass::CTRL_P;
  raw.reference_model.kind = wire::ReferenceModelKind::REF_QUADCOPTER_RATE;
  raw.reference_model.params = {{"t_m_s", std::numeric_limits<double>::quiet_NaN()}};
  raw.filter = wire::FilterKind::FILTER_TD_SQUARED_NORMALIZED;
  raw.experiment.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN;
  raw.experiment.amplitude = 1.0;
  raw.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  raw.experiment_timeout_s = 60.0;
  raw.job_timeout_s = 120.0;
  const auto nan_param = send_raw(tuning, raw);
  EXPECT_EQ(nan_param.rep.status, wire::ReplyStatus::STATUS_INVALID);
  EXPECT_EQ(nan_param.rep.reason, "reference_model.params.t_m_s must be finite (got nan)");
  raw.reference_model.params = {{"t_m_s", 0.05}};
  raw.experiment.amplitude = std::numeric_limits<double>::quiet_NaN();
  const auto nan_amplitude = send_raw(tuning, raw);
  EXPECT_EQ(nan_amplitude.rep.status, wire::ReplyStatus::STATUS_INVALID);
  EXPECT_EQ(nan_amplitude.rep.reason, "experiment.amplitude must be finite (got nan)");

  // Nothing changed: the live gains, no staged set, no reports of the refused jobs, and the loop
  // is free (a job after all this is accepted: see generic_job_end_to_end).
  const LiveGains g = live_gains(sys, "quad-t", "rate");
  EXPECT_EQ(g.version, before.active.version);
  EXPECT_EQ(g.values, before.active.values);
  EXPECT_EQ(sys.states->get("quad-t/rate")->staged_version, 0u);
  for (const char* job : {"job-busy", "job-fast-model", "job-unstable-model", "job-pi", "job-nan", "job-nan-raw"})
    EXPECT_FALSE(std::filesystem::exists(sys.dir.path() + "/reports/" + job)) << job;
  const auto jobs = sys.sintonia({"jobs"}, 30s);
  EXPECT_EQ(jobs.code, 0) << jobs.err;
  EXPECT_EQ(jobs.out.find("job-busy"), std::string::npos) << jobs.out;
  sys.stop_all();
}

TEST(TunerSafety, FastBadRequestsAreRejectedWithTheReasonAndChangeNothing) { bad_requests_change_nothing("fast"); }
TEST(TunerSafety, CycloneBadRequestsAreRejectedWithTheReasonAndChangeNothing) {
  bad_requests_change_nothing("cyclone");
}

}  // namespace
}  // namespace sintonia::testing::loops

