#pragma once
// ControllerClass-specific validation of a gain vector (issue 4, "checks specific to the structure").

#include <vector>

#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {

// Builds the controller with the shared control classes (make_controller) and checks:
//   - the gain count the class takes (kWrongLength);
//   - its poles (roots of D(z), or of Q for the LPV PID): every pole |z| < 1 − 1e-9, except a
//     single integrator pole at z = 1 (PI, PID, LPV PID, linear TF) and, for kResonant, the pair
//     e^(±jΩ₀) (kUnstable, naming the pole);
//   - for kResonant, that the class's pair lies on e^(±jΩ₀), Ω₀ = 2π f₀ ts_s, within 1e-9
//     (kResonantOffF0);
//   - with require_stable_positive_zeros, every zero of C(z) has |z| < 1 and Re z > 0 (kBadZero,
//     naming the zero).
// With these classes the denominators are fixed by the declaration, so the pole checks trip on a
// bad declaration (e.g. an unstable linear_tf_den) rather than on the values; they run on every
// request anyway, so a structure whose poles do depend on its gains is covered the same way.
// The values are assumed finite and in bounds (check_values runs those checks first).
GainStatus check_structure(const LoopSpec& spec, const std::vector<double>& values);

}  // namespace sintonia::controller
