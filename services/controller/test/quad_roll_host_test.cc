// QuadRollHost: the daemon's flight-mode switch over hosted loops runs exactly the pure
// QuadRollCascade (same numbers, bit for bit), switches at the sample boundary after a request,
// and resumes an outer level bumplessly.
#include "sintonia/controller/quad_roll_host.h"

#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {
namespace {

constexpr double kTs = 0.0041;  // thesis 000 sampling period

HostedLoopConfig level(const char* id, ControllerClass s, std::vector<std::string> names, std::vector<double> initial,
                       double u_lim) {
  HostedLoopConfig c;
  c.spec.loop_id = id;
  c.spec.controller_class = s;
  c.spec.ts_s = kTs;
  c.spec.bounds.assign(names.size(), GainBound{-100.0, 100.0});
  c.spec.gain_names = std::move(names);
  c.spec.u_min = -u_lim;
  c.spec.u_max = u_lim;
  c.initial_values = std::move(initial);
  c.experiment_bounds = {0.5, 60.0};
  return c;
}

// Thesis 000 simulation gains: C1 = 0.08970, C2 = 5.1049, C3 = 0.2361 + 0.001273 z/(z − 1).
const HostedLoopConfig kRate = level("quad.rate", ControllerClass::CTRL_P, {"kp"}, {0.08970}, 1.0);
const HostedLoopConfig kAngle = level("quad.angle", ControllerClass::CTRL_P, {"kp"}, {5.1049}, 10.0);
const HostedLoopConfig kVelocity = level("quad.velocity", ControllerClass::CTRL_PI, {"rho", "varrho"}, {0.2361, 0.001273}, 0.5);

LoopCore core_of(const HostedLoopConfig& c) {
  GainBook book(c.spec, c.initial_values);
  return LoopCore(c.spec, book.active());
}

// Roll-axis model of docs/methods.md §2 (as in cascade_test.cc): 41 Euler sub-steps per sample.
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

struct HostedCascade {
  LoopHost rate{kRate, nullptr}, angle{kAngle, nullptr}, velocity{kVelocity, nullptr};
  QuadRollHost host{rate, angle, velocity, FlightMode::kPosition};
};

void expect_same(const LevelSignals& got, const LevelSignals& want, const char* level, int k) {
  EXPECT_EQ(got.active, want.active) << level << " step " << k;
  EXPECT_EQ(got.reference, want.reference) << level << " step " << k;
  EXPECT_EQ(got.control, want.control) << level << " step " << k;
  EXPECT_EQ(got.measurement, want.measurement) << level << " step " << k;
  EXPECT_EQ(got.version, want.version) << level << " step " << k;
  EXPECT_EQ(got.experiment, want.experiment) << level << " step " << k;
}

TEST(QuadRollHost, RunsThePureCascadeSampleForSampleAcrossModeSwitches) {
  auto hosted = std::make_unique<HostedCascade>();
  QuadRollCascade pure(core_of(kRate), core_of(kAngle), core_of(kVelocity));
  RollPlant hosted_plant, pure_plant;
  // position (velocity reference 0.5 m/s) → stabilized (angle 0.05 rad) → rate (0.2 rad/s) → position.
  struct Phase {
    int from;
    FlightMode mode;
    double pilot;
  };
  const std::vector<Phase> phases{{0, FlightMode::kPosition, 0.5},
                                  {400, FlightMode::kStabilized, 0.05},
                                  {800, FlightMode::kRate, 0.2},
                                  {1000, FlightMode::kPosition, 0.5}};
  std::size_t p = 0;
  for (int k = 0; k < 1500; ++k) {
    if (p + 1 < phases.size() && k == phases[p + 1].from) {
      ++p;
      hosted->host.request_mode(phases[p].mode);  // between samples, as the command worker does
      EXPECT_EQ(hosted->host.live().mode, phases[p - 1].mode) << "a request changes nothing before the next sample";
    }
    const QuadRollStep got = hosted->host.step(k, phases[p].pilot, hosted_plant.y());
    const QuadRollStep want = pure.step(phases[p].mode, phases[p].pilot, pure_plant.y());
    ASSERT_EQ(got.mode, phases[p].mode) << k;
    expect_same(got.rate, want.rate, "rate", k);
    expect_same(got.angle, want.angle, "angle", k);
    expect_same(got.velocity, want.velocity, "velocity", k);
    ASSERT_EQ(got.motor_command, want.motor_command) << k;
    EXPECT_EQ(hosted->host.live().mode, phases[p].mode);
    EXPECT_EQ(hosted->host.live().since_step, phases[p].from) << k;
    hosted_plant.step(got.motor_command);
    pure_plant.step(want.motor_command);
  }
}

TEST(QuadRollHost, SwitchedOffLevelsPublishTheirMeasurementOnly) {
  HostedCascade c;
  c.host.request_mode(FlightMode::kRate);
  const QuadRollStep s = c.host.step(0, 0.3, {0.1, 0.02, 0.4});
  EXPECT_FALSE(s.velocity.active);
  EXPECT_FALSE(s.angle.active);
  EXPECT_TRUE(s.rate.active);
  EXPECT_EQ(s.velocity.reference, 0.0);
  EXPECT_EQ(s.velocity.control, 0.0);
  EXPECT_EQ(s.velocity.measurement, 0.4);
  EXPECT_EQ(s.angle.measurement, 0.02);
  EXPECT_EQ(s.rate.reference, 0.3);  // rate mode: the external reference drives the rate loop
  EXPECT_EQ(s.motor_command, 0.08970 * (0.3 - 0.1));
  EXPECT_EQ(c.host.live().since_step, 0);
}

TEST(QuadRollHost, SwitchToPositionResumesTheVelocityLoopFromTheAngleReferenceInUse) {
  HostedCascade c;
  RollPlant plant;
  c.host.request_mode(FlightMode::kStabilized);
  for (int k = 0; k < 500; ++k) plant.step(c.host.step(k, 0.05, plant.y()).motor_command);
  // Hand over with the velocity reference equal to the current velocity: zero error, so the
  // velocity PI's first output is exactly the angle reference the angle loop was using.
  c.host.request_mode(FlightMode::kPosition);
  const QuadRollStep s = c.host.step(500, plant.vel, plant.y());
  EXPECT_TRUE(s.velocity.active);
  EXPECT_NEAR(s.velocity.control, 0.05, 1e-15);
  EXPECT_NEAR(s.angle.reference, 0.05, 1e-15);
  EXPECT_EQ(c.host.live().mode, FlightMode::kPosition);
  EXPECT_EQ(c.host.live().since_step, 500);
}

TEST(QuadRollHost, SwitchingALevelOffAbortsItsExperimentOnThatStep) {
  HostedCascade c;
  wire::ExperimentCommand start;
  start.asset_id = "quad";
  start.loop_id = "velocity";
  start.experiment_id = "trial4";
  start.action = wire::ExperimentAction::EXPERIMENT_START;
  start.design.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN_X5;
  start.design.amplitude = 0.3;
  start.design.output_limit = 5.0;
  start.design.max_saturation_s = 1.0;
  ASSERT_EQ(c.velocity.handle_experiment(start, 0).rep.status, wire::ReplyStatus::STATUS_OK);
  RollPlant plant;
  for (int k = 0; k < 10; ++k) {
    const QuadRollStep s = c.host.step(k, 0.0, plant.y());
    ASSERT_EQ(s.velocity.experiment, ExperimentState::kRunning) << k;
    plant.step(s.motor_command);
  }
  c.host.request_mode(FlightMode::kStabilized);
  const QuadRollStep s = c.host.step(10, 0.0, plant.y());
  EXPECT_FALSE(s.velocity.active);
  EXPECT_EQ(s.velocity.experiment, ExperimentState::kAborted);
  std::string why;
  EXPECT_EQ(c.velocity.experiment_report(&why).decision.reason, AbortReason::kLevelSwitchedOff);
  EXPECT_EQ(why, "the flight mode switched this level off at step 10");
  // The next step of the switched-off level reports nothing new, and a new experiment may start.
  EXPECT_EQ(c.host.step(11, 0.0, plant.y()).velocity.experiment, ExperimentState::kIdle);
  EXPECT_EQ(c.velocity.handle_experiment(start, 0).rep.status, wire::ReplyStatus::STATUS_OK);
}

TEST(QuadRollHost, ModeRunsTheLevelsUpToItsOwn) {
  EXPECT_TRUE(mode_runs(FlightMode::kRate, 0));
  EXPECT_FALSE(mode_runs(FlightMode::kRate, 1));
  EXPECT_TRUE(mode_runs(FlightMode::kStabilized, 1));
  EXPECT_FALSE(mode_runs(FlightMode::kStabilized, 2));
  EXPECT_TRUE(mode_runs(FlightMode::kPosition, 2));
}

}  // namespace
}  // namespace sintonia::controller
