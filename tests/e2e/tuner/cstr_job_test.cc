// Issue 6: "CSTR: the LPV job beats an LTI PID job on the same loop by at least 5x in J", end to
// end over DDS: sintonia-plantsim (two CSTRs of the LPV thesis, §4.2, in lockstep at Ts = 0.1 s),
// -controller, -recorder and -tuner as processes; both jobs sent with `sintonia tune --recipe lpv`.
//
// "The same loop": a loop's LPV degree fixes its gain vector, so one loop cannot host both
// controllers. The fleet has two identical CSTR assets instead, each with one lpv_pid loop on its
// concentration, scheduled on it: cstr-lpv with f = {1, y, y^2} and cstr-lti with f = {1}, which is
// exactly the LTI PID of the same velocity form. Both start from the same controller, the thesis's
// LTI PID b = {0.2721, -1.8803, 0.4939} (the case where one global ARX model with the controller
// frozen at the mean schedule refused the LPV design), resting at y = 0.1 (u = 6.4), and both
// jobs get the same request: the same open-loop identification trial (the thesis's steps every
// 6 s, the zigzag of 0.025 steps between y = 0.1 and 0.4 of plantsim::cstr_identification_input,
// as input levels, run on until back at rest), the same Td = 0.0172(z+0.88)/(z-0.82)^2 and
// L = Td(1-Td), verification at three operating points, commit, and the same guarded trial, the
// thesis's test reference 0.1 -> 0.4 -> 0.1 in 0.06 steps of 10 s (plantsim::cstr_test_reference).
// J is each job's J_MR measured on that guarded trial.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

#include "sintonia/plantsim/cstr_experiments.h"
#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

// One CSTR asset: the plant at its equilibrium y = 0.1 (x1 = 1 - 2y), the loop held at r = 0.1.
std::string cstr_asset(const std::string& asset, int degree) {
  const int m = degree + 1;
  std::ostringstream names, initial, lo, hi;
  const double b[3] = {0.2721, -1.8803, 0.4939};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < m; ++j) {
      names << " t" << i << j;
      initial << " " << (j == 0 ? b[i] : 0.0);
      lo << " -500";
      hi << " 500";
    }
  std::ostringstream c;
  c << "[plant " << asset << "]\nkind = cstr\nts_s = 0.1\nx1_0 = 0.8\nx2_0 = 0.1\n\n"
    << "[asset " << asset << "]\nlevels = y\nreference = constant\nreference_offset = 0.1\nbatch = 50\n\n"
    << "[loop " << asset << " y]\nstructure = lpv_pid\nlpv_degree = " << degree << "\nschedule = 0\nmeasure = 0\n"
    << "ts_s = 0.1\ngains =" << names.str() << "\ninitial =" << initial.str() << "\nmin =" << lo.str()
    << "\nmax =" << hi.str() << "\nu_min = 0\nu_max = 100\n"
    << "experiment_max_amplitude = 10\nexperiment_max_duration_s = 500\n\n";
  return c.str();
}

std::string list(const std::vector<double>& v) {
  std::ostringstream o;
  o.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
  return o.str();
}

// One value per held level of a piecewise-constant signal.
std::vector<double> levels_of(const std::vector<double>& x, std::size_t hold) {
  std::vector<double> l;
  for (std::size_t k = 0; k < x.size(); k += hold) l.push_back(x[k]);
  return l;
}

// The identification trial's input levels: the thesis's zigzag (plantsim::cstr_identification_input)
// run on from its 60 levels of 6 s (3600 samples, which end at y = 0.175) until it is back at
// y = 0.1 (69 levels, 414 s): the plant rests at y = 0.1 when the trial ends (its open-loop time
// constants are below 0.2 s there), where the controller resumes, so the guarded trial starts at
// rest however long the tuner takes in between. (A direct jump back from 0.175, three steps at once,
// made the LPV design much worse: the 5x holds for small steps only, lpv_cases_test.cc.)
std::vector<double> identification_levels() {
  const std::vector<double> l = levels_of(plantsim::cstr_identification_input(0.025, 60, 69 * 60), 60);
  EXPECT_EQ(l.back(), l.front());
  return l;
}

std::vector<std::string> cstr_job(const std::string& asset, const std::string& job_id) {
  return {"tune", "--asset", asset, "--loop", "y", "--recipe", "lpv", "--method", "lpv", "--class", "lpv_pid",
          "--reference", "explicit", "--num", "0.0172,0.015136", "--den", "1,-1.64,0.6724", "--filter",
          "td_one_minus_td", "--excitation", "steps", "--amplitude", "1", "--period-s", "6", "--levels",
          list(identification_levels()), "--output-limit", "0.6",
          "--trial-excitation", "ref_steps", "--trial-amplitude", "1", "--trial-period-s", "10", "--trial-levels",
          list(levels_of(plantsim::cstr_test_reference(), 100)), "--policy", "guarded",
          "--experiment-timeout-s", "900", "--job-timeout-s", "1800", "--job-id", job_id, "--json"};
}

// The number named `key` in a command's JSON output (NaN when absent).
double number_after(const std::string& json, const std::string& key) { return number_at(document(json), key); }

// The values of the result's new_gains, {"t00": v, "t01": v, ...}, in order.
std::vector<double> new_gains(const std::string& json) {
  const Json values = at(at(document(json), "new_gains"), "values");
  std::vector<double> v;
  for (const auto& [name, value] : values.items()) v.push_back(value.get<double>());
  return v;
}

// The reference column of a report's trial CSV (k,t_s,reference,output,model_output,control).
std::vector<double> reference_column(const std::string& csv) {
  std::vector<double> r;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string k, t, ref;
    std::getline(f, k, ',');
    std::getline(f, t, ',');
    std::getline(f, ref, ',');
    r.push_back(std::strtod(ref.c_str(), nullptr));
  }
  return r;
}

// The latest plant step and measurement of each asset's loop, from its SampleBatches.
class RestWatch {
 public:
  explicit RestWatch(st::Transport& t)
      : sub_(t, st::topics::loop_samples(), [this](const wire::SampleBatch& b) {
          if (b.measurement.empty()) return;
          std::lock_guard lock(mutex_);
          const auto last = b.first_step + static_cast<std::int64_t>(b.measurement.size()) - 1;
          last_[b.asset_id] = {last, b.measurement.back()};
        }) {}
  // The loop has run `steps` steps and rests within tol of y.
  bool at_rest(const std::string& asset, std::int64_t steps, double y, double tol) {
    std::lock_guard lock(mutex_);
    const auto it = last_.find(asset);
    return it != last_.end() && it->second.first >= steps && std::abs(it->second.second - y) <= tol;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::pair<std::int64_t, double>> last_;
  st::Subscription<wire::SampleBatch> sub_;
};

// vendors: controller+plantsim, recorder+tuner, cli/test participant.
void cstr_jobs_end_to_end(const std::string& loop_vendor, const std::string& tuner_vendor,
                          const std::string& cli_vendor) {
  SystemOptions o;
  o.conf = cstr_asset("cstr-lpv", 2) + cstr_asset("cstr-lti", 0);
  o.loops = {"cstr-lpv/y", "cstr-lti/y"};
  o.plantsim_args = {"--steps", "100000000"};
  System sys(loop_vendor, tuner_vendor, cli_vendor, o);
  // The controllers start with u = 0 in their history: wait until both loops rest at y = 0.1
  // (about 1000 steps), so that each trial starts at rest at the operating point.
  RestWatch rest(*sys.me);
  ASSERT_TRUE(st::wait_until([&] {
    return rest.at_rest("cstr-lpv", 3000, 0.1, 1e-7) && rest.at_rest("cstr-lti", 3000, 0.1, 1e-7);
  }, 120s));
  const std::uint64_t v_lpv = sys.states->get("cstr-lpv/y")->active.version;
  const std::uint64_t v_lti = sys.states->get("cstr-lti/y")->active.version;

  // The two jobs run in parallel (one job per loop, many loops at a time).
  auto lpv_cli = sys.start_cli(cstr_job("cstr-lpv", "job-cstr-lpv"));
  auto lti_cli = sys.start_cli(cstr_job("cstr-lti", "job-cstr-lti"));
  const int lpv_code = lpv_cli->wait(1800s).value_or(-1);
  const int lti_code = lti_cli->wait(1800s).value_or(-1);
  const std::string lpv = lpv_cli->out(), lti = lti_cli->out();
  std::printf("LPV job: %s\nLTI PID job: %s\n", lpv.c_str(), lti.c_str());
  ASSERT_EQ(lpv_code, 0) << lpv << lpv_cli->err() << "\ntuner:\n" << sys.tuner->err();
  ASSERT_EQ(lti_code, 0) << lti << lti_cli->err() << "\ntuner:\n" << sys.tuner->err();
  for (const std::string* r : {&lpv, &lti}) {
    EXPECT_EQ(at(document(*r), "final_phase"), "PHASE_DONE") << *r;
    EXPECT_EQ(at(document(*r), "y.committed"), 1) << *r;
  }
  const std::string reports = sys.dir.path() + "/reports/";
  for (const char* job : {"job-cstr-lpv", "job-cstr-lti"}) {
    const std::string json = slurp(reports + job + "/report.json");
    EXPECT_EQ(at(document(json), "verified"), true) << json;
    EXPECT_EQ(at(document(json), "outcome"), "committed (guarded trial passed)") << json;
  }
  // The same validation trial: the guarded trials (each report's trial 2) ran the same reference,
  // the thesis's test reference.
  const auto r_lpv = reference_column(slurp(reports + "job-cstr-lpv/trial_2.csv"));
  const auto r_lti = reference_column(slurp(reports + "job-cstr-lti/trial_2.csv"));
  EXPECT_EQ(r_lpv, r_lti);
  EXPECT_EQ(r_lpv, plantsim::cstr_test_reference());

  const double j_lpv = number_after(lpv, "jmr_after"), j_lti = number_after(lti, "jmr_after");
  const std::vector<double> g_lpv = new_gains(lpv), g_lti = new_gains(lti);
  std::printf("CSTR over %s/%s/%s: J_LPV %.9g, J_LTI %.9g, ratio %.4g\n  LPV Theta (t_ij, i = delay, j = power of y):",
              loop_vendor.c_str(), tuner_vendor.c_str(), cli_vendor.c_str(), j_lpv, j_lti, j_lti / j_lpv);
  for (double g : g_lpv) std::printf(" %.6g", g);
  std::printf("\n  LTI PID b:");
  for (double g : g_lti) std::printf(" %.6g", g);
  std::printf("\n");
  ASSERT_EQ(g_lpv.size(), 9u);
  ASSERT_EQ(g_lti.size(), 3u);
  EXPECT_GE(j_lti / j_lpv, 5.0);
  // Lockstep makes the loops deterministic: the same figures on every vendor pair (to 1e-8 relative:
  // each trial starts at rest to within the settling of the loop when it starts).
  EXPECT_NEAR(j_lpv, 6.708573e-6, 1e-6 * 6.708573e-6);
  EXPECT_NEAR(j_lti, 1.2599133e-4, 1e-6 * 1.2599133e-4);
  // The committed sets are live.
  EXPECT_EQ(sys.states->get("cstr-lpv/y")->active.version, v_lpv + 1);
  EXPECT_EQ(sys.states->get("cstr-lti/y")->active.version, v_lti + 1);
  EXPECT_EQ(sys.states->get("cstr-lpv/y")->active.values, g_lpv);
  EXPECT_EQ(sys.states->get("cstr-lti/y")->active.values, g_lti);
  sys.stop_all();
}

TEST(CstrJob, FastLpvJobBeatsTheLtiPidJobByFiveTimes) { cstr_jobs_end_to_end("fast", "fast", "fast"); }

TEST(CstrJob, CycloneLpvJobBeatsTheLtiPidJobByFiveTimes) { cstr_jobs_end_to_end("cyclone", "cyclone", "cyclone"); }

TEST(CstrJob, InteropFastLoopsCycloneTunerLpvJobBeatsTheLtiPidJobByFiveTimes) {
  cstr_jobs_end_to_end("fast", "cyclone", "fast");
}

}  // namespace
}  // namespace sintonia::testing::loops
