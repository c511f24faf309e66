// The UPS recipe end to end over DDS: sintonia-plantsim (the half-bridge with its LC filter, no
// load, in lockstep at 21.6 kHz), -controller (the two-pole resonant voltage loop with the inner
// K_iL gain, deploy/fleet/fleet.conf's gains), -recorder and -tuner as processes on a leased domain
// and a unique partition; the job is sent with `sintonia tune --recipe ups` with p0 = 0.90 (inside
// the thesis's range for second-trial designs, 0.88 to 0.96). It runs the baseline trial, the
// loaded open-loop multisine and K_iL (printed T_diL, committed), the second trial and the
// resonant VRFT (committed through its guarded trial), and the load-step validation. Asserted:
// the three UPS properties of issue 6 from the job's report and `sintonia gains --json`: every
// zero of the committed controller inside the unit circle with a positive real part, the bridge
// voltage never at the +-260 V bus during the load steps, and the RMS voltage inside the IEC
// 62040-3 and IEEE 944 envelopes after each step. (p0 = 0.60, the thesis's pick for K_iL, closes
// an unstable loop with two poles and is refused by the verification: ups_recipe_test.cc.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "harness.h"
#include "tuner_system.h"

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

// The "values" list of loop `loop` in `sintonia gains --json` output.
std::vector<double> json_values(const std::string& out, const std::string& loop) {
  const Json doc = document(out);
  if (doc.is_discarded()) return {};
  for (const Json& l : doc.value("loops", Json::array())) {
    if (l.value("loop_id", "") == loop) return l.value("values", std::vector<double>{});
  }
  return {};
}

// vendors: controller+plantsim, recorder+tuner, cli/test participant.
void ups_job_end_to_end(const std::string& loop_vendor, const std::string& tuner_vendor,
                        const std::string& cli_vendor) {
  SystemOptions o;
  o.conf = kUpsConf;
  o.loops = {"ups-t/voltage", "ups-t/current"};
  o.plantsim_args = {"--steps", "1000000000"};
  System sys(loop_vendor, tuner_vendor, cli_vendor, o);
  const std::uint64_t v_volt = sys.states->get("ups-t/voltage")->active.version;
  const std::uint64_t v_cur = sys.states->get("ups-t/current")->active.version;

  const auto tune = sys.sintonia({"tune", "--asset", "ups-t", "--loop", "current,voltage", "--recipe", "ups",
                                  "--reference", "ups", "--param", "p0=0.9", "--filter", "td_one_minus_td",
                                  "--output-limit", "400", "--policy", "guarded", "--experiment-timeout-s", "600",
                                  "--job-timeout-s", "1700", "--job-id", "job-ups", "--json"},
                                 1800s);
  std::printf("%s\n", slurp(sys.dir.path() + "/reports/job-ups/summary.txt").c_str());
  std::printf("sintonia tune --json:\n%s\n", tune.out.c_str());
  EXPECT_EQ(tune.code, 0) << tune.out << tune.err << "\ntuner:\n" << sys.tuner->err();
  EXPECT_EQ(at(document(tune.out), "final_phase"), "PHASE_DONE") << tune.out;
  const std::string json = slurp(sys.dir.path() + "/reports/job-ups/report.json");
  const Json report = document(json);
  // The steps in order: baseline, K_iL, resonant, load-step validation.
  const Json s_kil = step_json(report, "1-2 "), s_res = step_json(report, "3-4 "), s_val = step_json(report, "5 ");
  ASSERT_FALSE(s_kil.is_null()) << json;
  ASSERT_FALSE(s_res.is_null()) << json;
  ASSERT_FALSE(s_val.is_null()) << json;
  EXPECT_EQ(at(s_kil, "outcome"), "committed") << json;
  EXPECT_EQ(at(s_res, "outcome"), "committed (guarded trial passed)") << json;
  EXPECT_EQ(at(s_val, "outcome"), "validated") << json;

  // 1. Every zero of the committed controller inside the unit circle with a positive real part.
  const double max_zero = json_figure(s_res, "max_zero_modulus");
  const double min_re = json_figure(s_res, "min_zero_real_part");
  std::printf("resonant zeros: max |z| = %.6g, min Re z = %.6g; zero_0 = %.6g %+.6gj\n", max_zero, min_re,
              json_figure(s_res, "zero_0_re"), json_figure(s_res, "zero_0_im"));
  EXPECT_LT(max_zero, 1.0);
  EXPECT_GT(min_re, 0.0);
  // 2. The DC bus never saturates during the load-step validation: max |u_bridge| < Vcc/2.
  const double max_u = json_figure(s_val, "bus.max_abs_u");
  std::printf("load-step validation: max |u_bridge| = %.6g V (bus %.6g V), samples at the limit %.0f of %.0f\n", max_u,
              json_figure(s_val, "bus.limit"), json_figure(s_val, "bus.samples_at_limit"),
              json_figure(s_val, "bus.samples"));
  EXPECT_LT(max_u, 260.0);
  EXPECT_EQ(json_figure(s_val, "bus.samples_at_limit"), 0.0);
  EXPECT_GT(json_figure(s_val, "bus.samples"), 100000.0);  // the whole 4.9 s trial
  // 3. The RMS voltage on the load steps inside both envelopes.
  for (const std::string step : {"load_on.", "load_off."}) {
    const double first = json_figure(s_val, step + "rms_worst_deviation_first_100ms_pct");
    const double after = json_figure(s_val, step + "rms_worst_deviation_after_100ms_pct");
    const double lo = json_figure(s_val, step + "rms_min_pct_after_2s");
    const double hi = json_figure(s_val, step + "rms_max_pct_after_2s");
    std::printf("%s RMS deviation %.4g %% in the first 100 ms (IEC 62040-3: 30 %%), %.4g %% after (10 %%); "
                "%.4f..%.4f %% of 127 V after 2 s (IEEE 944: 87..106 %%)\n",
                step.c_str(), first, after, lo, hi);
    EXPECT_LT(first, 30.0) << step;
    EXPECT_LT(after, 10.0) << step;
    EXPECT_GE(lo, 87.0) << step;
    EXPECT_LE(hi, 106.0) << step;
  }
  std::printf("J_MR on the nominal sine: before %.6g V^2, after %.6g V^2 (guarded trial), %.6g V^2 (load-step trial)\n",
              json_figure(s_res, "jmr_before"), json_figure(s_res, "jmr_after"),
              json_figure(s_val, "jmr_after"));

  const auto gains = sys.sintonia({"gains", "--asset", "ups-t", "--json"}, 30s);
  ASSERT_EQ(gains.code, 0) << gains.err;
  std::printf("sintonia gains --json: %s\n", gains.out.c_str());
  ASSERT_TRUE(st::wait_until([&] { return sys.states->get("ups-t/voltage")->active.version > v_volt; }, 10s));
  const wire::GainState volt = *sys.states->get("ups-t/voltage");
  const wire::GainState cur = *sys.states->get("ups-t/current");
  EXPECT_EQ(cur.active.version, v_cur + 1);  // committed, kept
  EXPECT_EQ(volt.active.version, v_volt + 1);
  ASSERT_EQ(cur.active.values.size(), 1u);
  ASSERT_EQ(volt.active.values.size(), 3u);
  std::printf("committed: K_iL = %.6g; C = (%.6g z^2 %+.6g z %+.6g)/(z^2 - 2 cos(W) z + 1)\n", cur.active.values[0],
              volt.active.values[0], volt.active.values[1], volt.active.values[2]);
  // K_iL(0.90) by the printed T_diL from the steady-state rows (2.448 from rest in the core test).
  EXPECT_GT(cur.active.values[0], 2.3);
  EXPECT_LT(cur.active.values[0], 2.6);
  EXPECT_EQ(json_values(gains.out, "voltage"), volt.active.values) << gains.out;
  EXPECT_EQ(json_values(gains.out, "current"), cur.active.values) << gains.out;
  // The zeros of the controller `sintonia gains` reports, from its own coefficients.
  const std::vector<double> c = json_values(gains.out, "voltage");
  ASSERT_EQ(c.size(), 3u);
  // c0 z^2 + c1 z + c2: a complex pair has |z|^2 = c2/c0 and Re z = -c1/(2 c0).
  const double disc = c[1] * c[1] - 4.0 * c[0] * c[2];
  const double re = -c[1] / (2.0 * c[0]);
  const double half = disc < 0.0 ? 0.0 : std::sqrt(disc) / (2.0 * std::abs(c[0]));
  const double modulus = disc < 0.0 ? std::sqrt(c[2] / c[0]) : std::abs(re) + half;
  const double min_real = re - half;
  std::printf("zeros of the live controller: max |z| = %.6g, min Re z = %.6g\n", modulus, min_real);
  EXPECT_LT(modulus, 1.0);
  EXPECT_GT(min_real, 0.0);

  sys.stop_all();
}

TEST(UpsJob, FastCommitsKilAndTheResonantInsideBothEnvelopes) { ups_job_end_to_end("fast", "fast", "fast"); }

TEST(UpsJob, CycloneCommitsKilAndTheResonantInsideBothEnvelopes) {
  ups_job_end_to_end("cyclone", "cyclone", "cyclone");
}

TEST(UpsJobInterop, MixedVendorsCommitKilAndTheResonantInsideBothEnvelopes) {
  ups_job_end_to_end("cyclone", "fast", "cyclone");
}

}  // namespace
}  // namespace sintonia::testing::loops
