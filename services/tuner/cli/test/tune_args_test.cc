// `sintonia tune` flags to a TuningRequest; job command flags; renderings and exit codes.
#include "json_out.h"
#include "sintonia/tuner/tune_args.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

namespace sintonia::tuner::cli {
namespace {

using V = std::vector<std::string>;

TEST(TuneArgs, BuildsTheRequestFromFlags) {
  const TuneArgs t = parse_tune_args(
      V{"--asset", "quad-a", "--loop", "rate", "--loop", "angle,velocity", "--recipe", "quadcopter_cascade",
        "--method", "flexible", "--class", "p", "--reference", "quadcopter_rate", "--param", "t_m_s=0.25", "--filter",
        "unity", "--excitation", "pulse_train_x5", "--amplitude", "0.5", "--duration-s", "12", "--output-limit", "3",
        "--policy", "guarded", "--experiment-timeout-s", "20", "--job-timeout-s", "100", "--json"},
      "job-1");
  const wire::TuningRequest& r = t.request;
  EXPECT_EQ(r.asset_id, "quad-a");
  EXPECT_EQ(r.loop_ids, (V{"rate", "angle", "velocity"}));
  EXPECT_EQ(r.recipe, "quadcopter_cascade");
  EXPECT_EQ(r.method, wire::TuningMethod::METHOD_FLEXIBLE);
  EXPECT_EQ(r.controller_class, wire::ControllerClass::CTRL_P);
  EXPECT_EQ(r.reference_model.kind, wire::ReferenceModelKind::REF_QUADCOPTER_RATE);
  ASSERT_EQ(r.reference_model.params.size(), 1u);
  EXPECT_EQ(r.reference_model.params[0].name, "t_m_s");
  EXPECT_EQ(r.reference_model.params[0].value, 0.25);
  EXPECT_EQ(r.filter, wire::FilterKind::FILTER_UNITY);
  EXPECT_EQ(r.experiment.excitation, wire::ExcitationKind::EXC_PULSE_TRAIN_X5);
  EXPECT_EQ(r.experiment.amplitude, 0.5);
  EXPECT_EQ(r.experiment.duration_s, 12.0);
  EXPECT_EQ(r.experiment.output_limit, 3.0);
  EXPECT_EQ(r.policy, wire::ApplyPolicy::APPLY_GUARDED_TRIAL);
  EXPECT_EQ(r.experiment_timeout_s, 20.0);
  EXPECT_EQ(r.job_timeout_s, 100.0);
  EXPECT_EQ(r.job_id, "job-1");
  EXPECT_TRUE(r.req.requester.empty());  // the tuner takes the identity the request came under
  EXPECT_TRUE(t.json);
  EXPECT_EQ(t.wait_s, 130.0);  // job timeout + 30
  EXPECT_EQ(t.discovery_s, 10.0);
  const V minimal{"--asset", "a", "--loop", "l", "--class", "p", "--reference", "quadcopter_rate"};
  V slow = minimal;
  slow.insert(slow.end(), {"--discovery-s", "45"});
  EXPECT_EQ(parse_tune_args(slow, "job-2").discovery_s, 45.0);
  V bad = minimal;
  bad.insert(bad.end(), {"--discovery-s", "0"});
  EXPECT_THROW(parse_tune_args(bad, "job-3"), std::invalid_argument);
}

TEST(TuneArgs, LevelsAndAGuardedTrialOfItsOwn) {
  const TuneArgs t = parse_tune_args(
      V{"--asset", "cstr", "--loop", "y", "--recipe", "lpv", "--method", "lpv", "--class", "lpv_pid",
        "--reference", "explicit", "--num", "0.0172,0.015136", "--den", "1,-1.64,0.6724", "--excitation", "steps",
        "--levels", "6.4,4.5,6.4", "--period-s", "6", "--output-limit", "0.6", "--max-saturation-s", "2",
        "--trial-excitation", "ref_steps", "--trial-amplitude", "1", "--trial-period-s", "10", "--trial-levels",
        "0.1 0.16 0.1", "--trial-output-limit", "0.3"},
      "job-1");
  const wire::TuningRequest& r = t.request;
  EXPECT_EQ(r.experiment.excitation, wire::ExcitationKind::EXC_STEPS);
  EXPECT_EQ(r.experiment.levels, (std::vector<double>{6.4, 4.5, 6.4}));
  EXPECT_EQ(r.trial.excitation, wire::ExcitationKind::EXC_REF_STEPS);
  EXPECT_EQ(r.trial.amplitude, 1.0);
  EXPECT_EQ(r.trial.offset, 0.0);
  EXPECT_EQ(r.trial.period_s, 10.0);
  EXPECT_EQ(r.trial.duration_s, 0.0);
  EXPECT_EQ(r.trial.levels, (std::vector<double>{0.1, 0.16, 0.1}));
  EXPECT_EQ(r.experiment.output_limit, 0.6);
  EXPECT_EQ(r.trial.output_limit, 0.3);
  EXPECT_EQ(r.trial.max_saturation_s, 0.0);  // none given: the recipe uses the experiment's (own_trial)
}

TEST(TuneArgs, ExplicitModelAndSpecFileWithCommandLineOverride) {
  char path[] = "/tmp/tune-args-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  {
    std::ofstream f(path);
    f << "# a generic P job\nasset = a\nloop = L1\nclass = p\nreference = explicit\nnum = 0.4\nden = 1, -0.5\n"
         "policy = log\n";
  }
  const TuneArgs t = parse_tune_args(V{"--spec", path, "--policy", "approve", "--job-id", "j7"}, "dflt");
  std::remove(path);
  EXPECT_EQ(t.request.asset_id, "a");
  EXPECT_EQ(t.request.loop_ids, V{"L1"});
  EXPECT_EQ(t.request.reference_model.model.num, (std::vector<double>{0.4}));
  EXPECT_EQ(t.request.reference_model.model.den, (std::vector<double>{1.0, -0.5}));
  EXPECT_EQ(t.request.policy, wire::ApplyPolicy::APPLY_ON_APPROVAL);
  EXPECT_EQ(t.request.job_id, "j7");
  EXPECT_EQ(t.request.recipe, "generic");
  EXPECT_EQ(t.request.method, wire::TuningMethod::METHOD_STANDARD);
}

// Without --filter the request names the method's own prefilter (the spec file's default, by the
// same word); FILTER_SPECTRAL's AR order travels in the request.
TEST(TuneArgs, FilterDefaultsToTheMethodsPrefilter) {
  const V base{"--asset", "a", "--loop", "L1", "--class", "p", "--reference", "second_order"};
  auto filter_of = [&](V extra) {
    V v = base;
    v.insert(v.end(), extra.begin(), extra.end());
    return parse_tune_args(v, "j").request;
  };
  EXPECT_EQ(filter_of({}).filter, wire::FilterKind::FILTER_TD_ONE_MINUS_TD);
  EXPECT_EQ(filter_of({"--method", "feedback"}).filter, wire::FilterKind::FILTER_TD_SQUARED);
  EXPECT_EQ(filter_of({"--method", "flexible"}).filter, wire::FilterKind::FILTER_TD_SQUARED_NORMALIZED);
  EXPECT_EQ(filter_of({"--method", "feedback", "--filter", "user"}).filter, wire::FilterKind::FILTER_USER);
  const auto spectral = filter_of({"--filter", "spectral", "--ar-order", "3"});
  EXPECT_EQ(spectral.filter, wire::FilterKind::FILTER_SPECTRAL);
  EXPECT_EQ(spectral.spectral_ar_order, 3);
}

struct BadCase {
  V args;
  std::string message;
};

TEST(TuneArgs, BadFlagsNameTheFlagAndTheAllowedValues) {
  const V base{"--asset", "a", "--loop", "L1", "--class", "p", "--reference", "second_order"};
  auto with = [&](V extra) {
    V v = base;
    v.insert(v.end(), extra.begin(), extra.end());
    return v;
  };
  const std::vector<BadCase> cases{
      {with({"--policy", "maybe"}), "--policy must be log, approve or guarded (got \"maybe\")"},
      {with({"--method", "magic"}),
       "--method must be standard, iv, flexible, lpv, feedback or joint (got \"magic\")"},
      {with({"--amplitude", "nan"}), "--amplitude must be a finite number (got \"nan\")"},
      {with({"--job-timeout-s", "-1"}), "--job-timeout-s must be > 0 (got -1)"},
      {with({"--param", "t_m_s"}), "--param must be NAME=VALUE (got \"t_m_s\")"},
      {with({"--bogus", "1"}), "unknown flag --bogus"},
      {with({"--amplitude"}), "--amplitude needs a value"},
      {V{"--loop", "L1", "--class", "p", "--reference", "second_order"}, "--asset ID is required"},
      {V{"--asset", "a", "--class", "p", "--reference", "second_order"}, "--loop ID is required"},
      {V{"--asset", "a", "--loop", "L1", "--reference", "second_order"}, "--class is required with --recipe generic"},
      {V{"--asset", "a", "--loop", "L1", "--class", "p", "--reference", "explicit"},
       "--reference explicit needs --num LIST and --den LIST"},
      {with({"--recipe", "soup"}), "--recipe must be generic, quadcopter_cascade, ups or lpv (got \"soup\")"},
  };
  for (const auto& c : cases) {
    try {
      parse_tune_args(c.args, "j");
      ADD_FAILURE() << "accepted: " << c.message;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

TEST(JobArgs, TakesTheJobAndRefusesExtras) {
  const JobArgs j = parse_job_args(V{"job-9", "--wait-s", "5"}, true);
  EXPECT_EQ(j.job_id, "job-9");
  EXPECT_THROW(parse_job_args(V{"job-9", "--requester", "carol"}, true), std::invalid_argument);  // --identity
  EXPECT_EQ(j.wait_s, 5.0);
  EXPECT_THROW(parse_job_args(V{}, true), std::invalid_argument);
  EXPECT_THROW(parse_job_args(V{"a", "b"}, true), std::invalid_argument);
  EXPECT_THROW(parse_job_args(V{"x"}, false), std::invalid_argument);
  EXPECT_TRUE(parse_job_args(V{}, false).job_id.empty());
}

TEST(Renderings, ProgressBarStatusResultAndExitCodes) {
  EXPECT_EQ(progress_bar(45.0, 10), "[#####.....]  45%");  // 4.5 cells round half away from zero
  EXPECT_EQ(progress_bar(42.0, 10), "[####......]  42%");
  EXPECT_EQ(progress_bar(150.0, 4), "[####] 100%");
  EXPECT_EQ(progress_bar(std::numeric_limits<double>::quiet_NaN(), 4), "[....]   0%");
  wire::JobStatus s;
  s.job_id = "j";
  s.asset_id = "a";
  s.loop_id = "L1";
  s.phase = wire::JobPhase::PHASE_SOLVING;
  s.progress_pct = 50.0;
  s.message = "VRFT";
  EXPECT_EQ(status_line(s), "job j a/L1 PHASE_SOLVING 50% VRFT");
  wire::JobResult r;
  r.job_id = "j";
  r.final_phase = wire::JobPhase::PHASE_DONE;
  r.new_gains.version = 2;
  r.new_gains.hash = 0xab12;
  r.new_gains.names = {"kp"};
  r.new_gains.values = {0.8};
  r.jmr_before = std::numeric_limits<double>::quiet_NaN();
  r.report_path = "reports/j";
  const std::string json = result_json(r);
  const auto doc = sintonia::testing::document(json);
  EXPECT_EQ(doc.value("final_phase", ""), "PHASE_DONE") << json;
  EXPECT_EQ(doc.value("new_gains", sintonia::testing::Json()),
            sintonia::testing::Json::parse(R"({"version": 2, "hash": "000000000000ab12", "values": {"kp": 0.8}})"))
      << json;
  EXPECT_TRUE(doc.contains("jmr_before") && doc["jmr_before"].is_null()) << json;
  EXPECT_NE(result_text(r).find("report: reports/j"), std::string::npos);
  EXPECT_EQ(exit_code_of(wire::JobPhase::PHASE_DONE), 0);
  EXPECT_EQ(exit_code_of(wire::JobPhase::PHASE_ROLLED_BACK), 1);
  EXPECT_EQ(exit_code_of(wire::JobPhase::PHASE_FAILED), 1);
  EXPECT_EQ(exit_code_of(wire::JobPhase::PHASE_ABORTED), 1);
  EXPECT_EQ(exit_code_of(wire::JobPhase::PHASE_GUARDED_TRIAL), -1);
}

TEST(Renderings, ResultJsonReadsBackAsTheResult) {
  wire::JobResult r;
  r.job_id = "j";
  r.asset_id = "a";
  r.loop_id = "rate";
  r.final_phase = wire::JobPhase::PHASE_ROLLED_BACK;
  r.reason = "trial: overshoot";
  r.old_gains.version = 1;
  r.old_gains.hash = 0xffffffffffffffffull;
  r.old_gains.names = {"kp", "ki"};
  r.old_gains.values = {0.05, 0.25};
  r.new_gains.version = 2;
  r.new_gains.hash = 0xab12;
  r.new_gains.names = {"kp", "ki"};
  r.new_gains.values = {0.1 + 0.2, 1e-300};
  r.jmr_before = 2.57e-3;
  r.jmr_after = std::numeric_limits<double>::quiet_NaN();
  r.jmr_predicted = 1.0 / 3.0;
  r.jvr = 4.0;
  r.condition_number = 12.5;
  r.figures = {{"rate.committed", 0.0}, {"rate.active_version", 1.0}};
  r.report_path = "reports/j";
  const wire::JobResult back = result_from_json(json::Json::parse(result_json(r)));
  EXPECT_EQ(result_json(back), result_json(r));
  EXPECT_EQ(back.final_phase, wire::JobPhase::PHASE_ROLLED_BACK);
  EXPECT_EQ(back.old_gains.hash, 0xffffffffffffffffull);
  EXPECT_EQ(back.new_gains.values, r.new_gains.values);  // exactly
  EXPECT_EQ(back.new_gains.names, r.new_gains.names);
  EXPECT_TRUE(std::isnan(back.jmr_after));
  const auto error = [](const char* text) {
    try {
      result_from_json(json::Json::parse(text));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  json::Json j = json::Json::parse(result_json(r));
  j["final_phase"] = "PHASE_MAYBE";
  EXPECT_EQ(error(j.dump().c_str()), "result: \"final_phase\": not a JobPhase (got \"PHASE_MAYBE\")");
  j = json::Json::parse(result_json(r));
  j["new_gains"]["version"] = 1.5;
  EXPECT_EQ(error(j.dump().c_str()), "result: \"new_gains\": version must be an unsigned integer");
  j = json::Json::parse(result_json(r));
  j.erase("report_path");
  EXPECT_EQ(error(j.dump().c_str()).rfind("result: \"report_path\" missing or mistyped", 0), 0u);
}

}  // namespace
}  // namespace sintonia::tuner::cli
