#include "sintonia/controller/controller_factory.h"

#include <stdexcept>

#include "sintonia/control/lpv_controller.h"

namespace sintonia::controller {

std::size_t structure_gain_count(const LoopSpec& spec) {
  switch (spec.controller_class) {
    case ControllerClass::CTRL_P: return 1;
    case ControllerClass::CTRL_PI: return 2;
    case ControllerClass::CTRL_PID: return 3;
    case ControllerClass::CTRL_FEEDBACK_GAIN: return 1;
    case ControllerClass::CTRL_RESONANT: return static_cast<std::size_t>(spec.resonant_num_poles) + 1;
    case ControllerClass::CTRL_LINEAR_TF: return spec.linear_tf_basis.size();
    case ControllerClass::CTRL_LPV_PID: return 3 * (static_cast<std::size_t>(spec.lpv_degree) + 1);
  }
  return 0;
}

std::unique_ptr<control::Controller> make_controller(const LoopSpec& spec, const std::vector<double>& v) {
  const std::size_t need = structure_gain_count(spec);
  if (v.size() != need) {
    throw std::invalid_argument("values must hold " + std::to_string(need) + " gains for structure " +
                                std::string(controller_class_name(spec.controller_class)) + " (got " +
                                std::to_string(v.size()) + ")");
  }
  switch (spec.controller_class) {
    case ControllerClass::CTRL_P: return std::make_unique<control::PController>(v[0]);
    case ControllerClass::CTRL_PI: return std::make_unique<control::PiController>(v[0], v[1]);
    case ControllerClass::CTRL_PID: return std::make_unique<control::PidController>(v[0], v[1], v[2]);
    case ControllerClass::CTRL_FEEDBACK_GAIN: return std::make_unique<control::FeedbackGain>(v[0]);
    case ControllerClass::CTRL_RESONANT:
      return std::make_unique<control::ResonantController>(spec.resonant_num_poles, spec.resonant_f0_hz,
                                                           1.0 / spec.ts_s, v);
    case ControllerClass::CTRL_LINEAR_TF:
      return std::make_unique<control::LinearController>(spec.linear_tf_basis, spec.linear_tf_den, v);
    case ControllerClass::CTRL_LPV_PID: {
      const auto m = static_cast<Eigen::Index>(spec.lpv_degree + 1);
      Eigen::MatrixXd theta(3, m);
      for (Eigen::Index i = 0; i < 3; ++i)
        for (Eigen::Index j = 0; j < m; ++j) theta(i, j) = v[static_cast<std::size_t>(i * m + j)];
      return std::make_unique<control::LpvController>(
          control::LpvController::pid(control::ScheduleBasis::monomials(spec.lpv_degree), theta));
    }
  }
  throw std::invalid_argument("structure is not a known controller structure");
}

}  // namespace sintonia::controller
