#pragma once
// Cascade compositions of loop cores (issue 4, "Cascades"). Each level publishes its own
// reference, control output and measurement, so that each level can be tuned from data: the
// "plant" of an outer loop runs from that loop's control output to its measurement (the inner
// loops closed inside it).

#include <cstdint>

#include "sintonia/controller/loop_core.h"

namespace sintonia::controller {

// The signals one level used in one step.
struct LevelSignals {
  bool active = false;  // false: the level was switched off by the mode and not stepped
  double reference = 0.0;
  double control = 0.0;
  double measurement = 0.0;
  bool saturated = false;
  std::uint64_t version = 0;  // gain version used
  ExperimentState experiment = ExperimentState::kIdle;
};

// Quadcopter flight modes of thesis 000 §3.1 (Fig. 2 switches):
//   kRate (acro): the pilot's command is the roll-rate reference; only the rate loop runs.
//   kStabilized: the command is the roll-angle reference; angle → rate.
//   kPosition: the command is the lateral-velocity reference; velocity → angle → rate.
enum class FlightMode : std::uint8_t { kRate, kStabilized, kPosition };

struct QuadRollMeasurements {
  double rate_rad_s = 0.0;     // roll rate ω
  double angle_rad = 0.0;      // roll angle φ
  double velocity_m_s = 0.0;   // lateral velocity v
};

struct QuadRollStep {
  double motor_command = 0.0;  // the rate loop's control output (differential motor command)
  FlightMode mode = FlightMode::kRate;
  LevelSignals rate, angle, velocity;
};

// Roll axis: rate (C1) ← angle (C2) ← velocity (C3). The levels are ordinary LoopCores (any
// structure): commits and experiments go to each level through rate()/angle()/velocity().
class QuadRollCascade {
 public:
  QuadRollCascade(LoopCore rate, LoopCore angle, LoopCore velocity);

  // One sample in the given mode. When a mode switch activates an outer level, that level is
  // resumed bumplessly from the reference its inner level was using (LoopCore::prepare_resume).
  // An experiment on a level the mode switches off is aborted (reason kLevelSwitchedOff).
  // Never throws, never allocates.
  QuadRollStep step(FlightMode mode, double pilot_command, const QuadRollMeasurements& y) noexcept;

  LoopCore& rate() noexcept { return rate_; }
  LoopCore& angle() noexcept { return angle_; }
  LoopCore& velocity() noexcept { return velocity_; }

 private:
  LoopCore rate_, angle_, velocity_;
  FlightMode last_mode_ = FlightMode::kRate;
  bool started_ = false;
  double last_rate_ref_ = 0.0;
  double last_angle_ref_ = 0.0;
};

struct UpsMeasurements {
  double voltage_v = 0.0;             // capacitor (output) voltage
  double inductor_current_a = 0.0;    // inductor current i_L
};

struct UpsStep {
  double inverter_voltage_v = 0.0;  // u = u_c − K_iL·i_L, clamped by the current level's limits
  LevelSignals voltage;             // reference v_ref, control u_c, measurement v
  LevelSignals current;             // reference u_c, control u, measurement i_L
};

// UPS (thesis 002 §3.4): resonant voltage loop with the inner inductor-current feedback gain in
// the feedback path. The current level must have structure kFeedbackGain.
class UpsVoltageCascade {
 public:
  // Throws std::invalid_argument naming "current" if the current level is not kFeedbackGain.
  UpsVoltageCascade(LoopCore voltage, LoopCore current);
  UpsStep step(double voltage_reference_v, const UpsMeasurements& y) noexcept;

  LoopCore& voltage() noexcept { return voltage_; }
  LoopCore& current() noexcept { return current_; }

 private:
  LoopCore voltage_, current_;
};

}  // namespace sintonia::controller
