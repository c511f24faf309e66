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
  bool applied_commit = false;  // a newly committed set took effect at this step
  // kAborted also on the step a mode switch turned the level off during an experiment.
  ExperimentState experiment = ExperimentState::kIdle;
};

// The signals of a level that was stepped.
LevelSignals signals_of(const LoopStep& s) noexcept;

// Quadcopter flight modes of thesis 000 §3.1 (Fig. 2 switches):
//   kRate (acro): the pilot's command is the roll-rate reference; only the rate loop runs.
//   kStabilized: the command is the roll-angle reference; angle → rate.
//   kPosition: the command is the lateral-velocity reference; velocity → angle → rate.
enum class FlightMode : std::uint8_t { kRate, kStabilized, kPosition };

// "rate", "stabilized", "position".
const char* flight_mode_name(FlightMode m) noexcept;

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

// The flight-mode switch of the roll cascade, over any kind of level: the pure LoopCore
// (QuadRollCascade below) or the daemon's LoopHost, which wraps a LoopCore with its command
// mailboxes. A Level provides, from the loop's own thread:
//   LoopStep step(double reference, double measurement);
//   bool prepare_resume(double u0);          // LoopCore::prepare_resume
//   void abort_experiment(AbortReason);      // LoopCore::abort_experiment
//   bool experiment_running() const;
//   const std::shared_ptr<const GainVersion>& active() const;
// One definition of the switching logic, so the daemon runs exactly what the core is tested for.
class QuadRollSwitch {
 public:
  // One sample in the given mode. When a mode switch activates an outer level, that level is
  // resumed bumplessly from the reference its inner level was using (prepare_resume). An
  // experiment on a level the mode switches off is aborted (reason kLevelSwitchedOff); that
  // step reports the level kAborted. Never throws, never allocates (LoopCore levels).
  template <class Level>
  QuadRollStep step(Level& rate, Level& angle, Level& velocity, FlightMode mode, double pilot,
                    const QuadRollMeasurements& y) noexcept;

  // The mode of the last step (kRate before the first).
  FlightMode mode() const noexcept { return last_mode_; }
  bool started() const noexcept { return started_; }

 private:
  template <class Level>
  static LevelSignals switched_off(Level& level, double measurement) noexcept;

  FlightMode last_mode_ = FlightMode::kRate;
  bool started_ = false;
  double last_rate_ref_ = 0.0;
  double last_angle_ref_ = 0.0;
  // An experiment's signal replaced the angle's (rate's) reference at the last step: the levels
  // above it drive nothing and are held (stepped with zero error) so that they do not wind up.
  bool angle_trial_ = false;
  bool rate_trial_ = false;
};

// Roll axis: rate (C1) ← angle (C2) ← velocity (C3). The levels are ordinary LoopCores (any
// structure): commits and experiments go to each level through rate()/angle()/velocity().
class QuadRollCascade {
 public:
  QuadRollCascade(LoopCore rate, LoopCore angle, LoopCore velocity);

  // One sample in the given mode (QuadRollSwitch::step). Never throws, never allocates.
  QuadRollStep step(FlightMode mode, double pilot_command, const QuadRollMeasurements& y) noexcept {
    return switch_.step(rate_, angle_, velocity_, mode, pilot_command, y);
  }

  LoopCore& rate() noexcept { return rate_; }
  LoopCore& angle() noexcept { return angle_; }
  LoopCore& velocity() noexcept { return velocity_; }

 private:
  LoopCore rate_, angle_, velocity_;
  QuadRollSwitch switch_;
};

template <class Level>
LevelSignals QuadRollSwitch::switched_off(Level& level, double measurement) noexcept {
  LevelSignals l;
  l.measurement = measurement;
  l.version = level.active()->version;
  // A level switched off cannot run its experiment: stop it now rather than let it resume
  // whenever the mode comes back, and say so on this step.
  const bool was_running = level.experiment_running();
  level.abort_experiment(AbortReason::kLevelSwitchedOff);
  if (was_running) l.experiment = ExperimentState::kAborted;
  return l;
}

template <class Level>
QuadRollStep QuadRollSwitch::step(Level& rate, Level& angle, Level& velocity, FlightMode mode, double pilot,
                                  const QuadRollMeasurements& y) noexcept {
  // An outer level switched on takes over from the reference its inner level had, so the
  // switch does not kick the inner loop.
  if (started_ && mode != last_mode_) {
    if (mode != FlightMode::kRate && last_mode_ == FlightMode::kRate) angle.prepare_resume(last_rate_ref_);
    if (mode == FlightMode::kPosition) velocity.prepare_resume(last_angle_ref_);
  }
  QuadRollStep out;
  out.mode = mode;
  if (mode != FlightMode::kPosition) out.velocity = switched_off(velocity, y.velocity_m_s);
  if (mode == FlightMode::kRate) out.angle = switched_off(angle, y.angle_rad);
  double rate_ref = pilot;
  const bool hold_velocity = angle_trial_ || rate_trial_;
  if (mode == FlightMode::kPosition) {
    const LoopStep v = velocity.step(hold_velocity ? y.velocity_m_s : pilot, y.velocity_m_s);
    out.velocity = signals_of(v);
    const LoopStep a = angle.step(rate_trial_ ? y.angle_rad : v.control, y.angle_rad);
    out.angle = signals_of(a);
    rate_ref = a.control;
  } else if (mode == FlightMode::kStabilized) {
    const LoopStep a = angle.step(rate_trial_ ? y.angle_rad : pilot, y.angle_rad);
    out.angle = signals_of(a);
    rate_ref = a.control;
  }
  const LoopStep r = rate.step(rate_ref, y.rate_rad_s);
  out.rate = signals_of(r);
  angle_trial_ = out.angle.active && out.angle.experiment == ExperimentState::kRunning;
  rate_trial_ = out.rate.experiment == ExperimentState::kRunning;
  out.motor_command = r.control;
  last_rate_ref_ = r.reference;
  last_angle_ref_ = out.angle.active ? out.angle.reference : y.angle_rad;
  last_mode_ = mode;
  started_ = true;
  return out;
}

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
