#pragma once
// Verification of a candidate controller independent of the VRFT fit (issue 6, "Safety"):
// identify an ARX model of the loop's plant from the same data, close the loop with the
// candidate, check the closed-loop poles and predict J_MR against Td on the experiment's reference,
// and compare with the same prediction for the gains in service.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/signal/transfer_function.h"

namespace sintonia::tuner {

/// ARX model  A(q^-1) y(t) = B(q^-1) u(t - nk) + e(t),
///   A = 1 + a_1 q^-1 + ... + a_na q^-na,  B = b_1 + b_2 q^-1 + ... + b_nb q^-(nb-1),
/// fitted by least squares (Householder QR, not the normal equations) over t = max(na, nk+nb-1) .. N-1.
struct ArxModel {
  std::size_t na = 0, nb = 0, nk = 1;
  Eigen::VectorXd a;                      // a_1..a_na
  Eigen::VectorXd b;                      // b_1..b_nb
  signal::TransferFunction g;             // the same model in positive powers of z
  double residual_rms = std::numeric_limits<double>::quiet_NaN();
  double condition_number = std::numeric_limits<double>::quiet_NaN();
};

/// Throws std::invalid_argument naming "u"/"y" (length mismatch, non-finite, too short for the
/// orders) or "nb"/"nk" (nb >= 1, nk >= 1).
ArxModel identify_arx(const std::vector<double>& u, const std::vector<double>& y, std::size_t na, std::size_t nb,
                      std::size_t nk = 1);

/// Order selection for noise-free or lightly noisy data: fits ARX(n, n) for n = 1..max_order and
/// returns the smallest n whose residual RMS is within (1 + rel_tol) of the best one plus
/// abs_tol * rms(y). An over-parameterised exact fit would leave arbitrary pole/zero pairs that
/// can look unstable, so the smallest adequate order is used. Throws as identify_arx.
ArxModel identify_arx_auto(const std::vector<double>& u, const std::vector<double>& y, std::size_t max_order,
                           std::size_t nk = 1, double rel_tol = 0.05, double abs_tol = 1e-9);

/// Closed loop of the model g with controller c in the forward path: T = g c / (1 + g c);
/// feedback_path = true: the controller is in the feedback path (u = r - c y): T = g / (1 + g c).
signal::TransferFunction predicted_closed_loop(const signal::TransferFunction& g, const signal::TransferFunction& c,
                                               bool feedback_path = false);

/// Predicted J_MR = mean[(T r - Td r)^2] over t = skip..N-1, both filters from rest.
double predicted_jmr(const signal::TransferFunction& t, const signal::TransferFunction& td,
                     const std::vector<double>& r, std::size_t skip = 0);

struct VerificationOptions {
  double max_pole_modulus = 1.0 - 1e-6;   // every closed-loop pole |z| <= this
  /// The candidate is refused when jmr_candidate > jmr_current * (1 + worse_tolerance).
  double worse_tolerance = 0.0;
  bool feedback_path = false;
};

struct Verification {
  bool ok = false;
  std::string reason;                      // empty when ok
  Eigen::VectorXcd closed_loop_poles;      // of the candidate loop
  double max_pole_modulus = std::numeric_limits<double>::quiet_NaN();
  double jmr_predicted_candidate = std::numeric_limits<double>::quiet_NaN();
  double jmr_predicted_current = std::numeric_limits<double>::quiet_NaN();
  bool current_stable = false;
  double current_max_pole_modulus = std::numeric_limits<double>::quiet_NaN();
};

/// Closes the loop of `model` with c_candidate and with c_current (the gains in service), predicts
/// both J_MR on `reference`, and refuses (ok = false, reason) when the candidate loop has a pole with
/// |z| > max_pole_modulus ("predicted closed loop unstable: pole 1.0123 ...") or predicts a J_MR
/// worse than the current gains' (only compared when the current loop is itself stable).
Verification verify_candidate(const ArxModel& model, const signal::TransferFunction& c_candidate,
                              const signal::TransferFunction& c_current, const signal::TransferFunction& td,
                              const std::vector<double>& reference, const VerificationOptions& opt = {});

}  // namespace sintonia::tuner
