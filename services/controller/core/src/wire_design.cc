#include "sintonia/controller/wire_design.h"

#include <stdexcept>
#include <string>

namespace sintonia::controller {

ExperimentDesign design_from_wire(const wire::ExperimentDesign& d) {
  const int kind = static_cast<int>(d.excitation);
  if (kind < 0 || kind > static_cast<int>(ExcitationKind::kRefSteps))
    throw std::invalid_argument("design.excitation is not a known ExcitationKind (got " + std::to_string(kind) + ")");
  ExperimentDesign c;
  c.excitation = static_cast<ExcitationKind>(kind);
  c.amplitude = d.amplitude;
  c.offset = d.offset;
  c.duration_s = d.duration_s;
  c.period_s = d.period_s;
  c.tones_hz = d.tones_hz;
  c.seed = d.seed;
  c.output_limit = d.output_limit;
  c.max_saturation_s = d.max_saturation_s;
  c.load_step_at_s = d.load_step_at_s;
  c.load_step_duration_s = d.load_step_duration_s;
  c.load_step_admittance_s = d.load_step_admittance_s;
  c.settle_s = d.settle_s;
  c.levels = d.levels;
  return c;
}

}  // namespace sintonia::controller
