#pragma once
// Builds the shared control class (sintonia::control) a loop declaration names.

#include <memory>
#include <vector>

#include "sintonia/control/controller.h"
#include "sintonia/controller/loop_spec.h"

namespace sintonia::controller {

// kP → PController, kPi → PiController (thesis form ρ + ϱ z/(z−1)), kPid → PidController,
// kLinearTf → LinearController(linear_tf_basis, linear_tf_den), kResonant →
// ResonantController(resonant_num_poles, resonant_f0_hz, 1/ts_s), kLpvPid → LpvController::pid
// with monomials up to lpv_degree, kFeedbackGain → FeedbackGain.
// Allocates (configuration time). Throws std::invalid_argument (from the class, naming the field)
// when the declaration or the values do not fit the class.
std::unique_ptr<control::Controller> make_controller(const LoopSpec& spec, const std::vector<double>& values);

// Number of gains the structure takes under the declaration (the class's num_params()).
std::size_t structure_gain_count(const LoopSpec& spec);

}  // namespace sintonia::controller
