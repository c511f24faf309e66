#include "sintonia/controller/cascade.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {
namespace {

constexpr double kTs = 0.0041;  // thesis 000 sampling period

LoopSpec level(const char* id, ControllerClass s, std::vector<std::string> names, double u_lim) {
  LoopSpec spec;
  spec.loop_id = id;
  spec.controller_class = s;
  spec.ts_s = kTs;
  spec.bounds.assign(names.size(), GainBound{-100.0, 100.0});
  spec.gain_names = std::move(names);
  spec.u_min = -u_lim;
  spec.u_max = u_lim;
  return spec;
}

LoopCore make_core(const LoopSpec& spec, std::vector<double> v) {
  GainBook book(spec, std::move(v));
  return LoopCore(spec, book.active());
}

// Thesis 000 simulation gains: C1 = 0.08970, C2 = 5.1049, C3 = 0.2361 + 0.001273 z/(z − 1).
QuadRollCascade thesis_cascade() {
  return QuadRollCascade(make_core(level("quad.roll.rate", ControllerClass::CTRL_P, {"kp"}, 1.0), {0.08970}),
                         make_core(level("quad.roll.angle", ControllerClass::CTRL_P, {"kp"}, 10.0), {5.1049}),
                         make_core(level("quad.roll.velocity", ControllerClass::CTRL_PI, {"rho", "varrho"}, 0.5),
                                   {0.2361, 0.001273}));
}

// Roll-axis model of docs/methods.md §2: τ' = (u − τ)/T_m, φ'' = b τ, v' = g φ − (k_drag/m) v,
// integrated with 41 Euler sub-steps per sample.
struct RollPlant {
  double tau = 0, rate = 0, angle = 0, vel = 0;
  void step(double u) {
    const double h = kTs / 41.0;
    for (int i = 0; i < 41; ++i) {
      const double dtau = (u - tau) / 0.0136, drate = 176.0 * tau, dangle = rate, dvel = 9.81 * angle - 0.244 * vel;
      tau += h * dtau;
      rate += h * drate;
      angle += h * dangle;
      vel += h * dvel;
    }
  }
  QuadRollMeasurements y() const { return {rate, angle, vel}; }
};

TEST(QuadRollCascade, PositionModeChainsTheLevelsAndPublishesEachOne) {
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  plant.rate = 0.01;
  plant.angle = 0.02;
  plant.vel = 0.3;
  const QuadRollStep s = c.step(FlightMode::kPosition, 1.0, plant.y());
  ASSERT_TRUE(s.velocity.active && s.angle.active && s.rate.active);
  // Velocity PI on e = 0.7: u = (0.2361 + 0.001273)·0.7.
  EXPECT_NEAR(s.velocity.control, 0.7 * (0.2361 + 0.001273), 1e-12);
  EXPECT_DOUBLE_EQ(s.velocity.reference, 1.0);
  EXPECT_DOUBLE_EQ(s.velocity.measurement, 0.3);
  // Each outer control output is the next level's reference.
  EXPECT_DOUBLE_EQ(s.angle.reference, s.velocity.control);
  EXPECT_NEAR(s.angle.control, 5.1049 * (s.velocity.control - 0.02), 1e-12);
  EXPECT_DOUBLE_EQ(s.rate.reference, s.angle.control);
  EXPECT_NEAR(s.rate.control, 0.08970 * (s.angle.control - 0.01), 1e-12);
  EXPECT_DOUBLE_EQ(s.motor_command, s.rate.control);
  EXPECT_EQ(s.velocity.version, 1u);
}

TEST(QuadRollCascade, ModesSwitchOffTheOuterLevels) {
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  QuadRollStep s = c.step(FlightMode::kRate, 0.5, plant.y());
  EXPECT_FALSE(s.velocity.active);
  EXPECT_FALSE(s.angle.active);
  EXPECT_DOUBLE_EQ(s.rate.reference, 0.5);
  EXPECT_NEAR(s.motor_command, 0.08970 * 0.5, 1e-12);
  s = c.step(FlightMode::kStabilized, 0.1, plant.y());
  EXPECT_FALSE(s.velocity.active);
  EXPECT_TRUE(s.angle.active);
  EXPECT_DOUBLE_EQ(s.angle.reference, 0.1);
  EXPECT_EQ(c.velocity().steps(), 0);  // never stepped while switched off
}

TEST(QuadRollCascade, StabilizedModeTracksTheAngleReference) {
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  for (int k = 0; k < 1000; ++k) plant.step(c.step(FlightMode::kStabilized, 0.1, plant.y()).motor_command);
  EXPECT_NEAR(plant.angle, 0.1, 1e-4);  // P ← P on an integrating plant: no steady error
  EXPECT_NEAR(plant.rate, 0.0, 1e-4);
}

TEST(QuadRollCascade, PositionModeTracksTheVelocityReference) {
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  for (int k = 0; k < 20000; ++k) plant.step(c.step(FlightMode::kPosition, 1.0, plant.y()).motor_command);  // 82 s
  EXPECT_NEAR(plant.vel, 1.0, 1e-3);  // the PI removes the drag's steady error
}

TEST(QuadRollCascade, SwitchToPositionIsBumpless) {
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  // Hover at a 0.05 rad angle in stabilized mode, then hand over to the velocity loop with the
  // velocity reference equal to the current velocity: the angle reference continues from 0.05.
  for (int k = 0; k < 500; ++k) plant.step(c.step(FlightMode::kStabilized, 0.05, plant.y()).motor_command);
  const QuadRollStep s = c.step(FlightMode::kPosition, plant.vel, plant.y());
  EXPECT_NEAR(s.angle.reference, 0.05, 1e-12);
}

TEST(QuadRollCascade, PulseTrainOnTheAngleLevelIsPublishedAsThatLevelsReference) {
  // Trial 1/2 of thesis 000 §3.3: the pulse train on the roll-angle reference in stabilized mode.
  // The angle level publishes the pulse as its reference, the rate level the angle output as its
  // reference: the data each level's VRFT needs.
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  auto sig = std::make_shared<PulseTrain>(quad_pulse_train_spec(0.1, kTs), ExperimentBounds{0.2, 60.0});
  c.angle().start_experiment({"trial1", ExperimentKind::kClosedLoop, sig, AbortLimits{-0.5, 0.5, 0.5, 60.0}, false});
  double max_angle = 0.0;
  for (std::int64_t k = 0; k < sig->length(); ++k) {
    const QuadRollStep s = c.step(FlightMode::kStabilized, 0.0, plant.y());
    ASSERT_DOUBLE_EQ(s.angle.reference, sig->value(k)) << k;
    ASSERT_DOUBLE_EQ(s.rate.reference, s.angle.control) << k;
    ASSERT_EQ(s.angle.experiment, k + 1 < sig->length() ? ExperimentState::kRunning : ExperimentState::kFinished);
    plant.step(s.motor_command);
    max_angle = std::max(max_angle, std::abs(plant.angle));
  }
  EXPECT_GT(max_angle, 0.09);  // the loop follows the 0.1 rad pulses
  EXPECT_LT(max_angle, 0.5);
  EXPECT_DOUBLE_EQ(c.step(FlightMode::kStabilized, 0.0, plant.y()).angle.reference, 0.0);  // back to the pilot's
}

TEST(QuadRollCascade, LevelsAboveATrialAreHeldSoTheyDoNotWindUp) {
  // Position mode, a pulse train on the angle reference: the velocity level drives nothing while
  // the trial lasts. Stepped on its error it would wind up (the plant drifts at several m/s) and
  // throw the cascade into a long saturated transient once the trial hands the reference back.
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  auto sig = std::make_shared<PulseTrain>(quad_pulse_train_spec(0.2, kTs), ExperimentBounds{0.3, 60.0});
  c.angle().start_experiment({"trial1", ExperimentKind::kClosedLoop, sig, AbortLimits{-0.5, 0.5, 0.5, 60.0}, false});
  double max_vel = 0.0, max_vel_u = 0.0;
  for (std::int64_t k = 0; k < sig->length(); ++k) {
    const QuadRollStep s = c.step(FlightMode::kPosition, 0.0, plant.y());
    ASSERT_DOUBLE_EQ(s.angle.reference, sig->value(k)) << k;
    plant.step(s.motor_command);
    max_vel = std::max(max_vel, std::abs(plant.vel));
    if (k > 0) max_vel_u = std::max(max_vel_u, std::abs(s.velocity.control));
  }
  EXPECT_GT(max_vel, 1.0);     // the trial moves the quad
  EXPECT_LT(max_vel_u, 1e-9);  // the held velocity PI keeps its (zero) pre-trial output
  const QuadRollStep after = c.step(FlightMode::kPosition, 0.0, plant.y());
  EXPECT_LT(std::abs(after.velocity.control), 0.5);  // not saturated once the trial is over
}

TEST(QuadRollCascade, SwitchingALevelOffAbortsItsExperiment) {
  QuadRollCascade c = thesis_cascade();
  RollPlant plant;
  auto sig = std::make_shared<PulseTrain>(quad_pulse_train_x5_spec(0.3, kTs), ExperimentBounds{0.5, 60.0});
  c.velocity().start_experiment({"trial4", ExperimentKind::kClosedLoop, sig, AbortLimits{-5.0, 5.0, 1.0, 60.0}, false});
  for (int k = 0; k < 10; ++k) {
    const QuadRollStep s = c.step(FlightMode::kPosition, 0.0, plant.y());
    ASSERT_EQ(s.velocity.experiment, ExperimentState::kRunning);
    plant.step(s.motor_command);
  }
  EXPECT_EQ(c.step(FlightMode::kStabilized, 0.0, plant.y()).velocity.experiment, ExperimentState::kAborted);
  EXPECT_FALSE(c.velocity().experiment_running());
  std::string why;
  EXPECT_EQ(c.velocity().experiment_report(&why).decision.reason, AbortReason::kLevelSwitchedOff);
  EXPECT_EQ(why, "the flight mode switched this level off at step 10");
}

TEST(UpsVoltageCascade, InnerCurrentGainInTheFeedbackPath) {
  LoopSpec v = level("ups.voltage", ControllerClass::CTRL_RESONANT, {"r0", "r1", "r2"}, 1e4);
  v.ts_s = 1.0 / 21600.0;
  v.resonant_f0_hz = 60.0;
  v.resonant_num_poles = 2;
  LoopSpec i = level("ups.current", ControllerClass::CTRL_FEEDBACK_GAIN, {"k_il"}, 260.0);
  i.ts_s = v.ts_s;
  UpsVoltageCascade c(make_core(v, {0.5, -0.9, 0.41}), make_core(i, {3.955}));
  control::ResonantController twin(2, 60.0, 21600.0, {0.5, -0.9, 0.41});
  for (int k = 0; k < 20; ++k) {
    const double ref = 127.0 * std::sqrt(2.0) * std::sin(2.0 * M_PI * 60.0 * k / 21600.0);
    const UpsMeasurements y{0.3 * k, 0.05 * k};
    const UpsStep s = c.step(ref, y);
    const double uc = twin.step(ref - y.voltage_v);
    EXPECT_NEAR(s.voltage.control, uc, 1e-9) << k;
    EXPECT_DOUBLE_EQ(s.current.reference, s.voltage.control);
    EXPECT_DOUBLE_EQ(s.current.measurement, 0.05 * k);
    EXPECT_NEAR(s.inverter_voltage_v, std::clamp(uc - 3.955 * 0.05 * k, -260.0, 260.0), 1e-9) << k;
  }
}

TEST(UpsVoltageCascade, RejectsAnInnerLevelThatIsNotAFeedbackGain) {
  LoopSpec v = level("ups.voltage", ControllerClass::CTRL_P, {"kp"}, 1e4);
  EXPECT_THROW(UpsVoltageCascade(make_core(v, {1.0}), make_core(v, {1.0})), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::controller
