// Recipes: reference models from the request (numbers of methods.md), rejections by field.
#include <cmath>

#include <gtest/gtest.h>

#include "sintonia/tuner/recipe.h"

namespace sintonia::tuner {
namespace {

TEST(ReferenceModelFromSpec, QuadcopterModelsFromTmAndT) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_QUAD_RATE;
  s.params = {{"t_m_s", 0.0136}};
  const auto rate = reference_model_from_spec(s, 0.0041);
  EXPECT_NEAR(rate.poles()(0).real(), 0.8699, 5e-5);  // a1 = (1 + p_m)/2
  s.kind = wire::ReferenceModelKind::REF_QUAD_ANGLE;
  EXPECT_NEAR(reference_model_from_spec(s, 0.0041).poles()(0).real(), 0.9566, 5e-5);
  s.kind = wire::ReferenceModelKind::REF_QUAD_VELOCITY;
  const auto t3 = reference_model_from_spec(s, 0.0041);
  EXPECT_NEAR(t3.zeros()(0).real(), 0.99462, 5e-6);
  EXPECT_NEAR(t3.dc_gain(), 1.0, 1e-9);
}

TEST(ReferenceModelFromSpec, UpsModelHasUnitGainAt60Hz) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_UPS_RESONANT;
  s.params = {{"p0", 0.75}};
  const auto td = reference_model_from_spec(s, 1.0 / 21600.0);
  EXPECT_NEAR(std::abs(td.freq_response_hz(60.0, 21600.0)), 1.0, 1e-9);
}

TEST(ReferenceModelFromSpec, MissingParameterNamesIt) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_QUAD_RATE;
  try {
    reference_model_from_spec(s, 0.0041);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "reference_model.params.t_m_s is required");
  }
}

}  // namespace
}  // namespace sintonia::tuner

// ---------------------------------------------------------------------------------------------
// The quadcopter cascade recipe end to end on the plantsim roll axis (methods.md §2 calibration).
#include "harness.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/vrft/closed_loop.h"

namespace sintonia::tuner {
namespace {

LoopConfig quad_loop(const std::string& id, wire::ControllerClass c, controller::Structure s,
                     std::vector<std::string> names, std::vector<controller::GainBound> bounds,
                     std::vector<double> initial) {
  LoopConfig l;
  l.descriptor.asset_id = "quad1";
  l.descriptor.loop_id = id;
  l.descriptor.controller_class = c;
  l.descriptor.ts_s = 0.0041;
  l.spec.loop_id = id;
  l.spec.structure = s;
  l.spec.ts_s = 0.0041;
  l.spec.gain_names = std::move(names);
  l.spec.bounds = std::move(bounds);
  l.spec.u_min = -1e6;
  l.spec.u_max = 1e6;
  const controller::GainBook book(l.spec, initial);
  l.active = testing::wire_set("quad1", *book.active(), c);
  return l;
}

struct QuadWorld {
  testing::Harness* h = nullptr;
  Dataset trial(const std::string& loop, const std::string& id, const std::string& excited,
                const wire::ExperimentDesign& d) {
    plantsim::QuadRollAxis plant;
    auto make = [&](const std::string& l) {
      return controller::make_controller(h->book(l).spec(), h->book(l).active()->values);
    };
    auto rate = make("rate"), angle = make("angle"), velocity = make("velocity");
    std::vector<vrft::Loop> loops;
    std::vector<std::string> order;
    std::vector<double> r;
    if (excited == "velocity") {
      loops = {{velocity.get(), 2, {}, {}, false}, {angle.get(), 1, {}, {}, false}, {rate.get(), 0, {}, {}, false}};
      order = {"velocity", "angle", "rate"};
      r = vrft::pulse_train({1.25, 2.5, 5.0, 10.0}, d.amplitude, plant.ts_s());
    } else {
      loops = {{angle.get(), 1, {}, {}, false}, {rate.get(), 0, {}, {}, false}};
      order = {"angle", "rate"};
      r = vrft::pulse_train({0.25, 0.5, 1.0, 2.0}, d.amplitude, plant.ts_s());
    }
    const auto sim = vrft::simulate_closed_loop(plant, loops, r);
    const std::size_t i = static_cast<std::size_t>(std::find(order.begin(), order.end(), loop) - order.begin());
    Dataset ds;
    ds.experiment_id = id;
    ds.loop_id = loop;
    ds.reference = sim.loops.at(i).r;
    ds.measurement = sim.loops.at(i).y;
    ds.control = sim.loops.at(i).u;
    ds.expected_samples = ds.received_samples = r.size();
    return ds;
  }
};

struct QuadFixture {
  QuadWorld world;
  std::unique_ptr<testing::Harness> h;
  QuadFixture() {
    using controller::Structure;
    using wire::ControllerClass;
    std::vector<LoopConfig> loops{
        quad_loop("rate", ControllerClass::CTRL_P, Structure::kP, {"kp"}, {{0.0, 1.0}}, {0.04}),
        quad_loop("angle", ControllerClass::CTRL_P, Structure::kP, {"kp"}, {{0.0, 20.0}}, {2.0}),
        quad_loop("velocity", ControllerClass::CTRL_PI, Structure::kPi, {"rho", "varrho"},
                  {{-1.0, 1.0}, {-1.0, 1.0}}, {0.1809, 0.0})};
    h = std::make_unique<testing::Harness>(
        std::move(loops), [this](const std::string& loop, const std::string& id, const std::string& excited,
                                 const wire::ExperimentDesign& d) { return world.trial(loop, id, excited, d); });
    world.h = h.get();
  }
};

wire::TuningRequest quad_request(wire::FilterKind velocity_filter) {
  wire::TuningRequest r;
  r.req.requester = "op";
  r.job_id = "q1";
  r.asset_id = "quad1";
  r.loop_ids = {"rate", "angle", "velocity"};
  r.recipe = "quadcopter_cascade";
  r.reference_model.params = {{"t_m_s", 0.0136}, {"overshoot", 5.0}};
  r.filter = velocity_filter;
  r.experiment.amplitude = 0.2;  // rad for the angle trials, m/s for the velocity trial
  r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
  r.experiment_timeout_s = 120.0;
  r.job_timeout_s = 600.0;
  return r;
}

TEST(QuadcopterCascadeRecipe, TunesRateAngleThenVelocityWithGuardedCommits) {
  QuadFixture f;
  const auto o = f.h->request(quad_request(wire::FilterKind::FILTER_NONE));
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto& res = f.h->engine().results().at("q1");
  ASSERT_EQ(res.final_phase, wire::JobPhase::PHASE_DONE) << res.reason;
  const auto rep = f.h->all<WriteReport>().at(0).report;
  ASSERT_EQ(rep.steps.size(), 4u);
  for (const auto& s : rep.steps) {
    std::cout << "  " << s.name << " [" << s.outcome << "] new";
    for (double v : s.new_gains.values) std::cout << " " << v;
    std::cout << " k=" << s.k_flexible << " J_MR before " << s.jmr_before << " after " << s.jmr_after
              << " predicted " << s.jmr_predicted << " (current " << s.jmr_predicted_current << ") pe " << s.quality.pe_order
              << " cond " << s.quality.regressor_condition_number << " arx " << s.arx_order << "\n";
  }
  // methods.md: C1 = 0.08970 (k1 = 1.0269), C2 = 5.1049 (k2 = 1.0156) in simulation.
  EXPECT_NEAR(f.h->book("rate").active()->values[0], 0.0897, 0.1 * 0.0897);
  EXPECT_NEAR(f.h->book("angle").active()->values[0], 5.10, 0.1 * 5.10);
  EXPECT_NEAR(rep.steps[0].k_flexible, 1.0, 0.1);
  EXPECT_NEAR(rep.steps[1].k_flexible, 1.0, 0.1);
  EXPECT_EQ(rep.steps[2].outcome, "validated");
  const auto& c3 = f.h->book("velocity").active()->values;
  EXPECT_GT(c3[1], 0.0);  // a positive integral gain with L = 1
  EXPECT_EQ(f.h->book("velocity").active()->version, 2u);
  for (std::size_t i : {0u, 1u, 3u}) {
    EXPECT_TRUE(rep.steps[i].verified) << rep.steps[i].verification;
    EXPECT_LT(rep.steps[i].jmr_after, rep.steps[i].jmr_before) << rep.steps[i].name;
  }
}

TEST(QuadcopterCascadeRecipe, TdOneMinusTdOnTheVelocityLoopIsRefusedAndTheInnerLoopsRestored) {
  QuadFixture f;
  f.h->request(quad_request(wire::FilterKind::FILTER_TD_1_MINUS_TD));
  const auto& res = f.h->engine().results().at("q1");
  EXPECT_EQ(res.final_phase, wire::JobPhase::PHASE_FAILED);
  EXPECT_EQ(res.reason.rfind("verification: predicted closed loop unstable", 0), 0u) << res.reason;
  const auto rep = f.h->all<WriteReport>().at(0).report;
  ASSERT_EQ(rep.steps.size(), 4u);
  EXPECT_LT(rep.steps[3].new_gains.values[1], 0.0);  // the negative integral gain
  EXPECT_GT(rep.steps[3].max_pole_modulus, 1.0);
  // The rate and angle commits of this job were rolled back to the pre-job gains.
  EXPECT_EQ(f.h->book("rate").active()->values[0], 0.04);
  EXPECT_EQ(f.h->book("angle").active()->values[0], 2.0);
  EXPECT_EQ(f.h->book("rate").active()->version, 3u);
  EXPECT_EQ(f.h->book("velocity").active()->version, 1u);
}

}  // namespace
}  // namespace sintonia::tuner
