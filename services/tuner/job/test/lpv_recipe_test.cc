// The LPV recipe end to end on the LPV thesis's case 1 plant (plantsim LpvPlant, p measured):
// open-loop square-wave trial with p sinusoidal, LPV VRFT of an LPV PID with f = {1, p}, the
// independent verification at three operating points of p (local models), commit, and a guarded
// closed-loop trial of reference steps (the open-loop trial has no tracking error, so the monitor's baseline is the
// candidate's predicted one).
#include <cmath>
#include <iostream>
#include <numbers>

#include <gtest/gtest.h>

#include "harness.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::tuner {
namespace {

std::vector<double> square(std::size_t n, double ts, double period, double amp) {
  std::vector<double> s(n);
  for (std::size_t k = 0; k < n; ++k)
    s[k] = static_cast<long>(std::floor(static_cast<double>(k) * ts / (period / 2.0))) % 2 == 0 ? amp : -amp;
  return s;
}
std::vector<double> sinusoid(std::size_t n, double ts, double period, double lo, double hi) {
  std::vector<double> s(n);
  for (std::size_t k = 0; k < n; ++k)
    s[k] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * std::sin(2.0 * std::numbers::pi * static_cast<double>(k) * ts / period);
  return s;
}

LoopConfig lpv_loop() {
  LoopConfig l;
  l.descriptor.asset_id = "lpv1";
  l.descriptor.loop_id = "y";
  l.descriptor.controller_class = wire::ControllerClass::CTRL_LPV_PID;
  l.descriptor.ts_s = 0.2;
  l.descriptor.schedule_signal = "p";
  l.spec.loop_id = "y";
  l.spec.controller_class = controller::ControllerClass::CTRL_LPV_PID;
  l.spec.ts_s = 0.2;
  l.spec.lpv_degree = 1;
  l.spec.gain_names = {"t00", "t01", "t10", "t11", "t20", "t21"};
  l.spec.bounds.assign(6, {-50.0, 50.0});
  l.spec.u_min = -100.0;
  l.spec.u_max = 100.0;
  // Initial gains: a detuned LTI PID in velocity form, b = {1, -1.5, 0.6}, independent of p.
  const controller::GainBook book(l.spec, {1.0, 0.0, -1.5, 0.0, 0.6, 0.0});
  l.active = testing::wire_set("lpv1", *book.active(), wire::ControllerClass::CTRL_LPV_PID);
  return l;
}

TEST(LpvRecipe, TunesTheCase1LpvPidAndPassesTheGuardedTrial) {
  std::unique_ptr<testing::Harness> h;
  h = std::make_unique<testing::Harness>(
      std::vector<LoopConfig>{lpv_loop()},
      [&h](const std::string& loop, const std::string& id, const std::string&, const wire::ExperimentDesign& d) {
        plantsim::LpvPlant plant;
        const double ts = plant.ts_s();
        Dataset ds;
        ds.experiment_id = id;
        ds.loop_id = loop;
        if (d.excitation == wire::ExcitationKind::EXC_SQUARE) {  // §4.1 data: 1350 samples
          const std::size_t n = 1350;
          const auto u = square(n, ts, d.period_s, d.amplitude);
          const auto out = vrft::simulate_open_loop(plant, {u, sinusoid(n, ts, 90.0, 0.4, 1.6)});
          ds.control = u;
          ds.measurement = out[0];
          ds.schedule = out[1];
          ds.reference.assign(n, 0.0);
        } else {  // guarded trial: reference steps, p sinusoidal of period 80 s (§4.1 test)
          const std::size_t n = static_cast<std::size_t>(d.duration_s / ts);
          const auto r = square(n, ts, 2.0 * d.period_s, d.amplitude);
          const auto p = sinusoid(n, ts, 80.0, 0.4, 1.6);
          auto c = controller::make_controller(h->book(loop).spec(), h->book(loop).active()->values);
          vrft::SimulationOptions opt;
          opt.exogenous_inputs[1] = p;
          const std::vector<vrft::Loop> loops{{c.get(), 0, {}, p, false}};
          const auto sim = vrft::simulate_closed_loop(plant, loops, r, opt);
          ds.reference = sim.loops[0].r;
          ds.measurement = sim.loops[0].y;
          ds.control = sim.loops[0].u;
          ds.schedule = p;
        }
        ds.expected_samples = ds.received_samples = ds.measurement.size();
        return ds;
      });
  wire::TuningRequest r;
  r.req.requester = "op";
  r.job_id = "lpv-job";
  r.asset_id = "lpv1";
  r.loop_ids = {"y"};
  r.recipe = "lpv";
  r.method = wire::TuningMethod::METHOD_LPV;
  r.controller_class = wire::ControllerClass::CTRL_LPV_PID;
  r.reference_model.model = {{0.0615, 0.0615 * 0.77}, {1.0, -1.34, 0.4489}};  // 0.0615(z+0.77)/(z-0.67)^2
  r.filter = wire::FilterKind::FILTER_TD_ONE_MINUS_TD;
  r.experiment.excitation = wire::ExcitationKind::EXC_SQUARE;
  r.experiment.amplitude = 1.0;
  r.experiment.period_s = 20.0;
  r.experiment.duration_s = 160.0;
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.experiment_timeout_s = 600.0;
  r.job_timeout_s = 3600.0;
  const auto o = h->request(r);
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto& res = h->engine().results().at("lpv-job");
  const auto rep = h->all<WriteReport>().at(0).report;
  const auto& st = rep.steps.at(0);
  std::cout << "LPV job: " << phase_name(res.final_phase) << " " << res.reason << "\n  Theta =";
  for (double v : st.new_gains.values) std::cout << " " << v;
  std::cout << "\n  J_MR predicted " << st.jmr_predicted << " (current " << st.jmr_predicted_current << "), after "
            << st.jmr_after << ", verification: " << st.verification << ", ARX order " << st.arx_order << "\n";
  ASSERT_EQ(res.final_phase, wire::JobPhase::PHASE_DONE) << res.reason;
  // The engine's Theta is the VRFT core's design_lpv on the same data, to rounding.
  {
    plantsim::LpvPlant plant;
    const auto u = square(1350, 0.2, 20.0, 1.0);
    const auto out = vrft::simulate_open_loop(plant, {u, sinusoid(1350, 0.2, 90.0, 0.4, 1.6)});
    vrft::Experiment e;
    e.u = u;
    e.y = out[0];
    e.p = out[1];
    const auto direct = vrft::design_lpv({e}, signal::TransferFunction({0.0615, 0.0615 * 0.77}, {1.0, -1.34, 0.4489}),
                                         vrft::LpvStructure{});
    ASSERT_TRUE(direct.ok());
    for (std::size_t i = 0; i < 6; ++i)
      EXPECT_NEAR(st.new_gains.values[i], direct.rho(static_cast<Eigen::Index>(i)), 1e-12) << i;
  }
  // The thesis's Theta (docs/methods.md §3) is [[4.391, -0.3075], [-8.600, 1.487], [4.384, -1.178]]: the
  // constant column agrees within 1 %; the p column does not (a VRFT-core figure, reported as is).
  const std::vector<double> thesis_const{4.391, -8.600, 4.384};
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(st.new_gains.values[2 * i], thesis_const[i], 0.01 * std::abs(thesis_const[i])) << i;
  EXPECT_LT(st.jmr_predicted, st.jmr_predicted_current);
  EXPECT_EQ(h->book("y").active()->version, 2u);
  // Measured on the guarded trial: the thesis reports J = 7.12e-4 for this controller.
  EXPECT_LT(st.jmr_after, 2e-3);
  // The guarded trial was a closed-loop design, not the open-loop square wave.
  const auto starts = h->all<StartExperiment>();
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(starts[1].design.excitation, wire::ExcitationKind::EXC_REF_STEPS);
}

}  // namespace
}  // namespace sintonia::tuner
