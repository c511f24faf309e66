// The LPV thesis's CSTR experiments (§4.2), one definition for the tests, the CLI and the recipes.
#pragma once

#include <cstddef>
#include <vector>

namespace sintonia::plantsim {

// The closed-loop test reference of §4.2: "between 0.1 and 0.4 in jumps of amplitude 0.06", here
// 0.10 → 0.40 → 0.10 (11 levels), samples_per_level samples each (the thesis does not say how long;
// 100 samples = 10 s gives J = 9.3e-6 / 1.3e-5 / 1.59e-4 for the thesis's LPV, interpolated and
// LTI controllers against the printed 1.17e-5 / 1.49e-5 / 1.56e-4). Absolute y; it starts at the
// equilibrium y = 0.1 (u = Cstr::equilibrium_input(0.1) = 6.4).
// Throws std::invalid_argument naming "samples_per_level" if it is 0.
std::vector<double> cstr_test_reference(std::size_t samples_per_level = 100);

// The identification input of §4.2: a step every hold_samples samples (6 s at Ts = 0.1 s) to the
// equilibrium input of the next output level, n samples in all (3600). The output levels climb
// from 0.1 to 0.4 in a zigzag of +step, −step, +step (so every level is approached from above and
// from below), then descend the same way, and repeat. The thesis gives neither the levels nor
// Fig. 10's data; what it fixes is the step timing, the sample count and the range. Small steps
// are what reproduce its design: with step = 0.025 the thesis's printed Θ and LTI PID come within
// 3.5 % and 11 % of the least-squares optimum J_VR on these data, against 13× and 1.6× on steps
// to uniformly random levels (services/tuner/core/test/lpv_cases_test.cc).
// Throws std::invalid_argument naming the field: step in (0, 0.3] ("step"), hold_samples >= 1,
// n >= 1.
std::vector<double> cstr_identification_input(double step = 0.025, std::size_t hold_samples = 60,
                                              std::size_t n = 3600);

}  // namespace sintonia::plantsim
