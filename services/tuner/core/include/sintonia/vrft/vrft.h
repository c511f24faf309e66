#pragma once
// Virtual Reference Feedback Tuning: every method of docs/methods.md (equations and conventions there).
//
// Conventions
//  - Transfer functions are in POSITIVE powers of z, coefficients highest power first
//    (sintonia::signal::TransferFunction).
//  - Every filter starts at rest (zero initial conditions) at the first sample of EACH experiment;
//    experiments are filtered separately and their rows stacked, so no filter transient leaks
//    across an experiment boundary.
//  - Relative degree: Td^-1 advances by r = reldeg(Td) samples. Each regression column is
//    formed as ONE rational filter (e.g. L beta_i (1-Td)/Td, with Td's numerator cancelled
//    exactly when L contains it), delayed by d = the largest advance of any column (d = r for the
//    standard method whatever L is, unless L cancels part of it). The row for time t needs
//    y(t + d), so THE LAST d ROWS OF EACH EXPERIMENT ARE DROPPED (rows t = 0 .. N-1-d enter), as
//    peers do. Diagnostics::rows_dropped_per_experiment reports d.
//  - The least squares are solved by a streaming blocked Householder QR of [Phi | u_L]
//    (StreamingLeastSquares), never by the normal equations.
//
// Errors
//  - Bad input throws std::invalid_argument with a message naming the field: NaN/Inf
//    ("experiment 0: y[17] is NaN"), length mismatch, too few samples, improper/unstable/zero Td,
//    missing schedule. A constant input returns Status::kRankDeficient with reason naming "u".
//  - Data-dependent failures (rank deficiency) return a VrftResult with status and reason.
#include <cstddef>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/control/controller.h"
#include "sintonia/control/lpv_controller.h"
#include "sintonia/signal/transfer_function.h"
#include "sintonia/vrft/result.h"

namespace sintonia::vrft {

using signal::TransferFunction;

/// One experiment: plant input u, plant output y (same length) and the signals some methods need
/// besides them. Each field means one thing.
struct Experiment {
  std::vector<double> u;
  std::vector<double> y;    // the loop's output (joint: the capacitor voltage v)
  std::vector<double> p;    // LPV: the scheduling signal (empty if unused)
  std::vector<double> r;    // reference of the intended use (optional, spectral L)
  std::vector<double> y2;   // IV: the instrument run (same u, independent noise)
  std::vector<double> i_l;  // joint: the inductor current
  std::string name;         // for messages; "experiment <i>" if empty
};

/// The experiments a design reads, as a view: a vector's, an array's, or a braced list's at the
/// call site (`design_standard({e}, ...)`: a parameter only, the list lives for the call), never
/// copied by the designers.
class Experiments : public std::span<const Experiment> {
 public:
  using std::span<const Experiment>::span;
  Experiments(std::span<const Experiment> s) : std::span<const Experiment>(s) {}
  Experiments(std::initializer_list<Experiment> l) : std::span<const Experiment>(l.begin(), l.size()) {}
};

/// Prefilter L(z) choices (docs/methods.md §1).
struct Prefilter {
  enum class Kind {
    kTdOneMinusTd,         // L = Td (1 - Td)   (default)
    kUnity,                // L = 1
    kTdSquaredNormalized,  // L = Td^2 / Td(1)^2
    kUser,                 // L = user
    kSpectral,             // |L|^2 = |Td|^2 |1-Td|^2 Phi_r / Phi_u, Phi from AR(ar_order) fits
    kTdSquared,            // L = Td^2   (the feedback method's default, UPS eq. 27)
  };
  Kind kind = Kind::kTdOneMinusTd;
  TransferFunction user;   // kUser only; must be proper and stable
  int ar_order = kDefaultArOrder;  // kSpectral: Yule-Walker AR order for Phi_u (and Phi_r if r is given)
  static constexpr int kDefaultArOrder = 8;

  static Prefilter td_one_minus_td() { return {}; }
  static Prefilter unity() { return {Kind::kUnity, TransferFunction(), 8}; }
  static Prefilter td_squared_normalized() { return {Kind::kTdSquaredNormalized, TransferFunction(), 8}; }
  static Prefilter custom(TransferFunction l) { return {Kind::kUser, std::move(l), 8}; }
  static Prefilter spectral(int ar_order = 8) { return {Kind::kSpectral, TransferFunction(), ar_order}; }
  static Prefilter td_squared() { return {Kind::kTdSquared, TransferFunction(), 8}; }
};
/// The kind's word, the same in the spec file, `tune --filter` and the IDL (FILTER_<WORD>):
/// td_one_minus_td, unity, td_squared_normalized, user, spectral, td_squared.
std::string to_string(Prefilter::Kind k);

struct Options {
  /// Singular values below rank_tolerance * sigma_max count as zero (rank deficiency).
  double rank_tolerance = 1e-10;
  /// Above this condition number a warning is added.
  double warn_condition_number = 1e8;
  /// Rows per QR block. 256 keeps a block's filter and QR buffers in L1 together: with the Gram
  /// update, 10^6 x 6 ran 5-10 % faster than with 512 (and p = 12 2 % slower); BENCHMARKS.md.
  std::size_t block_rows = 256;
  /// Rows skipped at the START of each experiment (e.g. to discard an initial transient of a plant
  /// that was not at rest); 0 = all rows (consistent with the zero initial conditions).
  std::size_t skip_initial_rows = 0;
  /// Warn when a controller zero has |z| >= 1 or Re z < 0 (the UPS thesis rejects those); with
  /// reject_bad_zeros = true such a design returns Status::kRejected.
  bool reject_bad_zeros = false;
};

/// The L(z) actually used (resolves the kind; kSpectral estimates from the experiments' u and r).
TransferFunction resolve_prefilter(const Prefilter& l, const TransferFunction& td, Experiments experiments);

/// Validates td: at most kMaxTfCoefficients (limits.h) in num and den, nonzero, proper, stable.
/// Throws std::invalid_argument naming field_name.
void validate_reference_model(const TransferFunction& td, const std::string& field_name = "td");
/// Throws std::invalid_argument "<field>.den: 5003 coefficients, at most 64" when num or den of tf
/// has more than kMaxTfCoefficients (limits.h). The user prefilter is checked as "prefilter".
void validate_coefficient_count(const TransferFunction& tf, const std::string& field);

// ---------------------------------------------------------------------------------------------
/// Standard VRFT (docs/methods.md §1): rho = argmin (1/N) sum [L(u - beta^T rho ebar)]^2,
/// ebar = (1 - Td)/Td y. beta: the controller basis C = beta^T rho (e.g. LinearController::basis()).
VrftResult design_standard(Experiments experiments, const TransferFunction& td,
                           const std::vector<TransferFunction>& beta, const Prefilter& l = {},
                           const Options& opt = {});

/// Instrumental-variable VRFT from two runs with the same excitation: every experiment carries
/// y2, the output of the second run. Phi is built from y, the instrument Z from y2, and
/// rho = (Z^T Phi)^-1 Z^T u_L (solved by column-pivoted QR of the p x p matrix).
VrftResult design_iv(Experiments experiments, const TransferFunction& td, const std::vector<TransferFunction>& beta,
                     const Prefilter& l = {}, const Options& opt = {});

/// Flexible VRFT, non-iterative variant (quadcopter §3.2.1): Td(k, z) = k * td_shape(z) with the
/// static gain k free and C = beta^T rho. With L independent of k (default Td^2/Td(1)^2, or unity,
/// or user), eq. (16) is linear in (rho/k, rho):
///   L u = sum_i (rho_i/k) [L beta_i td_shape^-1 y] - rho_i [L beta_i y].
/// Returns rho and k (k = theta2.theta1/theta1.theta1; exact for one parameter, the thesis's case).
/// Throws std::invalid_argument naming "prefilter" for the k-dependent kinds (td_one_minus_td, spectral).
VrftResult design_flexible(Experiments experiments, const TransferFunction& td_shape,
                           const std::vector<TransferFunction>& beta,
                           const Prefilter& l = Prefilter::td_squared_normalized(), const Options& opt = {});

/// Feedback-path VRFT (UPS §3.4): the plant input is u = r - C(z, rho) y. With w = Td^-1 y - u,
/// rho = argmin mean[L (w - beta^T rho y)]^2; default L = Td^2 (eq. 27). Used for K_iL with
/// y = i_L and Td = T_diL (ups_current_model) and beta = {1}. The prefilter is td_squared,
/// td_squared_normalized, unity or user; the others throw std::invalid_argument naming "prefilter".
VrftResult design_feedback_path(Experiments experiments, const TransferFunction& td,
                                const std::vector<TransferFunction>& beta, const Prefilter& l = Prefilter::td_squared(),
                                const Options& opt = {});

/// ControllerClass of an LPV controller (control::LpvController): Q(z^-1) ascending with q[0] = 1,
/// n delayed coefficients, basis f_j of the scheduling signal.
struct LpvStructure {
  std::vector<double> q{1.0, -1.0};
  std::size_t n = 3;
  control::ScheduleBasis basis = control::ScheduleBasis::monomials(1);
};

/// LPV VRFT (LPV thesis eq. 27-31): alpha_j(t) = L/Q [f_j(p(t)) ebar(t)], Psi_ij(t) = alpha_j(t-i),
/// Theta = argmin sum (L u - <Theta, Psi>)^2. ebar comes from the raw y (L acts after the
/// multiplication by f_j(p)), so Td's numerator must have its zeros inside the unit circle.
/// Every experiment needs p. The result carries theta, rho (= Theta row-major) and the schedule range
/// of the data; make_lpv_controller() turns it into a controller.
VrftResult design_lpv(Experiments experiments, const TransferFunction& td,
                      const LpvStructure& structure, const Prefilter& l = {}, const Options& opt = {});
control::LpvController make_lpv_controller(const VrftResult& r, const LpvStructure& structure);

/// Joint single-experiment estimate for the UPS (the thesis's open problem, docs/methods.md §5): the
/// plant input is u = C_v(z, rho) (r - v) - K i_L. With the virtual reference rbar = Td^-1 v,
/// u = beta_v^T rho (rbar - v) - K i_L is linear in (rho, K):
///   L u = sum_i rho_i [L beta_i (Td^-1 - 1) v] - K [L i_L],
/// experiments carry y = v and i_l = i_L. Returns rho (voltage controller) followed by K in rho.
VrftResult design_joint_voltage_current(Experiments experiments, const TransferFunction& td,
                                        const std::vector<TransferFunction>& beta_v, const Prefilter& l = {},
                                        const Options& opt = {});

/// Adds the zero/pole warnings of an LTI design (controller = sum rho_i beta_i) to r.diagnostics
/// and sets kRejected when opt.reject_bad_zeros and a zero is outside the unit circle or has Re < 0.
void check_controller(VrftResult& r, const std::vector<TransferFunction>& beta, const Options& opt);

/// Sum rho_i beta_i as one transfer function.
TransferFunction controller_transfer_function(const std::vector<TransferFunction>& beta, const Eigen::VectorXd& rho);

}  // namespace sintonia::vrft
