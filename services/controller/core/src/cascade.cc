#include "sintonia/controller/cascade.h"

#include <stdexcept>
#include <utility>

namespace sintonia::controller {
LevelSignals signals_of(const LoopStep& s) noexcept {
  LevelSignals l;
  l.active = true;
  l.reference = s.reference;
  l.control = s.control;
  l.measurement = s.measurement;
  l.saturated = s.saturated;
  l.version = s.version;
  l.applied_commit = s.applied_commit;
  l.experiment = s.experiment;
  return l;
}

const char* flight_mode_name(FlightMode m) noexcept {
  switch (m) {
    case FlightMode::kRate: return "rate";
    case FlightMode::kStabilized: return "stabilized";
    case FlightMode::kPosition: return "position";
  }
  return "unknown";
}

QuadRollCascade::QuadRollCascade(LoopCore rate, LoopCore angle, LoopCore velocity)
    : rate_(std::move(rate)), angle_(std::move(angle)), velocity_(std::move(velocity)) {}

UpsVoltageCascade::UpsVoltageCascade(LoopCore voltage, LoopCore current)
    : voltage_(std::move(voltage)), current_(std::move(current)) {
  if (current_.spec().controller_class != ControllerClass::CTRL_FEEDBACK_GAIN) {
    throw std::invalid_argument("current level must have structure feedback_gain (got " +
                                std::string(controller_class_name(current_.spec().controller_class)) + ")");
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
