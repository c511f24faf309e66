#pragma once
// Structure-specific validation of a gain vector (issue 4, "checks specific to the structure").

#include <vector>

#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {

// Number of gains a structure needs under a declaration:
//   kP 1 (kp); kPi 2 (kp, ki); kPid 3 (kp, ki, kd); kFeedbackGain 1 (k);
//   kResonant: numerator coefficients, 1 ..= 2 + resonant_extra_delays + 1;
//   kLpvPid: 3 · lpv_basis_count (Θ row-major, rows i = 0..2 of e(t−i), columns f_j);
//   kLinearTf: any count ≥ 1 (one per basis function).
// Returns 0 for "any".
std::size_t required_gain_count(const LoopSpec& spec);

// Builds the controller's transfer function from the values and checks:
//   - the gain count required by the structure (kWrongLength);
//   - every pole |z| < 1, except one integrator pole at z = 1 (PI, PID, LPV PID, linear TF) or
//     the resonant pair on e^(±jΩ₀), Ω₀ = 2π f₀ ts_s (kUnstable, naming the pole);
//   - for kResonant, that the pair is on e^(±jΩ₀) within 1e-9 (kResonantOffF0).
// The values are assumed finite and in bounds (check_values runs those first).
GainStatus check_structure(const LoopSpec& spec, const std::vector<double>& values);

}  // namespace sintonia::controller
