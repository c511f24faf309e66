#pragma once
// A recipe step, on the loop it tunes, as the core's DesignSpec: the job engine's one converter to
// vrft::design() (the CLI's is make_setup, from the same words).
#include "sintonia/tuner/job_types.h"
#include "sintonia/tuner/recipe.h"
#include "sintonia/vrft/design.h"
#include "sintonia/wire/types.h"

namespace sintonia::tuner {

/// METHOD_<WORD> -> vrft::Method of the same word.
vrft::Method method_of(wire::TuningMethod m);

/// The step's method, Td and prefilter; the controller class the loop hosts (a linear class's
/// basis; the feedback gain's {1}; CTRL_LPV_PID's structure with the loop's schedule basis degree);
/// the regression rows of the trial's first step.skip_initial_s seconds skipped.
vrft::DesignSpec design_spec(const RecipeStep& step, const LoopConfig& loop);

}  // namespace sintonia::tuner
