#pragma once
// The tuner e2e tests' process fixture: sintonia-controller, -recorder, -tuner and -plantsim as
// processes on a leased domain and a unique partition (tests/e2e/loops/harness.h), a test-side
// participant that watches GainState and JobStatus, and `sintonia ...` runs through the front end.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "harness.h"
#include "json_out.h"

namespace sintonia::testing::loops {

// One quadcopter whose roll rate loop (P) is the only level, held at r = 0 between experiments.
constexpr const char* kRateConf = R"(
[plant quad-t]
kind = quadcopter
ts_s = 0.0041

[asset quad-t]
levels = rate
reference = constant
batch = 50

[loop quad-t rate]
structure = p
ts_s = 0.0041
gains = kp
initial = 0.0897
min = 0
max = 1
u_min = -1
u_max = 1
measure = 0
experiment_max_amplitude = 2
experiment_max_duration_s = 60
)";

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The number named `name` in a job's JSON (result, report.json or one of its steps); NaN when absent.
inline double json_figure(const Json& json, const std::string& name) { return number_at(json, name); }

// The report.json step whose name starts with `prefix`; null when there is none.
inline Json step_json(const Json& report, const std::string& prefix) {
  for (const Json& s : report.value("steps", Json::array())) {
    if (s.value("name", "").rfind(prefix, 0) == 0) return s;
  }
  return Json();
}

struct SystemOptions {
  std::string conf = kRateConf;
  std::vector<std::string> loops{"quad-t/rate"};          // "<asset>/<loop>" of every loop in conf
  std::vector<std::string> plantsim_args{"--steps", "100000000"};  // lockstep by default
  std::vector<std::string> controller_args;               // e.g. {"--state-dir", dir}
  std::string tuner_state_dir;                            // empty: <dir>/state
  std::string security;  // DDS Security material (Fleet::security); the test participant is then `me_identity`
  std::string me_identity = "loops-test";
};

struct System {
  TempDir dir;
  Fleet fleet;
  std::unique_ptr<st::Transport> me;
  std::unique_ptr<GainStateWatch> states;
  std::unique_ptr<ChildProcess> controller, plantsim, recorder, tuner;
  std::string cli_vendor_;

  // vendors: controller+plantsim, recorder+tuner, cli/test participant.
  System(const std::string& loop_vendor, const std::string& tuner_vendor, const std::string& cli_vendor,
         const SystemOptions& o = {})
      : cli_vendor_(cli_vendor) {
    fleet.config_path = dir.write("fleet.conf", o.conf);
    fleet.security = o.security;
    me = fleet.participant(cli_vendor, o.me_identity);
    states = std::make_unique<GainStateWatch>(*me);
    controller = fleet.controller(loop_vendor, o.controller_args);
    EXPECT_TRUE(wait_for_output(*controller, "READY", 30s)) << controller->err();
    std::vector<std::string> rec{RECORDER_BIN, "--output", dir.path() + "/rec"};
    for (auto& a : fleet.transport_args(tuner_vendor)) rec.push_back(a);
    recorder = std::make_unique<ChildProcess>(rec);
    EXPECT_TRUE(wait_for_output(*recorder, "recording into", 30s)) << recorder->err();
    const std::string state = o.tuner_state_dir.empty() ? dir.path() + "/state" : o.tuner_state_dir;
    std::vector<std::string> tun{TUNER_BIN, "--config", fleet.config_path, "--state-dir", state,
                                 "--report-dir", dir.path() + "/reports", "--wait-gains-s", "25"};
    for (auto& a : fleet.transport_args(tuner_vendor)) tun.push_back(a);
    tuner = std::make_unique<ChildProcess>(tun);
    // Mixed-vendor discovery has once taken longer than 10 s here: the tuner waits up to 25 s for
    // the controller's GainState before READY.
    const std::string n = std::to_string(o.loops.size());
    EXPECT_TRUE(wait_for_output(*tuner, "READY tuner loops=" + n + " gain_states=" + n, 40s))
        << tuner->out() << tuner->err();
    // The recorder and the tuner must see an experiment's samples and markers from its first step.
    EXPECT_TRUE(wait_for_sample_readers(*me, 2, 30s, /*events=*/true)) << "recorder and tuner not matched";
    plantsim = fleet.plantsim(loop_vendor, o.plantsim_args);
    EXPECT_TRUE(wait_for_output(*plantsim, "READY", 30s)) << plantsim->err();
    for (const auto& k : o.loops)
      EXPECT_TRUE(st::wait_until([&] { return states->get(k).has_value(); }, 30s)) << k;
  }
  // `sintonia tune ...` (or another job command) through the front end; waits for its exit.
  struct Run {
    int code = -1;
    std::string out, err;
  };
  Run sintonia(std::vector<std::string> args, std::chrono::milliseconds timeout = 240s) {
    ChildProcess p(cli_argv(std::move(args)));
    Run r;
    const auto code = p.wait(timeout);
    r.code = code.value_or(-1);
    r.out = p.out();
    r.err = p.err();
    return r;
  }
  // The same, left running.
  std::unique_ptr<ChildProcess> start_cli(std::vector<std::string> args) {
    return std::make_unique<ChildProcess>(cli_argv(std::move(args)));
  }
  std::vector<std::string> cli_argv(std::vector<std::string> args) const {
    std::vector<std::string> argv{SINTONIA_CLI_BIN};
    for (auto& a : args) argv.push_back(a);
    for (auto& a : fleet.transport_args(cli_vendor_)) argv.push_back(a);
    return argv;
  }
  void stop_all() {
    if (plantsim) plantsim->stop();
    EXPECT_EQ(tuner->stop(), 0) << tuner->err();
    EXPECT_NE(tuner->out().find("STOPPED tuner"), std::string::npos) << tuner->out();
    EXPECT_EQ(recorder->stop(), 0) << recorder->err();
    EXPECT_EQ(controller->stop(), 0) << controller->err();
  }
};

// Flexible VRFT of the rate P gain against Td = k (1-a)^2/(z-a)^2 (REF_QUADCOPTER_RATE), from a
// closed-loop pulse train of amplitude 1 rad/s; guarded trial with the committed gain.
inline std::vector<std::string> generic_job(const std::string& job_id, const std::string& loop = "rate") {
  return {"tune",        "--asset",      "quad-t",      "--loop",    loop,           "--class",
          "p",           "--method",     "flexible", "--reference", "quadcopter_rate", "--param",
          "t_m_s=0.05",  "--excitation", "pulse_train", "--amplitude", "1",          "--output-limit",
          "20",          "--policy",     "guarded",     "--experiment-timeout-s", "120", "--job-timeout-s",
          "200",         "--filter",     "td_squared_normalized", "--job-id", job_id, "--json"};
}

// The demo's fleet (deploy/fleet/demo_tuning.conf: the quadcopter roll cascade quad-1 with flight
// modes, on detuned gains) with `copies` copies of its asset, quad-1 .. quad-<copies>.
inline SystemOptions demo_fleet(int copies) {
  const std::string one = slurp(SINTONIA_DEMO_FLEET);
  SystemOptions o;
  o.conf.clear();
  o.loops.clear();
  for (int i = 1; i <= copies; ++i) {
    const std::string asset = "quad-" + std::to_string(i);
    o.conf += std::regex_replace(one, std::regex("quad-1"), asset);
    for (const char* l : {"velocity", "angle", "rate"}) o.loops.push_back(asset + "/" + l);
  }
  return o;
}

// kRateConf's loop on `n` assets, quad-t1 .. quad-t<n> (generic_job() on each takes ~1 s in lockstep).
inline SystemOptions rate_fleet(int n) {
  SystemOptions o;
  o.conf.clear();
  o.loops.clear();
  for (int i = 1; i <= n; ++i) {
    const std::string asset = "quad-t" + std::to_string(i);
    o.conf += std::regex_replace(kRateConf, std::regex("quad-t"), asset);
    o.loops.push_back(asset + "/rate");
  }
  return o;
}

// The demo's cascade job (deploy/demo.sh) on one asset of demo_fleet().
inline std::vector<std::string> cascade_job(const std::string& asset, const std::string& job_id) {
  return {"tune", "--asset", asset, "--loop", "rate,angle,velocity", "--recipe", "quadcopter_cascade",
          "--reference", "quadcopter_rate", "--param", "t_m_s=0.0136", "--amplitude", "0.2", "--filter",
          "td_squared_normalized", "--policy", "guarded", "--experiment-timeout-s", "240", "--job-timeout-s", "900",
          "--job-id", job_id, "--json"};
}

// The same request with one flag's value replaced (the flag must be present).
inline std::vector<std::string> with_flag(std::vector<std::string> job, const std::string& flag,
                                          const std::string& value) {
  for (std::size_t i = 0; i + 1 < job.size(); ++i) {
    if (job[i] == flag) {
      job[i + 1] = value;
      return job;
    }
  }
  ADD_FAILURE() << "no " << flag << " in the request";
  return job;
}

inline std::vector<std::string> with_policy(std::vector<std::string> job, const std::string& policy) {
  return with_flag(std::move(job), "--policy", policy);
}

// The latest JobStatus per job, as the test participant sees it.
class StatusWatch {
 public:
  explicit StatusWatch(st::Transport& t)
      : sub_(t, st::topics::job_status(), [this](const wire::JobStatus& s) {
          std::lock_guard lock(mutex_);
          latest_[s.job_id] = s.phase;
        }) {}
  bool reaches(const std::string& job, wire::JobPhase phase, std::chrono::milliseconds timeout) {
    return st::wait_until([&] {
      std::lock_guard lock(mutex_);
      auto it = latest_.find(job);
      return it != latest_.end() && it->second == phase;
    }, timeout);
  }

 private:
  std::mutex mutex_;
  std::map<std::string, wire::JobPhase> latest_;
  st::Subscription<wire::JobStatus> sub_;
};

// The controllers' experiment markers, as this process sees them.
class ExperimentEvents {
 public:
  explicit ExperimentEvents(st::Transport& t)
      : sub_(t, st::topics::experiment_events(), [this](const wire::ExperimentEvent& e) {
          std::lock_guard lock(mutex_);
          events_.push_back(e);
        }) {}
  std::optional<wire::ExperimentEvent> wait_for(const std::string& experiment_id, wire::ExperimentPhase phase,
                                                std::chrono::milliseconds timeout) {
    std::optional<wire::ExperimentEvent> found;
    st::wait_until([&] {
      std::lock_guard lock(mutex_);
      for (const auto& e : events_)
        if (e.experiment_id == experiment_id && e.phase == phase) found = e;
      return found.has_value();
    }, timeout);
    return found;
  }

 private:
  std::mutex mutex_;
  std::vector<wire::ExperimentEvent> events_;
  st::Subscription<wire::ExperimentEvent> sub_;
};

}  // namespace sintonia::testing::loops
