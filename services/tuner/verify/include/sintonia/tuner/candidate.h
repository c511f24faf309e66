#pragma once
// Candidate validation through the controller core's own checks (length, finite, bounds,
// structure: poles, resonant pair, zeros), so the tuner refuses exactly what the controller would.
#include <string>
#include <vector>

#include "sintonia/controller/loop_spec.h"

namespace sintonia::tuner {

struct CandidateCheck {
  bool ok = false;
  std::string code;     // controller::gain_error_name, e.g. "out_of_bounds"
  std::string message;  // empty when ok
};

/// controller::check_values(spec, values) as a result; never throws.
CandidateCheck validate_candidate(const controller::LoopSpec& spec, const std::vector<double>& values);

}  // namespace sintonia::tuner
