// The UPS recipe end to end in process, on the plantsim UPS half-bridge (no load, the 5 ohm load
// switched in by the validation's load step) with the controller's own loop cores and experiment
// plans, stepped as the controller daemon steps an asset (ControllerNode::on_output): the voltage
// level's control is the current level's reference, levels above an open-loop experiment are held,
// and the load step's current drives the plant's disturbance input. Between trials the loop runs
// on the asset's nominal sine, as in the daemon.
#include <cmath>
#include <cstdio>
#include <limits>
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

LoopConfig ups_loop(const std::string& id, wire::ControllerClass c, controller::ControllerClass s,
                    std::vector<std::string> names, std::vector<controller::GainBound> bounds,
                    std::vector<double> initial) {
  LoopConfig l;
  l.descriptor.asset_id = "ups1";
  l.descriptor.loop_id = id;
  l.descriptor.controller_class = c;
  l.descriptor.ts_s = kTs;
  l.spec.loop_id = id;
  l.spec.controller_class = s;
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
  // Per trial, from the end of the previous one (the loop running as usual, settling, the trial):
  // samples, and samples at which the voltage level's output was clamped to its +-260 V limit.
  std::map<std::string, std::int64_t> samples, voltage_clamped;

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
    // Recorded from the first experiment sample on, as the node's batches (a sine trial may wait
    // up to a period for the running reference's phase).
    bool recording = false;
    for (;; ++k) {
      if (k == start)
        ex.start_experiment(controller::make_experiment_plan(id, controller::design_from_wire(d), ex.spec(), {200.0, 10.0}));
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
        if (i == 0 && s.saturated) ++voltage_clamped[id];
        load += s.load_admittance_s * y[0];
        if (levels[i] == &ex && s.experiment == controller::ExperimentState::kRunning) recording = true;
        if (recording) {
          Dataset& ds = out[i == 0 ? "voltage" : "current"];
          ds.reference.push_back(s.reference);
          ds.measurement.push_back(s.measurement);
          ds.control.push_back(s.control);
          ds.schedule.push_back(0.0);
        }
        if (levels[i] == &ex && recording && s.experiment != controller::ExperimentState::kRunning) ended = true;
      }
      max_abs_bridge_v = std::max(max_abs_bridge_v, std::abs(r));
      ++samples[id];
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
  UpsFixture(std::vector<double> voltage_gains, double k_il, double gain_bound = 50.0) {
    using wire::ControllerClass;
    const std::size_t n = voltage_gains.size();
    std::vector<LoopConfig> loops{
        ups_loop("current", ControllerClass::CTRL_FEEDBACK_GAIN, ControllerClass::CTRL_FEEDBACK_GAIN, {"k_il"}, {{0.0, 10.0}},
                 {k_il}),
        ups_loop("voltage", ControllerClass::CTRL_RESONANT, ControllerClass::CTRL_RESONANT, names(n),
                 std::vector<controller::GainBound>(n, {-gain_bound, gain_bound}), std::move(voltage_gains))};
    h = std::make_unique<testing::Harness>(
        std::move(loops), [this](const std::string& loop, const std::string& id, const std::string& excited,
                                 const wire::ExperimentDesign& d) { return world.trial(loop, id, excited, d); });
    world.h = h.get();
  }
};

wire::TuningRequest ups_request(double p0) {
  wire::TuningRequest r;
  r.req.requester = "op";
  r.job_id = "u1";
  r.asset_id = "ups1";
  r.loop_ids = {"current", "voltage"};
  r.recipe = "ups";
  r.reference_model.params = {{"p0", p0}};
  r.filter = wire::FilterKind::FILTER_TD_ONE_MINUS_TD;
  r.experiment.output_limit = 2000.0;
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.experiment_timeout_s = 120.0;
  r.job_timeout_s = 600.0;
  return r;
}

void print_steps(const JobReport& report) {
  for (const auto& s : report.steps) {
    std::printf("%s [%s]: %s  jmr_before %g jmr_after %g gains", s.name.c_str(), s.loop_id.c_str(), s.outcome.c_str(),
                s.jmr_before, s.jmr_after);
    for (double v : s.new_gains.values) std::printf(" %.6g", v);
    std::printf("\n");
    for (const auto& fig : s.figures) std::printf("    %s = %.6g\n", fig.name.c_str(), fig.value);
  }
}

double figure(const StepReport& s, const std::string& name) {
  for (const auto& f : s.figures)
    if (f.name == name) return f.value;
  return std::numeric_limits<double>::quiet_NaN();
}

// The fleet's loop (K_iL = 3.955, C = 0.5 (z - 0.95)^2/den) and the thesis's p0 = 0.60 for both
// models: K_iL = 3.931 (the thesis's 3.955), committed unguarded; the two-pole resonant VRFT from
// the second trial has its zeros in the right half of the disc (0.944 +- 0.062j) but closes an
// unstable loop (the verification's ARX model: |z| = 1.0085; the exact plant: 1.0079), as the
// thesis's own second-trial designs below p0 = 0.88 (its Table 2). Refused; K_iL rolled back.
TEST(UpsRecipe, RefusesTheFastTwoPoleResonantAsUnstableAndRollsKilBack) {
  UpsFixture f({0.5, -0.95, 0.45125}, 3.955, 100.0);
  const auto o = f.h->request(ups_request(0.60));
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto results = f.h->all<PublishResult>();
  ASSERT_EQ(results.size(), 1u);
  const auto reports = f.h->all<WriteReport>();
  ASSERT_EQ(reports.size(), 1u);
  print_steps(reports[0].report);
  const auto& r = results[0].result;
  EXPECT_EQ(r.final_phase, wire::JobPhase::PHASE_FAILED);
  EXPECT_EQ(r.reason.rfind("verification: predicted closed loop unstable: ", 0), 0u) << r.reason;
  const auto& steps = reports[0].report.steps;
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_EQ(steps[0].outcome, "validated");
  EXPECT_EQ(steps[1].outcome, "committed");
  ASSERT_EQ(steps[1].new_gains.values.size(), 1u);
  EXPECT_NEAR(steps[1].new_gains.values[0], 3.9309, 1e-4);
  EXPECT_EQ(steps[2].outcome, "refused: verification");
  EXPECT_NEAR(figure(steps[2], "max_zero_modulus"), 0.946094, 1e-6);
  EXPECT_NEAR(steps[2].max_pole_modulus, 1.0085, 1e-4);
  // Both loops end on their pre-job values: K_iL rolled back (a new version), C untouched.
  EXPECT_EQ(f.h->book("current").active()->values, (std::vector<double>{3.955}));
  EXPECT_EQ(f.h->book("current").active()->version, 3u);
  EXPECT_EQ(f.h->book("voltage").active()->version, 1u);
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 1u);
}

// p0 = 0.90, inside the thesis's range for the second-trial designs (0.88 <= p0 <= 0.96): K_iL =
// 2.427, then C = (3.603 z^2 - 7.043 z + 3.453)/(z^2 - 2 cos(W) z + 1), zeros 0.9774 +- 0.0549j,
// committed through its guarded trial; the load steps (0 -> 5 ohm -> 0) keep the RMS voltage
// within 0.30 % of 127 V (IEC 62040-3: 30 %/10 %, IEEE 944: 87-106 %) and the bridge within
// 176 V of the 260 V bus.
TEST(UpsRecipe, CommitsKilAndTheTwoPoleResonantInsideBothEnvelopes) {
  UpsFixture f({0.5, -0.95, 0.45125}, 3.955);
  const auto o = f.h->request(ups_request(0.90));
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto results = f.h->all<PublishResult>();
  ASSERT_EQ(results.size(), 1u);
  const auto reports = f.h->all<WriteReport>();
  ASSERT_EQ(reports.size(), 1u);
  print_steps(reports[0].report);
  const auto& r = results[0].result;
  EXPECT_EQ(r.final_phase, wire::JobPhase::PHASE_DONE) << r.reason;
  const auto& steps = reports[0].report.steps;
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_EQ(steps[1].outcome, "committed");
  ASSERT_EQ(steps[1].new_gains.values.size(), 1u);
  EXPECT_NEAR(steps[1].new_gains.values[0], 2.42659, 1e-5);
  EXPECT_EQ(steps[2].outcome, "committed (guarded trial passed)");
  const std::vector<double> c = steps[2].new_gains.values;
  ASSERT_EQ(c.size(), 3u);
  EXPECT_NEAR(c[0], 3.60287, 1e-5);
  EXPECT_NEAR(c[1], -7.04325, 1e-5);
  EXPECT_NEAR(c[2], 3.45308, 1e-5);
  // The thesis's acceptance: every zero inside the unit circle with a positive real part.
  EXPECT_NEAR(figure(steps[2], "max_zero_modulus"), 0.978991, 1e-6);
  EXPECT_NEAR(figure(steps[2], "min_zero_real_part"), 0.977449, 1e-6);
  EXPECT_EQ(steps[3].outcome, "validated");
  for (const char* step : {"load_on.", "load_off."}) {
    const std::string p = step;
    EXPECT_LT(figure(steps[3], p + "rms_worst_deviation_first_100ms_pct"), 0.31) << p;
    EXPECT_LT(figure(steps[3], p + "rms_worst_deviation_after_100ms_pct"), 0.03) << p;
    EXPECT_NEAR(figure(steps[3], p + "rms_min_pct_after_2s"), 100.0, 0.03) << p;
    EXPECT_NEAR(figure(steps[3], p + "rms_max_pct_after_2s"), 100.0, 0.03) << p;
  }
  EXPECT_EQ(figure(steps[3], "bus.samples_at_limit"), 0.0);
  EXPECT_NEAR(figure(steps[3], "bus.max_abs_u"), 175.854, 1e-3);
  EXPECT_EQ(f.h->book("current").active()->values, (std::vector<double>{steps[1].new_gains.values[0]}));
  EXPECT_EQ(f.h->book("voltage").active()->values, c);
  EXPECT_EQ(f.h->gain_commands(wire::GainAction::GAIN_ROLLBACK), 0u);
}

// Three poles at the thesis's p0 = 0.60: the resonant VRFT gives zeros 0.940 +- 0.062j and 0.396
// (all accepted) with rho0 = 56.8 V/V. The loop cores have no anti-windup (loop_core.h): a
// controller keeps its unclamped output in its history. When the open-loop identification trial on
// the voltage level ends, the voltage controller resumes from its frozen history against a plant
// the multisine moved, and with this gain its output runs into the +-260 V limit and stays there:
// the commit lands on a wound-up loop, and the guarded trial rolls it back at its first sample.
TEST(UpsRecipe, ThreePoleResonantAtP060WindsUpAfterTheOpenLoopTrialAndIsRolledBack) {
  UpsFixture f({0.5, -0.95, 0.45125, 0.0}, 3.955, 500.0);  // the fleet's C, written with three poles
  const auto o = f.h->request(ups_request(0.60));
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto results = f.h->all<PublishResult>();
  ASSERT_EQ(results.size(), 1u);
  const auto reports = f.h->all<WriteReport>();
  ASSERT_EQ(reports.size(), 1u);
  print_steps(reports[0].report);
  const auto& r = results[0].result;
  EXPECT_EQ(r.final_phase, wire::JobPhase::PHASE_ROLLED_BACK);
  EXPECT_EQ(r.reason.rfind("guarded trial: divergence: ", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find("(sample 0)"), std::string::npos) << r.reason;
  const auto& steps = reports[0].report.steps;
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_NEAR(steps[1].new_gains.values.at(0), 3.9309, 1e-4);
  ASSERT_EQ(steps[2].new_gains.values.size(), 4u);
  EXPECT_NEAR(steps[2].new_gains.values[0], 56.7559, 1e-4);
  EXPECT_NEAR(figure(steps[2], "max_zero_modulus"), 0.94238, 1e-5);
  EXPECT_NEAR(figure(steps[2], "min_zero_real_part"), 0.395778, 1e-6);
  // Up to the end of the open-loop trial the voltage level is clamped at 20 of 21708 samples; from
  // then on (5 ms of the loop's own sine, the commit, one period of settling, the guarded trial) at
  // 11302 of 11304.
  const auto& w = f.world;
  for (const auto& [id, n] : w.samples) {
    const std::int64_t c = w.voltage_clamped.count(id) ? w.voltage_clamped.at(id) : 0;
    std::printf("trial %s: %lld samples, voltage level clamped at %lld\n", id.c_str(), static_cast<long long>(n),
                static_cast<long long>(c));
  }
  const std::string guard = "u1-s2-guard-4";
  ASSERT_TRUE(w.samples.count(guard));
  ASSERT_TRUE(w.voltage_clamped.count(guard));
  EXPECT_GT(static_cast<double>(w.voltage_clamped.at(guard)), 0.99 * static_cast<double>(w.samples.at(guard)));
  ASSERT_TRUE(w.samples.count("u1-s2-3"));
  EXPECT_LT(static_cast<double>(w.voltage_clamped.count("u1-s2-3") ? w.voltage_clamped.at("u1-s2-3") : 0),
            0.01 * static_cast<double>(w.samples.at("u1-s2-3")));
  // Both loops end on their pre-job values.
  EXPECT_EQ(f.h->book("current").active()->values, (std::vector<double>{3.955}));
  EXPECT_EQ(f.h->book("voltage").active()->values, (std::vector<double>{0.5, -0.95, 0.45125, 0.0}));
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
