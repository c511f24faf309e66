#pragma once
// The wire's ExperimentDesign (idl/sintonia.idl) as the core's, field for field. One definition,
// for the controller node and for the tuner's in-process test worlds.

#include "sintonia/controller/experiment_design.h"
#include "sintonia/wire/types.h"

namespace sintonia::controller {

// Throws std::invalid_argument "design.excitation is not a known ExcitationKind (got N)" for an
// enumerator outside the IDL's; every other field is checked by make_experiment_plan.
ExperimentDesign design_from_wire(const wire::ExperimentDesign& d);

}  // namespace sintonia::controller
