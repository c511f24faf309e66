#pragma once
// Controller classes shared by the tuner (VRFT basis) and the controller service (real-time loop).
//
// Transfer functions follow sintonia::signal's convention: positive powers of z, highest first.
// Every controller here is linear in its parameters: the tuner estimates the gains, the controller
// service runs step() at the sampling rate.
//
// Real-time contract: step() and reset() do not allocate and do not throw. set_gains() validates and
// returns false (keeping the old gains) when the new ones are bad; it does not allocate either.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "sintonia/signal/transfer_function.h"

namespace sintonia::control {

using signal::Poly;
using signal::TransferFunction;

/// Common run-time interface of every controller class.
class Controller {
 public:
  virtual ~Controller() = default;
  /// Short class name ("p", "pi", "pid", "resonant", "lpv", "feedback_gain", "linear").
  virtual std::string kind() const = 0;
  virtual std::size_t num_params() const = 0;
  virtual std::span<const double> gains() const = 0;
  /// Replaces the gains. bumpless = true keeps the internal state (past outputs), so the output
  /// continues smoothly from its last value; bumpless = false restarts the controller at rest.
  /// Returns false and keeps the old gains if the size is wrong or a gain is not finite.
  virtual bool set_gains(std::span<const double> gains, bool bumpless) noexcept = 0;
  /// Controller output for the error e(k) (for FeedbackGain: the measured variable y(k)).
  /// p is the scheduling variable; LTI controllers ignore it.
  virtual double step(double e, double p = 0.0) noexcept = 0;
  /// Back to rest (zero history).
  virtual void reset() noexcept = 0;
  // No anti-windup: the history holds the outputs step() returned, whatever the actuator applied
  // (services/controller/core/include/sintonia/controller/loop_core.h says what that means).
};

/// C(z, rho) = sum_i rho_i n_i(z) / D(z): numerator basis polynomials n_i with a common, known
/// denominator D. beta_i(z) = n_i(z)/D(z). Run in direct form I on D(z) u = N(z, rho) e, so that a
/// gain change with bumpless = true keeps the past outputs (the velocity form of an integrating
/// controller is bumpless by construction).
class LinearController : public Controller {
 public:
  /// Throws std::invalid_argument naming "numerator_basis" (empty, or deg n_i > deg D: improper),
  /// "den" (zero, non-finite) or "gains" (wrong size, non-finite).
  LinearController(std::vector<Poly> numerator_basis, Poly den, std::vector<double> gains);

  std::string kind() const override { return "linear"; }
  std::size_t num_params() const override { return basis_.size(); }
  std::span<const double> gains() const override { return gains_; }
  bool set_gains(std::span<const double> gains, bool bumpless) noexcept override;
  double step(double e, double p = 0.0) noexcept override;
  void reset() noexcept override;
  /// Initialises the history as if the controller had held the output u0 with zero error (for a
  /// bumpless hand-over from another controller whose last output was u0).
  void initialize_output(double u0) noexcept;

  /// beta(z): the VRFT regressor basis, C = beta^T rho.
  std::vector<TransferFunction> basis() const;
  /// C(z) with the current gains.
  TransferFunction transfer_function() const;
  const Poly& den() const { return den_; }

 private:
  void rebuild_numerator() noexcept;

  std::vector<Poly> basis_;  // each padded to len(den_), highest power first
  Poly den_;                 // monic
  std::vector<double> gains_;
  std::vector<double> num_;     // N(z, rho) in z^-1 ascending (len = order+1)
  std::vector<double> e_hist_;  // e(k), e(k-1), ...
  std::vector<double> u_hist_;  // u(k-1), u(k-2), ...
};

/// C = Kp.
class PController : public LinearController {
 public:
  explicit PController(double kp = 0.0);
  std::string kind() const override { return "p"; }
};

/// The quadcopter thesis's PI: C(z) = rho + varrho z/(z - 1); gains {rho, varrho}.
class PiController : public LinearController {
 public:
  PiController(double rho = 0.0, double varrho = 0.0);
  std::string kind() const override { return "pi"; }
};

/// PID: C(z) = kp + ki z/(z - 1) + kd (z - 1)/z; gains {kp, ki, kd} (backward-difference derivative).
class PidController : public LinearController {
 public:
  PidController(double kp = 0.0, double ki = 0.0, double kd = 0.0);
  std::string kind() const override { return "pid"; }
};

/// Resonant controller (internal model of a sinusoid at f0_hz):
///   C(z) = (rho_0 z^n + rho_1 z^(n-1) + ... + rho_n) / ((z^2 - 2 cos(Omega) z + 1) z^(n-2)),
///   Omega = 2 pi f0_hz / fs_hz, n = num_poles in {2, 3, 4}; n + 1 gains, highest power first.
/// (The UPS thesis misprints the denominator as z^2 + 0.99986 z + 1; this is the correct form.)
class ResonantController : public LinearController {
 public:
  /// Throws std::invalid_argument naming "num_poles" (not 2..4), "f0_hz" or "fs_hz"
  /// (need 0 < f0_hz < fs_hz/2), or "gains" (size != num_poles + 1).
  ResonantController(int num_poles, double f0_hz, double fs_hz, std::vector<double> gains = {});
  std::string kind() const override { return "resonant"; }
  /// z^2 - 2 cos(Omega) z + 1 times z^(n-2).
  static Poly denominator(int num_poles, double f0_hz, double fs_hz);
};

/// Gain in the feedback path: the plant input is u = r - K y; step(y) returns K y.
class FeedbackGain : public Controller {
 public:
  explicit FeedbackGain(double k = 0.0);
  std::string kind() const override { return "feedback_gain"; }
  std::size_t num_params() const override { return 1; }
  std::span<const double> gains() const override { return {&k_, 1}; }
  bool set_gains(std::span<const double> gains, bool bumpless) noexcept override;
  double step(double y, double p = 0.0) noexcept override { (void)p; return k_ * y; }
  void reset() noexcept override {}
  /// beta(z) = {1}.
  std::vector<TransferFunction> basis() const { return {TransferFunction()}; }

 private:
  double k_;
};

}  // namespace sintonia::control
