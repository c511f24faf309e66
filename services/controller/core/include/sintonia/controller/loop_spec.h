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
  ControllerClass controller_class = ControllerClass::CTRL_P;
  double ts_s = 0.0;                    // sampling period [s], > 0
  std::vector<std::string> gain_names;  // the complete set, unique, [A-Za-z0-9_.-]; fixes the length
  std::vector<GainBound> bounds;        // one per gain
  double u_min = -1.0;                  // actuator limits (u is clamped to them; saturation is
  double u_max = 1.0;                   //   u outside them before the clamp); u_min < u_max
  // kResonant (ResonantController): resonant frequency f₀ [Hz] in (0, 1/(2 ts_s)) and the
  // number of poles n ∈ {2, 3, 4} (the pair on e^(±jΩ₀) times z^(n−2)); n + 1 gains.
  double resonant_f0_hz = 0.0;
  int resonant_num_poles = 2;
  // kLinearTf (LinearController): C(z, ρ) = Σ ρ_i n_i(z) / D(z); one basis numerator per gain,
  // polynomials in positive powers of z, highest power first; deg n_i ≤ deg D.
  // A kLinearTf may also declare resonant_f0_hz > 0: its denominator must then hold the resonant
  // pair e^(±j2πf₀ts) (checked like the resonant structure's).
  std::vector<std::vector<double>> linear_tf_basis;
  std::vector<double> linear_tf_den;
  // kLpvPid (LpvController::pid): scheduling basis f_j(p) = p^j, j = 0..lpv_degree; gains are
  // Θ (3 × (lpv_degree + 1)) row-major.
  int lpv_degree = 1;
  // Linear structures: also require every controller zero strictly inside the unit circle with a
  // positive real part (the UPS thesis's acceptance of a resonant design, thesis 002 §4). This
  // check depends on the gains. Default off.
  bool require_stable_positive_zeros = false;
};

// The core's loop id of a wire (asset_id, loop_id): "<asset>.<loop>", so that gain-set hashes
// differ across assets.
std::string core_loop_id(const std::string& asset_id, const std::string& loop_id);

// Throws std::invalid_argument naming the field and the allowed range when the declaration is
// inconsistent (empty loop_id, bad characters, ts_s ≤ 0, names/bounds count mismatch, a bound
// with min > max or not finite, u_min ≥ u_max, f0 outside (0, Nyquist), ...).
void validate_loop_spec(const LoopSpec& spec);

}  // namespace sintonia::controller
