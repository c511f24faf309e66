#pragma once
// Verification of a candidate controller independent of the VRFT fit (issue 6, "Safety"):
// identify an ARX model of the loop's plant from the same data, close the loop with the
// candidate, check the closed-loop poles and predict J_MR against Td on the experiment's reference,
// and compare with the same prediction for the gains in service.
#include <cstddef>
#include <functional>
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
  double intercept = 0.0;                 // c of a local model (identify_local_arx), else 0
  std::size_t rows = 0;                   // regression rows fitted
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

/// Local ARX model of a scheduled plant around the schedule range [p_lo, p_hi]:
///   A(q^-1) y(t) = B(q^-1) u(t - nk) + c + e(t),
/// fitted by least squares only on the rows t whose window of schedule samples p(t - i),
/// i = 0..max(na, nk+nb-1), all lie in [p_lo, p_hi]. The intercept c absorbs the local equilibrium
/// (the data are deviations from another operating point); g is A, B alone. Throws
/// std::invalid_argument as identify_arx, naming "p" (length, non-finite, fewer than 2(na+nb+1)
/// rows in range) or "p_lo" (p_lo < p_hi, both finite).
ArxModel identify_local_arx(const std::vector<double>& u, const std::vector<double>& y, const std::vector<double>& p,
                            double p_lo, double p_hi, std::size_t na, std::size_t nb, std::size_t nk = 1);

/// identify_arx_auto's order selection on local models (abs_tol relative to the rms of all of y).
ArxModel identify_local_arx_auto(const std::vector<double>& u, const std::vector<double>& y,
                                 const std::vector<double>& p, double p_lo, double p_hi, std::size_t max_order,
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

/// A scheduled controller frozen at the schedule value p: an LTI transfer function (positive powers of z).
using FrozenController = std::function<signal::TransferFunction(double p)>;

struct ScheduledVerificationOptions {
  /// The data's schedule range [min p, max p] is cut into this many equal bins; each bin is one
  /// operating point: a local ARX model of its data, the controllers frozen at its centre.
  std::size_t points = 3;
  std::size_t max_order = 6;              // of the local ARX models (identify_local_arx_auto)
  VerificationOptions verification;       // max_pole_modulus at every point, worse_tolerance on the means
};

struct OperatingPointCheck {
  double p = std::numeric_limits<double>::quiet_NaN();  // the frozen schedule value (bin centre)
  double p_lo = std::numeric_limits<double>::quiet_NaN(), p_hi = std::numeric_limits<double>::quiet_NaN();
  ArxModel model;                         // local model on [p_lo, p_hi]
  Verification v;                         // verify_candidate on it (ok: stable; J_MR is judged on the means)
};

struct ScheduledVerification {
  bool ok = false;
  std::string reason;                     // empty when ok
  std::vector<OperatingPointCheck> points;  // low to high schedule
  double max_pole_modulus = std::numeric_limits<double>::quiet_NaN();         // over every point
  double jmr_predicted_candidate = std::numeric_limits<double>::quiet_NaN();  // mean over the points
  double jmr_predicted_current = std::numeric_limits<double>::quiet_NaN();    // mean (NaN if unstable anywhere)
};

/// Verification of a scheduled (LPV) candidate at several operating points across the data's
/// schedule range: at each point, the local ARX model closed with the candidate and with the
/// current gains, both frozen at the point. Refused when the candidate's loop has a pole with
/// |z| > max_pole_modulus at any point ("at schedule 0.325 (local ARX(1,1) on [0.25, 0.4], 399
/// rows): predicted closed loop unstable: ..."), or when its predicted J_MR averaged over the
/// points is worse than the current gains' average (compared only when the current loop is stable
/// at every point). Every point is evaluated and reported.
/// Why the mean and not every point: a trial that visits the schedule range averages its error
/// over the points it visits, and a frozen point's prediction (on `reference`, not the trial's
/// profile) is only local. On the CSTR the LTI PID designed by VRFT predicts 1.42e-3 against a
/// detuned PID's 1.56e-4 at y = 0.35 but measures 3.8x better on the test reference (1.19e-4
/// against 4.50e-4). Why several points: one global model with the controller frozen at the mean
/// schedule mixes the operating points of a nonlinear plant into one poor model (on the CSTR it
/// refused an LPV design that measures 25x better than the PID in service).
/// Throws std::invalid_argument naming "points" (>= 1), "p" (constant, or as identify_local_arx:
/// too few rows in a bin), or the fields of identify_local_arx.
ScheduledVerification verify_scheduled_candidate(const std::vector<double>& u, const std::vector<double>& y,
                                                 const std::vector<double>& p, const FrozenController& candidate_at,
                                                 const FrozenController& current_at,
                                                 const signal::TransferFunction& td,
                                                 const std::vector<double>& reference,
                                                 const ScheduledVerificationOptions& opt = {});

}  // namespace sintonia::tuner
