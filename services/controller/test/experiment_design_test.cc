#include "sintonia/controller/experiment_design.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/wire_design.h"

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

LoopSpec loop() {
  LoopSpec s;
  s.loop_id = "ups.voltage";
  s.controller_class = ControllerClass::CTRL_P;
  s.ts_s = 0.001;
  s.gain_names = {"kp"};
  s.bounds = {{0.0, 10.0}};
  s.u_min = -260.0;
  s.u_max = 260.0;
  return s;
}

const ExperimentBounds kBounds{100.0, 30.0};

std::string message_of(const ExperimentDesign& d) {
  try {
    make_experiment_plan("x", d, loop(), kBounds);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(ExperimentDesign, MultiSineIsOpenLoopWithTheGivenTones) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kMultiSine;
  d.amplitude = 10.0;
  d.tones_hz = {10.0, 60.0};
  d.duration_s = 1.0;
  d.output_limit = 200.0;
  d.max_saturation_s = 0.01;
  const ExperimentPlan p = make_experiment_plan("ms", d, loop(), kBounds);
  EXPECT_EQ(p.kind, ExperimentKind::kOpenLoop);
  EXPECT_EQ(p.signal->length(), 1000);
  EXPECT_NEAR(p.signal->value(5), 10.0 * (std::sin(2 * M_PI * 10 * 0.005) + std::sin(2 * M_PI * 60 * 0.005)), 1e-12);
  EXPECT_DOUBLE_EQ(p.limits.output_min, -200.0);
  EXPECT_DOUBLE_EQ(p.limits.output_max, 200.0);
  EXPECT_DOUBLE_EQ(p.limits.max_saturation_s, 0.01);
  EXPECT_DOUBLE_EQ(p.limits.max_duration_s, 1.0);
}

TEST(ExperimentDesign, PrbsOrderCoversTheExperiment) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kPrbs;
  d.amplitude = 1.0;
  d.period_s = 0.003;  // hold 3 samples
  d.duration_s = 2.0;  // 2000 samples → (2^n − 1)·3 ≥ 2000 → n = 10 (3069)
  d.seed = 5;
  const ExperimentPlan p = make_experiment_plan("prbs", d, loop(), kBounds);
  const auto* prbs = dynamic_cast<const Prbs*>(p.signal.get());
  ASSERT_NE(prbs, nullptr);
  EXPECT_EQ(prbs->period_draws(), 1023);
  EXPECT_DOUBLE_EQ(p.signal->value(0), p.signal->value(2));  // held
}

TEST(ExperimentDesign, ReferenceStepsAlternateAroundTheOffset) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kRefSteps;
  d.amplitude = 0.5;
  d.offset = 1.0;
  d.period_s = 0.002;
  d.duration_s = 0.005;
  const ExperimentPlan p = make_experiment_plan("st", d, loop(), kBounds);
  EXPECT_EQ(p.kind, ExperimentKind::kClosedLoop);
  const std::vector<double> expected = {1.5, 1.5, 0.5, 0.5, 1.5};
  ASSERT_EQ(p.signal->length(), 5);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(p.signal->value(k), expected[static_cast<std::size_t>(k)]) << k;
}

TEST(ExperimentDesign, StepsFollowGivenLevelsInOrder) {
  // offset + amplitude * levels[i], two samples each; duration 0 runs the whole sequence.
  ExperimentDesign d;
  d.excitation = ExcitationKind::kSteps;
  d.amplitude = 2.0;
  d.offset = 1.0;
  d.period_s = 0.002;
  d.levels = {0.5, 3.0, -1.0};
  const ExperimentPlan p = make_experiment_plan("lv", d, loop(), kBounds);
  EXPECT_EQ(p.kind, ExperimentKind::kOpenLoop);
  const std::vector<double> expected = {2.0, 2.0, 7.0, 7.0, -1.0, -1.0};
  ASSERT_EQ(p.signal->length(), 6);
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(p.signal->value(k), expected[static_cast<std::size_t>(k)]) << k;
  // A duration cuts the sequence; closed loop drives the reference the same way.
  d.excitation = ExcitationKind::kRefSteps;
  d.duration_s = 0.003;
  const ExperimentPlan cut = make_experiment_plan("lv", d, loop(), kBounds);
  EXPECT_EQ(cut.kind, ExperimentKind::kClosedLoop);
  ASSERT_EQ(cut.signal->length(), 3);
  EXPECT_DOUBLE_EQ(cut.signal->value(2), 7.0);
}

TEST(ExperimentDesign, LevelRejectionsNameTheField) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kSteps;
  d.amplitude = 1.0;
  d.period_s = 0.002;
  d.levels = {0.5, 3.0};
  ExperimentDesign bad = d;
  bad.duration_s = 0.005;
  EXPECT_EQ(message_of(bad), "duration_s must be at most levels × period_s (4 samples) (got 0.005)");
  bad = d;
  bad.levels[1] = NAN;
  EXPECT_EQ(message_of(bad), "levels[1] must be finite (got nan)");
  bad = d;
  bad.duration_s = -1.0;
  EXPECT_EQ(message_of(bad), "duration_s must be finite and >= 0 (0: the whole sequence of levels) (got -1)");
  bad = d;
  bad.excitation = ExcitationKind::kSquare;
  bad.duration_s = 1.0;
  EXPECT_EQ(message_of(bad), "levels must be empty except for steps and ref_steps (got 2 levels)");
  bad = d;
  bad.levels = {0.5, 150.0};
  EXPECT_THAT(message_of(bad), HasSubstr("max_amplitude = 100"));
}

TEST(ExperimentDesign, PulseTrainsAreClosedLoopAndNoLimitMeansNone) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kPulseTrainX5;
  d.amplitude = 0.2;
  LoopSpec l = loop();
  l.ts_s = 0.0041;
  const ExperimentPlan p = make_experiment_plan("p5", d, l, ExperimentBounds{1.0, 60.0});
  EXPECT_EQ(p.kind, ExperimentKind::kClosedLoop);
  EXPECT_EQ(p.signal->length(), 2 * (2439 + 1220 + 610 + 305));
  // No envelope and no saturation limit: a huge output and permanent saturation never trip.
  ExperimentSupervisor sup(p.limits, l.ts_s, p.signal->length());
  for (int k = 0; k < 100; ++k) ASSERT_EQ(sup.observe(k, 1e12, true).verdict, Verdict::kContinue) << k;
}

TEST(ExperimentDesign, LoadStepIsPlacedInExperimentSamples) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kSine;
  d.amplitude = 10.0;
  d.period_s = 0.1;
  d.duration_s = 1.0;
  const ExperimentPlan none = make_experiment_plan("x", d, loop(), kBounds);
  EXPECT_EQ(none.load_admittance_s, 0.0);
  EXPECT_EQ(none.settle_steps, 100);  // one 0.1 s period at 1 ms to settle, then in phase
  EXPECT_EQ(none.start_wait_max, 100);
  d.load_step_at_s = 0.25;
  d.load_step_duration_s = 0.5;
  d.load_step_admittance_s = 0.2;
  const ExperimentPlan p = make_experiment_plan("x", d, loop(), kBounds);  // ts 1 ms
  EXPECT_EQ(p.load_from, 250);
  EXPECT_EQ(p.load_to, 750);
  EXPECT_EQ(p.load_admittance_s, 0.2);
}

TEST(ExperimentDesign, LoadStepRejectionsNameTheField) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kSine;
  d.amplitude = 10.0;
  d.period_s = 0.1;
  d.duration_s = 1.0;
  d.load_step_at_s = 0.25;
  d.load_step_duration_s = 0.5;
  ExperimentDesign bad = d;
  bad.load_step_admittance_s = -0.2;
  EXPECT_THAT(message_of(bad), HasSubstr("load_step_admittance_s must be finite and >= 0 (0 = no load step)"));
  bad = d;
  bad.load_step_admittance_s = 0.2;
  bad.load_step_duration_s = 0.0;
  EXPECT_THAT(message_of(bad), HasSubstr("load_step_duration_s must be finite and > 0"));
  bad.load_step_duration_s = 0.8;
  EXPECT_THAT(message_of(bad), HasSubstr("load_step_duration_s must be such that the load step ends within the experiment (1 s)"));
  bad.load_step_duration_s = 0.5;
  bad.load_step_at_s = NAN;
  EXPECT_THAT(message_of(bad), HasSubstr("load_step_at_s must be finite and >= 0"));
}

TEST(ExperimentDesign, SettleTimeIsCountedInSamplesAndBounded) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kRefSteps;
  d.amplitude = 10.0;
  d.period_s = 0.1;
  d.duration_s = 1.0;
  EXPECT_EQ(make_experiment_plan("x", d, loop(), kBounds).settle_steps, 0);
  d.settle_s = 0.0125;
  EXPECT_EQ(make_experiment_plan("x", d, loop(), kBounds).settle_steps, 13);  // round(12.5) at ts 1 ms
  EXPECT_EQ(make_experiment_plan("x", d, loop(), kBounds).start_wait_max, 0);
  // A sine settles at least one period (0.1 s), longer when asked.
  d.excitation = ExcitationKind::kSine;
  EXPECT_EQ(make_experiment_plan("x", d, loop(), kBounds).settle_steps, 100);
  d.settle_s = 0.25;
  EXPECT_EQ(make_experiment_plan("x", d, loop(), kBounds).settle_steps, 250);
  for (double bad : {-0.001, 30.5, static_cast<double>(NAN)}) {
    d.settle_s = bad;
    EXPECT_THAT(message_of(d), HasSubstr("settle_s must be finite, >= 0 and at most the loop's max_duration_s 30"))
        << bad;
  }
}

TEST(ExperimentDesign, FromTheWireFieldForField) {
  wire::ExperimentDesign w;
  w.excitation = wire::ExcitationKind::EXC_PRBS;
  w.amplitude = 1.5;
  w.offset = -0.25;
  w.duration_s = 3.0;
  w.period_s = 0.02;
  w.tones_hz = {10.0, 60.0};
  w.seed = 7;
  w.output_limit = 2.5;
  w.max_saturation_s = 0.1;
  w.load_step_at_s = 0.5;
  w.load_step_duration_s = 1.0;
  w.load_step_admittance_s = 0.2;
  w.settle_s = 0.75;
  w.levels = {1.0, -0.5};
  const ExperimentDesign c = design_from_wire(w);
  EXPECT_EQ(c.excitation, ExcitationKind::kPrbs);
  EXPECT_EQ(c.amplitude, 1.5);
  EXPECT_EQ(c.offset, -0.25);
  EXPECT_EQ(c.duration_s, 3.0);
  EXPECT_EQ(c.period_s, 0.02);
  EXPECT_EQ(c.tones_hz, (std::vector<double>{10.0, 60.0}));
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.output_limit, 2.5);
  EXPECT_EQ(c.max_saturation_s, 0.1);
  EXPECT_EQ(c.load_step_at_s, 0.5);
  EXPECT_EQ(c.load_step_duration_s, 1.0);
  EXPECT_EQ(c.load_step_admittance_s, 0.2);
  EXPECT_EQ(c.settle_s, 0.75);
  EXPECT_EQ(c.levels, (std::vector<double>{1.0, -0.5}));
  w.excitation = static_cast<wire::ExcitationKind>(8);
  try {
    design_from_wire(w);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "design.excitation is not a known ExcitationKind (got 8)");
  }
}

TEST(ExperimentDesign, RejectionsNameTheField) {
  ExperimentDesign d;
  d.excitation = ExcitationKind::kSquare;
  d.amplitude = 1.0;
  d.period_s = 0.01;
  d.duration_s = 1.0;
  ExperimentDesign bad = d;
  bad.amplitude = NAN;
  EXPECT_THAT(message_of(bad), HasSubstr("amplitude must be finite and > 0"));
  bad = d;
  bad.amplitude = 150.0;
  EXPECT_THAT(message_of(bad), HasSubstr("must be <= max_amplitude = 100"));
  bad = d;
  bad.duration_s = 31.0;
  EXPECT_THAT(message_of(bad), HasSubstr("duration_s must be in (0, max_duration_s = 30]"));
  bad = d;
  bad.output_limit = -1.0;
  EXPECT_THAT(message_of(bad), HasSubstr("output_limit must be finite and >= 0"));
  bad = d;
  bad.excitation = ExcitationKind::kMultiSine;
  bad.tones_hz = {700.0};
  EXPECT_THAT(message_of(bad), HasSubstr("tones_hz[0] must be in (0, 500)"));
  bad = d;
  bad.excitation = ExcitationKind::kSine;
  bad.period_s = 0.0;
  EXPECT_THAT(message_of(bad), HasSubstr("period_s must be finite and > 0"));
}

}  // namespace
}  // namespace sintonia::controller
