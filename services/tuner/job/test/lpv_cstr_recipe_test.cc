// The LPV recipe on the CSTR of the LPV thesis (§4.2), scheduled on its output, against an LTI PID
// job (the same recipe with a degree-0 basis: the LTI PID of the same velocity form) on the same
// simulated loop: both identify from the same open-loop trial (plantsim::cstr_identification_input)
// and are measured on the same guarded trial (plantsim::cstr_test_reference). The datasets are
// absolute, as the recorder gives them: the loop rests at the equilibrium y = 0.1, u = 6.4, and the
// engine works in deviations from the trial's first output (the schedule is the absolute y).
#include <iomanip>
#include <iostream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "harness.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/cstr_experiments.h"
#include "sintonia/vrft/closed_loop.h"

namespace sintonia::tuner {
namespace {

const double kY0 = plantsim::cstr_test_reference().front();
const double kU0 = plantsim::Cstr::equilibrium_input(kY0);

plantsim::Cstr cstr_at_rest() {
  const Eigen::Vector2d x0 = plantsim::Cstr::equilibrium(kU0);
  plantsim::Cstr::Params p;
  p.x1_0 = x0(0);
  p.x2_0 = x0(1);
  return plantsim::Cstr(p);
}

// initial_scale: the initial gains are this times the thesis's LTI PID.
LoopConfig cstr_loop(int degree, double initial_scale) {
  LoopConfig l;
  l.descriptor.asset_id = "cstr1";
  l.descriptor.loop_id = "y";
  l.descriptor.controller_class = wire::ControllerClass::CTRL_LPV_PID;
  l.descriptor.ts_s = 0.1;
  l.descriptor.schedule_signal = "y";
  l.spec.loop_id = "y";
  l.spec.controller_class = controller::ControllerClass::CTRL_LPV_PID;
  l.spec.ts_s = 0.1;
  l.spec.lpv_degree = degree;
  const auto m = static_cast<std::size_t>(degree + 1);
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < m; ++j) l.spec.gain_names.push_back("t" + std::to_string(i) + std::to_string(j));
  l.spec.bounds.assign(3 * m, {-500.0, 500.0});
  l.spec.u_min = -kU0;  // the flow stays >= 0
  l.spec.u_max = 100.0;
  // Initial gains: an LTI PID, a multiple of the thesis's b = {0.2721, -1.8803, 0.4939},
  // independent of y. (The designs do not depend on them, only the verification's "better than the
  // current gains" gate does; see the tests below.)
  std::vector<double> g(3 * m, 0.0);
  g[0] = initial_scale * 0.2721;
  g[m] = initial_scale * -1.8803;
  g[2 * m] = initial_scale * 0.4939;
  const controller::GainBook book(l.spec, g);
  l.active = testing::wire_set("cstr1", *book.active(), wire::ControllerClass::CTRL_LPV_PID);
  return l;
}

struct JobFigures {
  wire::JobPhase phase{};
  std::string reason;
  double jmr_after = 0.0;
  std::vector<double> gains;
  StepReport step;
};

double figure(const StepReport& s, const std::string& name) {
  for (const auto& f : s.figures)
    if (f.name == name) return f.value;
  ADD_FAILURE() << "no figure " << name;
  return std::numeric_limits<double>::quiet_NaN();
}

JobFigures run_job(int degree, double initial_scale = 0.5) {
  std::unique_ptr<testing::Harness> h;
  h = std::make_unique<testing::Harness>(
      std::vector<LoopConfig>{cstr_loop(degree, initial_scale)},
      [&h](const std::string& loop, const std::string& id, const std::string&, const wire::ExperimentDesign& d) {
        plantsim::Cstr plant = cstr_at_rest();
        Dataset ds;
        ds.experiment_id = id;
        ds.loop_id = loop;
        if (d.excitation == wire::ExcitationKind::EXC_STEPS) {  // §4.2 data, open loop
          const auto u = plantsim::cstr_identification_input();
          const auto y = vrft::simulate_open_loop(plant, {u})[0];
          ds.control = u;
          ds.measurement = y;
          ds.schedule = y;
          ds.reference.assign(u.size(), 0.0);
        } else {  // guarded trial: the §4.2 test reference in closed loop
          auto c = controller::make_controller(h->book(loop).spec(), h->book(loop).active()->values);
          // The controller's u is a deviation from the equilibrium input its integrator holds.
          vrft::SimulationOptions opt;
          opt.input_offset = kU0;
          const std::vector<vrft::Loop> loops{{c.get(), 0, std::size_t{0}, {}, false}};
          const auto sim = vrft::simulate_closed_loop(plant, loops, plantsim::cstr_test_reference(), opt);
          ds.reference = sim.loops[0].r;
          ds.measurement = sim.loops[0].y;
          for (double u : sim.loops[0].u) ds.control.push_back(u + kU0);
          ds.schedule = sim.loops[0].y;
        }
        ds.expected_samples = ds.received_samples = ds.measurement.size();
        return ds;
      });
  wire::TuningRequest r;
  r.req.requester = "op";
  r.job_id = "cstr-job";
  r.asset_id = "cstr1";
  r.loop_ids = {"y"};
  r.recipe = "lpv";
  r.method = wire::TuningMethod::METHOD_LPV;
  r.controller_class = wire::ControllerClass::CTRL_LPV_PID;
  r.reference_model.model = {{0.0172, 0.0172 * 0.88}, {1.0, -1.64, 0.6724}};  // 0.0172(z+0.88)/(z-0.82)^2
  r.filter = wire::FilterKind::FILTER_TD_ONE_MINUS_TD;
  r.experiment.excitation = wire::ExcitationKind::EXC_STEPS;
  r.experiment.amplitude = 0.025;
  r.experiment.period_s = 6.0;
  r.experiment.duration_s = 360.0;
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.experiment_timeout_s = 600.0;
  r.job_timeout_s = 3600.0;
  const auto o = h->request(r);
  EXPECT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  JobFigures f;
  const auto& res = h->engine().results().at("cstr-job");
  f.phase = res.final_phase;
  f.reason = res.reason;
  const auto rep = h->all<WriteReport>().at(0).report;
  f.jmr_after = rep.steps.at(0).jmr_after;
  f.gains = rep.steps.at(0).new_gains.values;
  f.step = rep.steps.at(0);
  return f;
}

// From a detuned LTI PID (half the thesis's) both jobs commit.
TEST(LpvRecipe, CstrLpvJobBeatsAnLtiPidJobOnTheSameLoopByFiveTimes) {
  const JobFigures lpv = run_job(2);
  const JobFigures lti = run_job(0);
  std::cout << std::setprecision(7) << "CSTR jobs: LPV " << phase_name(lpv.phase) << " J_MR after " << lpv.jmr_after
            << "; LTI PID " << phase_name(lti.phase) << " J_MR after " << lti.jmr_after << " (ratio "
            << lti.jmr_after / lpv.jmr_after << ")\n";
  ASSERT_EQ(lpv.phase, wire::JobPhase::PHASE_DONE) << lpv.reason;
  ASSERT_EQ(lti.phase, wire::JobPhase::PHASE_DONE) << lti.reason;
  EXPECT_LE(5.0 * lpv.jmr_after, lti.jmr_after);
  // The core's LpvCstr.LpvPidScheduledOnOutputBeatsLtiPidByFiveTimes regresses on deviations of
  // both u and y (4.805e-6, 1.190e-4); the engine has y(0) but not the input before the trial, and
  // u's offset 6.4 passes L = Td(1 - Td) (zero at DC) only as a transient.
  EXPECT_NEAR(lpv.jmr_after, 4.578e-6, 0.001e-6);
  EXPECT_NEAR(lti.jmr_after, 1.211e-4, 0.001e-4);
}

// The loop already runs the thesis's LTI PID. One ARX model of the whole trial with the controller
// frozen at the mean schedule refused the LPV design here ("predicted J_MR 0.00171638 is worse than
// the current gains' 0.00151101") although it measures 25x better. Verified at three operating
// points across y in [0.1, 0.4], each on its local model, it passes at every one and commits.
TEST(LpvRecipe, CstrLpvJobFromTheThesisLtiPidPassesAtEveryOperatingPoint) {
  const JobFigures lpv = run_job(2, 1.0);
  ASSERT_EQ(lpv.phase, wire::JobPhase::PHASE_DONE) << lpv.reason;
  EXPECT_NEAR(lpv.jmr_after, 4.578e-6, 0.001e-6);  // the design does not depend on the initial gains
  // Per operating point (bin centre of y, local ARX order, max |pole| of the candidate loop,
  // predicted J_MR of the LPV candidate and of the LTI PID in service, on a unit step): the LPV
  // design is stable and better at every point.
  struct Point {
    double schedule, order, max_pole, jmr_lpv, jmr_lti;
  };
  const Point want[3] = {{0.1499831, 3, 0.9907232, 1.342060e-4, 3.362734e-3},
                         {0.2499492, 3, 0.9967235, 1.781172e-5, 5.753429e-5},
                         {0.3499154, 3, 0.9940595, 9.430567e-5, 7.678428e-4}};
  for (int i = 0; i < 3; ++i) {
    const std::string n = "point_" + std::to_string(i) + "_";
    const Point got{figure(lpv.step, n + "schedule"), figure(lpv.step, n + "arx_order"),
                    figure(lpv.step, n + "max_pole_modulus"), figure(lpv.step, n + "jmr_predicted"),
                    figure(lpv.step, n + "jmr_predicted_current")};
    std::cout << std::setprecision(7) << "schedule " << got.schedule << ": ARX order " << got.order << ", max |pole| "
              << got.max_pole << ", predicted J_MR LPV " << got.jmr_lpv << " vs LTI PID " << got.jmr_lti << "\n";
    EXPECT_NEAR(got.schedule, want[i].schedule, 1e-7);
    EXPECT_EQ(got.order, want[i].order);
    EXPECT_NEAR(got.max_pole, want[i].max_pole, 1e-7);
    EXPECT_NEAR(got.jmr_lpv, want[i].jmr_lpv, 1e-6 * want[i].jmr_lpv);
    EXPECT_NEAR(got.jmr_lti, want[i].jmr_lti, 1e-6 * want[i].jmr_lti);
  }
  EXPECT_NEAR(lpv.step.jmr_predicted, (1.342060e-4 + 1.781172e-5 + 9.430567e-5) / 3.0, 1e-10);
  EXPECT_NEAR(lpv.step.jmr_predicted_current, (3.362734e-3 + 5.753429e-5 + 7.678428e-4) / 3.0, 1e-9);
}

}  // namespace
}  // namespace sintonia::tuner
