#include "sintonia/controller/loop_core.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

LoopSpec pi_spec() {
  LoopSpec s;
  s.loop_id = "quad.roll.velocity";
  s.controller_class = ControllerClass::CTRL_PI;
  s.ts_s = 0.01;
  s.gain_names = {"rho", "varrho"};
  s.bounds = {{0.0, 10.0}, {0.0, 1.0}};
  s.u_min = -2.0;
  s.u_max = 2.0;
  return s;
}

// A first-order plant y(k+1) = a y(k) + b u(k), stepped by the tests.
struct Plant {
  double a = 0.9, b = 0.1, y = 0.0;
  double step(double u) { return y = a * y + b * u; }
};

class LoopCoreTest : public ::testing::Test {
 protected:
  GainBook book_{pi_spec(), {0.5, 0.05}};
  LoopCore core_{pi_spec(), book_.active()};

  std::shared_ptr<const GainVersion> commit(std::vector<double> v) {
    EXPECT_TRUE(book_.stage({"quad.roll.velocity", book_.active()->version, std::move(v)}).ok());
    EXPECT_TRUE(book_.commit().ok());
    return book_.active();
  }
};

TEST_F(LoopCoreTest, CommitAppliesExactlyAtTheNextStep) {
  for (int k = 0; k < 5; ++k) EXPECT_EQ(core_.step(1.0, 0.0).version, 1u);
  ASSERT_TRUE(core_.offer(commit({0.6, 0.06})));
  EXPECT_EQ(core_.active()->version, 1u);  // not before the boundary
  const LoopStep s = core_.step(1.0, 0.0);
  EXPECT_EQ(s.step, 5);
  EXPECT_EQ(s.version, 2u);
  EXPECT_TRUE(s.applied_commit);
  EXPECT_EQ(s.hash, book_.active()->hash);
  const LoopStep s2 = core_.step(1.0, 0.0);
  EXPECT_FALSE(s2.applied_commit);
  EXPECT_EQ(s2.version, 2u);
  EXPECT_EQ(std::vector<double>(core_.controller().gains().begin(), core_.controller().gains().end()),
            (std::vector<double>{0.6, 0.06}));
}

TEST_F(LoopCoreTest, LatestOfSeveralOffersWinsAndOldOnesAreRefused) {
  auto v2 = commit({0.6, 0.06});
  auto v3 = commit({0.7, 0.07});
  EXPECT_TRUE(core_.offer(v2));
  EXPECT_TRUE(core_.offer(v3));
  EXPECT_FALSE(core_.offer(v2));  // not newer than the pending one
  EXPECT_EQ(core_.step(0.0, 0.0).version, 3u);
  EXPECT_FALSE(core_.offer(v3));  // not newer than the one in use
}

TEST_F(LoopCoreTest, OfferRefusesSetsOfAnotherLoopOrShape) {
  auto other = std::make_shared<GainVersion>(*commit({0.6, 0.06}));
  other->loop_id = "quad.roll.angle";
  EXPECT_FALSE(core_.offer(other));
  auto shape = std::make_shared<GainVersion>(*book_.active());
  shape->values = {0.6};
  shape->version = 99;
  EXPECT_FALSE(core_.offer(shape));
  auto structure = std::make_shared<GainVersion>(*book_.active());
  structure->controller_class = ControllerClass::CTRL_PID;
  structure->version = 99;
  EXPECT_FALSE(core_.offer(structure));
  EXPECT_FALSE(core_.offer(nullptr));
  auto nan = std::make_shared<GainVersion>(*book_.active());
  nan->values = {NAN, 0.05};
  nan->version = 99;
  EXPECT_FALSE(core_.offer(nan));
  auto out_of_bounds = std::make_shared<GainVersion>(*book_.active());
  out_of_bounds->values = {50.0, 0.05};
  out_of_bounds->version = 99;
  EXPECT_FALSE(core_.offer(out_of_bounds));
  EXPECT_EQ(core_.step(0.0, 0.0).version, 1u);
}

TEST_F(LoopCoreTest, BumplessTransferKeepsTheIntegralState) {
  // Constant error e = 1: the PI output ramps by varrho per step. After a switch to
  // (rho', varrho') the velocity form gives u(k) = u(k−1) + rho'(e(k) − e(k−1)) + varrho' e(k),
  // i.e. a step of exactly varrho' = 0.2 — no jump to rho'·e + integral recomputed.
  double u_prev = 0.0;
  for (int k = 0; k < 50; ++k) u_prev = core_.step(1.0, 0.0).control_unclamped;
  EXPECT_NEAR(u_prev, 0.55 + 49 * 0.05, 1e-12);
  ASSERT_TRUE(core_.offer(commit({5.0, 0.2})));
  const LoopStep s = core_.step(1.0, 0.0);
  EXPECT_NEAR(s.control_unclamped - u_prev, 0.2, 1e-12);
}

TEST_F(LoopCoreTest, ClampsAndFlagsSaturation) {
  const LoopStep s = core_.step(10.0, 0.0);  // (0.5 + 0.05)·10 = 5.5 > u_max = 2
  EXPECT_NEAR(s.control_unclamped, 5.5, 1e-12);
  EXPECT_DOUBLE_EQ(s.control, 2.0);
  EXPECT_TRUE(s.saturated);
}

TEST_F(LoopCoreTest, OpenLoopExcitationReplacesUAndFinishes) {
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{0.5, -0.5}, {0.02, 0.01}, 0.01}, b);
  core_.start_experiment({"ol1", ExperimentKind::kOpenLoop, sig, AbortLimits{-5, 5, 0.1, 10.0}, false});
  const std::vector<double> expected = {0.5, 0.5, -0.5};
  for (int k = 0; k < 3; ++k) {
    const LoopStep s = core_.step(1.0, 0.0);
    EXPECT_DOUBLE_EQ(s.control, expected[static_cast<std::size_t>(k)]) << k;
    EXPECT_EQ(s.experiment, k < 2 ? ExperimentState::kRunning : ExperimentState::kFinished) << k;
  }
  EXPECT_FALSE(core_.experiment_running());
  std::string why;
  const ExperimentReport r = core_.experiment_report(&why);
  EXPECT_EQ(r.state, ExperimentState::kFinished);
  EXPECT_EQ(r.start_step, 0);
  EXPECT_EQ(r.end_step, 3);
  EXPECT_THAT(why, HasSubstr("finished at step 2"));
  EXPECT_EQ(core_.step(1.0, 0.0).experiment, ExperimentState::kIdle);
}

TEST_F(LoopCoreTest, LoadStepReportsItsAdmittanceOverItsSamples) {
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{0.5}, {0.05}, 0.01}, b);
  ExperimentPlan plan{"load1", ExperimentKind::kClosedLoop, sig, AbortLimits{-100, 100, 0.1, 10.0}, false};
  plan.load_from = 1;
  plan.load_to = 3;
  plan.load_admittance_s = 0.2;
  core_.start_experiment(std::move(plan));
  EXPECT_FALSE(core_.open_loop_experiment_running());  // closed loop: the levels above run on
  const std::vector<double> want = {0.0, 0.2, 0.2, 0.0, 0.0};
  for (std::size_t k = 0; k < want.size(); ++k) EXPECT_EQ(core_.step(0.0, 1.0).load_admittance_s, want[k]) << k;
  EXPECT_EQ(core_.step(0.0, 1.0).load_admittance_s, 0.0);  // idle
}

TEST_F(LoopCoreTest, OpenLoopExperimentIsReportedWhileItRuns) {
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{0.5}, {0.02}, 0.01}, b);
  core_.start_experiment({"ol2", ExperimentKind::kOpenLoop, sig, AbortLimits{-5, 5, 0.1, 10.0}, false});
  EXPECT_TRUE(core_.open_loop_experiment_running());
  core_.step(0.0, 0.0);
  EXPECT_TRUE(core_.open_loop_experiment_running());
  EXPECT_EQ(core_.step(0.0, 0.0).experiment, ExperimentState::kFinished);
  EXPECT_FALSE(core_.open_loop_experiment_running());
}

TEST_F(LoopCoreTest, EnvelopeAbortRestoresThePreExperimentLoop) {
  // Reference: the same loop without the experiment.
  LoopCore twin(pi_spec(), book_.active());
  for (int k = 0; k < 10; ++k) {
    core_.step(0.5, 0.1 * k);
    twin.step(0.5, 0.1 * k);
  }
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<SquareWave>(SquareWaveSpec{0.8, 0.04, 0.01, 1.0, 0.0}, b);
  core_.start_experiment({"sq", ExperimentKind::kOpenLoop, sig, AbortLimits{-1.0, 1.0, 0.5, 10.0}, false});
  // Measurements inside the envelope for 6 experiment samples, then 1.25 > 1 at sample 6.
  for (int j = 0; j < 6; ++j) {
    const LoopStep s = core_.step(0.5, 0.2);
    EXPECT_DOUBLE_EQ(s.control, (j % 4) < 2 ? 0.8 : -0.8) << j;
  }
  const LoopStep tripped = core_.step(0.5, 1.25);
  EXPECT_EQ(tripped.experiment, ExperimentState::kAborted);
  // Restored at once: this step's u is the controller's, continuing from its pre-experiment
  // state (it was frozen), exactly as the twin that never saw the experiment.
  EXPECT_DOUBLE_EQ(tripped.control, twin.step(0.5, 1.25).control);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(core_.step(0.5, 0.3).control, twin.step(0.5, 0.3).control);
  std::string why;
  const ExperimentReport r = core_.experiment_report(&why);
  EXPECT_EQ(r.state, ExperimentState::kAborted);
  EXPECT_EQ(r.decision.reason, AbortReason::kOutputEnvelope);
  EXPECT_EQ(r.decision.step, 6);
  EXPECT_EQ(r.start_step, 10);
  EXPECT_EQ(r.end_step, 16);
  EXPECT_EQ(r.restored_version, 1u);
  EXPECT_EQ(why, "output 1.25 outside envelope [-1, 1] at step 6");
}

TEST_F(LoopCoreTest, SaturationAbortInClosedLoopProfile) {
  // Closed-loop step profile of 1.5 with y held at 0: u = 0.55·1.5 ... grows past u_max = 2.
  ExperimentBounds b{2.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{1.5}, {1.0}, 0.01}, b);
  core_.start_experiment({"cl", ExperimentKind::kClosedLoop, sig, AbortLimits{-1.0, 1.0, 0.03, 10.0}, false});
  // PI on e = 1.5: u(j) = 1.5·(0.5 + 0.05(j+1)) = 0.825 + 0.075 j → > 2 from j = 16 (2.025).
  // Saturated samples 16, 17, 18, 19 → 4 > 3 allowed, seen at sample 20.
  int aborted_at = -1;
  for (int j = 0; j < 40; ++j) {
    const LoopStep s = core_.step(0.0, 0.0);
    if (s.experiment == ExperimentState::kRunning) {
      EXPECT_DOUBLE_EQ(s.reference, 1.5);
    }
    if (s.experiment == ExperimentState::kAborted) {
      aborted_at = j;
      EXPECT_DOUBLE_EQ(s.reference, 0.0);  // the external reference is back at once
      break;
    }
  }
  EXPECT_EQ(aborted_at, 20);
  std::string why;
  EXPECT_EQ(core_.experiment_report(&why).decision.reason, AbortReason::kSaturationTime);
  EXPECT_THAT(why, HasSubstr("in actuator saturation for 0.04 s (> max_saturation_s 0.03 s) at step 20"));
}

TEST_F(LoopCoreTest, CommitDuringAnExperimentAbortsIt) {
  ExperimentBounds b{2.0, 10.0};
  auto sig = std::make_shared<Sinusoid>(SinusoidSpec{0.5, 1.0, 0.01, 1.0, 0.0, 0.0}, b);
  core_.start_experiment({"sin", ExperimentKind::kClosedLoop, sig, AbortLimits{-1.0, 1.0, 1.0, 10.0}, false});
  for (int j = 0; j < 3; ++j) core_.step(0.0, 0.0);
  ASSERT_TRUE(core_.offer(commit({0.6, 0.06})));
  const LoopStep s = core_.step(0.0, 0.0);
  EXPECT_TRUE(s.applied_commit);
  EXPECT_EQ(s.experiment, ExperimentState::kAborted);
  EXPECT_EQ(core_.experiment_report().decision.reason, AbortReason::kGainsCommitted);
  EXPECT_EQ(core_.experiment_report().restored_version, 2u);
}

// A sine trial on a loop that follows the same sine (period 0.2 s = 20 steps): after 20 steps of
// settling it starts at the sample nearest the running reference's rising zero crossing, and the
// reference it uses continues the running one without a jump.
TEST_F(LoopCoreTest, SineTrialStartsInPhaseWithTheRunningSineAfterSettling) {
  const double two_pi = 2.0 * std::numbers::pi;
  auto running = [&](int k) { return 0.5 * std::sin(two_pi * (k - 3) / 20.0); };  // crosses at k = 3, 23, 43
  ExperimentBounds b{2.0, 10.0};
  ExperimentPlan plan{"sin", ExperimentKind::kClosedLoop,
                      std::make_shared<Sinusoid>(SinusoidSpec{0.5, 5.0, 0.01, 0.2, 0.0, 0.0}, b),
                      AbortLimits{-1.0, 1.0, 1.0, 10.0}, false};
  plan.settle_steps = 20;
  plan.start_wait_max = 20;
  core_.start_experiment(std::move(plan));
  int first = -1;
  for (int k = 0; k < 60 && first < 0; ++k) {
    const LoopStep s = core_.step(running(k), 0.0);
    if (s.experiment == ExperimentState::kRunning) first = k;
    else EXPECT_DOUBLE_EQ(s.reference, running(k)) << k;  // the loop runs normally meanwhile
  }
  EXPECT_EQ(first, 23);  // not 3: that crossing falls inside the settling
  EXPECT_EQ(core_.experiment_report().start_step, 23);
  for (int k = 24; k < 30; ++k) EXPECT_NEAR(core_.step(running(k), 0.0).reference, running(k), 1e-12) << k;
}

TEST_F(LoopCoreTest, SineTrialStartsAfterItsLongestWaitWithoutACrossing) {
  ExperimentBounds b{2.0, 10.0};
  ExperimentPlan plan{"sin", ExperimentKind::kClosedLoop,
                      std::make_shared<Sinusoid>(SinusoidSpec{0.5, 5.0, 0.01, 0.2, 0.0, 0.0}, b),
                      AbortLimits{-1.0, 1.0, 1.0, 10.0}, false};
  plan.settle_steps = 20;
  plan.start_wait_max = 20;
  core_.start_experiment(std::move(plan));
  int first = -1;
  for (int k = 0; k < 60 && first < 0; ++k)
    if (core_.step(1.0, 0.0).experiment == ExperimentState::kRunning) first = k;  // a constant reference
  EXPECT_EQ(first, 40);
}

TEST_F(LoopCoreTest, OperatorAbortAndRelativeOpenLoop) {
  for (int k = 0; k < 3; ++k) core_.step(1.0, 0.0);  // u = 0.55, 0.6, 0.65
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{0.1}, {1.0}, 0.01}, b);
  core_.start_experiment({"rel", ExperimentKind::kOpenLoop, sig, AbortLimits{-1.0, 1.0, 1.0, 10.0}, true});
  EXPECT_NEAR(core_.step(1.0, 0.0).control, 0.75, 1e-12);  // 0.65 + 0.1
  EXPECT_THROW(core_.start_experiment({"second", ExperimentKind::kOpenLoop, sig, AbortLimits{}, false}),
               std::invalid_argument);
  core_.request_abort();
  const LoopStep s = core_.step(1.0, 0.0);
  EXPECT_EQ(s.experiment, ExperimentState::kAborted);
  EXPECT_NEAR(s.control, 0.70, 1e-12);  // the frozen PI continues: 0.65 + varrho
  EXPECT_EQ(core_.experiment_report().decision.reason, AbortReason::kOperator);
}

TEST_F(LoopCoreTest, SettleRunsTheLoopAsItIsBeforeTheFirstExperimentSample) {
  LoopCore twin(pi_spec(), book_.active());  // the same loop without the experiment
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{-0.5}, {0.02}, 0.01}, b);
  ExperimentPlan plan{"settled", ExperimentKind::kOpenLoop, sig, AbortLimits{-5, 5, 0.1, 10.0}, false};
  plan.settle_steps = 3;
  core_.start_experiment(std::move(plan));
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(core_.experiment_running()) << k;            // the loop is busy ...
    EXPECT_FALSE(core_.open_loop_experiment_running()) << k;  // ... but still runs closed
    const LoopStep s = core_.step(1.0, 0.0);
    EXPECT_EQ(s.experiment, ExperimentState::kIdle) << k;
    EXPECT_DOUBLE_EQ(s.control, twin.step(1.0, 0.0).control) << k;  // 0.55, 0.6, 0.65
  }
  EXPECT_TRUE(core_.open_loop_experiment_running());
  LoopStep s = core_.step(1.0, 0.0);
  EXPECT_EQ(s.experiment, ExperimentState::kRunning);
  EXPECT_DOUBLE_EQ(s.control, -0.5);
  s = core_.step(1.0, 0.0);
  EXPECT_EQ(s.experiment, ExperimentState::kFinished);
  const ExperimentReport r = core_.experiment_report();
  EXPECT_EQ(r.start_step, 3);
  EXPECT_EQ(r.end_step, 5);
}

TEST_F(LoopCoreTest, AnAbortWhileSettlingEndsTheExperimentBeforeItsFirstSample) {
  LoopCore twin(pi_spec(), book_.active());
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{-0.5}, {0.02}, 0.01}, b);
  ExperimentPlan plan{"cut", ExperimentKind::kOpenLoop, sig, AbortLimits{-5, 5, 0.1, 10.0}, false};
  plan.settle_steps = 5;
  core_.start_experiment(std::move(plan));
  for (int k = 0; k < 2; ++k) EXPECT_DOUBLE_EQ(core_.step(1.0, 0.0).control, twin.step(1.0, 0.0).control);
  core_.request_abort();
  const LoopStep s = core_.step(1.0, 0.0);
  EXPECT_EQ(s.experiment, ExperimentState::kAborted);
  EXPECT_DOUBLE_EQ(s.control, twin.step(1.0, 0.0).control);  // the excitation never ran
  EXPECT_FALSE(core_.experiment_running());
  const ExperimentReport r = core_.experiment_report();
  EXPECT_EQ(r.state, ExperimentState::kAborted);
  EXPECT_EQ(r.decision.reason, AbortReason::kOperator);
  EXPECT_EQ(r.start_step, -1);
  ExperimentPlan negative{"neg", ExperimentKind::kOpenLoop, sig, AbortLimits{}, false};
  negative.settle_steps = -1;
  try {
    core_.start_experiment(std::move(negative));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("settle_steps must be >= 0 (got -1)"));
  }
}

TEST_F(LoopCoreTest, StartRejectsMismatchedSamplingPeriod) {
  ExperimentBounds b{1.0, 10.0};
  auto sig = std::make_shared<StepSequence>(StepSequenceSpec{{0.1}, {1.0}, 0.02}, b);
  try {
    core_.start_experiment({"ts", ExperimentKind::kOpenLoop, sig, AbortLimits{}, false});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("signal ts_s must equal the loop's ts_s 0.01 (got 0.02)"));
  }
  EXPECT_FALSE(core_.experiment_running());
}

TEST(LoopCore, ClosedLoopWithPlantConverges) {
  // PI on a first-order plant: the output settles on the reference.
  LoopSpec s = pi_spec();
  GainBook book(s, {0.5, 0.05});
  LoopCore core(s, book.active());
  Plant plant;
  double y = 0.0;
  for (int k = 0; k < 2000; ++k) y = plant.step(core.step(1.0, y).control);
  EXPECT_NEAR(y, 1.0, 1e-9);
}

TEST(LoopCore, FeedbackGainLoopSubtractsKTimesMeasurement) {
  LoopSpec s;
  s.loop_id = "ups.current";
  s.controller_class = ControllerClass::CTRL_FEEDBACK_GAIN;
  s.ts_s = 1.0 / 21600.0;
  s.gain_names = {"k_il"};
  s.bounds = {{0.0, 10.0}};
  s.u_min = -260.0;
  s.u_max = 260.0;
  GainBook book(s, {3.955});
  LoopCore core(s, book.active());
  EXPECT_NEAR(core.step(100.0, 2.0).control, 100.0 - 3.955 * 2.0, 1e-12);
}

TEST(LoopCore, LpvPidUsesTheScheduleValue) {
  LoopSpec s;
  s.loop_id = "lpv.case1";
  s.controller_class = ControllerClass::CTRL_LPV_PID;
  s.ts_s = 0.2;
  s.lpv_degree = 1;
  s.gain_names = {"t00", "t01", "t10", "t11", "t20", "t21"};
  s.bounds.assign(6, GainBound{-20.0, 20.0});
  s.u_min = -100.0;
  s.u_max = 100.0;
  // Thesis 001 case 1 Θ; at the first step only b_0(p) = Θ00 + Θ01 p multiplies e(0).
  GainBook book(s, {4.391, -0.3075, -8.600, 1.487, 4.384, -1.178});
  LoopCore a(s, book.active()), b(s, book.active());
  EXPECT_NEAR(a.step(1.0, 0.0, 0.6).control, 4.391 - 0.3075 * 0.6, 1e-12);
  EXPECT_NEAR(b.step(1.0, 0.0, 1.4).control, 4.391 - 0.3075 * 1.4, 1e-12);
}

}  // namespace
}  // namespace sintonia::controller
