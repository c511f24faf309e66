#pragma once
// The declaration of one loop: which structure it hosts, its gain names and bounds, its
// actuator limits and structure-specific constants. Fixed at configuration.

#include <cstdint>
#include <string>
#include <vector>

#include "sintonia/controller/gain_set.h"

namespace sintonia::controller {

struct GainBound {
  double min = 0.0;  // inclusive; finite
  double max = 0.0;  // inclusive; finite, ≥ min
};

struct LoopSpec {
  std::string loop_id;                  // non-empty, characters [A-Za-z0-9_.-] only
  Structure structure = Structure::kP;
  double ts_s = 0.0;                    // sampling period [s], > 0
  std::vector<std::string> gain_names;  // the complete set; fixes the vector length
  std::vector<GainBound> bounds;        // one per gain
  double u_min = -1.0;                  // actuator limits (u is clamped to them; saturation is
  double u_max = 1.0;                   //   u outside them before the clamp); u_min < u_max
  // kResonant: the resonant frequency f₀ [Hz], in (0, 1/(2 ts_s)).
  double resonant_f0_hz = 0.0;
  // kResonant: extra poles at z = 0 beyond the resonant pair (0, 1 or 2).
  int resonant_extra_delays = 0;
  // kPid / kLpvPid: derivative filter pole (0 = pure backward difference), in [0, 1).
  double derivative_pole = 0.0;
  // kLinearTf: the fixed denominator of every basis function, coefficients of z^0..z^n in
  // positive powers (leading coefficient last).
  std::vector<double> linear_tf_denominator;
  // kLpvPid: the number of scheduling basis functions f_j(p) = p^j, j = 0..n−1 (≥ 1).
  int lpv_basis_count = 1;
};

// Throws std::invalid_argument naming the field and the allowed range when the declaration is
// inconsistent (empty loop_id, bad characters, ts_s ≤ 0, names/bounds count mismatch, a bound
// with min > max or not finite, u_min ≥ u_max, f0 outside (0, Nyquist), ...).
void validate_loop_spec(const LoopSpec& spec);

}  // namespace sintonia::controller
