#pragma once
// Outcome of a VRFT design: status, reason, gains and diagnostics.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/control/lpv_controller.h"

namespace sintonia::vrft {

enum class Status {
  kOk,            // gains computed; read warnings
  kRankDeficient, // the regressor lost rank (no excitation, constant input, too many parameters)
  kRejected,      // solved, but the result fails an acceptance rule (see reason)
};

std::string to_string(Status s);

struct Diagnostics {
  /// J_VR = (1/N) sum (u_L - Phi rho)^2 over the N rows used.
  double j_vr = std::numeric_limits<double>::quiet_NaN();
  /// sigma_max/sigma_min of the regressor Phi (2-norm); Inf if singular.
  double condition_number = std::numeric_limits<double>::quiet_NaN();
  /// Numerical rank of Phi (singular values above rank_tolerance * sigma_max).
  std::size_t rank = 0;
  std::size_t num_params = 0;
  /// Regression rows actually used (after the reldeg(Td) rows dropped per experiment).
  std::size_t samples_used = 0;
  /// Rows dropped per experiment for Td's relative degree (the last r rows).
  std::size_t rows_dropped_per_experiment = 0;
  /// IV only: condition number of Z^T Phi.
  double iv_condition_number = std::numeric_limits<double>::quiet_NaN();
  /// Controller zeros and poles of the designed controller (LTI classes).
  Eigen::VectorXcd controller_zeros;
  Eigen::VectorXcd controller_poles;
  std::vector<std::string> warnings;
};

struct VrftResult {
  Status status = Status::kOk;
  /// Empty when status == kOk; otherwise why the design failed.
  std::string reason;
  /// The parameter vector rho (C = beta^T rho); for LPV: Theta row-major (Theta_ij at i*m + j).
  Eigen::VectorXd rho;
  /// Flexible VRFT: the estimated static gain k of Td(k, z). NaN for other methods.
  double k = std::numeric_limits<double>::quiet_NaN();
  /// LPV: Theta (n x m) and the schedule range seen in the data.
  Eigen::MatrixXd theta;
  control::ScheduleRange schedule_range;
  Diagnostics diagnostics;

  bool ok() const { return status == Status::kOk; }
};

}  // namespace sintonia::vrft
