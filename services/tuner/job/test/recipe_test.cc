// Recipes: reference models from the request (numbers of docs/methods.md), rejections by field.
#include <cctype>
#include <cmath>
#include <complex>
#include <numbers>
#include <set>

#include <gtest/gtest.h>

#include "sintonia/tuner/recipe.h"
#include "sintonia/vrft/reference_kind.h"

namespace sintonia::tuner {
namespace {

TEST(ReferenceModelFromSpec, QuadcopterModelsFromTmAndT) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_QUADCOPTER_RATE;
  s.params = {{"t_m_s", 0.0136}};
  const auto rate = reference_model_from_spec(s, 0.0041);
  EXPECT_NEAR(rate.poles()(0).real(), 0.8699, 5e-5);  // a1 = (1 + p_m)/2
  s.kind = wire::ReferenceModelKind::REF_QUADCOPTER_ANGLE;
  EXPECT_NEAR(reference_model_from_spec(s, 0.0041).poles()(0).real(), 0.9566, 5e-5);
  s.kind = wire::ReferenceModelKind::REF_QUADCOPTER_VELOCITY;
  const auto t3 = reference_model_from_spec(s, 0.0041);
  EXPECT_NEAR(t3.zeros()(0).real(), 0.99462, 5e-6);
  EXPECT_NEAR(t3.dc_gain(), 1.0, 1e-9);
}

TEST(ReferenceModelFromSpec, UpsModelHasUnitGainAt60Hz) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_UPS;
  s.params = {{"p0", 0.75}};
  const auto td = reference_model_from_spec(s, 1.0 / 21600.0);
  EXPECT_NEAR(std::abs(td.freq_response_hz(60.0, 21600.0)), 1.0, 1e-9);
}

// One vocabulary: every REF_ value is a kind of sintonia/vrft/reference_kind.h by its word.
TEST(ReferenceModelFromSpec, EveryWireKindIsAReferenceKindByItsWord) {
  for (const auto name : wire::EnumInfo<wire::ReferenceModelKind>::kNames) {
    std::string word(name.substr(4));
    for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    EXPECT_TRUE(vrft::reference_kind_from_string(word).has_value()) << name;
  }
}

TEST(ReferenceModelFromSpec, MissingParameterNamesIt) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_QUADCOPTER_RATE;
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
// The quadcopter cascade recipe end to end on the plantsim roll axis (docs/methods.md §2 calibration).
#include "quad_world.h"

namespace sintonia::tuner {
namespace {

using testing::QuadFixture;
using testing::quad_request;

TEST(QuadcopterCascadeRecipe, TunesRateAngleThenVelocityWithGuardedCommits) {
  QuadFixture f;
  const auto o = f.h->request(quad_request(wire::FilterKind::FILTER_UNITY));
  ASSERT_EQ(o.reply.rep.status, wire::ReplyStatus::STATUS_OK) << o.reply.rep.reason;
  const auto& res = f.h->engine().results().at("q1");
  ASSERT_EQ(res.final_phase, wire::JobPhase::PHASE_DONE) << res.reason;
  // Each figure of the result names its step: no two share a name.
  std::set<std::string> names;
  for (const auto& fig : res.figures) EXPECT_TRUE(names.insert(fig.name).second) << fig.name;
  ASSERT_TRUE(names.count("steps[1].angle.jmr_after"));
  const auto rep = f.h->all<WriteReport>().at(0).report;
  ASSERT_EQ(rep.steps.size(), 4u);
  for (const auto& s : rep.steps) {
    std::cout << "  " << s.name << " [" << s.outcome << "] new";
    for (double v : s.new_gains.values) std::cout << " " << v;
    std::cout << " k=" << s.k_flexible << " J_MR before " << s.jmr_before << " after " << s.jmr_after
              << " predicted " << s.jmr_predicted << " (current " << s.jmr_predicted_current << ") pe " << s.quality.pe_order
              << " cond " << s.quality.regressor_condition_number << " arx " << s.arx_order << "\n";
  }
  // docs/methods.md §2: C1 = 0.08970 (k1 = 1.0269), C2 = 5.1049 (k2 = 1.0156) in simulation.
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

TEST(QuadcopterCascadeRecipe, EveryTrialLetsTheCascadeSettleFirst) {
  using wire::ControllerClass;
  const std::vector<LoopConfig> loops{
      testing::quad_loop("rate", ControllerClass::CTRL_P, ControllerClass::CTRL_P, {"kp"}, {{0.0, 1.0}}, {0.04}),
      testing::quad_loop("angle", ControllerClass::CTRL_P, ControllerClass::CTRL_P, {"kp"}, {{0.0, 20.0}}, {2.0}),
      testing::quad_loop("velocity", ControllerClass::CTRL_PI, ControllerClass::CTRL_PI, {"rho", "varrho"},
                         {{-1.0, 1.0}, {-1.0, 1.0}}, {0.1809, 0.0})};
  const std::vector<const LoopConfig*> ptrs{&loops[0], &loops[1], &loops[2]};
  wire::TuningRequest req = quad_request(wire::FilterKind::FILTER_UNITY);
  for (const auto& [asked, want] : {std::pair{0.0, 6.0}, std::pair{0.5, 0.5}}) {
    req.experiment.settle_s = asked;
    const Recipe r = make_recipe(req, ptrs);
    ASSERT_EQ(r.steps.size(), 4u);
    for (const auto& s : r.steps) {
      EXPECT_EQ(s.experiment.settle_s, want) << s.name;
      EXPECT_EQ(s.guard_experiment.settle_s, want) << s.name;
    }
  }
}

TEST(QuadcopterCascadeRecipe, TdOneMinusTdOnTheVelocityLoopIsRefusedAndTheInnerLoopsRestored) {
  QuadFixture f;
  f.h->request(quad_request(wire::FilterKind::FILTER_TD_ONE_MINUS_TD));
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

namespace sintonia::tuner {
namespace {

LoopConfig simple_loop(const std::string& id, wire::ControllerClass c, double ts) {
  LoopConfig l;
  l.descriptor.asset_id = "ups1";
  l.descriptor.loop_id = id;
  l.descriptor.controller_class = c;
  l.descriptor.ts_s = ts;
  return l;
}

TEST(UpsRecipe, ChainsTheThesisStepsWithItsModels) {
  const double ts = 1.0 / 21600.0;
  const LoopConfig cur = simple_loop("current", wire::ControllerClass::CTRL_FEEDBACK_GAIN, ts);
  const LoopConfig volt = simple_loop("voltage", wire::ControllerClass::CTRL_RESONANT, ts);
  wire::TuningRequest r;
  r.job_id = "u1";
  r.recipe = "ups";
  r.loop_ids = {"current", "voltage"};
  r.reference_model.params = {{"p0", 0.6}};
  r.filter = wire::FilterKind::FILTER_TD_ONE_MINUS_TD;
  const Recipe rec = make_recipe(r, {&cur, &volt});
  ASSERT_EQ(rec.steps.size(), 4u);
  // 0: baseline of the voltage loop on the nominal sine 127 sqrt(2) sin(2 pi 60 t), 0.5 s.
  const auto& s0 = rec.steps[0];
  EXPECT_EQ(s0.kind, StepKind::kValidate);
  EXPECT_EQ(s0.loop_index, 1u);
  EXPECT_EQ(s0.experiment.excitation, wire::ExcitationKind::EXC_SINE);
  EXPECT_NEAR(s0.experiment.amplitude, 179.60512242, 1e-8);
  EXPECT_NEAR(s0.experiment.period_s, 1.0 / 60.0, 1e-15);
  EXPECT_EQ(s0.experiment.duration_s, 0.5);
  EXPECT_EQ(s0.experiment.load_step_admittance_s, 0.0);
  // 1-2: open-loop multisine 10*sum sin(2 pi f t), f in {10, 60, 100, 150, 200, 300} Hz, 1 s; K_iL by
  // feedback-path VRFT against T_diL = [C_f (z-1)/z + Y0] Td as the thesis prints it (eq. 41);
  // not guarded on its own. The first 0.1 s of both identification trials are not solved.
  const auto& s1 = rec.steps[1];
  EXPECT_EQ(s1.method, wire::TuningMethod::METHOD_FEEDBACK);
  EXPECT_EQ(s1.experiment.excitation, wire::ExcitationKind::EXC_MULTISINE);
  EXPECT_EQ(s1.experiment.amplitude, 10.0);
  EXPECT_EQ(s1.experiment.duration_s, 1.0);
  EXPECT_EQ(s1.experiment.tones_hz, (std::vector<double>{10, 60, 100, 150, 200, 300}));
  EXPECT_EQ(s1.loop_index, 0u);
  EXPECT_EQ(s1.excite_loop_index, 0u);
  EXPECT_FALSE(s1.guarded);  // judged with the resonant controller tuned for it, in steps 4-5
  // Loaded over the whole trial by the default 0.2 S (the thesis's Y0).
  EXPECT_EQ(s1.experiment.load_step_at_s, 0.0);
  EXPECT_EQ(s1.experiment.load_step_duration_s, 1.0);
  EXPECT_EQ(s1.experiment.load_step_admittance_s, 0.2);
  // |T_diL(e^jw)| at 60 Hz = |C_f (1 - e^-jw) + Y0| since Td = 1 there.
  const double w = 2.0 * std::numbers::pi * 60.0 / 21600.0;
  EXPECT_NEAR(std::abs(s1.td.freq_response(w)), std::abs(300e-6 * (1.0 - std::polar(1.0, -w)) + 0.2), 1e-9);
  EXPECT_EQ(s1.skip_initial_s, 0.1);
  // 3-4: second trial with the current loop closed, resonant VRFT with Td = k z (z-z0)^2/(z-p0)^4.
  const auto& s2 = rec.steps[2];
  EXPECT_EQ(s2.method, wire::TuningMethod::METHOD_STANDARD);
  EXPECT_EQ(s2.loop_index, 1u);
  EXPECT_TRUE(s2.zeros_in_right_half_disc);
  EXPECT_NEAR(std::abs(s2.td.freq_response(w)), 1.0, 1e-9);
  EXPECT_NEAR(std::arg(s2.td.freq_response(w)), 0.0, 1e-9);
  EXPECT_EQ(s2.guard_experiment.excitation, wire::ExcitationKind::EXC_SINE);
  EXPECT_TRUE(s2.guarded);
  ASSERT_TRUE(s2.guard_loop_index.has_value());
  EXPECT_EQ(*s2.guard_loop_index, 1u);
  EXPECT_EQ(s2.experiment.load_step_admittance_s, 0.2);
  EXPECT_EQ(s2.skip_initial_s, 0.1);
  // The guard's floor: (1 % of the 179.6 V peak)^2 over one 360-sample cycle, in V^2.
  EXPECT_NEAR(s2.guard_error_floor, 0.0001 * 179.60512242 * 179.60512242 * 360.0, 1e-6);
  // 5: load step 0 -> 0.2 S at 0.5 s and back at 2.7 s, RMS over one 60 Hz cycle against the
  // envelopes, the bridge voltage (the current loop's control) against the bus limits.
  const auto& s3 = rec.steps[3];
  EXPECT_EQ(s3.kind, StepKind::kValidate);
  EXPECT_TRUE(s3.envelope);
  EXPECT_EQ(s3.validates_step, 2u);
  EXPECT_EQ(s3.rms_window, 360u);
  EXPECT_EQ(s3.nominal_rms, 127.0);
  EXPECT_EQ(s3.experiment.excitation, wire::ExcitationKind::EXC_SINE);
  EXPECT_EQ(s3.experiment.load_step_at_s, 0.5);
  EXPECT_EQ(s3.experiment.load_step_duration_s, 2.2);
  EXPECT_EQ(s3.experiment.load_step_admittance_s, 0.2);
  EXPECT_NEAR(s3.experiment.duration_s, 4.9, 1e-12);
  ASSERT_TRUE(s3.bus_loop_index.has_value());
  EXPECT_EQ(*s3.bus_loop_index, 0u);
}

TEST(UpsRecipe, RejectsAVoltageLoopOfTheWrongClass) {
  const LoopConfig cur = simple_loop("current", wire::ControllerClass::CTRL_FEEDBACK_GAIN, 1.0 / 21600.0);
  const LoopConfig volt = simple_loop("voltage", wire::ControllerClass::CTRL_PI, 1.0 / 21600.0);
  wire::TuningRequest r;
  r.job_id = "u1";
  r.recipe = "ups";
  r.loop_ids = {"current", "voltage"};
  r.reference_model.params = {{"p0", 0.6}};
  try {
    make_recipe(r, {&cur, &volt});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "loop_ids[1]: loop 'voltage' hosts CTRL_PI, the recipe needs CTRL_RESONANT");
  }
}

// The generic and lpv recipes run the request's own closed-loop trial after a commit (an open-loop
// identification of a loop at an operating point has no reference to replay); without one the
// trial follows the experiment, and open-loop levels (inputs) do not become references.
TEST(GenericRecipe, GuardedTrialIsTheRequestsOwnWhenItNamesOne) {
  const LoopConfig loop = simple_loop("y", wire::ControllerClass::CTRL_PI, 0.1);
  wire::TuningRequest r;
  r.job_id = "g1";
  r.recipe = "generic";
  r.loop_ids = {"y"};
  r.controller_class = wire::ControllerClass::CTRL_PI;
  r.reference_model.model = {{0.4}, {1.0, -0.6}};
  r.experiment.excitation = wire::ExcitationKind::EXC_STEPS;
  r.experiment.amplitude = 1.0;
  r.experiment.period_s = 6.0;
  r.experiment.levels = {6.4, 4.5};
  const Recipe derived = make_recipe(r, {&loop});
  EXPECT_EQ(derived.steps.at(0).guard_experiment.excitation, wire::ExcitationKind::EXC_REF_STEPS);
  EXPECT_TRUE(derived.steps.at(0).guard_experiment.levels.empty());
  r.trial.excitation = wire::ExcitationKind::EXC_REF_STEPS;
  r.trial.amplitude = 1.0;
  r.trial.period_s = 10.0;
  r.trial.levels = {0.1, 0.16, 0.1};
  const Recipe own = make_recipe(r, {&loop});
  EXPECT_EQ(own.steps.at(0).guard_experiment.levels, r.trial.levels);
  EXPECT_EQ(own.steps.at(0).guard_experiment.period_s, 10.0);
  EXPECT_EQ(own.steps.at(0).experiment.levels, r.experiment.levels);
  // The trial keeps the experiment's abort limits and settle time unless it sets its own.
  r.experiment.output_limit = 0.5;
  r.experiment.max_saturation_s = 0.2;
  r.experiment.settle_s = 3.0;
  const wire::ExperimentDesign kept = make_recipe(r, {&loop}).steps.at(0).guard_experiment;
  EXPECT_EQ(kept.output_limit, 0.5);
  EXPECT_EQ(kept.max_saturation_s, 0.2);
  EXPECT_EQ(kept.settle_s, 3.0);
  r.trial.output_limit = 0.3;
  EXPECT_EQ(make_recipe(r, {&loop}).steps.at(0).guard_experiment.output_limit, 0.3);
}

TEST(GenericRecipe, RejectsAnOpenLoopTrialAndATrialForARecipeWithItsOwn) {
  const LoopConfig loop = simple_loop("y", wire::ControllerClass::CTRL_PI, 0.1);
  wire::TuningRequest r;
  r.job_id = "g1";
  r.recipe = "generic";
  r.loop_ids = {"y"};
  r.controller_class = wire::ControllerClass::CTRL_PI;
  r.reference_model.model = {{0.4}, {1.0, -0.6}};
  r.trial.excitation = wire::ExcitationKind::EXC_STEPS;
  r.trial.amplitude = 1.0;
  auto message = [&]() {
    try {
      make_recipe(r, {&loop});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(message(), "trial.excitation: the guarded trial runs closed loop (pulse_train, pulse_train_x5, sine or "
                       "ref_steps; got EXC_STEPS)");
  r.trial.excitation = wire::ExcitationKind::EXC_SINE;
  r.recipe = "ups";
  EXPECT_EQ(message(), "trial: the ups recipe designs its own trials (trial.amplitude must be 0)");
}

}  // namespace
}  // namespace sintonia::tuner

// ---------------------------------------------------------------------------------------------
// The bounds of sintonia/vrft/limits.h on a request: request_bounds_problem, which make_recipe
// runs first, names the field and the cap; a request at every cap passes.
#include <chrono>
#include <functional>

#include "sintonia/vrft/limits.h"

namespace sintonia::tuner {
namespace {

// A generic PI request on loop "y" (ts 0.1 s), within every bound.
wire::TuningRequest bounded_request() {
  wire::TuningRequest r;
  r.job_id = "job-1";
  r.recipe = "generic";
  r.loop_ids = {"y"};
  r.method = wire::TuningMethod::METHOD_STANDARD;
  r.controller_class = wire::ControllerClass::CTRL_PI;
  r.reference_model.kind = wire::ReferenceModelKind::REF_EXPLICIT;
  r.reference_model.model = {{0.4}, {1.0, -0.6}};
  r.experiment.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN;
  r.experiment.amplitude = 1.0;
  r.experiment_timeout_s = 60.0;
  r.job_timeout_s = 600.0;
  return r;
}

std::vector<double> coefficients(std::size_t n) {
  std::vector<double> c(n, 0.0);
  c[0] = 1.0;
  return c;
}

std::string recipe_error(const wire::TuningRequest& r, const LoopConfig& loop) {
  try {
    make_recipe(r, {&loop});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

struct BoundCase {
  const char* name;
  std::function<void(wire::TuningRequest&)> at_cap, over_cap;
  std::string message;
};

TEST(RequestBounds, EveryCapNamesItsFieldAndTheCapItselfPasses) {
  using Req = wire::TuningRequest;
  auto times = [](auto member, const char* field) {
    return BoundCase{field, [member](Req& r) { r.experiment.*member = 3600.0; },
                     [member](Req& r) { r.experiment.*member = 3601.0; },
                     std::string("experiment.") + field + ": 3601 s, at most 3600"};
  };
  using D = wire::ExperimentDesign;
  const std::vector<BoundCase> cases{
      {"job_id length", [](Req& r) { r.job_id = std::string(64, 'j'); }, [](Req& r) { r.job_id = std::string(65, 'j'); },
       "job_id: 65 characters, at most 64"},
      {"job_id characters", [](Req& r) { r.job_id = "A-z_0.9"; }, [](Req& r) { r.job_id = "a/../b"; },
       "job_id must be 1 to 64 characters from A-Z a-z 0-9 . _ -, the first a letter or a digit (got 'a/../b')"},
      {"job_id empty", [](Req& r) { r.job_id = "7"; }, [](Req& r) { r.job_id = ""; },
       "job_id must be 1 to 64 characters from A-Z a-z 0-9 . _ -, the first a letter or a digit (got '')"},
      {"job_id dot dot", [](Req& r) { r.job_id = "a.."; }, [](Req& r) { r.job_id = ".."; },
       "job_id must be 1 to 64 characters from A-Z a-z 0-9 . _ -, the first a letter or a digit (got '..')"},
      {"job_id option", [](Req& r) { r.job_id = "x-"; }, [](Req& r) { r.job_id = "-x"; },
       "job_id must be 1 to 64 characters from A-Z a-z 0-9 . _ -, the first a letter or a digit (got '-x')"},
      {"loop_ids", [](Req& r) { r.loop_ids.assign(8, "y"); }, [](Req& r) { r.loop_ids.assign(9, "y"); },
       "loop_ids: 9 loops, at most 8"},
      {"model num", [](Req& r) { r.reference_model.model.num = coefficients(64); },
       [](Req& r) { r.reference_model.model.num = coefficients(65); },
       "reference_model.model.num: 65 coefficients, at most 64"},
      {"model den", [](Req& r) { r.reference_model.model.den = coefficients(64); },
       [](Req& r) { r.reference_model.model.den = coefficients(65); },
       "reference_model.model.den: 65 coefficients, at most 64"},
      {"user_filter num", [](Req& r) { r.user_filter.num = coefficients(64); },
       [](Req& r) { r.user_filter.num = coefficients(65); }, "user_filter.num: 65 coefficients, at most 64"},
      {"user_filter den", [](Req& r) { r.user_filter.den = coefficients(64); },
       [](Req& r) { r.user_filter.den = coefficients(65); }, "user_filter.den: 65 coefficients, at most 64"},
      {"params", [](Req& r) { r.reference_model.params.assign(16, {"p0", 0.5}); },
       [](Req& r) { r.reference_model.params.assign(17, {"p0", 0.5}); },
       "reference_model.params: 17 parameters, at most 16"},
      {"delay", [](Req& r) { r.reference_model.params = {{"delay_samples", 61.0}}; },
       [](Req& r) { r.reference_model.params = {{"delay_samples", 1e9}}; },
       "reference_model.params.delay_samples must be an integer in [0, 61] (got 1e+09)"},
      {"delay negative", [](Req& r) { r.reference_model.params = {{"delay_samples", 0.0}}; },
       [](Req& r) { r.reference_model.params = {{"delay_samples", -1.0}}; },
       "reference_model.params.delay_samples must be an integer in [0, 61] (got -1)"},
      {"delay fraction", [](Req& r) { r.reference_model.params = {{"delay_samples", 2.0}}; },
       [](Req& r) { r.reference_model.params = {{"delay_samples", 2.5}}; },
       "reference_model.params.delay_samples must be an integer in [0, 61] (got 2.5)"},
      times(&D::duration_s, "duration_s"),
      times(&D::settle_s, "settle_s"),
      times(&D::period_s, "period_s"),
      times(&D::load_step_at_s, "load_step_at_s"),
      times(&D::load_step_duration_s, "load_step_duration_s"),
      times(&D::max_saturation_s, "max_saturation_s"),
      {"trial duration", [](Req& r) { r.trial.duration_s = 3600.0; }, [](Req& r) { r.trial.duration_s = 1e7; },
       "trial.duration_s: 1e+07 s, at most 3600"},
      {"tones", [](Req& r) { r.experiment.tones_hz.assign(64, 1.0); },
       [](Req& r) { r.experiment.tones_hz.assign(65, 1.0); }, "experiment.tones_hz: 65 tones, at most 64"},
      {"levels", [](Req& r) { r.experiment.levels.assign(10000, 1.0); },
       [](Req& r) { r.experiment.levels.assign(10001, 1.0); }, "experiment.levels: 10001 levels, at most 10000"},
      {"levels x period",
       [](Req& r) {
         r.experiment.excitation = wire::ExcitationKind::EXC_STEPS;
         r.experiment.levels.assign(100, 1.0);
         r.experiment.period_s = 36.0;
       },
       [](Req& r) {
         r.experiment.excitation = wire::ExcitationKind::EXC_STEPS;
         r.experiment.levels.assign(100, 1.0);
         r.experiment.period_s = 37.0;
       },
       "experiment.levels x experiment.period_s: 3700 s, at most 3600"},
      {"experiment timeout", [](Req& r) { r.experiment_timeout_s = 7200.0; },
       [](Req& r) { r.experiment_timeout_s = 7201.0; }, "experiment_timeout_s: 7201 s, at most 7200"},
      {"job timeout", [](Req& r) { r.job_timeout_s = 86400.0; }, [](Req& r) { r.job_timeout_s = 86401.0; },
       "job_timeout_s: 86401 s, at most 86400"},
  };
  EXPECT_EQ(request_bounds_problem(bounded_request()), "");
  const LoopConfig loop = simple_loop("y", wire::ControllerClass::CTRL_PI, 0.1);
  for (const auto& c : cases) {
    wire::TuningRequest at = bounded_request(), over = bounded_request();
    c.at_cap(at);
    c.over_cap(over);
    EXPECT_EQ(request_bounds_problem(at), "") << c.name;
    EXPECT_EQ(request_bounds_problem(over), c.message) << c.name;
    EXPECT_EQ(recipe_error(over, loop), c.message) << c.name;  // make_recipe refuses it first
  }
}

// The reproduction: an explicit Td of 5003 coefficients took the tuner into its roots (O(n^3),
// 646 MB). It is refused before anything reads it, whatever it holds.
TEST(RequestBounds, A5003CoefficientTdIsRefusedAtOnce) {
  const LoopConfig loop = simple_loop("y", wire::ControllerClass::CTRL_PI, 0.1);
  wire::TuningRequest r = bounded_request();
  r.reference_model.model = {{1.0}, coefficients(5003)};
  const auto t0 = std::chrono::steady_clock::now();
  const std::string why = recipe_error(r, loop);
  const auto ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(why, "reference_model.model.den: 5003 coefficients, at most 64");
  EXPECT_LT(ms, 100.0);
  r.reference_model.model = {coefficients(5003), coefficients(5004)};
  EXPECT_EQ(request_bounds_problem(r), "reference_model.model.num: 5003 coefficients, at most 64");
  // At the cap the model is taken, and quickly: Td = 0.5/z^63 (roots of a 63rd-order den).
  r.reference_model.model = {{0.5}, coefficients(64)};
  const auto t1 = std::chrono::steady_clock::now();
  const Recipe rec = make_recipe(r, {&loop});
  using Ms = std::chrono::duration<double, std::milli>;
  EXPECT_LT(Ms(std::chrono::steady_clock::now() - t1).count(), 100.0);
  EXPECT_EQ(rec.steps.at(0).td.relative_degree(), 63);
}

// Bounds that need the loop's ts_s: a designer's time constant in samples, each step's dataset.
TEST(RequestBounds, DesignerHorizonsAndDatasetSamplesAtTheLoopsTs) {
  const LoopConfig loop = simple_loop("y", wire::ControllerClass::CTRL_PI, 0.1);
  wire::TuningRequest r = bounded_request();
  r.reference_model.kind = wire::ReferenceModelKind::REF_SECOND_ORDER;
  r.reference_model.params = {{"settling_time_s", 1e5}};  // 10^6 samples: the cap
  EXPECT_EQ(recipe_error(r, loop), "");
  r.reference_model.params = {{"settling_time_s", 2e5}};
  EXPECT_EQ(recipe_error(r, loop), "reference_model.params.settling_time_s: 2e+06 samples of ts_s, at most 1e+06");
  r.reference_model.params = {{"settling_time_s", 1.0}, {"delay_samples", 61.0}};
  EXPECT_EQ(recipe_error(r, loop), "");
  r.reference_model.kind = wire::ReferenceModelKind::REF_QUADCOPTER_RATE;
  r.reference_model.params = {{"t_m_s", 1e9}};
  EXPECT_EQ(recipe_error(r, loop), "reference_model.params.t_m_s: 1e+10 samples of ts_s, at most 1e+06");
  // A live dataset of at most 10^6 samples: 3600 s at 1 ms is 3.6e6.
  const LoopConfig fast = simple_loop("y", wire::ControllerClass::CTRL_PI, 1e-3);
  r = bounded_request();
  r.experiment.duration_s = 1000.0;
  EXPECT_EQ(recipe_error(r, fast), "");
  r.experiment.duration_s = 3600.0;
  EXPECT_EQ(recipe_error(r, fast),
            "experiment.duration_s: step 'y: METHOD_STANDARD' at ts_s 0.001: 3.6e+06 samples, at most 1e+06");
  // The UPS's sine trials run at the period 1/f0_hz.
  const LoopConfig cur = simple_loop("current", wire::ControllerClass::CTRL_FEEDBACK_GAIN, 1.0 / 21600.0);
  const LoopConfig volt = simple_loop("voltage", wire::ControllerClass::CTRL_RESONANT, 1.0 / 21600.0);
  wire::TuningRequest u;
  u.job_id = "u1";
  u.recipe = "ups";
  u.loop_ids = {"current", "voltage"};
  u.reference_model.params = {{"p0", 0.6}, {"f0_hz", 1e-4}};
  try {
    make_recipe(u, {&cur, &volt});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "reference_model.params.f0_hz: its period: 10000 s, at most 3600");
  }
}

}  // namespace
}  // namespace sintonia::tuner
