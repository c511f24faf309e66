// The UPS recipe end to end in process, on the plantsim UPS half-bridge (no load, the 5 ohm load
// switched in by the validation's load step) with the controller's own loop cores and experiment
// plans, stepped as the controller daemon steps an asset (ControllerNode::on_output): the voltage
// level's control is the current level's reference, levels above an open-loop experiment are held,
// and the load step's current drives the plant's disturbance input. Between trials the loop runs
// on the asset's nominal sine, as in the daemon.
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>

#include <gtest/gtest.h>

#include "harness.h"
#include "sintonia/controller/experiment_design.h"
#include "sintonia/controller/wire_design.h"
#include "sintonia/controller/loop_core.h"
#include "sintonia/plantsim/ups_inverter.h"

namespace sintonia::tuner {
namespace {

constexpr double kFs = 21600.0;
constexpr double kTs = 1.0 / kFs;

LoopConfig ups_loop(const std::string& id, wire::ControllerClass c, controller::Structure s,
                    std::vector<std::string> names, std::vector<controller::GainBound> bounds,
                    std::vector<double> initial) {
  LoopConfig l;
  l.descriptor.asset_id = "ups1";
  l.descriptor.loop_id = id;
  l.descriptor.controller_class = c;
  l.descriptor.ts_s = kTs;
  l.spec.loop_id = id;
  l.spec.structure = s;
  l.spec.ts_s = kTs;
  l.spec.gain_names = std::move(names);
  l.spec.bounds = std::move(bounds);
  l.spec.u_min = -260.0;  // the DC bus: +-Vcc/2
  l.spec.u_max = 260.0;
  l.spec.resonant_f0_hz = 60.0;
  l.spec.resonant_num_poles = static_cast<int>(initial.size()) - 1;
  const controller::GainBook book(l.spec, initial);
  l.active = testing::wire_set("ups1", *book.active(), c);
  return l;
}

// The live asset: plant and loop cores persist across trials (as in the daemons); each trial runs
// the nominal sine first, then the experiment on its level.
struct UpsWorld {
  testing::Harness* h = nullptr;
  plantsim::UpsInverter plant;
  std::unique_ptr<controller::LoopCore> voltage, current;
  std::int64_t k = 0;
  std::map<std::string, std::map<std::string, Dataset>> done;  // experiment -> loop -> dataset
  double max_abs_bridge_v = 0.0;

  void sync(std::unique_ptr<controller::LoopCore>& core, const std::string& loop) {
    const auto active = h->book(loop).active();
    if (!core) core = std::make_unique<controller::LoopCore>(h->book(loop).spec(), active);
    else if (core->active()->version != active->version) core->offer(active);
  }

  Dataset trial(const std::string& loop, const std::string& id, const std::string& excited,
                const wire::ExperimentDesign& d) {
    if (!done.count(id)) done[id] = run(id, excited, d);
    return done.at(id).at(loop);
  }

  std::map<std::string, Dataset> run(const std::string& id, const std::string& excited, const wire::ExperimentDesign& d) {
    sync(voltage, "voltage");
    sync(current, "current");
    controller::LoopCore* levels[2] = {voltage.get(), current.get()};
    controller::LoopCore& ex = excited == "voltage" ? *voltage : *current;
    // The first trial finds the loop settled on the nominal sine (0.5 s); later ones start 5 ms
    // after the previous one ended, about the tuner's reaction time in lockstep.
    const std::int64_t start = k + static_cast<std::int64_t>((k == 0 ? 0.5 : 0.005) * kFs);
    std::map<std::string, Dataset> out;
    for (const char* l : {"voltage", "current"}) {
      out[l].experiment_id = id;
      out[l].loop_id = l;
    }
    bool started = false;
    for (;; ++k) {
      if (k == start) {
        ex.start_experiment(controller::make_experiment_plan(id, controller::design_from_wire(d), ex.spec(), {200.0, 10.0}));
        started = true;
      }
      double y[2];
      plant.outputs(y);
      // As ControllerNode::on_output: the asset's reference, levels above an open-loop
      // experiment held with zero error, the load current on the disturbance input.
      double r = 127.0 * std::numbers::sqrt2 * std::sin(2.0 * std::numbers::pi * 60.0 * static_cast<double>(k) * kTs);
      const bool held = current->open_loop_experiment_running();
      double load = 0.0;
      bool ended = false;
      for (int i = 0; i < 2; ++i) {
        const double m = y[i == 0 ? 0 : 1];
        const controller::LoopStep s = levels[i]->step(i == 0 && held ? m : r, m);
        r = s.control;
        load += s.load_admittance_s * y[0];
        if (started) {
          Dataset& ds = out[i == 0 ? "voltage" : "current"];
          ds.reference.push_back(s.reference);
          ds.measurement.push_back(s.measurement);
          ds.control.push_back(s.control);
          ds.schedule.push_back(0.0);
        }
        if (levels[i] == &ex && started && s.experiment != controller::ExperimentState::kRunning) ended = true;
      }
      max_abs_bridge_v = std::max(max_abs_bridge_v, std::abs(r));
      const double u[2] = {r, load};
      plant.advance(u);
      if (ended) {
        ++k;
        break;
      }
    }
    for (auto& [l, ds] : out) ds.expected_samples = ds.received_samples = ds.measurement.size();
    return out;
  }
};

std::vector<std::string> names(std::size_t n) {
  std::vector<std::string> v;
  for (std::size_t i = 0; i < n; ++i) v.push_back("r" + std::to_string(i));
  return v;
}

struct UpsFixture {
  UpsWorld world;
  std::unique_ptr<testing::Harness> h;
  explicit UpsFixture(std::vector<double> voltage_gains, double k_il) {
    using controller::Structure;
    using wire::ControllerClass;
    const std::size_t n = voltage_gains.size();
    std::vector<LoopConfig> loops{
        ups_loop("current", ControllerClass::CTRL_FEEDBACK_GAIN, Structure::kFeedbackGain, {"k_il"}, {{0.0, 10.0}},
                 {k_il}),
        ups_loop("voltage", ControllerClass::CTRL_RESONANT, Structure::kResonant, names(n),
                 std::vector<controller::GainBound>(n, {-50.0, 50.0}), std::move(voltage_gains))};
    h = std::make_unique<testing::Harness>(
        std::move(loops), [this](const std::string& loop, const std::string& id, const std::string& excited,
                                 const wire::ExperimentDesign& d) { return world.trial(loop, id, excited, d); });
    world.h = h.get();
  }
};

wire::TuningRequest ups_request() {
  wire::TuningRequest r;
  r.req.requester = "op";
  r.job_id = "u1";
  r.asset_id = "ups1";
  r.loop_ids = {"current", "voltage"};
  r.recipe = "ups";
  r.reference_model.params = {{"p0", 0.6}};
  r.filter = wire::FilterKind::FILTER_TD_1_MINUS_TD;
  r.experiment.output_limit = 2000.0;
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.experiment_timeout_s = 120.0;
  r.job_timeout_s = 600.0;
  return r;
}

// The fleet's loop (K_iL = 3.955, C = 0.5 (z - 0.95)^2/den) and the thesis's p0 = 0.6 with the
// physical T_diL: the feedback-path VRFT gives K_iL = 0.08 (the thesis's 3.955 comes from its
// printed T_diL without f_s), committed unguarded; the two-pole resonant VRFT from the second
// trial then has a zero outside the unit circle, the candidate check refuses it, and K_iL is
// rolled back.
TEST(UpsRecipe, RefusesTheTwoPoleResonantForThePhysicalKilAndRollsKilBack) {
  UpsFixture f({0.5, -0.95, 0.45125}, 3.955);
  const auto o = f.h->request(ups_request());
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto results = f.h->all<PublishResult>();
  ASSERT_EQ(results.size(), 1u);
  const auto reports = f.h->all<WriteReport>();
  ASSERT_EQ(reports.size(), 1u);
  for (const auto& s : reports[0].report.steps) {
    std::printf("%s [%s]: %s  jmr_before %g jmr_after %g gains", s.name.c_str(), s.loop_id.c_str(), s.outcome.c_str(),
                s.jmr_before, s.jmr_after);
    for (double v : s.new_gains.values) std::printf(" %.6g", v);
    std::printf("\n");
    for (const auto& fig : s.figures) std::printf("    %s = %.6g\n", fig.name.c_str(), fig.value);
  }
  const auto& r = results[0].result;
  EXPECT_EQ(r.final_phase, wire::JobPhase::PHASE_FAILED);
  EXPECT_EQ(r.reason.rfind("candidate: bad_zero: controller of loop 'voltage' has a zero at ", 0), 0u) << r.reason;
  const auto& steps = reports[0].report.steps;
  ASSERT_EQ(steps.size(), 3u);
  // 0: the fleet's controller tracks the nominal sine (J_MR in V^2 against Td, from the settled loop).
  EXPECT_EQ(steps[0].outcome, "validated");
  EXPECT_LT(steps[0].jmr_after, 1.0);
  // 1-2: K_iL from the loaded multisine trial, committed without a guard of its own: an order of
  // magnitude below the thesis's 3.955 (its exact value moves with the state the trial starts
  // from: 0.083 to 0.127 here).
  EXPECT_EQ(steps[1].outcome, "committed");
  ASSERT_EQ(steps[1].new_gains.values.size(), 1u);
  EXPECT_GT(steps[1].new_gains.values[0], 0.05);
  EXPECT_LT(steps[1].new_gains.values[0], 0.2);
  // 3-4: refused on its zeros, which the report lists.
  EXPECT_EQ(steps[2].outcome, "refused: candidate bad_zero");
  bool outside = false;
  for (const auto& fig : steps[2].figures)
    if (fig.name == "max_zero_modulus") outside = fig.value >= 1.0;
  EXPECT_TRUE(outside);
  // Both loops end on their pre-job values: K_iL rolled back (a new version), C untouched.
  EXPECT_EQ(f.h->book("current").active()->values, (std::vector<double>{3.955}));
  EXPECT_EQ(f.h->book("current").active()->version, 3u);
  EXPECT_EQ(f.h->book("voltage").active()->version, 1u);
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 1u);
}

// Closed-loop poles of the UPS loops: the exact ZOH half-bridge (state [i_L, v_C]), u = u_c - K i_L,
// u_c = C(z)(r - v) with C = (r0 z^2 + r1 z + r2)/(z^2 - 2 cos(W) z + 1) in controllable form.
double max_closed_loop_pole(const std::vector<double>& r, double k_il, double load_s) {
  plantsim::UpsInverter::Params p;
  const auto [ad, bd] = plantsim::UpsInverter::discretize(p, load_s);
  const double w = 2.0 * std::numbers::pi * 60.0 / kFs;
  const double a1 = -2.0 * std::cos(w), a2 = 1.0;
  // u_c = d e + c1 xc1 + c2 xc2; xc+ = [[-a1, -a2], [1, 0]] xc + [1, 0] e; e = -v.
  const double d = r[0], c1 = r[1] - r[0] * a1, c2 = r[2] - r[0] * a2;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 2; ++i) {
    m(i, 0) = ad(i, 0) - bd(i, 0) * k_il;
    m(i, 1) = ad(i, 1) - bd(i, 0) * d;
    m(i, 2) = bd(i, 0) * c1;
    m(i, 3) = bd(i, 0) * c2;
  }
  m(2, 1) = -1.0;
  m(2, 2) = -a1;
  m(2, 3) = -a2;
  m(3, 2) = 1.0;
  return m.eigenvalues().cwiseAbs().maxCoeff();
}

// deploy/fleet/fleet.conf's UPS gains, unloaded and with 5 ohm (figures also found independently
// from the same equations in double precision, outside this code base).
TEST(UpsFleetGains, CloseAStableLoopWhereTheFormerOnesDidNot) {
  EXPECT_NEAR(max_closed_loop_pole({0.5, -0.95, 0.45125}, 3.955, 0.0), 0.99168, 1e-5);
  EXPECT_NEAR(max_closed_loop_pole({0.5, -0.95, 0.45125}, 3.955, 0.2), 0.99168, 1e-5);
  EXPECT_NEAR(max_closed_loop_pole({0.5, -0.9, 0.41}, 3.955, 0.0), 1.01902, 1e-5);
  EXPECT_NEAR(max_closed_loop_pole({0.5, -0.9, 0.41}, 3.955, 0.2), 1.01067, 1e-5);
}

}  // namespace
}  // namespace sintonia::tuner
