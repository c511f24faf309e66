#include "sintonia/controller/structure_check.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sintonia/control/lpv_controller.h"
#include "sintonia/controller/controller_factory.h"
#include "sintonia/signal/polynomial.h"

namespace sintonia::controller {
namespace {

constexpr double kPoleTol = 1e-9;

}  // namespace

GainStatus check_structure(const LoopSpec& spec, const std::vector<double>& values) {
  std::ostringstream os;
  const std::size_t need = structure_gain_count(spec);
  if (values.size() != need) {
    os << "values must hold " << need << " gains for structure " << controller_class_name(spec.controller_class)
       << " (got " << values.size() << ")";
    return {GainError::kWrongLength, os.str()};
  }
  std::unique_ptr<control::Controller> c;
  try {
    c = make_controller(spec, values);
  } catch (const std::invalid_argument& e) {
    return {GainError::kUnstable, std::string("controller cannot be built: ") + e.what()};
  }
  signal::Poly den;
  if (auto* lin = dynamic_cast<control::LinearController*>(c.get())) {
    den = lin->den();
  } else if (auto* lpv = dynamic_cast<control::LpvController*>(c.get())) {
    den = lpv->q();  // Q(z^-1) ascending = Q in positive powers, highest first
  } else {
    return {};  // a static gain has no poles
  }
  if (den.size() <= 1) return {};
  const Eigen::VectorXcd poles = signal::poly_roots(den);

  const double omega0 = 2.0 * std::numbers::pi * spec.resonant_f0_hz * spec.ts_s;
  const std::complex<double> res(std::cos(omega0), std::sin(omega0));
  // A linear TF may declare a resonance too (resonant_f0_hz > 0): its pair is then allowed, and
  // required, exactly like the resonant structure's.
  const bool resonant = spec.controller_class == ControllerClass::CTRL_RESONANT ||
                        (spec.controller_class == ControllerClass::CTRL_LINEAR_TF && spec.resonant_f0_hz > 0.0);
  const bool integrator_allowed = spec.controller_class != ControllerClass::CTRL_RESONANT;
  bool integrator_used = false, res_pos = false, res_neg = false;
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    const std::complex<double> p = poles[i];
    if (std::abs(p) < 1.0 - kPoleTol) continue;
    if (resonant && std::abs(p - res) < kPoleTol && !res_pos) {
      res_pos = true;
      continue;
    }
    if (resonant && std::abs(p - std::conj(res)) < kPoleTol && !res_neg) {
      res_neg = true;
      continue;
    }
    if (integrator_allowed && std::abs(p - 1.0) < kPoleTol && !integrator_used) {
      integrator_used = true;
      continue;
    }
    if (resonant && std::abs(std::abs(p) - 1.0) < 1e-6 && std::abs(p.imag()) > kPoleTol) {
      // On the unit circle but at another frequency: a resonant denominator with wrong
      // coefficients (e.g. the UPS thesis's misprinted z^2 + 0.99986 z + 1).
      os << "resonant poles of loop '" << spec.loop_id << "' must lie on e^(+-j 2pi f0 ts), f0 = "
         << spec.resonant_f0_hz << " Hz (got a pole at " << std::abs(std::arg(p)) / (2.0 * std::numbers::pi * spec.ts_s)
         << " Hz)";
      return {GainError::kResonantOffF0, os.str()};
    }
    os << "controller of loop '" << spec.loop_id << "' has a pole at " << p.real() << (p.imag() < 0 ? "-" : "+")
       << std::abs(p.imag()) << "j (|z| = " << std::abs(p) << "); only |z| < 1"
       << (resonant ? ", the resonant pair" : "") << (integrator_allowed ? " and one integrator at z = 1" : "")
       << " are allowed";
    return {GainError::kUnstable, os.str()};
  }
  if (resonant && !(res_pos && res_neg)) {
    os << "resonant poles of loop '" << spec.loop_id << "' must lie on e^(+-j 2pi f0 ts), f0 = "
       << spec.resonant_f0_hz << " Hz (the pair is missing)";
    return {GainError::kResonantOffF0, os.str()};
  }
  if (spec.require_stable_positive_zeros) {
    if (auto* lin = dynamic_cast<control::LinearController*>(c.get())) {
      const signal::TransferFunction tf = lin->transfer_function();
      if (tf.is_zero()) return {GainError::kBadZero, "controller of loop '" + spec.loop_id + "' is identically zero"};
      const Eigen::VectorXcd zeros = tf.zeros();
      for (Eigen::Index i = 0; i < zeros.size(); ++i) {
        const std::complex<double> z = zeros[i];
        if (std::abs(z) < 1.0 && z.real() > 0.0) continue;
        os << "controller of loop '" << spec.loop_id << "' has a zero at " << z.real() << (z.imag() < 0 ? "-" : "+")
           << std::abs(z.imag()) << "j; require_stable_positive_zeros needs |z| < 1 and Re z > 0";
        return {GainError::kBadZero, os.str()};
      }
    }
  }
  return {};
}

}  // namespace sintonia::controller
