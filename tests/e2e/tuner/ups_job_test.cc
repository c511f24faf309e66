// The UPS recipe end to end over DDS: sintonia-plantsim (the half-bridge with its LC filter, no
// load, in lockstep at 21.6 kHz), -controller (the resonant voltage loop with the inner K_iL
// gain, deploy/fleet/fleet.conf's gains), -recorder and -tuner as processes on a leased domain and
// a unique partition; the job is sent with `sintonia tune --recipe ups`. It runs the baseline trial,
// the loaded open-loop multisine and K_iL (committed), the second trial, and refuses the resonant
// candidate on its zeros; K_iL is rolled back. The successful path (commit, load-step validation
// against the IEC 62040-3 / IEEE 944 envelopes and the DC bus) is not reached with these loops.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "harness.h"

namespace sintonia::testing::loops {
namespace {

// deploy/fleet/fleet.conf's UPS, on its own asset id.
constexpr const char* kUpsConf = R"(
[plant ups-t]
kind = ups
fs_hz = 21600
load_admittance_s = 0

[asset ups-t]
levels = voltage current
reference = sine
reference_amplitude = 179.605
reference_period_s = 0.0166666666666667
inputs = 2
control_input = 0
load_input = 1
load_measure = 0
batch = 216

[loop ups-t voltage]
structure = resonant
ts_s = 0.0000462962962962963
resonant_f0_hz = 60
resonant_num_poles = 2
gains = r0 r1 r2
initial = 0.5 -0.95 0.45125
min = -10 -10 -10
max = 10 10 10
u_min = -260
u_max = 260
measure = 0
experiment_max_amplitude = 200

[loop ups-t current]
structure = feedback_gain
ts_s = 0.0000462962962962963
gains = k_il
initial = 3.955
min = 0
max = 10
u_min = -260
u_max = 260
measure = 1
experiment_max_amplitude = 60
)";

// The number after "name": in the job's JSON result (NaN when absent).
double figure(const std::string& json, const std::string& name) {
  const std::string key = "\"" + name + "\": ";
  const auto at = json.find(key);
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  return std::strtod(json.c_str() + at + key.size(), nullptr);
}

// The "values" list of loop `loop` in `sintonia gains --json` output.
std::vector<double> json_values(const std::string& json, const std::string& loop) {
  std::vector<double> v;
  auto at = json.find("\"" + loop + "\"");
  if (at == std::string::npos) return v;
  at = json.find("\"values\"", at);
  if (at == std::string::npos) return v;
  const char* p = json.c_str() + json.find('[', at) + 1;
  while (*p != ']' && *p != '\0') {
    char* end = nullptr;
    v.push_back(std::strtod(p, &end));
    if (end == p) break;
    p = end;
    while (*p == ',' || *p == ' ') ++p;
  }
  return v;
}

struct Run {
  int code = -1;
  std::string out, err;
};

void ups_job_end_to_end(const std::string& vendor) {
  TempDir dir;
  Fleet fleet;
  fleet.config_path = dir.write("fleet.conf", kUpsConf);
  auto me = fleet.participant(vendor);
  GainStateWatch states(*me);
  auto controller = fleet.controller(vendor);
  ASSERT_TRUE(wait_for_output(*controller, "READY", 30s)) << controller->err();
  std::vector<std::string> rec{RECORDER_BIN, "--output", dir.path() + "/rec"};
  for (auto& a : fleet.transport_args(vendor)) rec.push_back(a);
  ChildProcess recorder(rec);
  ASSERT_TRUE(wait_for_output(recorder, "recording into", 30s)) << recorder.err();
  std::vector<std::string> tun{TUNER_BIN, "--config", fleet.config_path, "--report-dir", dir.path() + "/reports",
                               "--wait-gains-s", "25"};
  for (auto& a : fleet.transport_args(vendor)) tun.push_back(a);
  ChildProcess tuner(tun);
  ASSERT_TRUE(wait_for_output(tuner, "READY tuner loops=2 gain_states=2", 40s)) << tuner.out() << tuner.err();
  auto plantsim = fleet.plantsim(vendor, {"--steps", "1000000000"});
  ASSERT_TRUE(wait_for_output(*plantsim, "READY", 30s)) << plantsim->err();
  const std::uint64_t v_volt = states.get("ups-t/voltage")->active.version;
  const std::uint64_t v_cur = states.get("ups-t/current")->active.version;

  auto cli = [&](std::vector<std::string> args, std::chrono::milliseconds timeout) {
    std::vector<std::string> argv{SINTONIA_CLI_BIN};
    for (auto& a : args) argv.push_back(a);
    for (auto& a : fleet.transport_args(vendor)) argv.push_back(a);
    ChildProcess p(argv);
    Run r;
    r.code = p.wait(timeout).value_or(-1);
    r.out = p.out();
    r.err = p.err();
    return r;
  };
  const Run tune = cli({"tune", "--asset", "ups-t", "--loop", "current,voltage", "--recipe", "ups", "--reference",
                        "ups_resonant", "--param", "p0=0.6", "--filter", "td_1_minus_td", "--output-limit", "400",
                        "--policy", "guarded", "--experiment-timeout-s", "600", "--job-timeout-s", "1700",
                        "--job-id", "job-ups", "--json"},
                       1800s);
  std::ifstream summary(dir.path() + "/reports/job-ups/summary.txt");
  std::stringstream ss;
  ss << summary.rdbuf();
  std::printf("%s\n", ss.str().c_str());
  // The job ran its trials over DDS and refused: the fleet's two-pole resonant loop cannot follow
  // the physical-T_diL K_iL (services/tuner/job/test/ups_recipe_test.cc shows the same in
  // process). Exit 1 with the reason; both loops end on their pre-job values.
  EXPECT_EQ(tune.code, 1) << tune.out << tune.err << "\ntuner:\n" << tuner.err();
  std::printf("sintonia tune --json:\n%s\n", tune.out.c_str());
  EXPECT_NE(tune.out.find("\"final_phase\": \"PHASE_FAILED\""), std::string::npos) << tune.out;
  EXPECT_NE(tune.out.find("candidate: bad_zero: controller of loop 'ups-t.voltage' has a zero at "), std::string::npos)
      << tune.out;
  const std::string json = [&] {
    std::ifstream f(dir.path() + "/reports/job-ups/report.json");
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }();
  // Steps 0 (baseline on the sine), 1-2 (multisine with the load step over it, K_iL) and 3-4 ran.
  EXPECT_NE(json.find("\"outcome\": \"validated\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"outcome\": \"committed\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"outcome\": \"refused: candidate bad_zero\""), std::string::npos) << json;
  const double max_zero = figure(tune.out, "voltage.max_zero_modulus");
  std::printf("refused resonant candidate: max |zero| = %.6g, min Re zero = %.6g\n", max_zero,
              figure(tune.out, "voltage.min_zero_real_part"));
  EXPECT_TRUE(max_zero >= 1.0 || figure(tune.out, "voltage.min_zero_real_part") <= 0.0) << tune.out;

  const Run gains = cli({"gains", "--asset", "ups-t", "--json"}, 30s);
  ASSERT_EQ(gains.code, 0) << gains.err;
  std::printf("sintonia gains --json: %s\n", gains.out.c_str());
  ASSERT_TRUE(st::wait_until([&] { return states.get("ups-t/current")->active.version > v_cur + 1; }, 10s));
  const wire::GainState volt = *states.get("ups-t/voltage");
  const wire::GainState cur = *states.get("ups-t/current");
  EXPECT_EQ(cur.active.version, v_cur + 2);  // committed, then rolled back as a new version
  EXPECT_EQ(cur.active.values, (std::vector<double>{3.955}));
  EXPECT_EQ(volt.active.version, v_volt);
  EXPECT_EQ(volt.active.values, (std::vector<double>{0.5, -0.95, 0.45125}));
  EXPECT_EQ(json_values(gains.out, "voltage"), volt.active.values) << gains.out;
  EXPECT_EQ(json_values(gains.out, "current"), cur.active.values) << gains.out;

  plantsim->stop();
  EXPECT_EQ(tuner.stop(), 0) << tuner.err();
  EXPECT_EQ(recorder.stop(), 0);
  EXPECT_EQ(controller->stop(), 0);
}

TEST(UpsJob, FastRunsTheTrialsAndRefusesTheResonantCandidateRollingKilBack) { ups_job_end_to_end("fast"); }

TEST(UpsJob, CycloneRunsTheTrialsAndRefusesTheResonantCandidateRollingKilBack) { ups_job_end_to_end("cyclone"); }

}  // namespace
}  // namespace sintonia::testing::loops
