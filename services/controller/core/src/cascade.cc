#include "sintonia/controller/cascade.h"

#include <stdexcept>
#include <utility>

namespace sintonia::controller {
namespace {

LevelSignals signals_of(const LoopStep& s) {
  LevelSignals l;
  l.active = true;
  l.reference = s.reference;
  l.control = s.control;
  l.measurement = s.measurement;
  l.saturated = s.saturated;
  l.version = s.version;
  l.experiment = s.experiment;
  return l;
}

LevelSignals inactive(const LoopCore& c, double measurement) {
  LevelSignals l;
  l.measurement = measurement;
  l.version = c.active()->version;
  return l;
}

}  // namespace

QuadRollCascade::QuadRollCascade(LoopCore rate, LoopCore angle, LoopCore velocity)
    : rate_(std::move(rate)), angle_(std::move(angle)), velocity_(std::move(velocity)) {}

QuadRollStep QuadRollCascade::step(FlightMode mode, double pilot, const QuadRollMeasurements& y) noexcept {
  // An outer level switched on takes over from the reference its inner level had, so the
  // switch does not kick the inner loop.
  if (started_ && mode != last_mode_) {
    if (mode != FlightMode::kRate && last_mode_ == FlightMode::kRate) angle_.prepare_resume(last_rate_ref_);
    if (mode == FlightMode::kPosition) velocity_.prepare_resume(last_angle_ref_);
  }
  // A level switched off cannot run its experiment: stop it now rather than let it resume
  // whenever the mode comes back.
  if (mode != FlightMode::kPosition) velocity_.abort_experiment(AbortReason::kLevelSwitchedOff);
  if (mode == FlightMode::kRate) angle_.abort_experiment(AbortReason::kLevelSwitchedOff);
  QuadRollStep out;
  out.mode = mode;
  double rate_ref = pilot;
  if (mode == FlightMode::kPosition) {
    const LoopStep v = velocity_.step(pilot, y.velocity_m_s);
    out.velocity = signals_of(v);
    const LoopStep a = angle_.step(v.control, y.angle_rad);
    out.angle = signals_of(a);
    rate_ref = a.control;
  } else if (mode == FlightMode::kStabilized) {
    out.velocity = inactive(velocity_, y.velocity_m_s);
    const LoopStep a = angle_.step(pilot, y.angle_rad);
    out.angle = signals_of(a);
    rate_ref = a.control;
  } else {
    out.velocity = inactive(velocity_, y.velocity_m_s);
    out.angle = inactive(angle_, y.angle_rad);
  }
  const LoopStep r = rate_.step(rate_ref, y.rate_rad_s);
  out.rate = signals_of(r);
  out.motor_command = r.control;
  last_rate_ref_ = r.reference;
  last_angle_ref_ = out.angle.active ? out.angle.reference : y.angle_rad;
  last_mode_ = mode;
  started_ = true;
  return out;
}

UpsVoltageCascade::UpsVoltageCascade(LoopCore voltage, LoopCore current)
    : voltage_(std::move(voltage)), current_(std::move(current)) {
  if (current_.spec().structure != Structure::kFeedbackGain) {
    throw std::invalid_argument("current level must have structure feedback_gain (got " +
                                std::string(structure_name(current_.spec().structure)) + ")");
  }
}

UpsStep UpsVoltageCascade::step(double v_ref, const UpsMeasurements& y) noexcept {
  UpsStep out;
  const LoopStep v = voltage_.step(v_ref, y.voltage_v);
  out.voltage = signals_of(v);
  const LoopStep c = current_.step(v.control, y.inductor_current_a);
  out.current = signals_of(c);
  out.inverter_voltage_v = c.control;
  return out;
}

}  // namespace sintonia::controller
