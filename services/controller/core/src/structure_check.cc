#include "sintonia/controller/structure_check.h"

#include <sstream>

namespace sintonia::controller {

std::size_t required_gain_count(const LoopSpec& spec) {
  switch (spec.structure) {
    case Structure::kP: return 1;
    case Structure::kPi: return 2;
    case Structure::kPid: return 3;
    case Structure::kFeedbackGain: return 1;
    case Structure::kLpvPid: return 3 * static_cast<std::size_t>(spec.lpv_basis_count);
    case Structure::kResonant:
    case Structure::kLinearTf: return 0;
  }
  return 0;
}

GainStatus check_structure(const LoopSpec& spec, const std::vector<double>& values) {
  const std::size_t need = required_gain_count(spec);
  if (need != 0 && values.size() != need) {
    std::ostringstream os;
    os << "values must hold " << need << " gains for structure " << structure_name(spec.structure)
       << " (got " << values.size() << ")";
    return {GainError::kWrongLength, os.str()};
  }
  return {};
}

}  // namespace sintonia::controller
