#include "sintonia/tuner/step_design.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "sintonia/control/controller.h"
#include "sintonia/controller/controller_factory.h"

namespace sintonia::tuner {

vrft::Method method_of(wire::TuningMethod m) {
  using wire::TuningMethod;
  switch (m) {
    case TuningMethod::METHOD_STANDARD: return vrft::Method::kStandard;
    case TuningMethod::METHOD_IV: return vrft::Method::kIv;
    case TuningMethod::METHOD_FLEXIBLE: return vrft::Method::kFlexible;
    case TuningMethod::METHOD_LPV: return vrft::Method::kLpv;
    case TuningMethod::METHOD_FEEDBACK: return vrft::Method::kFeedback;
    case TuningMethod::METHOD_JOINT: return vrft::Method::kJoint;
  }
  throw std::invalid_argument("method: unknown value " + std::to_string(static_cast<int>(m)));
}

vrft::DesignSpec design_spec(const RecipeStep& step, const LoopConfig& loop) {
  vrft::DesignSpec s;
  s.method = method_of(step.method);
  s.td = step.td;
  s.prefilter = step.prefilter;
  s.options.skip_initial_rows = static_cast<std::size_t>(std::llround(step.skip_initial_s / loop.descriptor.ts_s));
  if (s.method == vrft::Method::kFeedback) {
    s.beta = {signal::TransferFunction()};
  } else if (s.method == vrft::Method::kLpv) {
    s.lpv.basis = control::ScheduleBasis::monomials(loop.spec.lpv_degree);
  } else {
    const std::vector<double> zeros(controller::structure_gain_count(loop.spec), 0.0);
    const auto ctrl = controller::make_controller(loop.spec, zeros);
    if (const auto* lin = dynamic_cast<const control::LinearController*>(ctrl.get())) s.beta = lin->basis();
  }
  return s;
}

}  // namespace sintonia::tuner
