#pragma once
// Data-quality gate run before any solver sees a dataset (issue 6, "Safety"): finiteness, length,
// recorder gaps, persistence of excitation of u and the conditioning of an ARX regressor.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace sintonia::tuner {

struct DataQualityOptions {
  std::size_t min_samples = 200;        // N >= min_samples
  std::size_t required_pe_order = 2;    // u must be persistently exciting of at least this order
  std::size_t max_pe_order = 20;        // the PE order is searched up to this n
  double pe_rel_tolerance = 1e-9;       // lambda_min(R_n)/lambda_max(R_n) above this counts as full rank
  /// Regressor [-y(t-1..na), u(t-nk..t-nk-nb+1)]. The default na = 0 (lagged inputs only) judges
  /// the excitation, not the model order: with na > 0, noise-free data of a plant of order < na
  /// makes the y columns exactly dependent (see the test), which says nothing about the data.
  std::size_t arx_na = 0;
  std::size_t arx_nb = 4;
  std::size_t arx_nk = 1;
  double max_condition_number = 1e8;    // 2-norm condition of that regressor
  bool allow_gaps = false;              // a dataset with recorder gaps or missing samples is rejected unless true
};

struct DataQuality {
  bool ok = false;
  std::string reason;                   // empty when ok; else the first failed check and its numbers
  std::size_t samples = 0;
  std::size_t gap_count = 0;
  std::size_t expected_samples = 0;
  std::size_t received_samples = 0;
  std::size_t pe_order = 0;             // largest n <= max_pe_order with R_n(u) of full rank
  double regressor_condition_number = std::numeric_limits<double>::quiet_NaN();
  std::size_t regressor_rank = 0;
  double u_rms = 0.0;
  double y_rms = 0.0;
};

/// Persistence-of-excitation order of u: the largest n (<= max_order) for which the sample
/// covariance matrix of the lagged vector phi(t) = [u(t-1) ... u(t-n)],
///   R_n = (1/(N-n)) sum_{t=n}^{N-1} phi(t) phi(t)^T   (≈ the Toeplitz matrix of r_u(k) = E u(t)u(t+k)),
/// has lambda_min/lambda_max > rel_tol. The covariance (windowless) form is used instead of the
/// biased Toeplitz estimate because it makes the rank exact on finite data: one sinusoid gives 2,
/// m sinusoids 2m, a nonzero constant 1, zero 0. Returns 0 when N <= 1.
std::size_t persistence_of_excitation_order(const std::vector<double>& u, std::size_t max_order,
                                            double rel_tol = 1e-9);

/// The gate. u, y: the loop's plant input and output over the experiment (same length);
/// gap_count/expected/received: the recorder's loss figures. Checks, in this order, and reports the
/// first failure in `reason`: equal lengths ("y"), finite values ("u[17] is NaN"), N >= min_samples,
/// gaps == 0 and received == expected unless allow_gaps ("gap_count", "missing"), PE order >= required_pe_order, condition number of the
/// ARX regressor <= max_condition_number. Never throws on data; throws std::invalid_argument naming
/// the option when an option is out of range (arx_na + arx_nb == 0, arx_nb == 0).
DataQuality check_data_quality(const std::vector<double>& u, const std::vector<double>& y, std::size_t gap_count,
                               std::size_t expected_samples, std::size_t received_samples,
                               const DataQualityOptions& opt = {});

}  // namespace sintonia::tuner
