#include "sintonia/controller/experiment_design.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

LoopSpec loop() {
  LoopSpec s;
  s.loop_id = "ups.voltage";
  s.structure = Structure::kP;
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
  EXPECT_EQ(none.start_settle, 100);  // one 0.1 s period at 1 ms to settle, then in phase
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
