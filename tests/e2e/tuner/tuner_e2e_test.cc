// The tuner daemon end to end over DDS: sintonia-plantsim, -controller, -recorder and -tuner as
// processes on a leased domain and a unique partition; jobs sent with `sintonia tune` (the front
// end execs sintonia-tune). A generic single-loop job on the quadcopter's rate loop reaches
// PHASE_DONE, the controller's GainState shows the committed version, and the report files exist;
// a request naming an unknown loop is rejected with the engine's reason and changes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

void generic_job_end_to_end(const std::string& loop_vendor, const std::string& tuner_vendor,
                            const std::string& cli_vendor) {
  System sys(loop_vendor, tuner_vendor, cli_vendor);
  const std::uint64_t v0 = sys.states->get("quad-t/rate")->active.version;
  ASSERT_EQ(v0, 1u);

  // A bad request first: rejected with the engine's reason, nothing changes.
  const auto bad = sys.sintonia(generic_job("job-bad", "nope"), 60s);
  EXPECT_EQ(bad.code, 1) << bad.out << bad.err;
  EXPECT_NE(bad.err.find("STATUS_NOT_FOUND"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("loop_ids[0]: unknown loop 'nope' of asset 'quad-t'"), std::string::npos) << bad.err;
  EXPECT_EQ(sys.states->get("quad-t/rate")->active.version, v0);
  EXPECT_FALSE(std::filesystem::exists(sys.dir.path() + "/reports/job-bad"));

  const auto run = sys.sintonia(generic_job("job-1"));
  ASSERT_EQ(run.code, 0) << "stdout:\n" << run.out << "\nstderr:\n" << run.err << "\ntuner:\n" << sys.tuner->err();
  EXPECT_EQ(at(document(run.out), "final_phase"), "PHASE_DONE") << run.out;
  EXPECT_NE(run.err.find("job job-1 accepted"), std::string::npos) << run.err;
  // The commit shows in the controller's live state: one new version, the candidate's value.
  ASSERT_TRUE(st::wait_until([&] { return sys.states->get("quad-t/rate")->active.version > v0; }, 10s));
  const wire::GainState g = *sys.states->get("quad-t/rate");
  EXPECT_EQ(g.active.version, v0 + 1);
  ASSERT_EQ(g.active.values.size(), 1u);
  EXPECT_NE(g.active.values[0], 0.0897);
  EXPECT_GT(g.active.values[0], 0.0);
  EXPECT_LE(g.active.values[0], 1.0);
  std::printf("tuned kp = %.6g (was 0.0897)\n", g.active.values[0]);
  // The result names the same set, and the report files exist.
  const std::string reports = sys.dir.path() + "/reports/job-1";
  EXPECT_EQ(at(document(run.out), "report_path"), reports) << run.out;
  for (const char* f : {"/report.json", "/report.md", "/trial_1.csv", "/trial_1.png"}) {
    EXPECT_TRUE(std::filesystem::exists(reports + f)) << reports << f;
  }
  const std::string json = slurp(reports + "/report.json");
  EXPECT_EQ(at(document(json), "final_phase"), "PHASE_DONE") << json;
  EXPECT_EQ(at(document(json), "outcome"), "committed (guarded trial passed)") << json;
  EXPECT_EQ(at(document(json), "verified"), true) << json;
  // The JobResult carries the committed set's version.
  EXPECT_EQ(at(at(document(run.out), "new_gains"), "version"), v0 + 1) << run.out;

  // `sintonia jobs` lists it as done; `watch` on a finished job prints the result at once.
  const auto jobs = sys.sintonia({"jobs"}, 30s);
  EXPECT_EQ(jobs.code, 0) << jobs.err;
  EXPECT_NE(jobs.out.find("job job-1 quad-t/rate PHASE_DONE"), std::string::npos) << jobs.out;
  const auto watch = sys.sintonia({"watch", "job-1", "--json"}, 30s);
  EXPECT_EQ(watch.code, 0) << watch.err;
  EXPECT_EQ(at(document(watch.out), "final_phase"), "PHASE_DONE") << watch.out;
  // Control of a finished job: approve is refused (not awaiting approval) with exit 1.
  const auto approve = sys.sintonia({"approve", "job-1"}, 30s);
  EXPECT_EQ(approve.code, 1) << approve.out << approve.err;
  sys.stop_all();
}

TEST(TunerDaemon, FastGenericJobCommitsAndUnknownLoopIsRejected) { generic_job_end_to_end("fast", "fast", "fast"); }

TEST(TunerDaemon, CycloneGenericJobCommitsAndUnknownLoopIsRejected) {
  generic_job_end_to_end("cyclone", "cyclone", "cyclone");
}

TEST(TunerDaemonInterop, MixedVendorsGenericJobCommits) { generic_job_end_to_end("cyclone", "fast", "cyclone"); }

// Reject and abort first: once a job has committed the better gain, a second job on the same
// data is refused by the verification (its prediction is no better than the current gains').
TEST(TunerDaemon, ApproveCommitsRejectAndAbortChangeNothing) {
  System sys("fast", "fast", "fast");
  StatusWatch status(*sys.me);
  const std::uint64_t v0 = sys.states->get("quad-t/rate")->active.version;

  // Reject: the job ends PHASE_ABORTED with the reason; the gains stay.
  auto tune2 = sys.start_cli(with_policy(generic_job("job-r"), "approve"));
  ASSERT_TRUE(status.reaches("job-r", wire::JobPhase::PHASE_AWAITING_APPROVAL, 120s))
      << tune2->err() << "\ntuner:\n" << sys.tuner->err() << "\nrecorder:\n" << sys.recorder->err();
  const auto reject = sys.sintonia({"reject", "job-r", "--identity", "carol"}, 30s);
  EXPECT_EQ(reject.code, 0) << reject.out << reject.err;
  EXPECT_EQ(tune2->wait(60s).value_or(-1), 1) << tune2->out() << tune2->err();
  EXPECT_NE(tune2->err().find("job job-r PHASE_ABORTED: candidate rejected by 'carol'"), std::string::npos)
      << tune2->err();

  // Abort (here while it waits for approval, a phase the test can hold; the engine tests cover
  // every phase): PHASE_ABORTED naming the phase; the gains stay.
  auto tune3 = sys.start_cli(with_policy(generic_job("job-x"), "approve"));
  ASSERT_TRUE(status.reaches("job-x", wire::JobPhase::PHASE_AWAITING_APPROVAL, 120s)) << tune3->err();
  const auto abort = sys.sintonia({"abort", "job-x", "--identity", "dave"}, 30s);
  EXPECT_EQ(abort.code, 0) << abort.out << abort.err;
  EXPECT_EQ(tune3->wait(60s).value_or(-1), 1) << tune3->out() << tune3->err();
  EXPECT_NE(tune3->err().find("job job-x PHASE_ABORTED: aborted by 'dave' in PHASE_AWAITING_APPROVAL"), std::string::npos)
      << tune3->err();
  // Approval policy: the job waits for `sintonia approve`, then commits.
  auto tune = sys.start_cli(with_policy(generic_job("job-a"), "approve"));
  ASSERT_TRUE(status.reaches("job-a", wire::JobPhase::PHASE_AWAITING_APPROVAL, 120s)) << tune->err();
  EXPECT_EQ(sys.states->get("quad-t/rate")->active.version, v0);  // nothing committed while waiting
  const auto approve = sys.sintonia({"approve", "job-a"}, 30s);
  EXPECT_EQ(approve.code, 0) << approve.out << approve.err;
  EXPECT_EQ(tune->wait(60s).value_or(-1), 0) << tune->out() << tune->err();
  EXPECT_EQ(at(document(tune->out()), "final_phase"), "PHASE_DONE") << tune->out();
  ASSERT_TRUE(st::wait_until([&] { return sys.states->get("quad-t/rate")->active.version == v0 + 1; }, 10s));
  const std::vector<double> committed = sys.states->get("quad-t/rate")->active.values;

  // An unknown job: STATUS_NOT_FOUND, exit 1.
  const auto unknown = sys.sintonia({"abort", "job-none"}, 30s);
  EXPECT_EQ(unknown.code, 1) << unknown.out << unknown.err;
  EXPECT_NE(unknown.err.find("STATUS_NOT_FOUND"), std::string::npos) << unknown.err;

  std::this_thread::sleep_for(500ms);
  const wire::GainState g = *sys.states->get("quad-t/rate");
  EXPECT_EQ(g.active.version, v0 + 1);
  EXPECT_EQ(g.active.values, committed);
  sys.stop_all();
}

// The plant runs in real time, so that the experiment (a pulse train of about 7 s) is still on the
// loop when the tuner dies: the restarted tuner stops it from the journal.
TEST(TunerDaemon, KillNineMidJobThenRestartFailsTheJobFromTheJournal) {
  SystemOptions o;
  o.plantsim_args = {"--clock", "realtime"};
  System sys("cyclone", "cyclone", "cyclone", o);
  StatusWatch status(*sys.me);
  ExperimentEvents events(*sys.me);
  const wire::GainState before = *sys.states->get("quad-t/rate");
  auto tune = sys.start_cli(with_policy(generic_job("job-k"), "log"));
  ASSERT_TRUE(status.reaches("job-k", wire::JobPhase::PHASE_EXPERIMENT, 60s)) << tune->err();
  const std::string exp_id = "job-k-s0-1";  // the engine's id of step 0's first experiment
  ASSERT_TRUE(events.wait_for(exp_id, wire::ExperimentPhase::EXPERIMENT_STARTED, 30s).has_value());
  sys.tuner->kill_hard();
  // The same state dir: the journal says job-k was in its experiment.
  std::vector<std::string> tun{TUNER_BIN, "--config", sys.fleet.config_path, "--state-dir", sys.dir.path() + "/state",
                               "--report-dir", sys.dir.path() + "/reports"};
  for (auto& a : sys.fleet.transport_args("cyclone")) tun.push_back(a);
  sys.tuner = std::make_unique<ChildProcess>(tun);
  ASSERT_TRUE(wait_for_output(*sys.tuner, "READY tuner loops=1 gain_states=1 controllers=1 recorders=1 recovered=1", 30s))
      << sys.tuner->out() << sys.tuner->err();
  EXPECT_EQ(tune->wait(60s).value_or(-1), 1) << tune->out() << tune->err();
  EXPECT_NE(tune->err().find("job job-k PHASE_FAILED: tuner restarted during PHASE_"), std::string::npos)
      << tune->err();
  // The experiment the dead tuner started is stopped before its end, not left running on the loop.
  const auto stopped = events.wait_for(exp_id, wire::ExperimentPhase::EXPERIMENT_ABORTED, 30s);
  ASSERT_TRUE(stopped.has_value());
  EXPECT_FALSE(events.wait_for(exp_id, wire::ExperimentPhase::EXPERIMENT_FINISHED, 0ms).has_value());
  std::printf("experiment %s stopped after the restart at step %lld: %s\n", exp_id.c_str(),
              static_cast<long long>(stopped->step), stopped->reason.c_str());
  const auto watch = sys.sintonia({"watch", "job-k", "--json"}, 30s);
  EXPECT_EQ(watch.code, 1) << watch.err;
  EXPECT_EQ(at(document(watch.out), "final_phase"), "PHASE_FAILED") << watch.out;
  // Log-only and interrupted before any gain command: the gains are the ones before the job.
  const wire::GainState after = *sys.states->get("quad-t/rate");
  EXPECT_EQ(after.active.values, before.active.values);
  EXPECT_EQ(after.active.version, before.active.version);
  // A second restart finds nothing left to recover.
  EXPECT_EQ(sys.tuner->stop(), 0);
  sys.tuner = std::make_unique<ChildProcess>(tun);
  ASSERT_TRUE(wait_for_output(*sys.tuner, "recovered=0", 30s)) << sys.tuner->out() << sys.tuner->err();
  sys.stop_all();
}

// The demo fleet's quadcopter cascade (deploy/fleet/fleet.conf: velocity PI -> angle P -> rate P) on
// the thesis's initial gains (docs/methods.md §2: C1i = 0.04, C2i = 2.0, C3i = 0.1809, P only).
constexpr const char* kCascadeConf = R"(
[plant quad-c]
kind = quadcopter
ts_s = 0.0041
u_min = -1
u_max = 1

[asset quad-c]
levels = velocity angle rate
reference = constant
batch = 100

[loop quad-c velocity]
structure = pi
ts_s = 0.0041
gains = rho varrho
initial = 0.1809 0
min = 0 0
max = 2 0.1
u_min = -0.5
u_max = 0.5
measure = 2
experiment_max_amplitude = 1.0
experiment_max_duration_s = 120

[loop quad-c angle]
structure = p
ts_s = 0.0041
gains = kp
initial = 2.0
min = 0
max = 20
u_min = -10
u_max = 10
measure = 1
experiment_max_amplitude = 0.3
experiment_max_duration_s = 120

[loop quad-c rate]
structure = p
ts_s = 0.0041
gains = kp
initial = 0.04
min = 0
max = 1
u_min = -1
u_max = 1
measure = 0
experiment_max_amplitude = 2.0
experiment_max_duration_s = 120
)";

// The thesis's methodology as one job: rate and angle by flexible VRFT on angle pulse trains, a
// validation trial, velocity PI by VRFT on the x5 trial; guarded trials commit each step.
// vendors: controller+plantsim, recorder+tuner, cli/test participant.
void quadcopter_cascade_end_to_end(const std::string& loop_vendor, const std::string& tuner_vendor,
                                   const std::string& cli_vendor) {
  SystemOptions o;
  o.conf = kCascadeConf;
  o.loops = {"quad-c/rate", "quad-c/angle", "quad-c/velocity"};
  System sys(loop_vendor, tuner_vendor, cli_vendor, o);

  const auto tune = sys.sintonia({"tune", "--asset", "quad-c", "--loop", "rate,angle,velocity", "--recipe",
                                  "quadcopter_cascade", "--reference", "quadcopter_rate", "--param", "t_m_s=0.0136",
                                  "--amplitude", "0.2", "--filter", "td_squared_normalized", "--policy", "guarded",
                                  "--experiment-timeout-s", "240", "--job-timeout-s", "900", "--job-id", "job-c",
                                  "--json"},
                                 900s);
  std::printf("%s", slurp(sys.dir.path() + "/reports/job-c/report.md").c_str());
  ASSERT_EQ(tune.code, 0) << tune.out << tune.err << "\ntuner:\n" << sys.tuner->err();
  EXPECT_EQ(at(document(tune.out), "final_phase"), "PHASE_DONE") << tune.out;
  for (const char* loop : {"quad-c/rate", "quad-c/angle", "quad-c/velocity"}) {
    ASSERT_TRUE(sys.states->get(loop).has_value()) << loop;
    EXPECT_GE(sys.states->get(loop)->active.version, 2u) << loop << " committed";
  }
  // Issue 6's figures from the report: the angle loop's J_MR measured before and after improves at
  // least 10x, and the committed rate and angle gains land within 10 % of the thesis's simulated
  // C1 = 0.0897 and C2 = 5.10 (docs/methods.md §2).
  const std::string json = slurp(sys.dir.path() + "/reports/job-c/report.json");
  const Json angle = step_json(document(json), "2 angle loop");
  ASSERT_FALSE(angle.is_null()) << json;
  const double before = json_figure(angle, "jmr_before"), after = json_figure(angle, "jmr_after");
  std::printf("angle loop J_MR %.4g -> %.4g (%.1fx)\n", before, after, before / after);
  EXPECT_GE(before / after, 10.0) << angle;
  const double c1 = sys.states->get("quad-c/rate")->active.values.at(0);
  const double c2 = sys.states->get("quad-c/angle")->active.values.at(0);
  std::printf("committed C1 = %.5g (thesis 0.0897), C2 = %.5g (thesis 5.10)\n", c1, c2);
  EXPECT_NEAR(c1, 0.0897, 0.1 * 0.0897);
  EXPECT_NEAR(c2, 5.10, 0.1 * 5.10);
  sys.stop_all();
}

TEST(TunerDaemon, FastQuadcopterCascadeRecipeRunsEveryStep) { quadcopter_cascade_end_to_end("fast", "fast", "fast"); }
TEST(TunerDaemon, CycloneQuadcopterCascadeRecipeRunsEveryStep) {
  quadcopter_cascade_end_to_end("cyclone", "cyclone", "cyclone");
}
TEST(TunerDaemonInterop, MixedVendorsQuadcopterCascadeRecipeRunsEveryStep) {
  quadcopter_cascade_end_to_end("cyclone", "fast", "cyclone");
}

TEST(TunerDaemon, BadFlagsExitTwoWithOneLine) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{TUNER_BIN, "--bogus", "1"}, std::vector<std::string>{TUNER_BIN},
        std::vector<std::string>{TUNER_BIN, "--config", "/nonexistent.conf"},
        std::vector<std::string>{TUNER_BIN, "--config", "x", "--wait-gains-s", "soon"}}) {
    ChildProcess p(args);
    const auto code = p.wait(30s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 2) << args.back();
    const std::string err = p.err();
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_EQ(err.rfind("sintonia-tuner: ", 0), 0u) << err;
  }
  // The commands: usage errors exit 2.
  ChildProcess t({SINTONIA_CLI_BIN, "tune", "--asset", "a", "--loop", "l", "--class", "p", "--reference", "explicit"});
  EXPECT_EQ(t.wait(30s).value_or(-1), 2);
  EXPECT_NE(t.err().find("--reference explicit needs --num LIST and --den LIST"), std::string::npos) << t.err();
}

}  // namespace
}  // namespace sintonia::testing::loops
